"""The thesis's chapter 4 experiments on a small grid: 2 subjects × 1 trial, three fingers.

Both recognisers see the same recordings. What is asserted is what we measure; where it
differs from the thesis the report says so (``compare_with_thesis``):

* fuzzy: no unintended DoF moves while a manipulation is performed (the thesis's claim);
* the command algorithm: unintended DoFs are commanded in most trials (the thesis's claim);
* pistol grip: no drift with either (the master admits only PG there).
"""

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from handyman.apps import evaluation as ev
from handyman.apps.experiments import (
    MANIPULATIONS,
    PISTOL,
    SIX_DOF,
    SPEED_TARGETS,
    SWEEPS,
    EvalConfig,
    check_targets,
    compare_with_thesis,
    ninapro_activations,
    run_experiments,
    select_subjects,
    session_counted,
    speed_target,
    trace_master,
)
from handyman.core.features import SPIKE_JUMP
from handyman.core.master.guard import GuardConfig
from handyman.core.recognizers import make_recognizer
from handyman.sim import operator
from handyman.sim.operator import DESIGN_SUBJECTS, simulate, simulate_with_truth
from handyman.sim.scenarios import loads_scenario, resolve_scenario

STROKES = 10  # every built-in single-manipulation scenario performs ten strokes
CONFIG = EvalConfig(
    subjects=(0, 1), trials=1, modes=(3,), seed=7, sessions=False, sweep="off", everyday=None
)
#: A tiny run of the ground-truth side: one subject, the quick sweep, sessions, a short
#: everyday-movement scenario of our own.
EVERYDAY = str(Path(__file__).parent / "data" / "scenarios" / "everyday-small.toml")
TINY = EvalConfig(
    subjects=(1,), trials=1, modes=(3,), seed=7, sweep="quick", everyday=EVERYDAY,
    everyday_minutes=0.25,
)  # fmt: skip


@pytest.fixture(scope="module")
def experiment(lib):
    return run_experiments(CONFIG, library=lib)


def cell(experiment, manipulation, engine, mode="3"):
    return experiment.results["manipulation"]["summary"][mode][manipulation][engine]


def trials(experiment, manipulation, engine):
    return [
        t
        for t in experiment.results["manipulation"]["trials"]
        if t["manipulation"] == manipulation and t["engine"] == engine
    ]


def test_grid_covers_every_type_once_per_subject_and_engine(experiment):
    got = experiment.results["manipulation"]["trials"]
    assert len(got) == len(MANIPULATIONS) * 2 * 2  # types × subjects × engines
    assert {t["mode"] for t in got if t["manipulation"] == "PG"} == {PISTOL}
    # both engines ran on the same recordings
    for m in MANIPULATIONS:
        f, c = trials(experiment, m, "fuzzy"), trials(experiment, m, "command")
        assert [(t["subject"], t["seed"], t["metrics"]["frames"]) for t in f] == [
            (t["subject"], t["seed"], t["metrics"]["frames"]) for t in c
        ]


def test_strokes_are_found(experiment):
    for m in MANIPULATIONS:
        for e in ("fuzzy", "command"):
            assert [t["metrics"]["range"]["strokes"] for t in trials(experiment, m, e)] == [
                STROKES
            ] * 2, (m, e)


def test_fuzzy_no_drift_while_performing(experiment):
    for m in SIX_DOF:
        c = cell(experiment, m, "fuzzy")
        assert c["trials_with_performing_drift"] == 0, m
        assert c["drift_performing_sum"] == 0.0, m
        assert c["unintended_recognition"] == 0.0, m


@pytest.fixture(scope="module")
def ungated(lib):
    """The thesis's master: no entry gate (``dwell=0``), so a recognised manipulation
    switches the type at once."""
    return run_experiments(replace(CONFIG, guard=GuardConfig(dwell=0.0)), library=lib)


def test_command_algorithm_drifts_on_the_same_frames(ungated):
    drifting = [m for m in SIX_DOF if cell(ungated, m, "command")["trials_with_drift"] > 0]
    assert len(drifting) >= 4, drifting
    fuzzy = sum(cell(ungated, m, "fuzzy")["drift_total_sum"] for m in SIX_DOF)
    command = sum(cell(ungated, m, "command")["drift_total_sum"] for m in SIX_DOF)
    assert command > 5 * fuzzy
    # it also recognises other manipulation types while one is performed
    assert any(cell(ungated, m, "command")["unintended_recognition"] > 0 for m in SIX_DOF)


