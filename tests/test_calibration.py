"""Per-user calibration: the fit, its benefit on fresh sessions, the user-library file."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from _helpers import same_library
from handyman.apps import evaluation as ev
from handyman.apps.calibration import (
    COVER,
    MARGIN,
    NOISE_PERCENTILE,
    SPEED_TO_FOOT,
    Calibration,
    calibrate,
    check_user_library,
    despike,
    dumps_library,
    held_rate_noise,
    load_user_library,
    plan,
    quantum_rate,
    recall,
    samples_from_recording,
    save_library,
)
from handyman.apps.experiments import motion_threshold, session_counted, trace_master
from handyman.core.features import ANGLE_INPUTS, FEATURE_NAMES, compute_features
from handyman.core.fuzzy.fisfile import dumps_fis
from handyman.core.fuzzy.system import MembershipFunction, Variable
from handyman.core.gestures import check_uniqueness, loads_library, set_overlap
from handyman.core.recognizers.fuzzy import FuzzyRecognizer
from handyman.edges.glove import open_glove
from handyman.edges.glove.recording import Recording
from handyman.edges.library import load_library
from handyman.errors import LibraryError, RecordingError, SourceURLError
from handyman.sim.operator import get_subject, simulate, simulate_with_truth
from handyman.sim.scenarios import resolve_scenario

SECONDS = 3.0


@pytest.fixture(scope="module")
def base():
    return load_library()


def _calibration_recording(subject: int, fit: float, seed: int = 1) -> Recording:
    return simulate(resolve_scenario("calibration"), subject=subject, seed=seed, fit=fit)


@pytest.fixture(scope="module")
def misfit(base):
    """Subject 1 with a loose glove (fit 3), calibrated on one session."""
    rec = _calibration_recording(1, 3.0)
    return calibrate(base, samples_from_recording(rec, plan(base), seconds=SECONDS))


# ---------------------------------------------------------------------- the glove fit
def test_fit_scales_the_gloves_misfit_and_leaves_fit_1_bit_identical():
    s = get_subject(5)
    assert get_subject(5, fit=1.0) is not s  # a fresh value, but the same numbers
    np.testing.assert_array_equal(get_subject(5, fit=1.0).gain, s.gain)
    loose = get_subject(5, fit=3.0)
    np.testing.assert_allclose(loose.gain - 1.0, 3.0 * (s.gain - 1.0), rtol=0, atol=1e-15)
    np.testing.assert_allclose(loose.offset, 3.0 * s.offset, rtol=0, atol=0)
    np.testing.assert_array_equal(get_subject(5, fit=0.0).gain, np.ones(22))
    sc = resolve_scenario("XR")
    a = simulate(sc, subject=5, seed=2)
    b = simulate(sc, subject=5, seed=2, fit=1.0)
    np.testing.assert_array_equal(a.raw, b.raw)
    assert "fit" not in b.meta
    assert simulate(sc, subject=5, seed=2, fit=3.0).meta["fit"] == "3"
    for bad in (-0.5, 3.5, float("nan")):
        with pytest.raises(ValueError, match=r"fit must be in 0\.\.3"):
            get_subject(1, fit=bad)


def test_sim_url_takes_fit():
    with open_glove("sim://XR?subject=5&seed=2&fit=3") as src:
        frames = list(src)
    rec = simulate(resolve_scenario("XR"), subject=5, seed=2, fit=3.0)
    np.testing.assert_array_equal(np.stack([f.values for f in frames]), rec.raw)
    with pytest.raises(SourceURLError, match=r"fit=4: must be <= 3"):
        open_glove("sim://XR?fit=4")
    with pytest.raises(SourceURLError, match=r"fit='-1': must be >= 0"):
        open_glove("sim://XR?fit=-1")


# ---------------------------------------------------------------------- the plan
def test_plan_orders_by_kind_and_keeps_the_modes_gestures(base):
    assert plan(base) == (
        "standby", "formation2", "formation3", "grasp2", "grasp3", "grasp5", "grasp_pistol",
        "XR", "XT", "YR", "YT", "ZR", "ZT", "PG",
    )  # fmt: skip
    assert plan(base, 2) == (
        "standby", "formation2", "grasp2", "grasp_pistol", "XR", "XT", "YR", "YT", "ZT", "PG",
    )  # fmt: skip
    assert plan(base, 5) == (
        "standby", "grasp5", "grasp_pistol", "XR", "XT", "YR", "YT", "ZR", "ZT", "PG",
    )  # fmt: skip


def test_calibration_scenario_holds_every_gesture_long_enough(base):
    rec = _calibration_recording(3, 3.0)
    for name in plan(base):
        held = np.flatnonzero(rec.labels == name)
        assert len(held) / rec.rate >= 6.0, name


# ---------------------------------------------------------------------- samples
def test_samples_take_the_first_seconds_of_each_gesture_after_settling(base):
    rec = _calibration_recording(2, 1.0)
    samples = samples_from_recording(rec, ["standby", "XR"], seconds=2.0)
    # 2 s at 90 Hz is 180 frames, less the 0.75 s settle (68 frames).
    assert {k: len(v) for k, v in samples.items()} == {"standby": 112, "XR": 112}
    first = int(np.argmax(rec.labels == "XR"))
    F = compute_features(despike(rec.raw), rec.rate)  # one-sample spikes removed first
    np.testing.assert_array_equal(samples["XR"], F[first + 68 : first + 180])
    raw = samples_from_recording(rec, ["XR"], seconds=2.0, spikes=False)["XR"]
    np.testing.assert_array_equal(
        raw, compute_features(rec.raw, rec.rate)[first + 68 : first + 180]
    )


def test_samples_name_the_file_and_column_when_a_gesture_is_missing(base, tmp_path):
    rec = simulate(resolve_scenario("XR"), subject=0, seed=0)  # no formation2, no PG
    rec = dataclasses.replace(rec, source=str(tmp_path / "calib.csv"))
    with pytest.raises(RecordingError) as info:
        samples_from_recording(rec, plan(base))
    msg = str(info.value)
    assert msg.startswith(f"{tmp_path / 'calib.csv'}: column label: no frames labelled")
    assert "'formation2'" in msg
    unlabelled = dataclasses.replace(rec, labels=None)
    with pytest.raises(RecordingError, match="needs a label column"):
        samples_from_recording(unlabelled, ["standby"])


# ---------------------------------------------------------------------- recall in batch
def test_batch_recall_is_the_recognisers_decision_in_every_state(base, misfit):
    rec = _calibration_recording(4, 3.0, seed=3)
    samples = samples_from_recording(rec, plan(base), seconds=2.0)
    for lib in (base, misfit.library):
        got, counted = recall(lib, samples, counted_by=base)
        recognizer = FuzzyRecognizer(lib, prepare=False)
        for name, F in samples.items():
            motion = base.gestures[name].motion
            keep = np.ones(len(F), dtype=bool)
            if motion is not None:
                for j in motion.rates:
                    keep &= np.abs(F[:, FEATURE_NAMES.index(f"D_{j}")]) >= motion_threshold(base)
            X = F[keep]
            assert counted[name] == len(X)
            hits = sum(
                sum(g == name for g in recognizer.recognize(X, state).gestures)
                for state in base.gestures[name].admissible
            )
            expected = hits / (len(X) * len(base.gestures[name].admissible))
            assert got[name] == pytest.approx(expected, abs=1e-12), name


# ---------------------------------------------------------------------- the fit
def test_calibration_keeps_the_library_unique_and_its_rules(base, misfit):
    assert isinstance(misfit, Calibration)
    user = misfit.library
    assert not misfit.kept_base
    assert check_uniqueness(user).ok
    check_user_library(user, base)  # same gestures, labels, codes, motions; sets in range
    assert [g.name for g in user.gestures.values()] == list(base.names)
    assert user.fis().rules == base.fis().rules
    assert misfit.accuracy_before < 0.5  # measured 0.34
    assert misfit.accuracy_after > 0.97
    assert misfit.changes  # the sets did move
    assert 0 < misfit.overlap[1] <= 0.15


def test_every_recorded_label_covers_its_recorded_range(base, misfit):
    """Step 2's promise, where no back-off was needed: each single-label posture's
    recorded values (0.5-99.5 % plus MARGIN) have membership >= COVER."""
    rec = _calibration_recording(1, 3.0)
    samples = samples_from_recording(rec, plan(base), seconds=SECONDS)
    user = misfit.library
    for j in ANGLE_INPUTS:
        if misfit.joints[j].level != 2.0:
            continue
        sets = {mf.name: mf for mf in user.inputs[ANGLE_INPUTS.index(j)].mfs}
        for name, F in samples.items():
            labels = base.gestures[name].posture.get(j)
            if labels is None or len(labels) != 1:
                continue
            x = F[:, ANGLE_INPUTS.index(j)]
            lo, hi = np.percentile(x, [0.5, 99.5])
            pts = np.clip(np.array([lo - MARGIN, hi + MARGIN]), 0, 255)
            assert sets[labels[0]](pts).min() >= COVER - 1e-9, (j, name)


def test_the_affine_step_alone_keeps_every_overlap():
    """Step 1 maps a joint's sets through user = gain * base + offset, which leaves the
    overlap of any two of them unchanged."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        p = np.sort(rng.uniform(0, 255, 3))
        q = np.sort(rng.uniform(0, 255, 3))
        gain, offset = rng.uniform(0.3, 3.0), rng.uniform(-50, 50)
        a, b = MembershipFunction("a", "trimf", p), MembershipFunction("b", "trimf", q)
        am = MembershipFunction("a", "trimf", gain * p + offset)
        bm = MembershipFunction("b", "trimf", gain * q + offset)
        assert set_overlap(am, bm) == pytest.approx(set_overlap(a, b), abs=1e-9)


