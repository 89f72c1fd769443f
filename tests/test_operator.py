"""The virtual operator: determinism, labels, subjects, postures, physiology in the data."""

import numpy as np
import pytest

from handyman.errors import ScenarioError
from handyman.features import ANGLE_INPUTS, compute_features
from handyman.gestures import load_library
from handyman.glove.operator import (
    JOINTS,
    N_SUBJECTS,
    TRANSITION,
    enslaving_matrix,
    get_subject,
    minimum_jerk,
    simulate,
    tremor,
)
from handyman.glove.scenarios import loads_scenario, resolve_scenario
from handyman.glove.sensors import SENSORS_22, THESIS_SENSORS, sensor_index

RATE = 90.0
SETTLE = 10  # frames after a label change before a posture counts as held (filter + transient)
POSTURE_TOL = 5.0  # counts: held mean vs. target (trial jitter σ 1.5, drift ≤ 1, sway, noise)
ENSLAVING_TOL = 0.05  # absolute, on displacement ratios
STATIC = ("standby", "formation3", "grasp3", "grasp_pistol")
ANGLE_COLS = [sensor_index(j) for j in ANGLE_INPUTS]


@pytest.fixture(scope="module")
def lib():
    return load_library()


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
    if name == "PG":  # the pistol grip's grasp is entered from standby (thesis 2.1)
        lead = ["standby", TRANSITION, "grasp_pistol", TRANSITION, name]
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