def test_the_guards_entry_gate_stops_the_command_algorithms_drift(experiment):
    """The same recognitions through the guarded master: a false type switch must first
    show its posture held still, so none moves a DoF."""
    for m in SIX_DOF:
        assert cell(experiment, m, "command")["trials_with_drift"] == 0, m
    assert any(cell(experiment, m, "command")["unintended_recognition"] > 0 for m in SIX_DOF)


def test_pistol_grip_has_no_drift(experiment):
    for e in ("fuzzy", "command"):
        assert cell(experiment, "PG", e, mode=PISTOL)["trials_with_drift"] == 0


def test_drift_is_what_the_trace_shows(experiment, lib):
    """Recompute one trial's drift from its trace by hand."""
    rec = simulate(resolve_scenario("ZT"), subject=0, seed=7, mode=3, library=lib)
    trace = trace_master(rec, make_recognizer("command", lib), lib)
    manipulating = np.array([s.startswith("manipulation") for s in trace.states])
    other = [i for i, d in enumerate(ev.DOFS) if d != "ZT"]
    steps = np.abs(np.diff(trace.sent[:, other], axis=0))  # (n-1, 6)
    travel = steps[manipulating[1:]].sum()
    t0 = trials(experiment, "ZT", "command")[0]
    assert t0["subject"] == 0
    assert sum(t0["metrics"]["drift"]["total"].values()) == pytest.approx(travel, abs=1e-9)


def test_claims_are_stated_with_verdicts(experiment):
    results = {"config": CONFIG.as_dict(), **experiment.results}
    claims = compare_with_thesis(results)
    ids = [c["id"] for c in claims]
    assert ids[:2] == ["fuzzy-no-drift", "command-drift"]
    assert "pistol-grip" in ids and "link-bandwidth" in ids
    assert {c["verdict"] for c in claims} <= {"agrees", "partly", "differs"}
    assert json.loads(json.dumps(claims, allow_nan=False)) == claims  # results.json-ready
    # the fuzzy claim's verdict follows the measurement
    any_drift = sum(cell(experiment, m, "fuzzy")["trials_with_drift"] for m in SIX_DOF)
    assert claims[0]["verdict"] == ("agrees" if any_drift == 0 else "partly")


def test_session_recognition(lib):
    rec = simulate(resolve_scenario("session"), subject=0, seed=7, mode=3, library=lib)
    trace = trace_master(rec, make_recognizer("fuzzy", lib), lib)
    # The glove's one-sample spikes (tens of counts on one sensor) put a frame's posture
    # elsewhere; recognition is asked of every counted frame without one.
    x = trace.features[:, :10]  # (n, 10) angles
    jump = np.diff(x, axis=0)  # (n-1, 10)
    spike = np.zeros(len(x), dtype=bool)
    spike[1:-1] = np.any(
        (np.abs(jump[:-1]) > SPIKE_JUMP) & (np.abs(jump[1:]) > SPIKE_JUMP)
        & (np.sign(jump[:-1]) == -np.sign(jump[1:])),
        axis=1,
    )  # fmt: skip
    counted = session_counted(trace, lib) & ~spike
    r = ev.confusion(trace.labels.tolist(), trace.gestures, lib.names, counted=counted)
    for g in ("standby", "formation3", "grasp3"):
        assert r.recall[g] == 1.0, g
    # A manipulation may drop out for a frame or two where a stroke turns (the joints'
    # rates pass zero at slightly different frames: XT, 2 of 323 frames here); the
    # master's follow detector bridges that, the recogniser alone does not.
    for g in SIX_DOF:
        assert r.recall[g] >= 0.99, g
    for g in ("standby", "formation3", "grasp3", *SIX_DOF):
        assert r.precision[g] == 1.0, g
    assert spike.sum() < 0.01 * len(spike)


def _write_ninapro(path, rec):
    """A recording as a NinaPro file: 100 Hz rows held from the 90 Hz frames."""
    sio = pytest.importorskip("scipy.io", reason="NinaPro import needs scipy")
    rows = int(len(rec) / rec.rate * 100)
    src = np.minimum((np.arange(rows) / 100 * rec.rate).astype(int), len(rec) - 1)
    sio.savemat(
        path,
        {"glove": rec.raw[src].astype(np.float64), "restimulus": np.zeros((rows, 1), np.uint8)},
    )