@settings(max_examples=300, deadline=None)
@given(  # counts to 1/1000: sets and ranges as recordings give them, no denormals
    params=st.lists(st.integers(-100_000, 400_000), min_size=3, max_size=4).map(
        lambda xs: sorted(x / 1000 for x in xs)
    ),
    ends=st.tuples(st.integers(-100_000, 400_000), st.integers(1_000, 200_000)).map(
        lambda e: (e[0] / 1000, (e[0] + e[1]) / 1000)  # at least 1 count (in use 2 * MARGIN)
    ),
)
def test_cover_reaches_the_range_and_changes_nothing_it_need_not(params, ends):
    from handyman.apps.calibration.postures import _cover

    lo, hi = ends
    wide = (-1e6, 1e6)  # no clipping: the promise is exact
    before = MembershipFunction("s", "trimf" if len(params) == 3 else "trapmf", params)
    after = MembershipFunction("s", before.type, _cover(params, lo, hi, wide))
    x = np.linspace(lo, hi, 101)
    assert after(x).min() >= COVER - 1e-9
    if before(x).min() >= COVER:
        assert after.params == before.params


def test_nominal_subject_is_not_made_worse(base):
    rec = _calibration_recording(0, 1.0)
    cal = calibrate(base, samples_from_recording(rec, plan(base), seconds=SECONDS))
    assert cal.accuracy_after >= cal.accuracy_before - 1e-12
    assert check_uniqueness(cal.library).ok


