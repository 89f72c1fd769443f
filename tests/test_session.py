"""Session files (``docs/sessions.md``): record, check, info, replay, merge."""

from __future__ import annotations

import hashlib
import importlib.util
import json
import socket
import threading
from pathlib import Path

import numpy as np
import pytest

from _helpers import run_cli
from _sessions import record_sim_slave
from handyman.apps.session.check import check_session
from handyman.apps.session.replay import replay_session
from handyman.apps.session.summary import summarise
from handyman.core.slave import SlaveConfig, SlaveMachine
from handyman.edges.glove import open_glove
from handyman.edges.loops.runner import run_slave
from handyman.edges.session import (
    Recorder,
    SessionWriter,
    SlaveRecording,
    merge_sessions,
    read_session,
)

URL = "sim://XT?seed=3&subject=12"


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> Path:
    """A master session recorded through the CLI (`handyman master --record`)."""
    path = tmp_path_factory.mktemp("session") / "master.mcap"
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as slave:
        slave.bind(("127.0.0.1", 0))
        port = slave.getsockname()[1]
        from handyman.cli import main

        code = main(
            [
                "master",
                "--glove",
                URL,
                "--slave",
                f"udp://127.0.0.1:{port}",
                "--speed",
                "0",
                "--record",
                str(path),
            ]
        )
    assert code == 0
    return path


def test_master_record_holds_every_stream(recorded):
    s = read_session(recorded)
    with open_glove(URL, paced=False) as src:
        frames = list(src)
    glove = s.messages("/glove/raw")
    assert [m.data["values"] for m in glove] == [f.values.tolist() for f in frames]
    assert [m.data["t"] for m in glove] == [f.t for f in frames]
    n = len(frames)
    counts = {t: len(m) for t, m in s.channels.items()}
    # Played as fast as possible, the recorder may fall behind: it says so, once per time.
    behind = s.metadata["handyman.recorder.master"]["behind_events"]
    status = [m.data["event"] for m in s.messages("/recorder/status")]
    assert status.count("behind") == behind and counts.pop("/recorder/status", 0) == len(status)
    tail = counts["/master/state"] - n
    assert tail > 0  # the resync tail after the source ended
    assert counts == {
        "/glove/raw": n,
        "/master/features": n,
        "/master/recognition": n,
        "/master/state": n + tail,
        "/link/sent": n + tail,
        "/master/timing": n + tail,
        "/master/task_command": n + tail,
    }
    # Stages in order on every frame.
    for m in s.messages("/master/timing"):
        d = m.data
        assert d["glove_read"] <= d["recognised"] <= d["sent"]
    # The library in the file is the one used, with its hash.
    blob = s.attachments["library.toml"]
    assert hashlib.sha256(blob).hexdigest() == s.info["master"]["library_sha256"]
    # The ROS 2 task command carries the same task position as the JSON state.
    for st, cmd in zip(
        s.messages("/master/state"), s.messages("/master/task_command"), strict=True
    ):
        assert cmd.data["dof"] == list(st.data["task"])
        assert cmd.data["value"] == list(st.data["task"].values())
        assert cmd.data["state"] == st.data["state"]
    assert s.schemas["/master/task_command"][:2] == ("handyman_msgs/msg/TaskCommand", "ros2msg")


def _recorder_warnings(session) -> int:
    return int(session.metadata["handyman.recorder.master"]["behind_events"] > 0)


def test_check_passes_and_info_shows_latency(recorded, capsys):
    s = read_session(recorded)
    found = check_session(s)
    assert len(found) == _recorder_warnings(s)
    assert all(f.level == "warning" for f in found)
    code, out, _ = run_cli(capsys, "session", "check", str(recorded))
    assert code == 0
    assert out.strip().startswith(f"{recorded}: ok")
    code, out, _err = run_cli(capsys, "session", "info", str(recorded))
    assert code == 0
    assert "glove read to recognised" in out and "recognised to sent" in out
    assert "/slave/object_pose" in out and "absent: no slave side in this file" in out
    code, out, _ = run_cli(capsys, "session", "info", "--json", str(recorded))
    info = json.loads(out)
    lat = info["latency"]["glove_read_to_recognised"]
    assert lat["n"] == len(read_session(recorded).messages("/glove/raw"))
    assert 0 < lat["p50_ms"] <= lat["p99_ms"]
    assert info["latency"]["sent_to_received"] is None  # no slave side