def test_ninapro_false_activations(tmp_path, lib):
    recognizers = {e: make_recognizer(e, lib) for e in ("fuzzy", "command")}
    still = loads_scenario('[[steps]]\ngesture = "standby"\nhold = 8.0\n', name="still")
    quiet = tmp_path / "still.mat"
    _write_ninapro(quiet, simulate(still, subject=0, seed=1, library=lib))
    busy = tmp_path / "session.mat"
    _write_ninapro(busy, simulate(resolve_scenario("session"), subject=0, seed=1, library=lib))
    q = ninapro_activations(str(quiet), lib, recognizers)
    b = ninapro_activations(str(busy), lib, recognizers)
    for e in recognizers:
        assert q[e]["total"] == 0 and q[e]["moved_dofs"] == []
        # a whole session of task gestures: every kind of command is issued
        assert all(b[e]["counts"][k] >= 1 for k in ev.ACTIVATION_KINDS), b[e]
        assert b[e]["per_minute"]["total"] == pytest.approx(
            b[e]["total"] / b[e]["minutes"], rel=1e-12
        )
        # the everyday-movement metrics: standing still commands nothing, holds nothing
        assert q[e]["onsets"]["onsets"] == 0 and q[e]["longest_hold"]["seconds"] == 0.0
        # a session's manipulations are not labelled in a NinaPro file: all are false
        assert b[e]["onsets"]["entries"] >= b[e]["counts"]["manipulation"] > 0


# -- subjects --------------------------------------------------------------------------


def test_select_subjects(monkeypatch):
    monkeypatch.setattr(operator, "HELD_OUT_SUBJECTS", ())
    empty = select_subjects("held-out")
    assert empty.subjects == tuple(DESIGN_SUBJECTS) and empty.name == "design"
    assert "HELD_OUT_SUBJECTS is empty" in empty.note
    assert EvalConfig().subjects == empty.subjects and EvalConfig().subject_note == empty.note
    monkeypatch.setattr(operator, "HELD_OUT_SUBJECTS", (10, 11))
    monkeypatch.setattr(operator, "DESIGN_SUBJECTS", tuple(range(10)))
    monkeypatch.setattr(operator, "N_SUBJECTS", 12)
    assert select_subjects("held-out") == select_subjects("10,11")
    assert select_subjects("held-out").name == "held-out" and not select_subjects("held-out").note
    assert select_subjects("design").subjects == tuple(range(10))
    assert select_subjects("all").subjects == tuple(range(12))
    assert select_subjects("0, 1,1").subjects == (0, 1) and select_subjects("0,1").name == "design"
    assert select_subjects("0,11").name == "list"
    assert EvalConfig(subjects=(10,)).subject_set == "held-out"
    with pytest.raises(ValueError, match="not built in"):
        select_subjects("12")
    with pytest.raises(ValueError, match="held-out, design, all"):
        select_subjects("some")


def test_speed_targets():
    assert speed_target(20) == 0.75 and speed_target(39.9) == 0.75
    assert speed_target(40) == 0.90 and speed_target(300) == 0.90
    assert speed_target(10) is None and speed_target(301) is None
    assert SPEED_TARGETS[0][0] == min(SWEEPS["full"].speeds)
    assert SPEED_TARGETS[-1][1] == max(SWEEPS["full"].speeds)


# -- the ground-truth side on a tiny run -------------------------------------------------


@pytest.fixture(scope="module")
def tiny(lib):
    results = run_experiments(TINY, library=lib).results
    return {"config": TINY.as_dict(), **results}


def test_tiny_run_records_its_subject_set(tiny):
    assert tiny["config"]["subjects"] == [1]
    assert tiny["config"]["subject_set"] in ("design", "held-out", "list")
    assert tiny["config"]["sweep"] == "quick"


