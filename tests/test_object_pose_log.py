"""The slave's object-pose log (``handyman.edges.mujoco.pose_log``) and the pure analysis of
the object's motion (``handyman.apps.evaluation.object_motion``)."""

import importlib.util
import json

import numpy as np
import pytest

from _helpers import short_scenario
from handyman.apps.evaluation.object_motion import (
    PoseSeries,
    first_departure,
    glove_time,
    latency_summary,
    pose_series,
    stroke_latencies,
    stroke_windows,
    tracking,
    unintended_motion,
)
from handyman.cli import main
from handyman.core.link.codec import StateWord, ValueWord, encode
from handyman.core.master.machine import MasterState, MasterStatus
from handyman.core.slave import SlaveState, TaskTarget
from handyman.core.vocabulary import DOFS, Dof, Mode, TaskPosition
from handyman.errors import HandymanError

# Not importorskip: importing mujoco here, before handyman.edges.mujoco.sim picks the headless
# GL backend, would bind it to a display this machine does not have.
needs_sim = pytest.mark.skipif(
    importlib.util.find_spec("mujoco") is None, reason="needs the sim extra (MuJoCo)"
)
#: How far (deg, mm) the held object may move in a DoF nobody commanded while XR turns it
#: by 10 deg: the soft weld's give (measured: below 0.01 deg and 0.01 mm).
UNINTENDED_TOL = 0.05

RECORD_KEYS = {
    "event": str,
    "t": float,
    "wall": float,
    "sim_t": float,
    "state": (str, type(None)),
    "mode": (str, type(None)),
    "manipulation": (str, type(None)),
    "phase": (str, type(None)),
    "object": (str, type(None)),
    "held": bool,
    "command": dict,
    "target": dict,
    "pose": (dict, type(None)),
    "tips": list,
}


def _target(state, dof=None, value=0.0):
    task = TaskPosition.ZERO if dof is None else TaskPosition.ZERO.with_value(dof, value)
    held = state in (SlaveState.GRASP, SlaveState.MANIPULATION)
    return TaskTarget(state, Mode.THREE, dof, held, task, False, False)


class _Slave:
    """A SimRobot fed like the slave feeds it: a target every 90 Hz frame."""

    def __init__(self, robot):
        self.robot, self.t = robot, 0.0

    def run(self, target, seconds):
        for _ in range(round(seconds * 90)):
            self.t += 1 / 90
            self.robot.update(target, self.t)


def _read(path):
    lines = path.read_text(encoding="utf-8").splitlines()
    return [json.loads(line) for line in lines]


@pytest.fixture(scope="module")
def xr_session(tmp_path_factory):
    """Grasp in mode 3, then XR to 10 deg and hold: the pose log at 30 Hz."""
    from handyman.edges.mujoco.pose_log import PoseLog
    from handyman.edges.mujoco.sim import SimRobot

    path = tmp_path_factory.mktemp("pose") / "pose.jsonl"
    with SimRobot(step_budget=None) as robot:  # every update reaches its time
        log = PoseLog(path, rate=30.0, start=123.0, fingers=robot.controller.hand.finger_names)
        log.attach(robot)
        slave = _Slave(robot)
        slave.run(_target(SlaveState.GRASP), 1.5)
        assert robot.command.phase.value == "hold"
        slave.run(_target(SlaveState.MANIPULATION, Dof.XR, 0.0), 0.1)
        slave.run(_target(SlaveState.MANIPULATION, Dof.XR, 10.0), 0.6)
        log.close()
        steps = robot.stats.steps
    return _read(path), steps