def test_replay_reproduces_the_recording(recorded, capsys):
    s = read_session(recorded)
    r = replay_session(s)
    assert (r.gesture_differences, r.byte_differences, r.differences) == (0, 0, [])
    c = replay_session(s, commands=True)
    assert c.frames == r.frames == len(s.messages("/link/sent"))
    assert c.slave_states == r.slave_states
    assert any(name.startswith("manipulation XT") for name, _ in c.slave_states)
    code, out, err = run_cli(capsys, "session", "replay", str(recorded), "--hand", "allegro")
    assert code == 1 and out == ""
    assert err.count("\n") == 1 and "no hand file" in err and "allegro16, hand15" in err


@pytest.mark.skipif(importlib.util.find_spec("mujoco") is None, reason="needs the sim extra")
def test_replay_retargets_the_recorded_session_onto_the_second_hand(recorded):
    """The same recorded commands drive the four-finger hand: its own joints move."""
    from handyman.edges.hands import load_hand

    s = read_session(recorded)
    by_hand = {h: replay_session(s, commands=True, hand=h) for h in ("hand15", "allegro16")}
    assert by_hand["hand15"].slave_states == by_hand["allegro16"].slave_states
    for name, r in by_hand.items():
        joints = r.hand_final["joint_targets"]
        assert r.hand == name and len(joints) == len(load_hand(name).joint_names)
    assert len(by_hand["allegro16"].hand_final["joint_targets"]) != len(
        by_hand["hand15"].hand_final["joint_targets"]
    )


def test_replay_reports_differences_with_another_engine(recorded):
    r = replay_session(read_session(recorded), engine="command", limit=3)
    assert r.gesture_differences > 0  # the command recogniser decides differently
    assert len(r.differences) == 3
    assert all(d.recorded != d.replayed for d in r.differences)


def _rewrite(src: Path, dst: Path, edit) -> None:
    """Copy ``src`` to ``dst``, with ``edit(topic, log_time, message) -> (t, message)``."""
    s = read_session(src)
    w = SessionWriter(dst)
    for name, blob in s.attachments.items():
        w.attach(name, "application/toml", blob, 0)
    for topic, msgs in s.channels.items():
        for m in msgs:
            t, data = edit(topic, m.log_time, m.data)
            w.write(topic, t, data, m.sequence)
    for name, meta in s.metadata.items():
        w.metadata(name, meta)
    w.close()


def test_check_catches_time_going_back(recorded, tmp_path):
    bad = tmp_path / "back.mcap"
    first = read_session(recorded).messages("/link/sent")[0].log_time

    def edit(topic, t, data):
        if topic == "/link/sent" and data["frame"] == 100:
            return first, data
        return t, data

    _rewrite(recorded, bad, edit)
    found = [str(f) for f in check_session(read_session(bad)) if f.level == "error"]
    assert len(found) == 1 and found[0].startswith("error: /link/sent: log time goes back")


def test_check_catches_rate_drift(recorded, tmp_path):
    """Frames stamped 5% apart too far for the declared 90 Hz; and, declared real time,
    frames read 10% slower than their glove time (a recorder that fell behind)."""
    slow = tmp_path / "slow.mcap"

    def stretch(topic, t, data):
        if topic == "/glove/raw":
            data = {**data, "t": data["t"] * 1.05}
        return t, data

    _rewrite(recorded, slow, stretch)
    found = [f for f in check_session(read_session(slow)) if f.level == "error"]
    assert [f.where for f in found] == ["/glove/raw"]
    assert "declared rate 90 Hz" in found[0].message

    behind = tmp_path / "behind.mcap"
    glove = read_session(recorded).messages("/glove/raw")
    t0 = glove[0].log_time

    def late(topic, t, data):
        if topic == "/glove/raw":
            return t0 + int(data["t"] * 1.10e9), data
        if topic == "/recorder/status":
            return t, data
        return t, data

    _rewrite(recorded, behind, late)
    s = read_session(behind)
    s.info["master"]["speed"] = 1.0  # declared real time
    found = [f for f in check_session(s) if f.level == "error"]
    assert len(found) == 1
    assert "10.0% slower than their glove times at speed 1" in found[0].message