def test_calibrate_rejects_bad_samples(base):
    with pytest.raises(ValueError, match="at least one gesture"):
        calibrate(base, {})
    with pytest.raises(ValueError, match="unknown gesture 'wave'"):
        calibrate(base, {"wave": np.zeros((5, 22))})
    with pytest.raises(ValueError, match=r"standby: features must have shape \(n, 22\)"):
        calibrate(base, {"standby": np.zeros((5, 21))})
    with pytest.raises(ValueError, match="must be finite"):
        calibrate(base, {"standby": np.full((5, 22), np.nan)})


def test_calibration_improves_a_fresh_session_of_a_misfitted_subject(base, misfit):
    """Subject 1, glove fit 3: calibrated on seed 1, measured on the mixed session with
    seed 7 (never seen), closed loop through the master, counted as handyman eval
    counts. Stated margin: accuracy up by at least 0.5, and at least 0.95."""
    fresh = simulate(resolve_scenario("session"), subject=1, seed=7, mode=3, fit=3.0)
    acc = {}
    for key, lib in (("default", base), ("calibrated", misfit.library)):
        trace = trace_master(fresh, FuzzyRecognizer(lib, prepare=False), lib)
        counted = session_counted(trace, base)
        acc[key] = ev.confusion(trace.labels, trace.gestures, base.names, counted=counted).accuracy
    assert acc["calibrated"] >= 0.95
    assert acc["calibrated"] - acc["default"] >= 0.5