@needs_sim
def test_pose_log_header_and_record_schema(xr_session):
    records, _ = xr_session
    header, body = records[0], records[1:]
    assert header == {
        "event": "pose_log",
        "schema": 1,
        "rate": 30.0,
        "start": 123.0,
        "dofs": list(DOFS),
        "fingers": ["thumb", "index", "middle", "ring", "little"],
    }
    assert body
    for r in body:
        assert set(r) == set(RECORD_KEYS)
        for key, kind in RECORD_KEYS.items():
            assert isinstance(r[key], kind), (key, r[key])
        assert r["event"] == "pose"
        assert list(r["command"]) == list(DOFS) and list(r["target"]) == list(DOFS)
        assert all(isinstance(v, float) for v in (*r["command"].values(), *r["target"].values()))
        assert (r["pose"] is None) == (not r["held"])
        if r["pose"] is not None:
            assert list(r["pose"]) == list(DOFS)
        assert len(r["tips"]) == 5 and all(len(p) == 3 for p in r["tips"])
        assert r["t"] == pytest.approx(r["sim_t"])  # nothing skipped: no step budget
    held = [r for r in body if r["held"]]
    assert held and {r["object"] for r in held} == {"rod"}
    assert body[-1]["state"] == "manipulation" and body[-1]["manipulation"] == "XR"
    assert body[-1]["command"]["XR"] == 10.0


@needs_sim
def test_pose_log_rate_is_30_hz_of_simulated_time(xr_session):
    records, steps = xr_session
    t = np.array([r["sim_t"] for r in records[1:]])
    # one record every 1/30 s on the period's grid (the grid's last point may fall a
    # rounding error past the last tick)
    assert abs(len(t) - steps * 0.001 * 30) <= 1
    gaps = np.diff(t)
    assert np.all(np.abs(gaps - 1 / 30) <= 0.001 + 1e-9)


@needs_sim
def test_every_tick_on_a_four_finger_hand(tmp_path):
    from handyman.edges.hands import load_hand
    from handyman.edges.mujoco.pose_log import PoseLog
    from handyman.edges.mujoco.sim import SimRobot

    path = tmp_path / "pose.jsonl"
    hand = load_hand("allegro16")
    with SimRobot(hand=hand, step_budget=None) as robot:
        log = PoseLog(path, rate=None, fingers=hand.finger_names)
        log.attach(robot)
        _Slave(robot).run(_target(SlaveState.STANDBY), 0.1)
        log.close()
        steps = robot.stats.steps
    records = _read(path)
    assert records[0]["rate"] is None
    assert records[0]["fingers"] == list(hand.finger_names) and len(hand.finger_names) == 4
    assert all(len(r["tips"]) == 4 for r in records[1:])
    sim_t = np.array([r["sim_t"] for r in records[1:]])
    assert len(sim_t) == steps
    assert np.allclose(np.diff(sim_t), 0.001)
    assert all(r["pose"] is None and not r["held"] for r in records[1:])


@needs_sim
def test_commanded_xr_moves_the_objects_roll_and_nothing_else(xr_session):
    records, _ = xr_session
    series = pose_series(records)
    motion = unintended_motion(series)
    assert set(motion) == {"XR"}
    xr = motion["XR"]
    last = series.pose[-1]
    start = series.pose[np.flatnonzero(series.manipulation == "XR")[0]]
    assert last[0] - start[0] == pytest.approx(10.0, abs=0.5)  # the roll followed
    assert xr["rotation_deg"] <= UNINTENDED_TOL
    assert xr["translation_mm"] <= UNINTENDED_TOL
    assert xr["commanded"] == pytest.approx(10.0, abs=0.5)
    # tracking: the last records sit on the command
    assert abs(last[0] - 10.0) < 0.5


@needs_sim
def test_displacement_is_the_controllers_composition():
    from handyman.core.hand.pose import task_vector
    from handyman.edges.mujoco.pose_log import displacement
    from handyman.edges.mujoco.sim import SimRobot

    with SimRobot(step_budget=None) as robot:
        slave = _Slave(robot)
        assert displacement(robot) is None
        slave.run(_target(SlaveState.GRASP), 1.5)
        slave.run(_target(SlaveState.MANIPULATION, Dof.ZR, 6.0), 0.3)
        slave.run(_target(SlaveState.MANIPULATION, Dof.YT, 4.0), 0.3)
        c = robot.controller
        pose = robot.object_pose("rod")
        want = task_vector(c.grasp_frame.inverse() @ c.grasp_pose.inverse() @ pose @ c.grasp_frame)
        assert np.allclose(displacement(robot), want, atol=1e-9)