def test_check_tells_a_stall_from_a_lost_rate(recorded, tmp_path):
    """Declared real time, frames read 80 ms late and the next ones catching up (the machine
    stalled; the source's absolute due times recovered): a warning naming the
    frame, not an error. A lag that grows is still an error."""
    glove = read_session(recorded).messages("/glove/raw")
    assert len(glove) > 300  # room for the stall and blocks either side
    t0, first = glove[0].log_time, glove[0].data["t"]

    def read_at(late):
        def edit(topic, t, data):
            if topic == "/glove/raw":
                return t0 + int(((data["t"] - first) + late(data["frame"])) * 1e9), data
            return t, data

        return edit

    start = glove[200].data["frame"]
    cases = {
        # Frames start.. all read at once 80 ms after start was due, then on time again.
        "stall": lambda f: max(0.0, 0.080 - (f - start) / 90) if f >= start else 0.0,
        # From start on, each frame read 10% later than the last (the loop falls behind).
        "lost": lambda f: 0.10 * (f - start) / 90 if f >= start else 0.0,
    }
    found = {}
    for name, late in cases.items():
        _rewrite(recorded, tmp_path / f"{name}.mcap", read_at(late))
        s = read_session(tmp_path / f"{name}.mcap")
        s.info["master"]["speed"] = 1.0
        found[name] = [f for f in check_session(s) if f.where == "/glove/raw"]
    assert [(f.level, f.message) for f in found["stall"]] == [
        ("warning", "frame 200 was read 80 ms late and the next frames caught up "
         "(the machine stalled; the rate was kept)")
    ]  # fmt: skip
    assert [f.level for f in found["lost"]] == ["error"]
    assert "slower than their glove times at speed 1" in found["lost"][0].message


class _Replayed:
    """A receiver handing out given datagrams, then setting ``stop``."""

    def __init__(self, datagrams: list[bytes], stop: threading.Event) -> None:
        self.datagrams = list(datagrams)
        self.stop = stop
        self.address = ("127.0.0.1", 1)

    def receive(self, timeout: float):
        if not self.datagrams:
            self.stop.set()
            return None
        return self.datagrams.pop(0), ("127.0.0.1", 50000)


def test_slave_side_merges_onto_one_time_base(recorded, tmp_path):
    sent = [bytes.fromhex(m.data["data"]) for m in read_session(recorded).messages("/link/sent")]
    stop = threading.Event()
    side = tmp_path / "slave.mcap"
    with SlaveRecording(side, info={"robot": "none"}) as rec:
        rx, robot = rec.wrap(_Replayed(sent, stop), None)
        summary = run_slave(rx, SlaveMachine(SlaveConfig()), stop=stop, robot=robot)
    assert summary.stats.received == len(sent)
    out = tmp_path / "merged.mcap"
    info = merge_sessions(recorded, side, out)
    assert info["clocks"]["slave"]["method"] == "shared-monotonic"
    s = read_session(out)
    assert s.info["sides"] == ["master", "slave"]
    assert len(s.messages("/link/received")) == len(sent)
    assert [m.data["data"] for m in s.messages("/link/received")] == [b.hex() for b in sent]
    # One target per pass of the loop over the datagrams waiting (here all of them).
    passes = sum(m.data["received"] for m in s.messages("/slave/state"))
    assert 0 < passes <= len(sent)
    # Both sides ran as fast as they could: a recorder may fall
    # behind (it says so, and drops nothing); nothing else is wrong.
    found = check_session(s)
    assert all(f.level == "warning" and f.where.startswith("handyman.recorder.") for f in found)
    lat = summarise(s)["latency"]
    assert lat["received_to_commanded"]["n"] == len(sent)
    absent = {
        "/slave/joint_targets": "the robot reported no joint targets (--robot none, or no slave)",
        "/slave/object_pose": "the robot reported no object pose (--robot none, nothing "
        "grasped, or no slave)",
        "/slave/motion": "no object was held in the simulation (--robot none, nothing "
        "grasped, or no slave)",
        "/slave/scene": "no simulated scene (--robot none, or no slave)",
    }
    if "/recorder/status" not in s.channels:
        absent["/recorder/status"] = "the recorders never fell behind"
    assert summarise(s)["absent"] == absent


