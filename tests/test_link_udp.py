"""Real UDP on 127.0.0.1: the runners, a lossy relay, strangers, idle exit, signals, the CLI.

Every socket binds 127.0.0.1 with port 0; every wait is bounded; threads are joined.
"""

import itertools
import os
import signal
import subprocess
import sys
import time

import pytest

from _helpers import read_jsonl, wait_until
from handyman.core.link.codec import ValueWord
from handyman.core.link.faults import FaultModel
from handyman.core.link.transport import Loopback
from handyman.core.master.session import LinkConfig, MasterSession
from handyman.core.slave import SlaveMachine, SlaveState
from handyman.core.vocabulary import Dof, Mode
from handyman.edges.loops.runner import JsonLog, MasterLoop, run_master, run_slave
from handyman.edges.net.udp import UdpReceiver, UdpSender, format_address, parse_address
from handyman.errors import LinkError, NoListenerError
from link_script import (
    INDEX,
    LOOPBACK,
    RelayThread,
    SlaveProcess,
    SlaveThread,
    full_session,
    scripted,
    three_finger_manipulation,
)

BOUND = LinkConfig().resync_frames
FRAME_DT = 0.001  # scripted frames 1 ms apart: fast, yet paced so no socket buffer overflows
WAIT = 10.0  # longest any test waits for a thread or process


# -- addresses and sockets ---------------------------------------------------------------


@pytest.mark.parametrize(
    "text, address",
    [
        ("udp://127.0.0.1:5000", ("127.0.0.1", 5000)),
        ("127.0.0.1:0", ("127.0.0.1", 0)),
        ("udp://localhost:7", ("127.0.0.1", 7)),
    ],
)
def test_parse_address(text, address):
    assert parse_address(text) == address
    assert parse_address(format_address(address)) == address


@pytest.mark.parametrize(
    "text, match",
    [
        ("tcp://127.0.0.1:5", "expected udp://HOST:PORT"),
        ("udp://127.0.0.1", "no port"),
        ("udp://127.0.0.1:99999", "port must be"),
        ("udp://:5", "no host"),
        ("udp://127.0.0.1:5/x", "expected"),
        ("udp://no-such-host.invalid:5", "unknown host"),
    ],
)
def test_parse_address_errors_name_the_option(text, match):
    with pytest.raises(LinkError, match=match) as exc:
        parse_address(text, what="--slave")
    assert "--slave" in str(exc.value)


def test_peer_may_omit_the_port():
    assert parse_address("127.0.0.1", port_required=False) == ("127.0.0.1", 0)


def test_receiver_refuses_non_loopback_without_permission():
    with pytest.raises(LinkError, match="--allow-remote"):
        UdpReceiver(("0.0.0.0", 0))


def test_one_datagram_round_trip_with_its_source():
    with UdpReceiver(LOOPBACK) as rx, UdpSender(rx.address, bind=LOOPBACK) as tx:
        tx.send(b"\xe0")
        assert rx.receive(WAIT) == (b"\xe0", tx.local_address)
        assert rx.receive(0.01) is None


def test_bind_failure_is_a_link_error():
    with UdpReceiver(LOOPBACK) as rx:
        with pytest.raises(LinkError, match="cannot listen"):
            UdpReceiver(rx.address)
        with pytest.raises(LinkError, match="cannot bind"):
            UdpSender(rx.address, bind=rx.address)


# -- sessions over UDP -------------------------------------------------------------------


def run_session(frames, sender, *, tail=0):
    gloves, recognize = scripted(frames, FRAME_DT)
    loop = MasterLoop(recognize, MasterSession(INDEX), sender)
    summary = run_master(gloves, loop, speed=1.0, rate=1 / FRAME_DT, tail=tail)
    return loop, summary


