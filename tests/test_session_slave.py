"""The slave's side of a session: the loop's passes over waiting datagrams, the held
object's motion samples and the commanded → moved stage (``docs/sessions.md``)."""

from __future__ import annotations

import importlib.util
import os
import threading
from pathlib import Path

import numpy as np
import pytest

from _sessions import record_sim_slave
from handyman.apps.evaluation.object_motion import MOTION_THRESHOLD
from handyman.apps.session.summary import moved_times, stage_latencies
from handyman.core.slave import SlaveConfig, SlaveMachine, SlaveState, TaskTarget
from handyman.core.vocabulary import DOFS, TaskPosition
from handyman.edges.loops.runner import run_slave
from handyman.edges.session import SlaveRecording, read_session
from handyman.edges.session.reader import Message, Session

SOURCE = ("127.0.0.1", 50000)


class _Burst:
    """A receiver whose datagrams are all waiting at once (a slave that fell behind),
    then nothing, and ``stop`` set."""

    def __init__(self, datagrams: list[bytes], stop: threading.Event) -> None:
        self.datagrams = list(datagrams)
        self.stop = stop
        self.reads = 0

    def receive(self, timeout: float):
        self.reads += 1
        if not self.datagrams:
            self.stop.set()
            return None
        return self.datagrams.pop(0), SOURCE


class _Robot:
    def __init__(self) -> None:
        self.targets: list[TaskTarget] = []

    def update(self, target: TaskTarget, t: float) -> None:
        self.targets.append(target)


def test_slave_loop_reads_every_waiting_datagram_before_stepping_the_robot():
    """A burst of 60 waiting datagrams reaches the machine in a few passes (not one robot
    step per datagram), and the robot is still given every status the machine went
    through, in order, and the same last target."""
    burst = [b"\xe0"] * 30 + [b"\xe4"] * 30  # standby, then grasp3
    clock = iter(i * 1e-4 for i in range(10_000))  # 0.1 ms a read: no watchdog
    reference = SlaveMachine(SlaveConfig(), start=0.0)
    statuses = []
    for k, data in enumerate(burst):
        target = reference.receive(data, SOURCE, k * 1e-4)
        if not statuses or statuses[-1] != target.status:
            statuses.append(target.status)
    stop = threading.Event()
    robot = _Robot()
    summary = run_slave(
        _Burst(burst, stop),
        SlaveMachine(SlaveConfig(), start=0.0),
        stop=stop,
        clock=lambda: next(clock),
        start=0.0,
        robot=robot,
    )
    assert summary.stats.received == len(burst)
    assert len(robot.targets) < len(burst) // 4
    seen = []
    for t in robot.targets:
        if not seen or seen[-1] != t.status:
            seen.append(t.status)
    assert seen == statuses and len(statuses) >= 2
    assert robot.targets[-1].task == reference.target.task
    assert robot.targets[-1].state == reference.target.state == SlaveState.GRASP


def _state(ns: int, dof: str | None, value: float) -> Message:
    task = {d: 0.0 for d in DOFS}
    if dof is not None:
        task[dof] = value
    data = {"manipulation": dof, "task": task, "received": True, "commanded": ns}
    return Message(ns, 0, data)


def _sample(ns: int, dof: str, moved: float) -> Message:
    displacement = {d: 0.0 for d in DOFS}
    displacement[dof] = moved
    return Message(ns, 0, {"manipulation": dof, "displacement": displacement})


def test_moved_is_the_first_motion_past_the_threshold_after_a_run_of_commands():
    ms = 1_000_000
    states = [
        _state(0, None, 0.0),
        _state(100 * ms, "XT", 1.0),  # run 1: XT out, begins at 100 ms
        _state(130 * ms, "XT", 2.0),
        _state(400 * ms, "XT", 1.0),  # run 2: back, begins at 400 ms
        _state(700 * ms, "YT", 0.0),  # run 3 would need a change in YT: none
        _state(800 * ms, None, 0.0),
    ]
    th = MOTION_THRESHOLD
    samples = [_sample(k * 4 * ms, "XT", 0.0) for k in range(0, 40)]  # still until 160 ms
    samples += [_sample(160 * ms, "XT", 0.9 * th)]  # not yet past the threshold
    samples += [_sample(164 * ms, "XT", 1.1 * th)]  # run 1 moved at 164 ms
    samples += [_sample(k * 4 * ms, "XT", 2.0) for k in range(42, 110)]  # out, then still
    samples += [_sample(440 * ms + k * 4 * ms, "XT", 2.0 - k * 0.05) for k in range(1, 40)]
    samples.sort(key=lambda m: m.log_time)
    s = Session(Path("x.mcap"), channels={"/slave/state": states, "/slave/motion": samples})
    # Run 2 starts from 2.0 at 400 ms; 2.0 - 0.05 k is th past it at k = 2 (448 ms).
    assert moved_times(s) == [(100 * ms, 164 * ms), (400 * ms, 448 * ms)]
    lat = stage_latencies(s)["commanded_to_moved"]
    assert lat is not None and lat["n"] == 2 and lat["max_ms"] == 64.0