def test_recorder_that_falls_behind_says_so(tmp_path):
    gate = threading.Event()
    told: list[str] = []

    def slow(i):
        gate.wait()
        return [
            ("/recorder/status", i, {"side": "x", "event": "e", "backlog": i, "message": ""}, 0)
        ]

    # A thread recorder: the gate holds its writing back (a process's would need a
    # picklable gate).
    rec = Recorder(tmp_path / "r.mcap", side="master", behind=4, notice=told.append, process=False)
    for i in range(20):
        rec.put(slow, i)
    gate.set()
    rec.call("metadata", "handyman.recorder.master", rec.summary())
    rec.close()
    assert told[0] == "the master recorder is 5 records behind"
    assert rec.summary()["behind_events"] == 1 and rec.summary()["dropped"] == 0
    s = read_session(tmp_path / "r.mcap")
    status = [m.data for m in s.messages("/recorder/status") if m.data["side"] == "master"]
    assert status[0]["event"] == "behind" and status[0]["backlog"] == 5
    assert len(s.messages("/recorder/status")) == 20 + len(status)  # nothing dropped


def test_cli_errors_are_one_line(tmp_path, capsys):
    text = tmp_path / "not.mcap"
    text.write_text("hello\n")
    for argv in (
        ("session", "info", str(text)),
        ("session", "check", str(tmp_path / "missing.mcap")),
        ("session", "replay", str(tmp_path)),
    ):
        code, out, err = run_cli(capsys, *argv)
        assert code == 1 and out == "" and err.count("\n") == 1, (argv, err)
        assert err.startswith("handyman: error: ")


def test_record_refuses_an_existing_file_without_force(recorded, capsys):
    code, _, err = run_cli(
        capsys, "master", "--glove", URL, "--record", str(recorded), "--speed", "0"
    )
    assert code != 0 and err.count("\n") == 1 and "exists; pass --force" in err


def test_quaternion_of_rotations():
    from handyman.core.hand.pose import rotvec_matrix
    from handyman.edges.session.slave import quaternion

    rng = np.random.default_rng(0)
    for v in rng.normal(size=(20, 3)):
        x, y, z, w = quaternion(rotvec_matrix(v))
        angle = np.linalg.norm(v)
        axis = v / angle
        expect = np.r_[axis * np.sin(angle / 2), np.cos(angle / 2)]
        got = np.array([x, y, z, w])
        assert np.allclose(got, expect, atol=1e-9) or np.allclose(got, -expect, atol=1e-9)


def _expected(recorded):
    """The recorded values an export must reproduce, one row per glove frame."""
    s = read_session(recorded)
    glove = s.messages("/glove/raw")
    states = {m.data["frame"]: m.data for m in s.messages("/master/state")}
    return {
        "glove": np.array([m.data["values"] for m in glove]),
        "t": np.array([m.data["t"] for m in glove]),
        "features": np.array([m.data["values"] for m in s.messages("/master/features")]),
        "action": np.array(
            [list(states[m.data["frame"]]["task"].values()) for m in glove], dtype=float
        ),
        "state": [states[m.data["frame"]]["state"] for m in glove],
    }