def test_sweep_covers_every_type_speed_and_engine_on_the_same_frames(tiny):
    sweep = tiny["sweep"]
    preset = SWEEPS["quick"]
    assert sweep["speeds"] == list(preset.speeds) and sweep["modes"] == ["3", PISTOL]
    rows = sweep["rows"]
    assert len(rows) == len(MANIPULATIONS) * len(preset.speeds) * len(preset.amplitudes)
    assert {(r["type"], r["speed"]) for r in rows} == {
        (m, v) for m in MANIPULATIONS for v in preset.speeds
    }
    for r in rows:
        f, c = r["fuzzy"], r["command"]
        assert f["frames"] == c["frames"] > 0, r  # the same stroke frames for both
        assert f["frames"] == f["frames_out"] + f["frames_back"]
        assert 0.0 <= f["recall"] <= 1.0 and r["target"] == speed_target(r["speed"])
        assert f["recall"] == pytest.approx(f["hits"] / f["frames"], rel=1e-12)
    # by_speed pools the rows; the verdict counts the cells where a direction misses
    for e in ("fuzzy", "command"):
        xt = [r for r in rows if r["type"] == "XT"]
        assert sweep["by_speed"]["XT"][e]["recall"] == [r[e]["recall"] for r in xt]
        below = sum(min(r[e]["recall_out"], r[e]["recall_back"]) < r["target"] for r in rows)
        assert sweep["verdict_moving"][e]["below_target"] == below
        # each band judged on its frames: the faster one on the frames the glove shows
        judged = sum(
            min(r[e][f"{p}recall_out"], r[e][f"{p}recall_back"]) < r["target"]
            for r in rows
            for p in ["" if r["target_frames"] == "moving" else "visible_"]
        )
        assert sweep["verdict"][e]["below_target"] == judged
        assert sweep["verdict"][e]["rows"] == len(rows)
    for r in rows:
        for e in ("fuzzy", "command"):
            seen, all_ = r[e]["visible"], r[e]
            assert seen["frames"] == r["fuzzy"]["visible"]["frames"]  # the same frames
            assert 0 < seen["frames"] <= all_["frames"] and seen["hits"] <= all_["hits"]
            assert r[e]["visible_share"] == pytest.approx(seen["frames"] / all_["frames"])
        assert r["target_frames"] == ("moving" if r["speed"] < 40 else "visible")
    # slower strokes are harder: 20 counts/s is recognised less than 150 counts/s
    by = sweep["by_speed"]
    assert np.mean([by[m]["fuzzy"]["recall"][0] for m in by]) < np.mean(
        [by[m]["fuzzy"]["recall"][3] for m in by]
    )


def test_following_and_entry_against_the_truth(tiny, lib):
    for per_type in tiny["manipulation"]["summary"].values():
        for m, per in per_type.items():
            for e, c in per.items():
                assert c["strokes_measured"] + c["strokes_saturated"] <= 2 * STROKES, (m, e)
                assert c["entry_offset_steps_max"] >= c["entry_offset_steps"] >= 0.0
                assert 0.0 <= c["moving_recall"] <= 1.0
    # recompute one trial's entry offset and first stroke's follow from its trace by hand
    rec, truth = simulate_with_truth(resolve_scenario("XR"), subject=1, seed=7, mode=3,
                                     library=lib)  # fmt: skip
    trace = trace_master(rec, make_recognizer("fuzzy", lib), lib)
    k = ev.DOFS.index("XR")
    first = int(np.flatnonzero((truth.stroke >= 0) & (trace.labels == "XR"))[0])
    t0 = next(t for t in tiny["manipulation"]["trials"]
          if t["manipulation"] == "XR" and t["engine"] == "fuzzy")  # fmt: skip
    assert t0["metrics"]["entry_offset_steps"] == np.abs(trace.sent[:first, k]).max() / 2.0
    f = t0["metrics"]["follow"]
    assert len(f["follow"]) == 2 * STROKES and f["direction"] == [1, -1] * STROKES
    stop = first + int(np.sum(truth.stroke == truth.stroke[first]))
    joint = trace.measured[:, k]  # XR: gain 1 deg per count, limits ±30 deg
    change = joint[stop : stop + 3].mean() - joint[first - 3 : first].mean()
    ideal = float(np.clip(trace.sent[first - 1, k] + change, -30, 30) - trace.sent[first - 1, k])
    assert f["ideal"][0] == pytest.approx(ideal, abs=1e-9)


def test_mixed_sessions_and_everyday(tiny, lib):
    s = tiny["sessions"]
    assert [x["mode"] for x in s["sessions"]] == ["3"]
    for e in ("fuzzy", "command"):
        one = s["sessions"][0][e]
        assert set(one["performed"]) == {*SIX_DOF, "PG"}
        assert one["reaches_all"] == (one["missing"] == [])
        assert one["frames"] == one["static_frames"] + one["moving_frames"]
        assert s["summary"][e]["all"]["reaching_all"] == int(one["reaches_all"])
    ed = tiny["everyday"]
    assert ed["scenario"] == "everyday-small" and ed["minutes"] >= TINY.everyday_minutes
    assert ed["subjects"] == [1]
    for e in ("fuzzy", "command"):
        x = ed["summary"][e]
        assert x["onsets"] == sum(r[e]["onsets"]["onsets"] for r in ed["recordings"])
        assert x["per_minute"] == pytest.approx(x["onsets"] / ed["minutes"])
        assert x["longest_hold_s"] == max(r[e]["longest_hold"]["seconds"] for r in ed["recordings"])


