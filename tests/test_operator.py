"""The virtual operator: determinism, labels, subjects, postures, physiology in the data."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from handyman.core.features import ANGLE_INPUTS, compute_features
from handyman.core.sensors import RAW_MAX, RAW_MIN, SENSORS_22, THESIS_SENSORS, sensor_index
from handyman.edges.library import load_library
from handyman.errors import ScenarioError
from handyman.sim.operator import (
    AB_TO_FLEX,
    DESIGN_SUBJECTS,
    EVERYDAY,
    FLEX_TO_AB,
    HELD_OUT_SUBJECTS,
    JOINTS,
    MAX_FIT,
    MAX_OVERSHOOT,
    N_SUBJECTS,
    TRANSITION,
    crosstalk,
    enslaving_matrix,
    get_subject,
    glove_slip,
    label_region,
    minimum_jerk,
    readout,
    simulate,
    simulate_with_truth,
    spikes,
    tremor,
)
from handyman.sim.scenarios import loads_scenario, resolve_scenario

RATE = 90.0
SETTLE = 10  # frames after a label change before a posture counts as held (filter + transient)
POSTURE_TOL = 5.0  # counts: held mean vs. target (trial jitter σ 1.5, drift ≤ 1, sway, noise)
ENSLAVING_TOL = 0.05  # absolute, on displacement ratios
STATIC = ("standby", "formation3", "grasp3", "grasp_pistol")
ANGLE_COLS = [sensor_index(j) for j in ANGLE_INPUTS]


@pytest.fixture(scope="module")
def session():
    return resolve_scenario("session")


def held(rec, label):
    """Mask of frames of ``label`` at least SETTLE frames after the label began."""
    lab = rec.labels
    start = np.r_[True, lab[1:] != lab[:-1]]
    run_start = np.maximum.accumulate(np.where(start, np.arange(len(lab)), 0))
    return (lab == label) & (np.arange(len(lab)) - run_start >= SETTLE)


def hold_scenario(gesture="standby", seconds=20.0):
    text = f'[[steps]]\ngesture = "{gesture}"\nhold = {seconds}\n'
    return loads_scenario(text, name="hold")


def test_deterministic_for_a_seed(session):
    a = simulate(session, subject=3, seed=5)
    b = simulate(session, subject=3, seed=5)
    assert np.array_equal(a.raw, b.raw) and np.array_equal(a.labels, b.labels)
    c = simulate(session, subject=3, seed=6)
    assert not np.array_equal(a.raw[: len(c)], c.raw[: len(a)])


def test_session_labels_and_order(session):
    rec = simulate(session, mode=3)
    assert rec.labels is not None and rec.labels.shape == (len(rec),)
    order = [str(x) for x in dict.fromkeys(rec.labels.tolist())]
    assert order == [
        "standby", TRANSITION, "formation3", "grasp3",
        "XR", "XT", "YR", "YT", "ZR", "ZT", "grasp_pistol", "PG",
    ]  # fmt: skip
    assert rec.labels[0] == "standby" and rec.labels[-1] == "standby"
    assert 40.0 < rec.t[-1] < 70.0
    np.testing.assert_allclose(np.diff(rec.t), 1 / RATE, rtol=0, atol=1e-12)


def test_finger_modes_pick_formation_and_grasp(session):
    two = set(simulate(session, mode=2).labels.tolist())
    assert {"formation2", "grasp2"} <= two and "ZR" not in two and "formation3" not in two
    five = set(simulate(session, mode=5).labels.tolist())
    assert "grasp5" in five and not any(x.startswith("formation") for x in five)
    with pytest.raises(ScenarioError, match="not performed in 2-finger mode"):
        simulate(resolve_scenario("ZR"), mode=2)


@pytest.mark.parametrize("name", ["XR", "XT", "YR", "YT", "ZR", "ZT", "PG"])
def test_manipulation_scenarios_repeat_their_gesture(name):
    rec = simulate(resolve_scenario(name), seed=1)
    runs = np.flatnonzero(np.r_[True, rec.labels[1:] != rec.labels[:-1]])
    labels = [str(rec.labels[i]) for i in runs]
    if name == "PG":  # the pistol grip's grasp is entered from standby (thesis 2.1), and
        # its posture is PG's: the pulls start from it without a move
        lead = ["standby", TRANSITION, "grasp_pistol", name]
    else:
        lead = ["standby", TRANSITION, "formation3", TRANSITION, "grasp3", TRANSITION, name]
    assert labels[: len(lead)] == lead
    assert labels[-1] == "standby"
    assert np.sum(rec.labels == name) / RATE > 8.0  # ten strokes out and back


def test_values_are_glove_counts():
    sc = resolve_scenario("session")
    for k in range(N_SUBJECTS):
        rec = simulate(sc, subject=k, seed=k)
        assert rec.raw.dtype == np.uint8 and rec.raw.shape[1] == 22
        assert rec.raw.min() >= 1 and rec.raw.max() <= 254


def test_nominal_subject_holds_the_library_prototypes(session, lib):
    rec = simulate(session, subject=0, seed=2)
    for g in STATIC:
        mean = rec.raw[held(rec, g)][:, ANGLE_COLS].mean(axis=0)
        proto = np.array([lib.prototype(g)[j] for j in ANGLE_INPUTS])
        assert np.max(np.abs(mean - proto)) < POSTURE_TOL, g


def test_other_subjects_hold_their_own_version_of_the_prototypes(session, lib):
    k = 4
    subj = get_subject(k)
    rec = simulate(session, subject=k, seed=2)
    standby = np.array([lib.prototype("standby")[j] for j in ANGLE_INPUTS])
    gain, offset = subj.gain[ANGLE_COLS], subj.offset[ANGLE_COLS]
    for g in STATIC:
        nominal = subj.posture(lib, g)[: len(ANGLE_INPUTS)]
        expected = standby + gain * (nominal - standby) + offset
        mean = rec.raw[held(rec, g)][:, ANGLE_COLS].mean(axis=0)
        assert np.max(np.abs(mean - expected)) < POSTURE_TOL, g


def test_subjects_differ(session):
    means = []
    for k in range(N_SUBJECTS):
        rec = simulate(session, subject=k, seed=0)
        means.append(np.concatenate([rec.raw[held(rec, g)][:, ANGLE_COLS].mean(0) for g in STATIC]))
    means = np.array(means)  # (subjects, 4 gestures x 10 joints)
    for a in range(N_SUBJECTS):
        for b in range(a + 1, N_SUBJECTS):
            assert np.max(np.abs(means[a] - means[b])) > 8.0, (a, b)  # counts
    spread = means.max(0) - means.min(0)
    assert np.median(spread) > 15.0  # counts: wider than a narrow set such as RBase "5"
    assert N_SUBJECTS >= 10


def test_a_held_posture_is_never_still():
    rec = simulate(hold_scenario(), subject=0, seed=0)
    assert all(len(np.unique(rec.raw[:, i])) >= 3 for i in range(22))


@pytest.mark.parametrize(("hz", "rms"), [(6.5, 0.1), (10.0, 0.25), (11.5, 0.4)])
def test_tremor_is_a_narrow_band_of_the_given_rms(hz, rms):
    x = tremor(np.random.default_rng(3), 30 * 90, RATE, hz, rms)  # (n, 22)
    finger = [SENSORS_22.index(s) for s in ("IndexMCP", "IndexPIP", "MiddleMCP", "RingPIP")]
    np.testing.assert_allclose(np.sqrt(np.mean(x[:, finger] ** 2, axis=0)), rms, rtol=0.1)
    psd = np.mean(np.abs(np.fft.rfft(x[:, finger], axis=0)) ** 2, axis=1)
    f = np.fft.rfftfreq(len(x), 1 / RATE)
    band = lambda lo, hi: psd[(f >= lo) & (f < hi)].mean()  # noqa: E731
    assert band(hz - 1.5, hz + 1.5) > 20 * band(hz + 4, hz + 20)
    assert band(hz - 1.5, hz + 1.5) > 20 * band(0.1, hz - 4)
    smooth = np.convolve(psd, np.ones(31) / 31, mode="same")
    assert f[np.argmax(smooth)] == pytest.approx(hz, abs=0.5)


def displacement_ratio(rec, label, moving, other):
    m = rec.labels == label
    x = rec.raw[m][:, sensor_index(moving)].astype(float)
    y = rec.raw[m][:, sensor_index(other)].astype(float)
    x -= x.mean()
    y -= y.mean()
    return float(x @ y / (x @ x))


def test_finger_enslaving_moves_neighbours_not_the_thumb():
    rec = simulate(resolve_scenario("ZR"), subject=0, seed=0)  # MBase and MProx move
    e = enslaving_matrix()
    j = {name: i for i, name in enumerate(JOINTS)}
    drive = np.zeros(len(JOINTS))
    drive[[j["MBase"], j["MProx"]]] = 1.0
    moved = e @ drive
    expected = moved[j["RBase"]] / moved[j["MBase"]]
    assert expected > 0.3
    assert displacement_ratio(rec, "ZR", "MBase", "RBase") == pytest.approx(
        expected, abs=ENSLAVING_TOL
    )
    assert abs(displacement_ratio(rec, "ZR", "MBase", "TBase")) < ENSLAVING_TOL


def test_wrist_motion_disturbs_finger_sensors_a_little():
    rec = simulate(resolve_scenario("ZT"), subject=0, seed=0)  # P2 (WristPitch) moves
    e = enslaving_matrix()
    expected = e[JOINTS.index("IBase"), JOINTS.index("P2")]
    ratio = displacement_ratio(rec, "ZT", "P2", "IBase")
    assert 0 < expected < 0.1
    assert ratio == pytest.approx(expected, abs=ENSLAVING_TOL / 2)
    assert abs(displacement_ratio(rec, "ZT", "P2", "PProx")) < ENSLAVING_TOL / 2


def test_wrist_flexion_drags_abduction_along():
    # thesis 3.2.1: performing Z-translation, users tend to perform Y-translation too
    rec = simulate(resolve_scenario("ZT"), subject=0, seed=0)
    e = enslaving_matrix()
    expected = e[JOINTS.index("P3"), JOINTS.index("P2")]
    assert expected == pytest.approx(0.2)
    assert displacement_ratio(rec, "ZT", "P2", "P3") == pytest.approx(expected, abs=ENSLAVING_TOL)


def test_transitions_are_human_length(session):
    rec = simulate(session, subject=7, seed=1)
    t = (rec.labels == TRANSITION).astype(int)
    edges = np.flatnonzero(np.diff(np.r_[0, t, 0]))
    lengths = (edges[1::2] - edges[::2]) / RATE
    assert len(lengths) >= 10
    assert lengths.min() >= 0.3 - 1 / RATE and lengths.max() <= 0.8 + 1 / RATE


def test_manipulation_rates_sit_inside_the_rate_sets(lib):
    rec = simulate(resolve_scenario("XR"), subject=0, seed=0)
    f = compute_features(rec.raw, RATE)
    col = len(ANGLE_INPUTS) + ANGLE_INPUTS.index("TProx")
    peak = np.abs(f[rec.labels == "XR", col]).max()
    _lo, hi = lib.rate_range
    assert 100.0 < peak < 0.5 * hi  # well above stillness, well below the range's end


def test_minimum_jerk_profile():
    tau = np.linspace(0, 1, 101)
    s = minimum_jerk(tau)
    assert s[0] == 0.0 and s[-1] == 1.0 and s[50] == pytest.approx(0.5)
    assert np.all(np.diff(s) >= 0)
    assert minimum_jerk(np.array([-1.0, 2.0])).tolist() == [0.0, 1.0]


def test_subject_zero_is_nominal_and_others_are_not():
    s0 = get_subject(0)
    assert np.all(s0.gain == 1.0) and np.all(s0.offset == 0.0) and s0.style == 0.0
    lib = load_library()
    for g in lib.gestures:
        np.testing.assert_array_equal(s0.posture(lib, g)[:10], list(lib.prototype(g).values()))
    s1 = get_subject(1)
    assert np.std(s1.gain) > 0.03 and np.std(s1.offset) > 2.0
    assert 6.0 <= s1.tremor_hz <= 12.0
    with pytest.raises(ValueError, match="subject must be in"):
        get_subject(N_SUBJECTS)


def test_thesis_joints_cover_the_modelled_joints():
    assert set(JOINTS) == set(THESIS_SENSORS)


def test_scenario_gesture_errors_name_the_step(lib):
    sc = loads_scenario(
        '[[steps]]\ngesture = "standby"\n\n[[steps]]\ngesture = "wave"\n', name="x", source="x.toml"
    )
    with pytest.raises(ScenarioError) as exc:
        simulate(sc, library=lib)
    assert (exc.value.source, exc.value.line, exc.value.column) == ("x.toml", 4, "gesture")
    sc = loads_scenario(
        '[[steps]]\ngesture = "grasp3"\nrepetitions = 2\n', name="x", source="x.toml"
    )
    with pytest.raises(ScenarioError, match="static gesture"):
        simulate(sc, library=lib)


# ---------------------------------------------------------------- sensor and person model


def backlash_reference(x, width):
    """Frame-by-frame play operator, the definition ``readout`` vectorises."""
    b = x[0].copy()
    out = [b.copy()]
    for row in x[1:]:
        b = np.clip(b, row - width / 2, row + width / 2)
        out.append(b.copy())
    return np.array(out)


@pytest.mark.parametrize("width", [0.0, 0.5, 0.75, 1.0])
def test_readout_is_a_backlash_then_rounding(width):
    rng = np.random.default_rng(7)
    x = 128 + np.cumsum(rng.normal(0, 0.4, (1000, 5)), axis=0)  # (n, 5) wandering bend
    x[::97] += 300.0  # out of range on some frames: clipped to 1..254
    expected = np.clip(np.rint(backlash_reference(x, width)), RAW_MIN, RAW_MAX)
    np.testing.assert_array_equal(readout(x, width), expected.astype(np.uint8))
    if width == 0.0:
        np.testing.assert_array_equal(readout(x, 0.0), np.clip(np.rint(x), 1, 254))


@settings(max_examples=300, deadline=None)
@given(
    start=st.floats(2.0, 250.0),
    width=st.floats(0.5, 1.0),
    path=st.lists(st.floats(0.0, 1.0), min_size=2, max_size=60),
    fraction=st.floats(0.0, 0.999),
)
def test_hysteresis_never_flickers_on_sub_threshold_motion(start, width, path, fraction):
    # a bend that wanders inside a window narrower than the hysteresis changes the count
    # at most once, and never back
    x = start + fraction * width * np.array(path)[:, None]  # (n, 1)
    counts = readout(x, width)[:, 0].astype(int)
    assert np.count_nonzero(np.diff(counts)) <= 1


@settings(max_examples=300, deadline=None)
@given(
    start=st.floats(2.0, 250.0),
    width=st.floats(0.5, 1.0),
    steps=st.lists(st.floats(-1.5, 1.5), min_size=2, max_size=80),
)
def test_a_count_reverses_only_after_the_bend_moved_the_hysteresis_back(start, width, steps):
    x = start + np.cumsum(steps)
    counts = readout(x[:, None], width)[:, 0].astype(int)
    change = np.flatnonzero(np.diff(counts)) + 1  # frames where the count changed
    for a, b in itertools.pairwise(change):
        up_then_down = counts[a] > counts[a - 1] and counts[b] < counts[b - 1]
        down_then_up = counts[a] < counts[a - 1] and counts[b] > counts[b - 1]
        if up_then_down:
            assert x[a:b].max() - x[b] >= width - 1e-9
        if down_then_up:
            assert x[b] - x[a:b].min() >= width - 1e-9


def test_spikes_are_rare_single_frames_of_tens_of_counts():
    counts = np.full((60 * 90 * 10, 22), 128, dtype=np.uint8)  # 10 minutes
    counts[:, 0] = 1  # a sensor at the bottom of the range spikes upwards
    out = spikes(np.random.default_rng(1), counts, RATE, per_minute=1.0)
    hit = out != counts
    size = np.abs(out.astype(int) - counts)[hit]
    assert size.min() >= 15 and size.max() <= 60
    assert not np.any(hit[1:] & hit[:-1])  # never two frames in a row on a sensor
    assert np.all(out[hit[:, 0], 0] > 1)
    per_sensor = hit.sum(axis=0)  # expected 10 per sensor (Poisson)
    assert 150 <= per_sensor.sum() <= 290 and per_sensor.max() <= 25


def test_crosstalk_between_abduction_and_neighbouring_flex_sensors():
    base = np.full(22, 100.0)
    ab, flex = sensor_index("MiddleIndexAb"), [sensor_index("IBase"), sensor_index("MBase")]
    little, little_ab = sensor_index("PBase"), sensor_index("PinkieRingAb")  # one neighbour
    x = np.tile(base, (3, 1))
    x[1, ab] += 20.0  # the abduction sensor alone changes
    x[2, little] += 40.0  # the little finger's flex sensor alone changes
    out = crosstalk(x, base, scale=1.5)
    expected = x.copy()
    expected[1, flex] += 1.5 * AB_TO_FLEX * 20.0
    expected[2, little_ab] += 1.5 * FLEX_TO_AB * 40.0 * 40.0 / 128.0
    np.testing.assert_allclose(out, expected)  # every other sensor is untouched
    twice = crosstalk(np.vstack([x[2], base + 2 * (x[2] - base)]), base)
    assert twice[1, little_ab] - 100.0 == pytest.approx(4 * (twice[0, little_ab] - 100.0))
    np.testing.assert_array_equal(crosstalk(x, base, scale=0.0), x)


def test_glove_slip_drifts_a_few_counts_over_minutes():
    t = np.arange(0, 300.0 * RATE) / RATE
    walks = np.array([glove_slip(np.random.default_rng(s), t, 2.0) for s in range(40)])
    assert np.all(walks[:, 0] == 0.0)
    assert np.sqrt(np.mean(walks[:, -1] ** 2)) == pytest.approx(2.0, rel=0.15)
    assert np.abs(np.diff(walks, axis=1)).max() < 0.05  # slow: no frame-to-frame motion


def test_postures_are_placed_inside_the_required_labels_region(lib):
    """What the subject's own glove (fit 1) reads lies in the label's mu >= 0.5 region."""
    sets = {v.name: {mf.name: mf for mf in v.mfs} for v in lib.inputs[:10]}
    rest = lib.prototype("standby")
    placed = {}
    for k in range(1, N_SUBJECTS):
        subj = get_subject(k)
        for name, g in lib.gestures.items():
            q = subj.posture(lib, name)
            np.testing.assert_array_equal(q, subj.posture(lib, name))  # fixed per subject
            for i, joint in enumerate(ANGLE_INPUTS):
                if joint in g.posture:
                    s = SENSORS_22.index(THESIS_SENSORS[joint])
                    read = rest[joint] + subj.gain[s] * (q[i] - rest[joint]) + subj.offset[s]
                    lo, hi = label_region(sets[joint][g.posture[joint][0]])
                    assert lo - 1e-9 <= read <= hi + 1e-9, (k, name, joint)
                    placed.setdefault((name, joint), []).append((read - lo) / (hi - lo))
    # spread over the whole region, not at the peak
    fractions = np.concatenate(list(placed.values()))
    assert fractions.min() < 0.05 and fractions.max() > 0.95
    assert 0.4 < fractions.mean() < 0.6


def test_label_region_is_where_membership_reaches_one_half(lib):
    for var in lib.inputs[:10]:
        for mf in var.mfs:
            lo, hi = label_region(mf)
            mu = mf(np.array([lo, hi, (lo + hi) / 2]))
            np.testing.assert_allclose(mu[:2], 0.5, atol=1e-9)
            assert mu[2] >= 0.5


def test_transitions_start_joints_apart_and_overshoot_then_settle(lib):
    _rec, truth = simulate_with_truth(resolve_scenario("session"), subject=5, seed=3)
    subj = get_subject(5)
    edges = np.flatnonzero(np.diff(np.r_[0, (truth.phase == 1).astype(int), 0]))
    spreads, overshoots = [], []
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        q = truth.joints[a - 1 : b + int(subj.settle * RATE) + 3]  # (m, 12) from before to settled
        travel = q[-1] - q[0]
        big = np.abs(travel) > 20
        onset = np.argmax(np.abs(q - q[0]) > 0.2, axis=0)[big]  # first frame each joint moved
        spreads.append((onset.max() - onset.min()) / RATE)
        beyond = np.where(travel > 0, q.max(0) - q[-1], q[-1] - q.min(0))[big]
        overshoots.append(beyond.max())
        np.testing.assert_allclose(q[-1], truth.joints[b + int(subj.settle * RATE) + 5], atol=1e-9)
    assert max(spreads) <= subj.onset + 2 / RATE and max(spreads) > 0.03
    assert 0.5 < max(overshoots) <= MAX_OVERSHOOT + 3  # plus the neighbours' transient


@pytest.mark.parametrize("k", [0, 3, 9, 16, 21])
def test_strokes_have_the_subjects_speed_and_amplitude(k):
    subj = get_subject(k)
    for speed, amp in ((None, None), (25.0, 15.0), (300.0, 60.0)):
        _rec, truth = simulate_with_truth(
            resolve_scenario("XR"), subject=k, seed=1, stroke_speed=speed, amplitude=amp
        )  # XR: only TProx moves, so its excursion is the stroke's amplitude
        x = truth.joints[:, JOINTS.index("TProx")]
        for number in np.unique(truth.stroke[truth.stroke >= 0]):
            frames = np.flatnonzero(truth.stroke == number)
            excursion = abs(x[frames[-1] + 1] - x[frames[0] - 1])
            mean_speed = excursion / (len(frames) / RATE)
            want_amp = amp or subj.amplitude
            assert 0.85 * want_amp - 1 <= excursion <= 1.15 * want_amp + 1
            assert 0.85 * (speed or subj.stroke_speed) <= mean_speed
            assert mean_speed <= 1.2 * (speed or subj.stroke_speed)
            np.testing.assert_allclose(  # Truth.speed is the joint's speed
                truth.speed[frames[2:-2]],
                np.abs(np.gradient(x, 1 / RATE))[frames[2:-2]],
                rtol=0.1,
                atol=2.0,
            )


@pytest.mark.parametrize("name", ["session", "everyday", "calibration"])
def test_truth_is_consistent_with_the_labels(name, lib):
    rec, truth = simulate_with_truth(resolve_scenario(name), subject=14, seed=2, minutes=1)
    n = len(rec)
    assert truth.phase.shape == truth.stroke.shape == truth.speed.shape == (n,)
    assert truth.joints.shape == (n, len(JOINTS))
    manipulation = np.isin(rec.labels, [g for g, x in lib.gestures.items() if x.motion])
    assert np.all(manipulation[truth.moving])
    assert np.all((truth.stroke >= 0) == truth.moving)
    assert np.all((truth.speed > 0) <= truth.moving)
    assert np.all((truth.phase == 1) <= np.isin(rec.labels, [TRANSITION, EVERYDAY]))
    strokes = np.unique(truth.stroke[truth.moving])
    np.testing.assert_array_equal(strokes, np.arange(len(strokes)))
    if name == "everyday":
        assert not truth.moving.any()


def test_wrist_button_is_held_around_each_manipulation_steps_strokes():
    sc = resolve_scenario("session")
    rec, truth = simulate_with_truth(sc, subject=8, seed=4, button=True)
    plain = simulate(sc, subject=8, seed=4)
    np.testing.assert_array_equal(rec.raw, plain.raw)  # the button changes no sensor value
    assert plain.button is None and rec.button.dtype == bool
    edges = np.flatnonzero(np.diff(np.r_[0, rec.button.astype(int), 0]))
    presses = list(zip(edges[::2], edges[1::2], strict=True))
    assert len(presses) == 7  # XR XT YR YT ZR ZT PG in three-finger mode
    for a, b in presses:
        moving = np.flatnonzero(truth.moving[a:b]) + a
        assert len(set(rec.labels[moving])) == 1  # one manipulation step per press
        lead, lag = (moving[0] - a) / RATE, (b - 1 - moving[-1]) / RATE
        assert 0.15 - 1 / RATE <= lead <= 0.25 + 1 / RATE
        assert 0.15 - 1 / RATE <= lag <= 0.25 + 1 / RATE
    pressed = np.zeros(len(rec), dtype=bool)
    for a, b in presses:
        pressed[a:b] = True
    assert np.all(pressed[truth.moving])  # every stroke frame is inside a press


def test_subject_sets():
    assert N_SUBJECTS == 24
    assert tuple(range(12)) == DESIGN_SUBJECTS
    assert tuple(range(12, 24)) == HELD_OUT_SUBJECTS
    design = [get_subject(k) for k in DESIGN_SUBJECTS[1:]]
    held = [get_subject(k) for k in HELD_OUT_SUBJECTS]
    assert not any(s.held_out for s in design) and all(s.held_out for s in held)
    for subjects, speed, amp in ((design, (25, 250), (18, 50)), (held, (20, 300), (15, 60))):
        speeds = np.array([s.stroke_speed for s in subjects])
        amps = np.array([s.amplitude for s in subjects])
        assert speed[0] <= speeds.min() and speeds.max() <= speed[1]
        assert amp[0] <= amps.min() and amps.max() <= amp[1]
        assert speeds.max() / speeds.min() > 3  # wide, not clustered at a default
        for s in subjects:
            assert 0.5 <= s.hysteresis <= 1.0 and 6.0 <= s.tremor_hz <= 12.0
            assert 0.1 <= s.tremor <= 0.4 and s.onset <= 0.15
    gains = np.concatenate([s.gain for s in held])
    assert gains.min() >= 0.7 and gains.max() <= 1.4
    for k in range(N_SUBJECTS):
        assert get_subject(k, fit=MAX_FIT).gain.min() > 0
    loose = simulate(resolve_scenario("XT"), subject=23, fit=MAX_FIT)
    assert loose.meta["fit"] == "3" and loose.raw.min() >= 1 and loose.raw.max() <= 254
    with pytest.raises(ValueError, match=r"subject must be in 0\.\.23"):
        get_subject(24)


def test_everyday_movement(lib):
    sc = resolve_scenario("everyday")
    rec, truth = simulate_with_truth(sc, subject=2, seed=5, minutes=2)
    runs = np.flatnonzero(np.r_[True, rec.labels[1:] != rec.labels[:-1]])
    assert [str(rec.labels[i]) for i in runs] == ["standby", EVERYDAY, TRANSITION, "standby"]
    assert rec.t[runs[1]] == pytest.approx(2.0, abs=0.25)  # 2 s of standby first
    minutes = np.sum(rec.labels == EVERYDAY) / RATE / 60
    assert 2.0 <= minutes <= 2.05  # the last move may end a little after the two minutes
    q = truth.joints[rec.labels == EVERYDAY]
    home = get_subject(2).posture(lib, "standby")
    for f in "TIMRP":  # every finger flexes at some point, and the wrist moves both ways
        assert (q[:, JOINTS.index(f"{f}Prox")] - home[JOINTS.index(f"{f}Prox")]).max() > 20
    for j in ("P2", "P3"):
        assert np.ptp(q[:, JOINTS.index(j)]) > 30
    assert 0.2 < np.mean(truth.phase[rec.labels == EVERYDAY] == 1) < 0.7  # moves and holds
    a = simulate_with_truth(sc, subject=2, seed=5, minutes=2)
    np.testing.assert_array_equal(a[0].raw, rec.raw)
    np.testing.assert_array_equal(a[1].joints, truth.joints)
    other = simulate(sc, subject=2, seed=6, minutes=2)
    assert not np.array_equal(other.raw[:1000], rec.raw[:1000])