def test_export_hdf5_round_trip(recorded, tmp_path):
    import h5py

    from handyman.apps.session.export import TASK_STATES, export_sessions

    want = _expected(recorded)
    path = export_sessions([read_session(recorded)] * 2, "hdf5", tmp_path / "h5")
    with h5py.File(path, "r") as f:
        assert sorted(f["data"]) == ["demo_0", "demo_1"]
        assert f["data"].attrs["total"] == 2 * len(want["t"]) and f["data"].attrs["rate"] == 90
        d = f["data/demo_0"]
        assert np.array_equal(d["obs/glove"][:], want["glove"])
        assert np.array_equal(d["obs/features"][:], want["features"])
        assert np.array_equal(d["actions"][:], want["action"])
        assert [TASK_STATES[i] for i in d["task_state"][:]] == want["state"]
        assert np.array_equal(d["timestamps"][:], (want["t"] - want["t"][0]).astype(np.float32))
        assert d["dones"][-1] == 1 and d["dones"][:-1].sum() == 0
        assert "joint_targets" not in d and "object_pose" not in d["obs"]  # no slave side


def _pyarrow_works() -> bool:
    try:
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        return False
    return True


@pytest.mark.skipif(
    not _pyarrow_works(), reason="pyarrow cannot be imported (or not with this NumPy)"
)
def test_export_lerobot_round_trip(recorded, tmp_path):
    """The LeRobot v2 layout read back with pyarrow: the reference reader (the ``lerobot``
    package) cannot be installed here, so this reads the parquet files and the metadata
    as it would."""
    import pyarrow.parquet as pq

    from handyman.apps.session.export import export_sessions

    want = _expected(recorded)
    out = export_sessions([read_session(recorded)], "lerobot", tmp_path / "lr")
    info = json.loads((out / "meta" / "info.json").read_text())
    assert (info["codebase_version"], info["fps"], info["total_episodes"]) == ("v2.0", 90.0, 1)
    assert info["total_frames"] == len(want["t"])
    table = pq.read_table(out / info["data_path"].format(episode_chunk=0, episode_index=0))
    cols = table.to_pydict()
    assert np.array_equal(np.array(cols["observation.glove"]), want["glove"])
    assert np.array_equal(np.array(cols["observation.features"]), want["features"])
    assert np.array_equal(np.array(cols["action"]), want["action"])
    assert cols["index"] == list(range(len(want["t"])))
    assert set(info["features"]) == set(cols)
    episodes = [json.loads(x) for x in (out / "meta" / "episodes.jsonl").read_text().splitlines()]
    assert episodes[0]["length"] == len(want["t"]) and episodes[0]["episode_index"] == 0


@pytest.mark.skipif(
    not _pyarrow_works() or importlib.util.find_spec("mujoco") is None,
    reason="needs pyarrow importable with this NumPy, and the sim extra",
)
def test_export_lerobot_with_the_hand_camera_video(recorded, tmp_path):
    """Master and simulated slave merged, exported with --video: the LeRobot v2 video
    layout and feature, one frame per row at the dataset's fps (read back with imageio)."""
    imageio = pytest.importorskip("imageio.v2", reason="the video extra (imageio-ffmpeg)")
    from handyman.apps.session.export import export_sessions

    slave = record_sim_slave(tmp_path / "slave.mcap")
    merge_sessions(recorded, slave, tmp_path / "merged.mcap")
    out = export_sessions(
        [read_session(tmp_path / "merged.mcap")], "lerobot", tmp_path / "lr", video=True
    )
    info = json.loads((out / "meta" / "info.json").read_text())
    rows = info["total_frames"]
    feature = info["features"]["observation.images.front"]
    assert feature["dtype"] == "video" and feature["shape"] == [240, 320, 3]
    assert feature["info"]["video.fps"] == info["fps"] and info["total_videos"] == 1
    video = out / info["video_path"].format(
        episode_chunk=0, video_key="observation.images.front", episode_index=0
    )
    assert video == out / "videos/chunk-000/observation.images.front/episode_000000.mp4"
    with imageio.get_reader(video, format="FFMPEG") as reader:
        assert reader.count_frames() == rows
        assert reader.get_meta_data()["fps"] == pytest.approx(info["fps"])
        assert reader.get_data(0).shape == (240, 320, 3)


