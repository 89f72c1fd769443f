"""The demo report's pure pieces: the state diagram's edges, the manipulation review on a
constructed trace, unit formatting, and the animation's writer on synthetic frames."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from handyman.apps.demo.analysis import manipulation_review, scenario_segments
from handyman.apps.demo.animation import KeyFrames, animation_plan, pose_glove_times
from handyman.apps.experiments import Trace
from handyman.apps.report.animation import AnimationFrame
from handyman.apps.report.page import format_duration, format_size
from handyman.core.master.machine import TRANSITIONS, MasterState

pytest.importorskip("matplotlib", reason="reports need matplotlib (extra 'plots')")

from handyman.apps.report.diagrams import StateEdge, state_edges


def test_state_diagram_has_every_edge_of_the_table_and_nothing_else():
    edges = state_edges()
    drawn = {(e.source, g, e.target) for e in edges for g in e.gestures}
    table = {(s.value, g, n.value) for (s, g), n in TRANSITIONS.items() if n is not s}
    assert drawn == table
    assert len({(e.source, e.target) for e in edges}) == len(edges)  # one arrow per pair
    assert all(e.source != e.target for e in edges)
    by_pair = {(e.source, e.target): e for e in edges}
    assert by_pair[("grasp3", "manipulation3")].gestures == ("XR", "XT", "YR", "YT", "ZR", "ZT")
    assert by_pair[("standby", "formation3")].label == ""  # named like its target
    assert by_pair[("grasp_pistol", "manipulation_pistol")].label == "PG"


def test_state_diagram_follows_a_changed_table():
    s = MasterState
    table = {(s.STANDBY, "grasp5"): s.GRASP5, (s.GRASP5, "XR"): s.MANIPULATION5,
             (s.GRASP5, "grasp5"): s.GRASP5}  # fmt: skip
    assert state_edges(table) == [
        StateEdge("standby", "grasp5", ("grasp5",)),
        StateEdge("grasp5", "manipulation5", ("XR",)),
    ]


def _trace(labels, gestures, manipulation, sent=None):
    n = len(labels)
    states = tuple("manipulation3" if m else "grasp3" for m in manipulation)
    return Trace(
        t=np.arange(n) / 10.0,
        rate=10.0,
        labels=np.array(labels),
        gestures=tuple(gestures),
        states=states,
        manipulation=tuple(manipulation),
        task=np.zeros((n, 7)),
        sent=np.zeros((n, 7)) if sent is None else sent,
        bytes=np.zeros(n, dtype=np.uint8),
        features=np.zeros((n, 1)),
    )


def test_review_counts_a_spurious_switch_and_a_held_back_recognition():
    T = "transition"
    labels = ["grasp3", T, T, "XR", "XR", "XR", T, T, "XT", "XT", "XT", "XT"]
    gestures = ["grasp3", "YR", "XR", "XR", "XR", None, "ZR", "ZR", "XT", "YT", "XT", "XT"]
    manip = [None, None, None, "XR", "XR", "XR", "XR", "ZR", "XT", "XT", "XT", "XT"]
    # a held-back YR at 0.1 s; a ZR from 0.6 s that the master followed at 0.7 s
    sent = np.zeros((12, 7))
    sent[4:, 0] = 5.0  # XR moved to 5 deg and stays there
    sent[9:, 1] = -3.0  # XT to -3 mm in its own span
    r = manipulation_review(_trace(labels, gestures, manip, sent))
    assert r["spurious_switches"] == 1
    assert [(s["to"], s["spurious"]) for s in r["switches"]] == [
        ("XR", False),
        ("ZR", True),
        ("XT", False),
    ]
    assert [
        (w["gesture"], w["frames"], w["master_followed"]) for w in r["spurious_recognitions"]
    ] == [
        ("YR", 1, False),
        ("ZR", 2, True),
        ("YT", 1, False),
    ]
    xr, xt = r["per_manipulation"]
    assert (xr["intended"], xr["from"], xr["to"], xr["frames"]) == ("XR", 0.3, 0.5, 3)
    assert xr["entered_t"] == 0.3 and xr["entry_offset"] == 0.0
    assert xr["recognised_share"] == pytest.approx(2 / 3) and xr["others"] == {"none": 1}
    assert xr["peak"] == 5.0 and xr["unit"] == "deg" and xr["others_moved"] == {}
    assert xt["entry_offset"] == 0.0 and xt["types"] == ["XT"]
    assert xt["others"] == {"YT": 1} and xt["others_text"] == "YT ×1"
    assert xt["peak"] == 3.0 and xt["unit"] == "mm" and xt["others_moved"] == {}


def test_review_entry_before_the_label_and_a_manipulation_never_entered():
    T = "transition"
    labels = ["grasp3", T, T, "YT", "YT", T, "ZT", "ZT"]
    gestures = [None, None, "YT", "YT", "YT", None, None, None]
    manip = [None, None, "YT", "YT", "YT", "YT", "YT", "YT"]
    r = manipulation_review(_trace(labels, gestures, manip))
    yt, zt = r["per_manipulation"]
    assert yt["entry_offset"] == pytest.approx(-0.1)  # switched in the transition
    assert zt["entered_t"] is None and zt["entry_offset"] is None and zt["types"] == []
    assert r["spurious_switches"] == 0 and r["spurious_recognitions"] == []


def test_scenario_segments():
    t = np.arange(5) / 10.0
    segs = scenario_segments(t, np.array(["a", "a", "b", "b", "a"]))
    assert [(s["label"], s["from"], s["to"], s["first"], s["last"]) for s in segs] == [
        ("a", 0.0, 0.1, 0, 1),
        ("b", 0.2, 0.3, 2, 3),
        ("a", 0.4, 0.4, 4, 4),
    ]


@pytest.mark.parametrize(
    ("seconds", "text"),
    [
        (0.268119, "268 ms"),
        (0.0042, "4.2 ms"),
        (0.000850, "850 µs"),
        (1.5, "1.50 s"),
        (48.93, "48.9 s"),
        (0.0, "0.0 ms"),
        (None, "–"),
    ],
)
def test_format_duration(seconds, text):
    assert format_duration(seconds) == text


def test_format_size():
    assert [format_size(n) for n in (999, 812_345, 3_400_000)] == ["999 B", "812 kB", "3.4 MB"]


@given(st.floats(min_value=-1e4, max_value=1e4, allow_nan=False))
def test_format_duration_always_names_a_unit(seconds):
    assert format_duration(seconds).endswith((" s", " ms", " µs"))


def _frame(t, state="grasp3", manipulation=None, task=(0.0,) * 7):
    return AnimationFrame(t, "XR", "XR", state, manipulation, tuple(task))


def test_animation_frame_round_trips_through_json():
    f = _frame(1.25, "manipulation3", "XR", (1, 2, 3, 4, 5, 6, 7))
    assert AnimationFrame.from_json(f.to_json()) == f


def test_animation_plan_puts_poses_on_glove_time():
    tr = _trace(["XR"] * 10, ["XR"] * 10, ["XR"] * 10)  # glove t 0.0 .. 0.9
    send_wall = 100.0 + np.arange(10) * 0.05  # played at 2x: 0.05 s of wall per frame
    # the slave started at wall 99.0; its poses at 1.0 .. 1.45 s of its clock
    glove = pose_glove_times(1.0 + np.arange(10) * 0.05, 99.0, send_wall, tr.t)
    assert glove == pytest.approx(tr.t)
    frames, index = animation_plan(tr, glove, fps=5.0)
    assert [f.t for f in frames] == pytest.approx([0.0, 0.2, 0.4, 0.6, 0.8])
    assert index.tolist() == [0, 2, 4, 6, 8]


def test_key_frames_keep_the_furthest_moment_of_each_long_enough_state():
    keys = KeyFrames.empty()
    pic = np.zeros((2, 2, 3), np.uint8)
    for i in range(10):  # grasp3 for 0.9 s
        keys.add(_frame(i / 10), pic)
    for i, v in enumerate([1, 4, 9, 3, 2, 1, 0, 0]):  # XR for 0.7 s, furthest at 9 deg
        keys.add(_frame(1 + i / 10, "manipulation3", "XR", (v, 0, 0, 0, 0, 0, 0)), pic)
    keys.add(_frame(1.8, "manipulation3", "XT"), pic)  # 0 s: a passing state
    keys.add(_frame(1.9), pic)
    keys.close()
    assert [(f.t, f.master) for f in keys.frames] == [
        (0.9, "grasp3"),
        (1.2, "manipulation3 XR"),
    ]


def test_video_writer_writes_a_decodable_mp4_with_every_frame(tmp_path):
    pytest.importorskip("imageio_ffmpeg", reason="the animation needs the video extra")
    pytest.importorskip("PIL", reason="the animation needs the video extra")
    import imageio.v3 as iio

    from handyman.apps.report.animation import PANEL_WIDTH, VideoWriter, compose_frame, write_strip

    rng = np.random.default_rng(0)
    frames = [_frame(i / 10, "manipulation3", "XR", (3.0 * i, 0, 0, 0, 0, 0, 0)) for i in range(7)]
    pictures = [rng.integers(0, 255, (96, 64, 3), dtype=np.uint8) for _ in frames]
    path = tmp_path / "a.mp4"
    with VideoWriter(path, fps=10) as writer:
        for f, p in zip(frames, pictures, strict=True):
            writer.append(compose_frame(p, f))
    assert writer.frames == 7
    import subprocess

    import imageio_ffmpeg

    decode = [imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-i", str(path),
              "-f", "rawvideo", "-pix_fmt", "rgb24", "-"]  # fmt: skip
    raw = subprocess.run(decode, capture_output=True, check=True).stdout
    frame_bytes = 96 * (64 + PANEL_WIDTH) * 3
    assert len(raw) == 7 * frame_bytes  # every frame, at the composed size
    strip = write_strip(tmp_path / "s.png", pictures[:3], ["a", "b", "c"], columns=2)
    assert iio.imread(strip).shape == (2 * (96 + 20) + 6, 2 * 64 + 6, 3)


def test_video_writer_refuses_odd_sizes(tmp_path):
    pytest.importorskip("imageio_ffmpeg", reason="the animation needs the video extra")
    from handyman.apps.report.animation import VideoWriter
    from handyman.errors import HandymanError

    with VideoWriter(tmp_path / "b.mp4", fps=10) as writer:
        writer.append(np.zeros((32, 32, 3), np.uint8))
        with pytest.raises(HandymanError, match="not a multiple of 16"):
            writer.append(np.zeros((30, 32, 3), np.uint8))
        with pytest.raises(HandymanError, match="differs from the first"):
            writer.append(np.zeros((32, 48, 3), np.uint8))


def test_pose_recorder_saves_what_load_poses_reads(tmp_path):
    from types import SimpleNamespace

    from handyman.edges.mujoco.poses import PoseRecorder, load_poses
    from handyman.errors import HandymanError

    hooks = []
    robot = SimpleNamespace(
        add_observer=lambda cb, period: hooks.append((cb, period)),
        time=0.0,
        data=SimpleNamespace(qpos=np.zeros(4)),
    )
    rec = PoseRecorder(robot, rate=20.0, start=0.0)
    ((callback, period),) = hooks
    assert period == pytest.approx(0.05)
    for k in range(3):
        robot.time = k * 0.05
        robot.data.qpos[:] = k
        callback(robot)
    poses = load_poses(rec.save(tmp_path / "p.npz"))
    assert poses.sim_t.tolist() == pytest.approx([0.0, 0.05, 0.1])
    assert poses.qpos.tolist() == [[0.0] * 4, [1.0] * 4, [2.0] * 4]
    assert np.all(np.diff(poses.t) >= 0)
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(HandymanError, match=r"bad\.npz: not a poses file"):
        load_poses(tmp_path / "bad.npz")


def test_per_subject_means_over_trials_and_modes_and_its_figure(tmp_path):
    from handyman.apps.report.figures import _subject_figure, per_subject

    def trial(engine, m, subject, recall, followed):
        metrics = {"moving_recall": {"recall": recall}, "follow": {"fraction": followed}}
        return {"engine": engine, "manipulation": m, "subject": subject, "metrics": metrics}

    trials = [
        trial("fuzzy", "XR", 12, 0.9, 1.0),
        trial("fuzzy", "XR", 12, 0.7, 0.5),  # another trial or mode of the same subject
        trial("fuzzy", "XR", 13, 0.2, None),  # no follow value: left out there
        trial("command", "ZT", 13, 0.5, 0.25),
    ]
    assert per_subject(trials, ("moving_recall", "recall")) == {
        "fuzzy": {"XR": {12: pytest.approx(0.8), 13: 0.2}},
        "command": {"ZT": {13: 0.5}},
    }
    assert per_subject(trials, ("follow", "fraction"))["fuzzy"] == {"XR": {12: 0.75}}
    assert _subject_figure(tmp_path / "s.png", trials, ["fuzzy", "command"]) == "s.png"
    assert (tmp_path / "s.png").stat().st_size > 0