def test_scripted_session_over_udp_ends_where_the_master_is(tmp_path):
    slave = SlaveThread(tmp_path / "slave.jsonl")
    with UdpSender(slave.address) as tx:
        loop, summary = run_session(three_finger_manipulation().frames, tx)
    slave.finish(loop.sent)
    t = slave.summary.target
    assert summary.status.manipulation is Dof.ZT and summary.task.moved()
    assert (t.state, t.mode, t.manipulation, t.task, t.holding) == (
        SlaveState.MANIPULATION,
        Mode.THREE,
        Dof.ZT,
        summary.task,
        False,
    )
    assert slave.summary.stats.received == loop.sent and slave.summary.stats.invalid == 0
    events = read_jsonl(tmp_path / "slave.jsonl")
    final = events[-1]
    assert final == {
        "event": "final",
        "state": "manipulation",
        "mode": "3",
        "manipulation": "ZT",
        "task": summary.task.as_dict(),
        "stats": {"received": loop.sent, "invalid": 0, "unknown_peer": 0},
    }
    states = [(e["state"], e["manipulation"]) for e in events if e["event"] == "state"]
    assert states == [
        ("standby", None),
        ("grasp", None),
        ("manipulation", "XR"),
        ("manipulation", "XT"),
        ("manipulation", "YT"),
        ("manipulation", "ZR"),
        ("manipulation", "XR"),
        ("manipulation", "ZT"),
    ]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_lossy_relay_over_udp(seed):
    slave = SlaveThread()
    script = three_finger_manipulation().frames
    # 20 % loss, 10 % duplicates, 10 % reordering; the tail runs clean.
    model = FaultModel(loss=0.2, duplicate=0.1, reorder=0.1, stop=len(script), seed=seed)
    relay = RelayThread(slave.address, model)
    sent_values = {d: {0.0} for d in Dof}
    master_moved = set()
    with UdpSender(relay.address) as tx:
        gloves, recognize = scripted(script, FRAME_DT)
        loop = MasterLoop(recognize, MasterSession(INDEX), tx)
        original = loop.send

        def watch(out):
            master_moved.update(out.task.moved())
            if isinstance(out.word, ValueWord):
                sent_values[out.word.dof].add(out.word.value)
            return original(out)

        loop.send = watch
        summary = run_master(gloves, loop, speed=1.0, rate=1 / FRAME_DT, tail=BOUND)
    relay.close(loop.sent)
    slave.finish(relay.passed)
    assert relay.relay.stats.lost > 0.1 * len(script)
    assert relay.relay.stats.seen == loop.sent
    t = slave.summary.target
    assert (t.state, t.mode, t.manipulation, t.task, t.holding) == (
        SlaveState.MANIPULATION,
        Mode.THREE,
        summary.status.manipulation,
        summary.task,
        False,
    )
    for target in slave.robot.targets:  # no unintended DoF ever moved, no value invented
        for dof in Dof:
            v = target.task[dof]
            assert v == 0.0 or dof in master_moved, (dof, v)
            assert v in sent_values[dof], (dof, v)


def test_strangers_and_junk_are_counted_and_change_nothing():
    slave = SlaveThread()
    with UdpSender(slave.address) as tx, UdpSender(slave.address, bind=LOOPBACK) as stranger:
        stranger.send(b"\x10")  # a value word: cannot pair the stranger
        # ... counted before the master's first datagram can pair the master
        assert wait_until(lambda: slave.machine.stats.unknown_peer == 1, WAIT)
        loop, summary = run_session(full_session().frames[:200], tx)
        for data in (b"\xe0", b"\xe3\xe3", b"", bytes(range(256))):
            stranger.send(data)
        tx.send(b"")  # from the master: received but invalid
        tx.send(b"\xff")
        sent = loop.sent + 2
    slave.finish(sent)
    s = slave.summary.stats
    assert (s.received, s.invalid, s.unknown_peer) == (sent, 2, 5)
    assert summary.status.state.value == "grasp2"
    assert (slave.summary.target.state, slave.summary.target.mode) == (SlaveState.GRASP, Mode.TWO)


def test_idle_exit_and_in_process_loopback(tmp_path):
    link = Loopback()
    machine = SlaveMachine(start=time.monotonic())  # watchdog 0.1 s < idle_exit 0.2 s
    log = tmp_path / "s.jsonl"
    # ends in grasp3
    gloves, recognize = scripted(three_finger_manipulation().frames[:30], FRAME_DT)
    loop = MasterLoop(recognize, MasterSession(INDEX), link)
    run_master(gloves, loop, speed=0)
    started = time.monotonic()
    j = JsonLog(str(log))
    summary = run_slave(link, machine, log=j, idle_exit=0.2)
    j.close()
    assert summary.reason == "idle"
    assert time.monotonic() - started < WAIT
    assert summary.stats.received == 30 and summary.target.state is SlaveState.GRASP
    assert summary.target.link_lost and summary.target.holding  # idle 0.2 s > watchdog 0.1 s
    lines = read_jsonl(log)
    assert lines[-1]["event"] == "final" and lines[-1]["state"] == "grasp"