# ---------------------------------------------------------------------- noise and rates
def _spikes(rec: Recording, frames, per_frame: float, seed: int) -> Recording:
    """``rec`` with one-sample glove spikes (15-45 counts, up or down) on ``frames``."""
    rng = np.random.default_rng(seed)
    raw = rec.raw.astype(np.int64)
    hit = (rng.random(raw.shape) < per_frame) & frames[:, None]
    jump = rng.uniform(15, 45, raw.shape) * rng.choice([-1, 1], raw.shape)
    raw[hit] += np.rint(jump[hit]).astype(np.int64)
    return dataclasses.replace(rec, raw=np.clip(raw, 1, 254).astype(np.uint8))


@settings(max_examples=200, deadline=None)
@given(
    data=st.lists(st.integers(0, 255), min_size=0, max_size=40),
    at=st.integers(1, 38),
    h=st.integers(-200, 200),
)
def test_despike_removes_a_lone_spike_and_keeps_monotone_runs(data, at, h):
    x = np.array(data, dtype=np.int64)[:, None]  # (n, 1)
    y = despike(x)
    assert y.shape == x.shape and y.dtype == np.int64
    if len(x):
        assert y[0] == x[0] and y[-1] == x[-1]  # the ends pass
    ramp = np.sort(x, axis=0)
    np.testing.assert_array_equal(despike(ramp), ramp)  # steps, ramps, strokes pass
    if at < len(x) - 1 and x[at - 1] == x[at] == x[at + 1]:
        spiky = x.copy()
        spiky[at] += h
        np.testing.assert_array_equal(despike(spiky)[at], x[at])


def test_spikes_in_held_postures_barely_move_the_noise_and_do_not_lift_the_floor(base):
    """The issue's case: one-sample glove spikes in the held postures (here about 2 per
    second over the glove) set a 99.99th percentile on their own with a rate estimator
    that passes them; the rate estimator now despikes too (features.SPIKE_JUMP), so
    the estimate without calibration's despiking (spikes=False) is the clean one, and
    the despiked estimate barely moves."""
    names = plan(base)
    rec = _calibration_recording(3, 3.0)
    held = np.isin(rec.labels, [n for n in names if base.gestures[n].is_static])
    spiky = _spikes(rec, held, 2.0 / rec.rate / 22, seed=5)
    assert int(np.sum(spiky.raw != rec.raw)) > 50  # spikes were injected
    clean = samples_from_recording(rec, names, seconds=SECONDS)
    robust = samples_from_recording(spiky, names, seconds=SECONDS)
    raw = samples_from_recording(spiky, names, seconds=SECONDS, spikes=False)
    noise = {k: held_rate_noise(base, s) for k, s in (("clean", clean), ("robust", robust))}
    assert held_rate_noise(base, raw) == pytest.approx(noise["clean"], abs=1e-9)
    assert noise["robust"] == pytest.approx(noise["clean"], rel=0.1)
    a, b = calibrate(base, clean), calibrate(base, robust)
    assert b.rate_floor[1] <= motion_threshold(base)  # not lifted to 3 times the floor
    assert b.rate_floor[1] == pytest.approx(a.rate_floor[1], rel=0.1)
    assert not b.kept_base and b.rates_fitted


def test_noise_is_read_on_the_tested_rate_inputs_at_the_stated_percentile(base):
    names = plan(base)
    samples = samples_from_recording(_calibration_recording(2, 3.0), names, seconds=SECONDS)
    tested = {f"D_{j}" for g in base.gestures.values() if g.motion for j in g.motion.rates}
    cols = [FEATURE_NAMES.index(n) for n in sorted(tested)]
    held = np.concatenate(
        [np.abs(F[:, cols]).ravel() for n, F in samples.items() if base.gestures[n].is_static]
    )
    assert held_rate_noise(base, samples) == pytest.approx(np.percentile(held, NOISE_PERCENTILE))
    assert held_rate_noise(base, {"XR": samples["XR"]}) is None  # no held posture