def test_export_never_mixes_rates(recorded, tmp_path, capsys):
    from handyman.apps.session.export import export_sessions
    from handyman.errors import HandymanError

    other = tmp_path / "60hz.mcap"

    def same(topic, t, data):
        return t, data

    _rewrite(recorded, other, same)
    s60 = read_session(other)
    s60.info["master"]["rate"] = 60.0  # as if recorded from a 60 Hz glove
    with pytest.raises(HandymanError, match=r"recorded at 60 Hz, the dataset is at 90 Hz"):
        export_sessions([read_session(recorded), s60], "hdf5", tmp_path / "mixed")
    assert not (tmp_path / "mixed").exists()  # refused before anything is written
    import h5py

    path = export_sessions(
        [read_session(recorded), s60], "hdf5", tmp_path / "resampled", rate=30.0, resample=True
    )
    want = _expected(recorded)
    with h5py.File(path, "r") as f:
        g = f["data/demo_0/obs/glove"][:]
        step = np.round(1 / 30 * 90).astype(int)
        assert np.array_equal(g, want["glove"][::step][: len(g)])  # zero-order hold at 30 Hz
    code, out, err = run_cli(
        capsys,
        "session",
        "export",
        str(recorded),
        "--format",
        "hdf5",
        "--rate",
        "45",
        "--out",
        str(tmp_path / "cli"),
    )
    assert code == 1 and out == "" and err.count("\n") == 1 and "--resample" in err


def test_ros2_joint_targets_and_object_pose_round_trip(tmp_path):
    """The slave's two ROS 2 channels, written as the MuJoCo hand's observer writes them,
    read back through their stored message definitions."""
    from handyman.core.hand.model import JOINT_NAMES
    from handyman.core.hand.pose import rotvec_matrix
    from handyman.edges.session.slave import _joints, _pose, quaternion

    q = tuple(float(v) for v in np.linspace(-0.5, 1.2, len(JOINT_NAMES)))
    rot = rotvec_matrix(np.array([0.1, -0.2, 0.3]))
    pos = (0.01, -0.02, 0.15)
    w = SessionWriter(tmp_path / "ros.mcap")
    for topic, t, msg, seq in _joints(5, JOINT_NAMES, q) + _pose(6, "rod", pos, tuple(rot.ravel())):
        w.write(topic, t, msg, seq)
    w.close()
    s = read_session(tmp_path / "ros.mcap")
    assert s.schemas["/slave/joint_targets"][:2] == ("sensor_msgs/msg/JointState", "ros2msg")
    assert s.schemas["/slave/object_pose"][:2] == ("geometry_msgs/msg/PoseStamped", "ros2msg")
    (j,) = s.messages("/slave/joint_targets")
    assert j.data["name"] == list(JOINT_NAMES) and j.data["position"] == list(q)
    assert j.data["header"]["stamp"] == {"sec": 0, "nanosec": 5}
    (p,) = s.messages("/slave/object_pose")
    assert p.data["header"]["frame_id"] == "palm/rod"
    assert [p.data["pose"]["position"][k] for k in "xyz"] == list(pos)
    o = p.data["pose"]["orientation"]
    assert (o["x"], o["y"], o["z"], o["w"]) == quaternion(rot)


def test_sealed_datagrams_are_recorded_with_their_sequence_numbers():
    """The tap sits below the sealing: the file has the 17-byte datagrams as they left,
    and their sequence numbers; the slave's side reads the same number back."""
    from handyman.edges.net.auth import SealedSender, Sealer
    from handyman.edges.session import WireTap
    from handyman.edges.session.records import link_received_record, link_sent_record

    class Wire:
        def __init__(self):
            self.sent: list[bytes] = []

        def send(self, data: bytes) -> None:
            self.sent.append(data)

    wire = Wire()
    tap = WireTap(wire, lambda: 7)
    sender = SealedSender(tap, Sealer(bytes(range(32)), first_sequence=1000))
    for byte in (0xE0, 0xE0, 0x12):
        sender.send(bytes((byte,)))
        rec = link_sent_record(0, byte, tap.last)
        got = link_received_record(wire.sent[-1], "127.0.0.1:1", 0)
        assert rec["data"] == wire.sent[-1].hex() == got["data"] and len(wire.sent[-1]) == 17
        assert rec["sequence"] == got["sequence"] == 1000 + len(wire.sent) - 1
    assert tap.at == 7