def test_a_robots_figures_reach_the_stats_and_final_lines(tmp_path):
    # The loop knows no robot's figures: whatever ``figures`` gives is added, read anew
    # for every stats event and for the final line.
    link = Loopback()
    calls = []

    def figures():
        calls.append(None)
        return {"tick": {"count": len(calls)}}

    log = tmp_path / "s.jsonl"
    j = JsonLog(str(log))
    run_slave(link, SlaveMachine(start=time.monotonic()), log=j, idle_exit=0.35,
              stats_period=0.1, figures=figures)  # fmt: skip
    j.close()
    lines = read_jsonl(log)
    stats = [e for e in lines if e["event"] == "stats"]
    assert stats and [e["tick"]["count"] for e in stats] == list(range(1, len(stats) + 1))
    assert lines[-1]["stats"] == {
        "received": 0, "invalid": 0, "unknown_peer": 0, "tick": {"count": len(stats) + 1},
    }  # fmt: skip


# -- the CLI verbs as processes ----------------------------------------------------------


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_slave_process_stops_cleanly_on_signals(tmp_path, sig):
    with SlaveProcess(tmp_path / "slave.jsonl") as slave:
        with UdpSender(slave.address) as tx:
            for _ in range(3):
                tx.send(b"\xe4")  # grasp3
        assert wait_until(
            lambda: '"grasp"' in (slave.log.read_text() if slave.log.exists() else ""), WAIT
        )
        slave.proc.send_signal(sig)
        assert slave.wait() == 0
        final = slave.events()[-1]
    assert (final["event"], final["state"], final["mode"]) == ("final", "grasp", "3")
    assert final["stats"] == {"received": 3, "invalid": 0, "unknown_peer": 0}
    assert "stopped" in slave.stderr


def test_slave_process_idle_exit(tmp_path):
    with SlaveProcess(tmp_path / "slave.jsonl", "--idle-exit", "0.3") as slave:
        assert slave.wait() == 0
        assert "idle" in slave.stderr
        assert slave.events()[-1]["event"] == "final"


def test_the_sender_learns_that_nothing_listens_and_recovers_when_a_slave_does():
    with UdpReceiver(LOOPBACK) as probe:
        port = probe.address[1]  # a port that was free a moment ago, now closed
    with UdpSender(("127.0.0.1", port)) as tx:
        outcomes = []
        for _ in range(6):
            try:
                tx.send(b"\x00")
                outcomes.append("sent")
            except NoListenerError as exc:
                assert f"nothing is listening at udp://127.0.0.1:{port}" in str(exc)
                outcomes.append("refused")
        assert "refused" in outcomes  # loopback answers port unreachable
        with UdpReceiver(("127.0.0.1", port)) as rx:
            got = None
            for _ in range(3):  # at most one refusal still queued from before
                try:
                    tx.send(b"\x01")
                except NoListenerError:
                    continue
                got = rx.receive(WAIT)
                break
        assert got is not None and got[0] == b"\x01"


def test_slave_refuses_remote_listen_without_flag():
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "handyman",
            "slave",
            "--listen",
            "udp://0.0.0.0:0",
            "--idle-exit",
            "0.1",
        ],
        capture_output=True,
        text=True,
        timeout=WAIT * 3,
    )
    assert out.returncode == 2  # an argument mistake (it was 1 before the CLI convention)
    assert "not a loopback address" in out.stderr and "Traceback" not in out.stderr


def test_master_and_slave_processes_end_to_end(tmp_path):
    with SlaveProcess(tmp_path / "slave.jsonl", "--idle-exit", "30") as slave:
        out = subprocess.run(
            [
                sys.executable,
                "-m",
                "handyman",
                "master",
                "--glove",
                "sim://XT?mode=3",
                "--slave",
                format_address(slave.address),
                "--speed",
                "8",
                "--tail",
                "20",
                "--log",
                str(tmp_path / "master.jsonl"),
            ],
            capture_output=True,
            text=True,
            timeout=WAIT * 6,
        )
        assert out.returncode == 0, out.stderr
        master = read_jsonl(tmp_path / "master.jsonl")
        sent = master[-1]["stats"]["sent"]
        assert wait_until(  # a stats line comes every second
            lambda: any(e["event"] == "stats" and e["received"] == sent for e in slave.events()),
            WAIT,
        )
        os.kill(slave.proc.pid, signal.SIGTERM)
        assert slave.wait() == 0
        events = slave.events()
    final = events[-1]
    assert final["stats"] == {"received": sent, "invalid": 0, "unknown_peer": 0}
    expected_state = {
        "standby": "standby",
        "formation3": "release",
        "grasp3": "grasp",
        "manipulation3": "manipulation",
    }[master[-1]["state"]]
    assert final["state"] == expected_state
    assert final["task"] == master[-1]["task"]
    slave_path = [e["state"] for e in events if e["event"] == "state"]
    assert "manipulation" in slave_path and "grasp" in slave_path
    assert any(e["event"] == "state" and e["manipulation"] == "XT" for e in master)