def test_the_quantum_is_what_the_rate_estimator_makes_of_a_one_count_step():
    for hz in (90.0, 100.0, 150.0):
        raw = np.full((400, 22), 100, dtype=np.int64)
        raw[200:] += 1
        peak = np.abs(compute_features(raw, hz)[100:, 10:]).max()
        assert quantum_rate(hz) == pytest.approx(peak)
        assert peak == 0.0  # a one-count step is not motion (features: rate 0 at rest)


def _ladder(lib, fn):
    """``lib`` with every rate set's parameters through ``fn`` (labels renamed too)."""
    inputs = []
    for v in lib.inputs:
        if v.name.startswith("D_"):
            mfs = tuple(
                MembershipFunction(f"r{k}", mf.type, tuple(fn(p) for p in mf.params))
                for k, mf in enumerate(v.mfs)
            )
            v = Variable(v.name, v.range, mfs)
        inputs.append(v)
    lib = dataclasses.replace(lib, inputs=tuple(inputs))
    return loads_library(dumps_library(lib))  # rules rebuilt for the new labels


def test_the_rate_fit_follows_another_ladder_read_from_the_library(base):
    """Nothing about the shipped ladder is assumed: scale every rate set by 1.5 (floor 6,
    the still set's foot) and rename its labels, and the fitted floor follows the same
    rule from that library, never below its still set, the sets through the same map."""
    names = plan(base)
    samples = samples_from_recording(_calibration_recording(5, 3.0), names, seconds=SECONDS)
    wide = _ladder(base, lambda p: p if abs(p) == 1000 else 1.5 * p)
    floor0 = motion_threshold(wide)
    assert floor0 == 1.5 * motion_threshold(base)
    cal = calibrate(wide, samples)
    want = max(cal.noise, floor0, min(floor0, min(cal.speeds.values()) / SPEED_TO_FOOT))
    assert cal.noise >= quantum_rate(90.0)
    assert cal.rates_fitted and not cal.kept_base
    assert cal.rate_floor == (floor0, pytest.approx(want)) and want >= floor0
    assert motion_threshold(cal.library) == pytest.approx(want)
    k = cal.rate_slope
    for before, after in zip(
        wide.inputs[len(ANGLE_INPUTS)].mfs, cal.library.inputs[len(ANGLE_INPUTS)].mfs, strict=True
    ):
        assert after.name == before.name and after.name.startswith("r")
        for p, q in zip(before.params, after.params, strict=True):
            mapped = p if abs(p) == 1000 else np.sign(p) * (want + (abs(p) - floor0) * k)
            assert q == pytest.approx(float(np.clip(mapped, -1000, 1000)))


def test_a_ladder_ending_inside_the_range_is_stretched_over_the_fastest_stroke(base):
    names = plan(base)
    samples = samples_from_recording(_calibration_recording(5, 3.0), names, seconds=SECONDS)
    # The same floor (4), the ladder squeezed to end at 103.6 counts/s: the strokes (to
    # about 300) would pass beyond it.
    short = _ladder(base, lambda p: float(np.sign(p)) * (4 + (abs(p) - 4) / 10))
    assert motion_threshold(short) == motion_threshold(base) == 4.0
    cal = calibrate(short, samples)
    assert any("ladder stretched" in n for n in cal.notes)
    ends = [abs(v) for mf in cal.library.inputs[len(ANGLE_INPUTS)].mfs for v in mf.params]
    fastest = max(
        np.percentile(np.abs(F[:, [FEATURE_NAMES.index(f"D_{j}") for j in m.rates]]).max(1), 99)
        for n, F in samples.items()
        if (m := base.gestures[n].motion) is not None
    )
    if cal.rates_fitted:
        assert max(ends) == pytest.approx(min(1.25 * fastest, 1000.0))