def test_pose_log_needs_the_simulated_robot(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["slave", "--robot", "none", "--pose-log", "p.jsonl", "--idle-exit", "0.1"])
    assert exc.value.code == 2
    assert "--pose-log needs --robot sim" in capsys.readouterr().err


def test_pose_rate_is_checked(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["slave", "--robot", "sim", "--pose-log", "p.jsonl", "--pose-rate", "2000"])
    assert exc.value.code == 2
    assert "--pose-rate" in capsys.readouterr().err


# -- the pure analysis --------------------------------------------------------------------


def test_first_departure():
    x = np.array([1.0, 1.05, np.nan, 0.8, 1.3])
    assert first_departure(x, 1.0, 0.1) == 3
    assert first_departure(x, 1.0, 0.25) == 4
    assert first_departure(x, 1.0, 1.0) is None
    assert first_departure(np.array([]), 0.0, 0.1) is None


def test_stroke_windows():
    stroke = np.array([-1, 0, 0, 1, 1, 1, -1, -1, 2, -1])
    assert stroke_windows(stroke) == [(1, 3), (3, 6), (8, 9)]


def test_glove_time_counts_the_slave_side_at_its_real_length():
    frame_t = np.arange(5) / 90  # glove time
    send = 100.0 + frame_t / 2  # speed 2
    wall = np.array([99.0, 100.0, 100.002, send[3] + 0.004, 200.0])
    got = glove_time(wall, send, frame_t)
    assert np.allclose(got, [-1.0, 0.0, 0.002, frame_t[3] + 0.004, frame_t[4] + (200 - send[4])])


def _series(wall, command, pose, *, lag=0.001, manipulation="XR", start=1000.0):
    m = len(wall)
    return PoseSeries(
        t=wall - lag,
        wall=wall,
        start=start,
        state=np.full(m, "manipulation"),
        manipulation=np.full(m, manipulation),
        held=np.ones(m, dtype=bool),
        command=command,
        target=command.copy(),
        pose=pose,
    )


def _constructed_stroke():
    """A stroke whose every stage is known: onset on frame 23, recognised on 26, the clutch
    on 27, a changed level on 29, in the byte sent on 30 (a state word on 29), at the slave
    5 ms later, the object past 0.1 deg 2 ms after that."""
    n = 100
    frame_t = np.arange(n) / 90
    send_wall = 1000.0 + frame_t / 2  # speed 2, on the slave's monotonic clock
    labels = np.full(n, "XR")
    stroke = np.full(n, -1)
    stroke[20:40] = 0
    counts = np.full(n, 100.0)
    counts[22:40] = 100.0 + np.arange(1, 19)  # 101, 102 (onset: 2 counts), ...
    gestures = [None] * 26 + ["XR"] * (n - 26)
    engaged = [None] * 27 + ["XR"] * (n - 27)
    sent = np.zeros((n, 7))
    sent[29:, 0] = 2.0
    sent_bytes = np.full(n, encode(StateWord(MasterStatus(MasterState.MANIPULATION3, Dof.XR))))
    sent_bytes[30:] = encode(ValueWord(Dof.XR, 1))  # 2 deg
    sent_bytes[:22] = encode(ValueWord(Dof.XR, 0))  # before the stroke: the old value
    wall = np.arange(0.0, 0.25, 0.001)  # slave clock, s since its start
    arrive = send_wall[30] + 0.005 - 1000.0
    k = int(np.ceil(arrive / 0.001 - 1e-9))
    command = np.zeros((len(wall), 7))
    command[k:, 0] = 2.0
    pose = np.zeros((len(wall), 7))
    pose[k:, 0] = 0.06 * np.arange(len(wall) - k)  # 60 deg/s from the command's record
    series = _series(wall, command, pose)
    args = dict(
        frame_t=frame_t, labels=labels, gestures=gestures, engaged=engaged, sent=sent,
        sent_bytes=sent_bytes, counts={d: counts for d in DOFS}, stroke=stroke,
        send_wall=send_wall, series=series,
    )  # fmt: skip
    return args, frame_t, send_wall, wall, k