def test_slave_process_drives_the_simulated_hand(tmp_path):
    pytest.importorskip("mujoco", reason="--robot sim needs the sim extra (mujoco)")
    shots = tmp_path / "shots"
    with SlaveProcess(
        tmp_path / "slave.jsonl", "--robot", "sim", "--snapshots", str(shots)
    ) as slave:
        with UdpSender(slave.address) as tx:
            # A master's frames at its 90 Hz (the pacing is the scenario, not a wait):
            # grasp3 for a third of a second, then standby.
            for _ in range(30):
                tx.send(b"\xe4")
                time.sleep(1 / 90)
            for _ in range(10):
                tx.send(b"\xe0")
                time.sleep(1 / 90)
        assert wait_until(
            lambda: '"standby", "mode": null' in slave.log.read_text().split("grasp", 1)[-1],
            WAIT,
        )
        slave.proc.send_signal(signal.SIGTERM)
        assert slave.wait() == 0
        states = [e["state"] for e in slave.events() if e["event"] == "state"]
    assert states == ["standby", "grasp", "release", "standby"]
    pngs = sorted(shots.glob("*.png"))  # one per finished task state, and the last one
    assert len(pngs) >= 3 and len(pngs) == len(list(shots.iterdir()))


def test_the_simulated_hands_tick_times_are_reported(tmp_path):
    # A real slave with the simulated hand: its stats events, its final line and its
    # status lines carry the hand's tick times; a pose record every tick counts the ticks.
    pytest.importorskip("mujoco", reason="--robot sim needs the sim extra (mujoco)")
    poses = tmp_path / "pose.jsonl"
    with SlaveProcess(
        tmp_path / "slave.jsonl", "--robot", "sim", "--pose-log", str(poses), "--pose-rate",
        "tick", "--status-every", "0.3",
    ) as slave:  # fmt: skip
        with UdpSender(slave.address) as tx:
            for byte in [b"\xe4"] * 30 + [b"\xe0"] * 10:  # grasp3, then standby, at 90 Hz
                tx.send(byte)
                time.sleep(1 / 90)
        assert wait_until(
            lambda: any(e["event"] == "stats" and "tick" in e for e in slave.events()), WAIT
        )
        slave.proc.send_signal(signal.SIGTERM)
        assert slave.wait() == 0
        events = slave.events()
    final = events[-1]["stats"]
    assert set(final) == {"received", "invalid", "unknown_peer", "tick"}
    tick = final["tick"]
    records = read_jsonl(poses)[1:]  # after the header: one record per tick
    assert tick["count"] == len(records) > 0
    assert 0 < tick["p50_us"] <= tick["p99_us"] <= tick["max_us"]
    assert tick["max_us"] < 10e6  # a tick, not the run
    periodic = [e["tick"] for e in events if e["event"] == "stats"]
    assert all(a["count"] <= b["count"] for a, b in itertools.pairwise(periodic))
    assert periodic[-1]["count"] <= tick["count"]
    lines = [x for x in slave.stderr.splitlines() if x.startswith("handyman: slave: state ")]
    assert lines and all("; tick " in x for x in lines), slave.stderr
    assert any("; tick p99 " in x and " ms, max " in x for x in lines), slave.stderr


def test_snapshots_need_the_simulated_hand():
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "handyman",
            "slave",
            "--listen",
            "udp://127.0.0.1:0",
            "--snapshots",
            "x",
        ],
        capture_output=True,
        text=True,
        timeout=WAIT * 3,
    )
    assert out.returncode == 2  # an argument mistake (it was 1 before the CLI convention)
    assert "--snapshots needs --robot sim" in out.stderr