def test_everyday_is_skipped_with_a_reason(lib):
    config = EvalConfig(subjects=(0,), trials=1, modes=(), sessions=False, sweep="off",
                        everyday="no-such-scenario")  # fmt: skip
    got = run_experiments(config, library=lib).results
    assert "no-such-scenario" in got["everyday"]["skipped"]
    targets = check_targets({"config": config.as_dict(), **got})
    assert {t["id"]: t["verdict"] for t in targets}["everyday"] == "not run"
    assert {t["id"]: t["verdict"] for t in targets}["speed-sweep"] == "not run"


def test_a_feature_that_does_not_work_never_agrees(tiny):
    claims = {c["id"]: c for c in compare_with_thesis(tiny)}
    pg = tiny["manipulation"]["summary"][PISTOL]["PG"]["fuzzy"]
    broken = (pg["follow_fraction"] or 0.0) < 0.8 or pg["trials_saturated_before_first"] > 0
    assert (claims["pistol-grip"]["verdict"] != "agrees") or not broken
    # make the trigger follow nothing and sit at its limit: the claim differs
    bad = json.loads(json.dumps(tiny))
    cell = bad["manipulation"]["summary"][PISTOL]["PG"]["fuzzy"]
    cell.update(follow_fraction=0.0, trials_saturated_before_first=1)
    got = {c["id"]: c for c in compare_with_thesis(bad)}["pistol-grip"]
    assert got["verdict"] == "differs" and got["note"].startswith("Not '")
    # a six-DoF type whose reach is the limit it entered at: range of motion never agrees
    bad["manipulation"]["summary"]["3"]["XT"]["fuzzy"].update(
        follow_fraction=1.0, trials_saturated_before_first=1
    )
    rom = {c["id"]: c for c in compare_with_thesis(bad)}["range-of-motion"]
    assert rom["verdict"] != "agrees" and "XT mode 3 sits at its limit" in rom["note"]
    # every stroke followed, no saturation, no sweep miss: the claim keeps its own verdict
    good = json.loads(json.dumps(tiny))
    for per in good["manipulation"]["summary"].values():
        for c in per.values():
            c["fuzzy"].update(follow_fraction=1.0, trials_saturated_before_first=0,
                              entry_offset_steps_max=0.0)  # fmt: skip
    good["sweep"]["verdict"]["fuzzy"]["below_target"] = 0
    fine = {c["id"]: c for c in compare_with_thesis(good)}
    assert not any(c["note"].startswith(("Not '", "What does not work")) for c in fine.values())
    targets = {t["id"]: t for t in check_targets(good)}
    assert targets["speed-sweep"]["verdict"] == "met"
    assert targets["entry-offset"]["verdict"] == "met" and targets["follow"]["verdict"] == "met"


def test_targets_follow_the_numbers(tiny):
    targets = {t["id"]: t for t in check_targets(tiny)}
    assert {"speed-sweep", "no-drift-while-performing", "entry-offset", "follow", "pg-follow",
            "sessions", "everyday"} <= set(targets)  # fmt: skip
    assert {t["verdict"] for t in targets.values()} <= {"met", "not met", "not run"}
    v = tiny["sweep"]["verdict"]["fuzzy"]
    assert targets["speed-sweep"]["verdict"] == ("met" if v["below_target"] == 0 else "not met")
    largest = max(
        c["fuzzy"]["entry_offset_steps_max"]
        for per in tiny["manipulation"]["summary"].values()
        for c in per.values()
    )
    assert targets["entry-offset"]["verdict"] == ("met" if largest <= 1 else "not met")
    # only 0.25 minutes of everyday movement: never "met"
    assert targets["everyday"]["verdict"] == "not met"
    if tiny["config"]["subject_set"] != "held-out":
        assert "not held-out" in targets["speed-sweep"]["note"]
    assert json.loads(json.dumps(targets, allow_nan=False)) == targets