def test_stroke_latency_stages_on_a_constructed_stroke():
    args, frame_t, send_wall, wall, k = _constructed_stroke()
    (s,) = stroke_latencies(**args)
    assert s.dof == "XR" and s.onset_t == pytest.approx(frame_t[23])
    assert s.stages["recogniser"] == pytest.approx(3 / 90)
    assert s.stages["guard"] == pytest.approx(1 / 90)
    assert s.stages["displacement"] == pytest.approx(2 / 90)
    assert s.stages["schedule"] == pytest.approx(1 / 90)
    link = 1000.0 + wall[k] - send_wall[30]
    assert s.stages["link"] == pytest.approx(link)
    assert 0.005 <= link < 0.006
    assert s.stages["controller"] == pytest.approx(0.002)  # 0.12 deg after 2 ticks
    assert s.stages["sim_lag"] == pytest.approx(0.0, abs=1e-9)
    assert s.total == pytest.approx(7 / 90 + link + 0.002)
    assert s.total == pytest.approx(sum(s.stages.values()))
    summary = latency_summary([s])
    assert summary["XR"]["strokes"] == summary["XR"]["moved"] == 1
    assert summary["XR"]["total_ms"]["p50"] == pytest.approx(s.total * 1e3)
    assert summary["all"]["stages_p50_ms"]["guard"] == pytest.approx(1e3 / 90)


def test_the_logs_four_decimals_still_match_the_values_sent():
    """The pose log writes the command to 4 decimals: a logged command within half its last
    digit of a value sent is that value (a link step of 0.46875 deg would be logged 0.4688),
    one further off is not."""
    args, *_ = _constructed_stroke()
    series = args["series"]
    for off, found in ((0.49e-4, True), (0.6e-4, False)):
        logged = np.where(series.command != 0, series.command + off, 0.0)
        args["series"] = _series(series.wall, logged, series.pose)
        (s,) = stroke_latencies(**args)
        assert ("link" in s.stages and s.total is not None) is found, off


def test_a_stroke_that_never_moves_the_object_has_no_total():
    args, *_ = _constructed_stroke()
    series = args["series"]
    args["series"] = _series(series.wall, series.command, np.zeros_like(series.pose))
    (s,) = stroke_latencies(**args)
    assert s.total is None and "link" in s.stages and "controller" not in s.stages
    summary = latency_summary([s])
    assert summary["XR"]["moved"] == 0 and summary["XR"]["total_ms"]["p95"] is None


def test_a_stroke_not_recognised_stops_at_the_onset():
    args, *_ = _constructed_stroke()
    args["gestures"] = [None] * 100
    args["engaged"] = [None] * 100
    (s,) = stroke_latencies(**args)
    assert s.stages == {} and s.total is None


def test_a_stroke_in_the_manipulation_under_way_is_followed_from_its_onset():
    """The clutch is engaged from before the onset (a repeated stroke of the same type) and
    the level changes on the onset's frame, before the recogniser reports the gesture: the
    recogniser and the guard cost it nothing, and the stroke is measured, not lost."""
    args, *_ = _constructed_stroke()
    args["engaged"] = ["XR"] * 100
    args["sent"][23:29, 0] = 2.0  # the level changed on the onset (23), the byte on 30
    (s,) = stroke_latencies(**args)
    assert s.stages["recogniser"] == s.stages["guard"] == s.stages["displacement"] == 0.0
    assert s.stages["schedule"] == pytest.approx(7 / 90)
    assert s.total == pytest.approx(sum(s.stages.values()))