def test_moved_times_without_motion_samples_is_empty():
    s = Session(Path("x.mcap"), channels={"/slave/state": [_state(0, "XT", 1.0)]})
    assert moved_times(s) == []
    assert stage_latencies(s)["commanded_to_moved"] is None


needs_sim = pytest.mark.skipif(
    importlib.util.find_spec("mujoco") is None, reason="needs the sim extra"
)


@pytest.fixture(scope="module")
def sim_session(tmp_path_factory) -> Path:
    """The slave's side of a short session on the simulated hand (:func:`record_sim_slave`)."""
    return record_sim_slave(tmp_path_factory.mktemp("sim") / "slave.mcap")


@needs_sim
def test_the_simulated_hand_records_the_held_objects_motion(sim_session):
    """The file has the motion samples while the rod is held, and the command's first
    motion comes after it, within a second."""
    s = read_session(sim_session)
    motion = s.messages("/slave/motion")
    assert motion and all(m.data["manipulation"] in (None, "XT") for m in motion)
    assert max(m.data["displacement"]["XT"] for m in motion) > 4.0
    (run,) = moved_times(s)
    assert 0 < run[1] - run[0] < 1_000_000_000


@needs_sim
def test_the_hand_camera_video_has_a_frame_per_row(sim_session, tmp_path):
    """The scene poses (30 Hz) rendered into an MP4 of one frame per row at the dataset's
    rate, read back with imageio."""
    imageio = pytest.importorskip("imageio.v2", reason="the video extra (imageio-ffmpeg)")
    from handyman.apps.session.video import VIDEO_SIZE, video_feature, write_video

    s = read_session(sim_session)
    assert s.info["slave"]["hand"] == "hand15"
    poses = s.messages("/slave/scene")
    assert poses and {len(m.data["qpos"]) for m in poses} == {len(poses[0].data["qpos"])}
    fps = 90.0
    first, last = poses[0].log_time, poses[-1].log_time
    at = np.arange(first - 50_000_000, last, round(1e9 / fps), dtype=np.int64)  # (n,)
    video = write_video(s, at, tmp_path / "episode_000000.mp4", fps)
    assert video.frames == len(at) and 0 < video.rendered <= len(poses)
    with imageio.get_reader(video.path, format="FFMPEG") as reader:
        meta = reader.get_meta_data()
        count = reader.count_frames()
        first_frame, last_frame = reader.get_data(0), reader.get_data(count - 1)
    assert count == len(at) and first_frame.shape == (VIDEO_SIZE[1], VIDEO_SIZE[0], 3)
    assert meta["fps"] == pytest.approx(fps) and meta["codec"] == "h264"
    assert not np.array_equal(first_frame, last_frame)  # the hand moved: not one picture
    feature = video_feature(fps)
    assert feature["shape"] == [VIDEO_SIZE[1], VIDEO_SIZE[0], 3]
    assert feature["info"]["video.fps"] == fps and feature["info"]["video.codec"] == "h264"


def test_video_is_refused_without_scene_poses_or_with_hdf5(tmp_path):
    """Every episode has its video or the export stops before writing: a session
    recorded without the simulated hand is named; HDF5 has no video layout."""
    from handyman.apps.session.export import export_sessions
    from handyman.errors import HandymanError

    bare = Session(
        tmp_path / "bare.mcap", metadata={"handyman.session": {"sides": ["master", "slave"]}}
    )
    with pytest.raises(HandymanError, match=r"bare\.mcap: no scene poses to render"):
        export_sessions([bare], "lerobot", tmp_path / "out", video=True)
    with pytest.raises(HandymanError, match="--video goes with --format lerobot"):
        export_sessions([bare], "hdf5", tmp_path / "out", video=True)
    assert not (tmp_path / "out").exists()


@needs_sim
@pytest.mark.parametrize("name", ["hand15", "allegro16"])
def test_joint_targets_name_the_simulated_hands_own_joints(name, tmp_path):
    os.environ.setdefault("MUJOCO_GL", "egl")
    from handyman.edges.hands import load_hand
    from handyman.edges.mujoco.sim import SimRobot

    standby = TaskTarget(SlaveState.STANDBY, None, None, False, TaskPosition.ZERO, False, False)
    with SimRobot(hand=load_hand(name), step_budget=None) as sim:
        with SlaveRecording(tmp_path / "s.mcap", info={}) as rec:
            _, robot = rec.wrap(None, sim)  # type: ignore[arg-type]
            for k in range(1, 11):
                robot.update(standby, k * 0.01)
        joints = sim.joint_names
    s = read_session(tmp_path / "s.mcap")
    assert s.info["slave"]["hand"] == name
    msgs = s.messages("/slave/joint_targets")
    assert msgs and {tuple(m.data["name"]) for m in msgs} == {joints}
    assert {len(m.data["position"]) for m in msgs} == {len(joints)}