def test_a_rate_fit_that_does_worse_is_dropped_alone(base, monkeypatch):
    """The issue's failure: a lifted rate floor (there, by spikes) lost the moving frames
    and with them the whole fit. Now only the rate sets fall back to the base's."""
    import handyman.apps.calibration.fit as cal

    real = cal._rate_fit

    def lifted(lib, samples, rate_hz, notes):
        fit = real(lib, samples, rate_hz, notes)
        return dataclasses.replace(fit, floor=3 * fit.floor0, slope=3.0)

    monkeypatch.setattr(cal, "_rate_fit", lifted)
    rec = _calibration_recording(3, 3.0)
    result = calibrate(base, samples_from_recording(rec, plan(base), seconds=SECONDS))
    assert not result.kept_base and not result.rates_fitted
    assert result.rate_floor == (motion_threshold(base),) * 2 and result.rate_slope == 1.0
    assert any("base rate sets kept" in n for n in result.notes)
    assert result.library.inputs[len(ANGLE_INPUTS)] == base.inputs[len(ANGLE_INPUTS)]
    assert result.accuracy_after > result.accuracy_before + 0.05


def test_calibration_raises_recall_on_a_fresh_spiky_session_of_a_misfitted_subject(base):
    """The issue's path on a design subject: a poorly fitting glove (fit 3) with one-sample
    spikes (2/s) in both sessions; calibrated on seed 1, scored on seed 7 closed loop:
    the mixed session's accuracy, and manipulation recall on the frames where the joint
    moves (ground truth). Stated margins from scripts/calibration_study.py (design
    subjects, docs/calibration.md)."""
    every = np.ones(1, dtype=bool)
    rec = _calibration_recording(3, 3.0)
    rec = _spikes(rec, np.broadcast_to(every, len(rec)), 2.0 / 90 / 22, seed=1)
    cal = calibrate(base, samples_from_recording(rec, plan(base), seconds=SECONDS))
    assert not cal.kept_base and cal.rates_fitted
    fresh, truth = simulate_with_truth(resolve_scenario("session"), subject=3, seed=7, fit=3.0)
    fresh = _spikes(fresh, np.broadcast_to(every, len(fresh)), 2.0 / 90 / 22, seed=7)
    moving = truth.moving & np.isin(
        fresh.labels, [n for n in base.names if base.gestures[n].motion]
    )
    acc, hits = {}, {}
    for key, lib in (("default", base), ("calibrated", cal.library)):
        trace = trace_master(fresh, FuzzyRecognizer(lib, prepare=False), lib)
        counted = session_counted(trace, base)
        acc[key] = ev.confusion(trace.labels, trace.gestures, base.names, counted=counted).accuracy
        hits[key] = np.mean((np.array(trace.gestures, dtype=object) == fresh.labels)[moving])
    assert acc["calibrated"] >= acc["default"] + 0.1, acc
    assert hits["calibrated"] > hits["default"], hits


# ---------------------------------------------------------------------- files
def test_dumps_round_trips_the_shipped_and_a_calibrated_library(base, misfit, tmp_path):
    for lib in (base, misfit.library):
        text = dumps_library(lib, header=["made here", "second line"])
        again = loads_library(text)
        assert same_library(again, lib)
        assert dumps_library(again, header=["made here", "second line"]) == text
    path = tmp_path / "user.toml"
    fis_path = save_library(misfit.library, path, header=["x"])
    assert fis_path == tmp_path / "user.fis"
    assert fis_path.read_text(encoding="utf-8") == dumps_fis(misfit.library.fis())
    assert same_library(load_library(path), misfit.library)
    assert same_library(load_user_library(path, base), misfit.library)


_text = st.text(
    alphabet=st.characters(blacklist_categories=("Cs",)), max_size=30
)  # any character a TOML string can hold, control characters included


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    data=st.data(),
    description=_text,
    gesture_text=_text,
)
def test_dumps_round_trips_any_sets_and_text(base, data, description, gesture_text):
    inputs = []
    for v in base.inputs[: len(ANGLE_INPUTS)]:
        mfs = []
        for mf in v.mfs:
            kind = data.draw(st.sampled_from(["trimf", "trapmf"]))
            k = 3 if kind == "trimf" else 4
            p = sorted(
                data.draw(
                    st.lists(
                        st.floats(0, 255, allow_nan=False, allow_subnormal=True),
                        min_size=k,
                        max_size=k,
                    )
                )
            )
            mfs.append(MembershipFunction(mf.name, kind, p))
        inputs.append(Variable(v.name, v.range, tuple(mfs)))
    inputs += base.inputs[len(ANGLE_INPUTS) :]
    first = base.names[0]
    gestures = dict(base.gestures)
    gestures[first] = dataclasses.replace(base.gestures[first], description=gesture_text)
    lib = dataclasses.replace(
        base, inputs=tuple(inputs), description=description, gestures=gestures
    )
    assert same_library(loads_library(dumps_library(lib)), lib)