def test_unintended_motion_and_tracking():
    wall = np.arange(6) * 0.01
    pose = np.zeros((6, 7))
    pose[:, 0] = [0, 1, 2, 3, 4, 5]  # the commanded XR
    pose[:, 2] = [0.1, 0.1, 0.15, 0.1, 0.1, 0.1]  # YR wobbles 0.05 deg from its start
    pose[:, 5] = [2.0, 2.0, 2.0, 1.7, 2.0, 2.0]  # ZT dips 0.3 mm
    command = np.zeros((6, 7))
    command[:, 0] = [0, 2, 3, 4, 5, 5]
    series = _series(wall, command, pose)
    got = unintended_motion(series)
    assert got["XR"]["segments"] == 1 and got["XR"]["records"] == 6
    assert got["XR"]["commanded"] == pytest.approx(5.0)
    assert got["XR"]["rotation_deg"] == pytest.approx(0.05)
    assert got["XR"]["translation_mm"] == pytest.approx(0.3)
    assert got["XR"]["unit"] == "deg"
    assert got["XR"]["command_rotation_deg"] == 0.0 and got["XR"]["command_translation_mm"] == 0.0
    assert got["XR"]["command_per_dof"]["XR"] == pytest.approx(5.0)
    err = tracking(series)["XR"]["error"]
    assert err["max"] == pytest.approx(1.0)
    assert err["rms"] == pytest.approx(np.sqrt(4 / 6))


def test_pose_series_names_a_bad_record():
    good = {"event": "pose_log", "start": 5.0}
    with pytest.raises(HandymanError, match=r"pose\.jsonl: line 2: not a pose record"):
        pose_series([good, {"event": "pose", "t": 1.0}], "pose.jsonl")
    assert pose_series([good]).start == 5.0 and len(pose_series([good])) == 0


SHORT = short_scenario("grasp and one XR stroke out and back", [("XR", 1)], pause=None)


# Unintended motion in a replayed session, deg / mm: hand15 measures under 0.01; allegro16's
# four-finger grip lets the rod roll about 0.09 deg (docs/range-of-motion.md). Both well
# inside the 0.5 deg / 0.5 mm the task space is held to.
HAND_UNINTENDED_TOL = {"hand15": UNINTENDED_TOL, "allegro16": 0.15}


@needs_sim
@pytest.mark.parametrize("hand_name", ["hand15", "allegro16"])
def test_a_session_replayed_on_the_hand(tmp_path, hand_name):
    from handyman.apps.experiments import trace_master
    from handyman.apps.experiments.hand_replay import hand_motion
    from handyman.core.recognizers import make_recognizer
    from handyman.edges.hands import load_hand
    from handyman.edges.library import load_library
    from handyman.sim.operator import simulate_with_truth
    from handyman.sim.scenarios import resolve_scenario

    path = tmp_path / "short.toml"
    path.write_text(SHORT)
    lib = load_library()
    rec, truth = simulate_with_truth(resolve_scenario(str(path)), subject=0, seed=0, mode=3)
    trace = trace_master(rec, make_recognizer("fuzzy", lib), lib)
    motion, strokes = hand_motion(trace, truth, hand=load_hand(hand_name))
    assert motion["records"] == pytest.approx(rec.t[-1] * 250, abs=2)
    assert set(motion["unintended"]) == {"XR"}
    xr = motion["unintended"]["XR"]
    assert xr["commanded"] > 5.0  # the strokes turned the rod
    tol = HAND_UNINTENDED_TOL[hand_name]
    assert xr["rotation_deg"] <= tol and xr["translation_mm"] <= tol
    assert len(strokes) == 2 and {s.dof for s in strokes} == {"XR"}
    moved = [s for s in strokes if s.total is not None]
    assert moved and all(s.stages["sim_lag"] == pytest.approx(0.0, abs=1e-6) for s in moved)
    assert motion["latency"]["XR"]["moved"] == len(moved)


def test_a_slave_still_on_earlier_bytes_is_not_a_link_delivery():
    # The slave shows a value past the stroke's old one from the start (it lags behind an
    # earlier stroke) and never changes: nothing this stroke sent has arrived.
    args, *_ = _constructed_stroke()
    series = args["series"]
    stale = np.zeros_like(series.command)
    stale[:, 0] = 5.0
    args["series"] = _series(series.wall, stale, series.pose)
    (s,) = stroke_latencies(**args)
    assert "link" not in s.stages and s.total is None
