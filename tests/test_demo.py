"""``handyman demo`` end to end: a real slave process, the real master path over UDP on
127.0.0.1, a short scenario, the report folder checked against both logs."""

import importlib.util
import itertools
import json
import subprocess
import sys

import pytest

pytest.importorskip("matplotlib", reason="reports need matplotlib (extra 'plots')")

from _helpers import short_scenario
from handyman.apps.demo import expected_slave, read_log, slave_state_name, snapshot_label
from handyman.core.master.session import LinkConfig
from test_report import check_report

# A short session: formation, grasp, two manipulation types, release.
SCENARIO = short_scenario("short demo for the tests", [("XT", 3), ("ZR", 2)], release=True)
SPEED = "4"
RESYNC_S = LinkConfig().resync_frames / 90.0  # glove seconds within which the slave catches up
HANG_GUARD = 180  # s: the run takes about 15 s; this only stops a hung slave


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("demo")
    scenario = tmp / "short.toml"
    scenario.write_text(SCENARIO)
    out = tmp / "report"
    robot = "sim" if importlib.util.find_spec("mujoco") else "none"
    proc = subprocess.run(
        [sys.executable, "-m", "handyman", "demo", "--out", str(out), "--scenario", str(scenario),
         "--speed", SPEED, "--robot", robot, "--seed", "3"],
        capture_output=True, text=True, timeout=HANG_GUARD,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    return out, proc, robot


def test_prints_progress_and_the_report_path(demo):
    out, proc, _ = demo
    assert proc.stdout.strip().splitlines()[-1] == str(out / "index.html")
    lines = proc.stderr.splitlines()
    assert all(line.startswith("handyman: demo: [") for line in lines), lines
    assert any("slave listening on udp://127.0.0.1:" in line for line in lines)
    assert any("master: glove t =" in line for line in lines)


def test_report_folder_is_consistent(demo):
    out, _, robot = demo
    results = check_report(out)
    for name in ("timeline.png", "engines.png", "results.json", "master.jsonl", "slave.jsonl"):
        assert (out / name).is_file(), name
    assert results["config"]["robot"] == robot and results["config"]["speed"] == 4.0
    assert results["provenance"]["command"].startswith("handyman demo --out ")
    if robot == "sim":
        snaps = results["snapshots"]
        assert len(snaps) >= 4 and all((out / s["file"]).is_file() for s in snaps)
        assert snaps[-1]["label"] == "final standby"
        anim = results["animation"]
        # one picture per 0.1 s of glove time, first frame to last, all in the MP4
        expected = round(results["glove"]["seconds"] * anim["fps"])
        assert abs(anim["frames"] - expected) <= 1, (anim["frames"], expected)
        assert (out / anim["file"]).stat().st_size == anim["bytes"] > 0
        assert (out / anim["strip"]["file"]).is_file() and anim["strip"]["captions"]
        assert not (out / "animation-input.npz").exists()
    assert set(results["manipulations"]) == {"XT", "ZR"}
    assert results["consistency"]["offline_matches_live"] is True


def test_slave_ends_where_the_master_last_was(demo):
    out, _, _ = demo
    master = read_log(out / "master.jsonl")
    slave = read_log(out / "slave.jsonl")
    m, s = master[-1], slave[-1]
    assert m["event"] == s["event"] == "final"
    assert slave_state_name(s["state"], s["mode"]) in expected_slave(m["state"])
    assert s["manipulation"] == m["manipulation"]
    assert s["task"] == m["task"]
    assert s["stats"]["invalid"] == 0 and s["stats"]["unknown_peer"] == 0
    # the slave followed every grasp and manipulation the master held for longer than the
    # link's resync bound (shorter ones may be lost with datagrams on a busy machine)
    changes = [e for e in master if e["event"] == "state"]
    seen = {(slave_state_name(e["state"], e["mode"]), e["manipulation"])
            for e in slave if e["event"] == "state"}  # fmt: skip
    held = [
        (a["state"], a["manipulation"])
        for a, b in itertools.pairwise(changes)
        if b["t"] - a["t"] >= RESYNC_S and not a["state"].startswith("formation")
    ]
    assert held
    for state in held:
        assert state in seen, state
    results = json.loads((out / "results.json").read_text())
    assert results["consistency"]["state_in_step"] and results["consistency"]["task_matches"]
    assert results["link"]["sent"] == m["stats"]["sent"]


def test_object_motion_from_the_slaves_pose_log(demo):
    out, _, robot = demo
    results = json.loads((out / "results.json").read_text())
    if robot != "sim":
        assert results["object_motion"] is None
        return
    pose = read_log(out / "pose.jsonl")
    assert pose[0]["event"] == "pose_log" and pose[0]["rate"] == 250.0
    assert {e["event"] for e in pose[1:]} == {"pose"}
    motion = results["object_motion"]
    assert motion["records"] == len(pose) - 1
    assert set(motion["unintended"]) <= {"XT", "ZR"} and set(motion["tracking"]) <= {"XT", "ZR"}
    lat = motion["latency"]
    assert lat["strokes"] and {s["dof"] for s in lat["strokes"]} <= {"XT", "ZR"}
    assert lat["by_type"]["all"]["strokes"] == len(lat["strokes"])
    assert (out / "object_pose.png").is_file()
    assert (out / "latency.png").is_file() == bool(lat["by_type"]["all"]["moved"])


def test_helpers():
    assert slave_state_name("grasp", "3") == "grasp3"
    assert slave_state_name("manipulation", "pistol") == "manipulation_pistol"
    assert slave_state_name("release", "3") == "release"
    assert expected_slave("formation3") == {"standby", "release"}
    assert snapshot_label("03-012.345s-manipulation-3-xt.png") == (
        12.345,
        "end of manipulation 3 XT",
    )
    assert snapshot_label("07-001.000s-standby.png", final=True) == (1.0, "final standby")
    assert snapshot_label("odd.png") == (None, "odd.png")


def test_missed_frames_section(demo):
    out, _, _ = demo
    results = json.loads((out / "results.json").read_text())
    missed = results["missed"]
    assert missed["engine"] == "fuzzy" and 0 <= missed["missed"] <= missed["counted"]
    assert sum(missed["by_gesture"].values()) == missed["missed"]
    assert len(missed["shown"]) == min(missed["spans"], 12)
    for span in missed["shown"]:
        assert span["advice"]["target"] == span["expected"] and not span["advice"]["achieved"]
    html = (out / "index.html").read_text()
    assert 'id="missed"' in html and 'data-key="missed.counted"' in html


def test_demo_with_a_user_library_a_misfitted_glove_and_the_authenticated_link(tmp_path):
    """The calibrate → demo path a user takes, over the authenticated link."""
    scenario = tmp_path / "short.toml"
    scenario.write_text(SCENARIO)
    user = tmp_path / "me.toml"
    calibrate = [
        sys.executable,
        "-m",
        "handyman",
        "calibrate",
        "--glove",
        "sim://calibration?subject=4&fit=2",
        "--out",
        str(user),
        "--yes",
        "--speed",
        "0",
    ]
    proc = subprocess.run(calibrate, capture_output=True, text=True, timeout=HANG_GUARD)
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "report"
    proc = subprocess.run(
        [sys.executable, "-m", "handyman", "demo", "--out", str(out), "--scenario", str(scenario),
         "--speed", SPEED, "--robot", "none", "--seed", "3", "--subject", "4", "--fit", "2",
         "--library", str(user), "--auth"],
        capture_output=True, text=True, timeout=HANG_GUARD,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    results = json.loads((out / "results.json").read_text())
    assert results["config"]["library"] == str(user) and results["config"]["auth"] is True
    assert "fit=2" in results["config"]["url"]
    c = results["consistency"]
    assert c["state_in_step"] and c["task_matches"] and c["offline_matches_live"]
    auth = results["link"]["auth"]
    assert auth["accepted"] == results["link"]["sent"] == results["link"]["received"]
    assert auth["forged"] == auth["replayed"] == auth["stale"] == auth["malformed"] == 0
    assert results["link"]["bandwidth"]["payload_bytes"] == 17
    page = (out / "index.html").read_text()
    assert "authenticated mode" in page and str(user) in page
    assert not list(out.glob("*.key")) and "link.key" not in page  # the key left no trace


@pytest.mark.skipif(not importlib.util.find_spec("mujoco"), reason="needs MuJoCo (extra 'sim')")
def test_demo_on_the_four_finger_hand(tmp_path):
    """The same session on allegro16: the slave's pose log, the object's motion and the
    report all follow the hand's four fingers. At the demo's default speed 2: at 4 times
    real time the short scenario's grasp ends before allegro16 has closed on the rod."""
    scenario = tmp_path / "short.toml"
    scenario.write_text(SCENARIO)
    out = tmp_path / "report"
    proc = subprocess.run(
        [sys.executable, "-m", "handyman", "demo", "--out", str(out), "--scenario", str(scenario),
         "--speed", "2", "--robot", "sim", "--seed", "3", "--hand", "allegro16"],
        capture_output=True, text=True, timeout=HANG_GUARD,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    results = check_report(out)
    assert results["config"]["hand"] == "allegro16"
    assert results["consistency"]["state_in_step"]
    with (out / "pose.jsonl").open() as f:
        header = json.loads(f.readline())
    assert header["fingers"] == ["thumb", "index", "middle", "ring"]
    motion = results["object_motion"]
    assert motion["hand"] == "allegro16" and motion["fingers"] == header["fingers"]
    assert motion["records"] > 0 and {"XT", "ZR"} <= set(motion["unintended"])
    assert (
        "hand allegro16 (4 fingers: thumb, index, middle, ring)" in (out / "index.html").read_text()
    )


@pytest.mark.skipif(
    not (importlib.util.find_spec("mujoco") and importlib.util.find_spec("mcap")),
    reason="needs MuJoCo and mcap (extras 'sim' and 'session')",
)
def test_demo_record_makes_one_session_file_that_checks(tmp_path):
    """``demo --record``: both sides merged into one file that ``session check`` passes, and
    the report shows its per-stage latency (``session info``'s).

    Recorded in real time, as a session is: at speed 4 the master must take 360 frames a
    second beside the slave and two recorders, which a busy 2-core machine does not always
    give it, and the check then rightly says the rate was not kept."""
    scenario = tmp_path / "short.toml"
    scenario.write_text(SCENARIO)
    out, record = tmp_path / "report", tmp_path / "demo.mcap"
    proc = subprocess.run(
        [sys.executable, "-m", "handyman", "demo", "--out", str(out), "--scenario", str(scenario),
         "--speed", "1", "--robot", "sim", "--seed", "3", "--record", str(record)],
        capture_output=True, text=True, timeout=HANG_GUARD,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert record.is_file() and not list(tmp_path.glob("demo.mcap.*"))  # side files merged
    check = subprocess.run(
        [sys.executable, "-m", "handyman", "session", "check", str(record)],
        capture_output=True, text=True, timeout=HANG_GUARD,
    )  # fmt: skip
    assert check.returncode == 0, check.stdout + check.stderr
    results = check_report(out)
    session = results["session"]
    assert session["file"] == str(record)
    latency = session["latency"]
    for stage in ("glove_read_to_recognised", "sent_to_received", "received_to_commanded",
                  "commanded_to_moved"):  # fmt: skip
        assert latency[stage]["n"] > 0 and latency[stage]["p50_ms"] >= 0, stage
    assert latency["sent_to_received"]["p50_ms"] < 1000  # ms on one machine, not seconds
    assert 'id="session"' in (out / "index.html").read_text()