# ---------------------------------------------------------------------- user-library errors
@pytest.fixture(scope="module")
def user_text(misfit):
    return dumps_library(misfit.library)


def _write(tmp_path, text):
    p = tmp_path / "user.toml"
    p.write_text(text, encoding="utf-8")
    return p


def _line_of(text, needle):
    return next(i for i, ln in enumerate(text.splitlines(), 1) if needle in ln)


def test_user_library_missing_a_gesture(base, user_text, tmp_path):
    text = user_text[: user_text.index("[gestures.PG]")]
    p = _write(tmp_path, text)
    with pytest.raises(LibraryError) as info:
        load_user_library(p, base)
    assert str(info.value) == (
        f"{p}:{_line_of(text, '[gestures.standby]')}: gestures: gesture 'PG' of the base "
        f"library ({base.source}) is missing"
    )


def test_user_library_with_a_broken_set(base, user_text, tmp_path):
    m = re.search(r"^TBase = \{ 5 = \[([^\]]*)\]", user_text, flags=re.M)
    a, b, c = (float(x) for x in m.group(1).split(","))
    broken = user_text.replace(m.group(0), f"TBase = {{ 5 = [{b!r}, {a!r}, {c!r}]")
    p = _write(tmp_path, broken)
    with pytest.raises(LibraryError) as info:
        load_user_library(p, base)
    line = _line_of(broken, "TBase = {")
    assert str(info.value).startswith(
        f"{p}:{line}: angles.sets.TBase.5: MF '5': trimf needs a <= b"
    )


def test_user_library_with_a_set_outside_the_range(base, user_text, tmp_path):
    m = re.search(r"^(PProx = \{ 5 = \[)([^,]*),", user_text, flags=re.M)
    text = user_text.replace(m.group(0), f"{m.group(1)}-20.0,")
    p = _write(tmp_path, text)
    with pytest.raises(LibraryError) as info:
        load_user_library(p, base)
    line = _line_of(text, "PProx = {")
    msg = str(info.value)
    assert msg.startswith(f"{p}:{line}: angles.sets.PProx.5: set [-20, ")
    assert msg.endswith("] reaches outside the range [0, 255]")


def test_user_library_whose_posture_differs(base, user_text, tmp_path):
    start = user_text.index("[gestures.XR.posture]")
    text = user_text[:start] + user_text[start:].replace('IProx = "5"', 'IProx = "45"', 1)
    p = _write(tmp_path, text)
    with pytest.raises(LibraryError) as info:
        load_user_library(p, base)
    line = _line_of(text, "[gestures.XR.posture]")
    assert str(info.value).startswith(f"{p}:{line}: gestures.XR.posture: {{TBase: 45, IProx: 45")
    assert "differs from the base library" in str(info.value)


def test_user_library_keeps_the_pistol_grasps_still_rule(base, user_text, tmp_path):
    assert 'still = ["IProx"]' in user_text  # written, and read back by the round trip
    text = user_text.replace('still = ["IProx"]\n', "", 1)  # still a valid library
    p = _write(tmp_path, text)
    with pytest.raises(LibraryError) as info:
        load_user_library(p, base)
    assert re.fullmatch(
        rf"{re.escape(str(p))}:\d+: gestures\.grasp_pistol\.still: \[\] differs from the base "
        rf"library \({re.escape(str(base.source))}\): \[IProx\]",
        str(info.value),
    )


def test_user_library_with_other_labels(base, user_text, tmp_path):
    text = user_text.replace("IBase = { 5 = ", "IBase = { five = ", 1)  # no gesture uses it
    p = _write(tmp_path, text)
    line = _line_of(text, "IBase = {")
    with pytest.raises(LibraryError) as info:
        load_user_library(p, base)
    assert str(info.value) == (
        f"{p}:{line}: angles.sets.IBase: labels five, 45, 90 differ from the base library "
        f"({base.source}): 5, 45, 90"
    )


_FUZZ_EXAMPLES = 300


@settings(
    max_examples=_FUZZ_EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(data=st.data())
def test_fuzz_user_library_loader_raises_only_library_errors(base, user_text, tmp_path, data):
    """Mutated user libraries either load and fit, or raise LibraryError naming the file."""
    lines = user_text.splitlines()
    for _ in range(data.draw(st.integers(1, 3))):
        i = data.draw(st.integers(0, len(lines) - 1))
        op = data.draw(st.sampled_from(["drop", "number", "junk", "swap"]))
        if op == "drop":
            del lines[i]
        elif op == "number":
            lines[i] = re.sub(
                r"-?\d+\.\d+",
                lambda _m: repr(data.draw(st.floats(-400, 400, allow_nan=False))),
                lines[i],
                count=1,
            )
        elif op == "junk":
            lines[i] = lines[i][: data.draw(st.integers(0, len(lines[i])))] + data.draw(_text)
        else:
            j = data.draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
        if not lines:
            break
    p = tmp_path / "fuzz.toml"
    p.write_text("\n".join(lines) + "\n", encoding="utf-8")
    try:
        user = load_user_library(p, base)
    except LibraryError as exc:
        assert exc.source == str(p)
        assert str(exc).startswith(str(p))
    else:
        check_user_library(user, base)


_ARBITRARY_EXAMPLES = 10


@settings(max_examples=_ARBITRARY_EXAMPLES, deadline=None)
@given(data=st.data())
def test_arbitrary_recordings_give_a_library_that_fits_and_stays_unique(base, data):
    """Whatever the person did (wrong postures, a saturated or dead sensor, no motion),
    the user library keeps the base library's rules, its sets stay in range and the
    uniqueness check passes."""
    names = data.draw(st.lists(st.sampled_from(base.names), min_size=1, max_size=6, unique=True))
    samples = {}
    for name in names:
        n = data.draw(st.integers(1, 40))
        centre = np.array(data.draw(st.lists(st.floats(0, 255), min_size=10, max_size=10)))
        spread = data.draw(st.floats(0, 60))
        seed = data.draw(st.integers(0, 2**32 - 1))
        rng = np.random.default_rng(seed)
        F = np.zeros((n, 22))
        F[:, :10] = np.clip(centre + rng.normal(0, spread + 1e-9, (n, 10)), 1, 254).round()
        F[:, 10:] = rng.normal(0, data.draw(st.floats(0, 400)), (n, 12))
        samples[name] = F
    cal = calibrate(base, samples)
    check_user_library(cal.library, base)
    assert check_uniqueness(cal.library).ok
    assert set(cal.recall_after) == set(names)
    assert cal.accuracy_after >= cal.accuracy_before - 1e-12  # else the base is kept


def test_a_pair_no_single_joint_can_part_keeps_the_base(base, monkeypatch):
    """A base library whose rules tell a pair apart on no single joint (possible with
    multi-label postures in a user's own library): if the fit makes that pair overlap,
    calibration keeps the base and says so, rather than fail or write a non-unique
    library. Simulated here: the fitted library reports a violation, no joint separates."""
    import handyman.apps.calibration.fit as cal

    real = cal.check_uniqueness

    class Overlapping:
        violations = (("XR", "ZR", 0.5),)

        def max_shared(self):
            return 0.5

    monkeypatch.setattr(
        cal, "check_uniqueness", lambda lib, t: real(lib, t) if lib is base else Overlapping()
    )
    monkeypatch.setattr(cal, "_separating_joints", lambda *a: [])
    rec = _calibration_recording(1, 3.0)
    result = calibrate(base, samples_from_recording(rec, plan(base), seconds=SECONDS))
    assert result.kept_base and result.library is base
    assert "could not keep XR/ZR apart by backing off one joint: base kept" in result.notes
    assert result.overlap == (real(base, 0.15).max_shared(),) * 2
