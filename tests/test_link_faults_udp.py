"""Link faults on real sockets: the UDP relay, sealed datagrams, a killed master, a
restarted slave. Everything on 127.0.0.1 with port 0 (or a port just freed), bounded waits.
"""

import os
import signal
import subprocess
import sys
import threading
import time

import pytest

from _helpers import read_jsonl, wait_until
from handyman.core.link.faults import FaultModel, FaultyChannel
from handyman.core.master.session import LinkConfig
from handyman.core.slave import SlaveState
from handyman.core.vocabulary import Dof
from handyman.edges.net.auth import (
    CHECKPOINT_EVERY,
    Opened,
    Opener,
    Rejected,
    Sealer,
    generate_key,
    write_key,
)
from handyman.edges.net.udp import UdpReceiver, UdpSender, format_address, parse_address
from link_script import LOOPBACK, RelayThread, SlaveProcess, SlaveThread

WAIT = 15.0
#: Bounds a wait that includes a master process's start (imports, the recogniser's engines):
#: seconds on a quiet machine, up to half a minute on a loaded 2-core one.
START = 60.0
FRAMES = 2153  # frames of sim://XT?mode=3 (the master's own count, stats.frames)
TAIL = LinkConfig().resync_frames  # the master's default --tail


class Reader:
    """Reads a socket in a thread while the test sends: a one-byte datagram costs the
    kernel's receive buffer about 1 KiB, so the default buffer holds only a few hundred."""

    def __init__(self, rx):
        self.rx, self.got = rx, []
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self.stop.is_set():
            d = self.rx.receive(0.01)
            if d:
                self.got.append(d[0])

    def finish(self, expect):
        """What came, once ``expect`` datagrams did (all the relay sent: so nothing more
        can come) or the wait ran out (the callers compare)."""
        wait_until(lambda: len(self.got) >= expect, WAIT)
        self.stop.set()
        self.thread.join(WAIT)
        return self.got


#: Datagrams in flight at most, before the relay and before the reader: far below what the
#: kernel's default receive buffer holds (a few hundred), so none is dropped for space.
WINDOW = 64


def send_paced(tx, datagrams, relay, reader):
    """Send ``datagrams`` to ``relay`` with at most WINDOW not yet read by the relay, and
    at most WINDOW that the relay forwarded not yet read by ``reader``."""
    for i, data in enumerate(datagrams):
        assert wait_until(
            lambda i=i: (
                relay.relay.stats.seen >= i - WINDOW
                and len(reader.got) >= relay.relay.forwarded - WINDOW
            ),
            WAIT,
            interval=0.001,
        ), "the relay or the reader stopped reading"
        tx.send(data)


def test_relay_does_what_the_in_process_channel_does():
    model = FaultModel(loss=0.3, duplicate=0.2, reorder=0.2, reorder_depth=3, corrupt=0.05, seed=7)
    sent = [bytes([i % 256]) for i in range(1500)]
    ch = FaultyChannel(model)
    for i, data in enumerate(sent):
        ch.push(float(i), data)
    expected = [d.data for d in ch.flush()]
    with UdpReceiver(LOOPBACK) as rx:
        reader = Reader(rx)
        relay = RelayThread(rx.address, model, record=True)
        with UdpSender(relay.relay.address) as tx:
            send_paced(tx, sent, relay, reader)
        relay.close(len(sent))
        got = reader.finish(relay.relay.forwarded)
    assert relay.relay.stats == ch.stats
    assert got == expected  # same losses, flips, copies and order, datagram for datagram


def test_sealed_datagrams_pass_the_relay_and_faults_are_rejected_by_reason():
    key = bytes(range(32))
    sealer, opener = Sealer(key, first_sequence=1000), Opener(key)
    model = FaultModel(loss=0.2, duplicate=0.2, reorder=0.2, reorder_depth=3, corrupt=0.1, seed=3)
    sent = [sealer.seal(i % 256) for i in range(1500)]
    with UdpReceiver(LOOPBACK) as rx:
        reader = Reader(rx)
        relay = RelayThread(rx.address, model, record=True)
        with UdpSender(relay.relay.address) as tx:
            send_paced(tx, sent, relay, reader)
        relay.close(len(sent))
        log = relay.relay.log
        got = reader.finish(relay.relay.forwarded)
    assert len(got) == len(log) and all(len(d) == 17 for d in got)
    verdicts = [opener.open(d) for d in got]
    opened = [v for v in verdicts if isinstance(v, Opened)]
    # Every flipped datagram is forged; every intact one opens exactly once; a second
    # copy of an intact one is a replay (the relay passes datagrams as opaque bytes).
    s = relay.relay.stats
    intact = {d.index for d in log if not d.corrupted}
    assert sum(v is Rejected.FORGED for v in verdicts) == sum(d.corrupted for d in log)
    assert len(opened) == len(intact) == len({o.sequence for o in opened})
    assert {o.sequence - 1000 for o in opened} == intact
    assert all(o.byte == (o.sequence - 1000) % 256 for o in opened)
    replays = sum(v is Rejected.REPLAYED for v in verdicts)
    assert replays == sum(d.duplicate and not d.corrupted for d in log)
    assert s.corrupted > 0 and replays > 0 and s.reordered > 0


def master_process(slave, *extra):
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "handyman",
            "master",
            "--glove",
            "sim://XT?mode=3",
            "--slave",
            format_address(slave),
            *extra,
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


@pytest.mark.slow
def test_master_killed_mid_manipulation_the_slave_holds_and_never_moves():
    slave = SlaveThread(watchdog=0.1)
    machine, robot = slave.machine, slave.robot
    master = master_process(slave.address, "--speed", "4")

    def xt_at(values):
        assert master.poll() is None, "the master ended before the kill"
        return machine.target.manipulation is Dof.XT and machine.target.task.XT not in values

    try:
        # The master process's start-up is inside this wait: a liveness limit, not a timing.
        assert wait_until(lambda: xt_at({0.0}), WAIT * 6, interval=0.002)
        moved_to = machine.target.task.XT
        assert wait_until(lambda: xt_at({0.0, moved_to}), WAIT, interval=0.002)  # XT moves
        master.send_signal(signal.SIGKILL)
        killed = time.monotonic()
        master.wait(WAIT)
        # The watchdog fires: the slave holds, the link lost; then 50 more of its polls
        # (10 ms each) in which nothing may move.
        assert wait_until(
            lambda: any(t > killed and x.holding and x.link_lost for t, x in robot.timed), WAIT
        )
        polls = len(robot.timed)
        assert wait_until(lambda: len(robot.timed) >= polls + 50, WAIT)
    finally:
        if master.poll() is None:
            master.kill()
            master.wait(WAIT)
        slave.close()
    after = [(t, x) for t, x in robot.timed if t > killed + 0.02]  # last datagrams landed
    assert after and after[-1][1].holding and after[-1][1].link_lost
    assert {x.task for _, x in after} == {after[0][1].task}  # never moved after the kill
    assert after[0][1].state is SlaveState.MANIPULATION and after[0][1].task.XT != 0
    held = next(t for t, x in robot.timed if t > killed and x.holding)
    assert held - killed < 0.1 + 0.1  # the watchdog, plus one poll and a busy machine
    for x in robot.targets:  # only XT ever moved
        assert x.task.moved() in ((), (Dof.XT,))


@pytest.mark.slow
@pytest.mark.parametrize("auth", [False, True], ids=["plain", "auth-state"])
def test_slave_restarted_mid_session_resyncs(tmp_path, auth):
    """Plain mode, and authenticated mode with ``--auth-state``: the restarted slave
    rejoins the master that kept running (without the state file it could not)."""
    key_args: tuple[str, ...] = ()
    slave_args: tuple[str, ...] = ()
    if auth:
        write_key(str(tmp_path / "key"), generate_key())
        key_args = ("--auth", str(tmp_path / "key"))
        slave_args = (*key_args, "--auth-state", str(tmp_path / "replay"))
    first = SlaveProcess(tmp_path / "s1.jsonl", *slave_args)
    second = None
    # At twice the glove's rate the manipulation lasts a few seconds of wall time, so the
    # restarted slave's start-up (its imports: seconds on a loaded 2-core machine) ends
    # within it; at 8 times it did not always.
    master = master_process(
        first.address, "--speed", "2", "--tail", str(TAIL), "--log", str(tmp_path / "m.jsonl"),
        *key_args,
    )  # fmt: skip

    def manipulating():
        assert master.poll() is None, "the master ended before the slave's restart"
        return any(e.get("state") == "manipulation" for e in first.events())

    try:
        assert wait_until(manipulating, START, interval=0.01)
        if auth:  # a checkpoint the restarted slave can rejoin from (saved before accepting)
            assert (tmp_path / "replay").exists()
        os.kill(first.proc.pid, signal.SIGKILL)
        first.reap()
        second = SlaveProcess(
            tmp_path / "s2.jsonl",
            "--idle-exit",
            "1",
            *slave_args,
            listen=format_address(first.address),
        )
        assert master.wait(WAIT * 2) == 0
        assert second.proc.wait(WAIT) == 0
        events = second.events()
    finally:
        for p in (first, second):
            if p is not None:
                p.reap()
        if master.poll() is None:
            master.kill()
            master.wait(WAIT)
    m_final = read_jsonl(tmp_path / "m.jsonl")[-1]
    final = events[-1]
    assert final["event"] == "final" and final["stats"]["invalid"] == 0
    assert (final["state"], final["task"]) == (
        {"formation3": "release", "standby": "standby"}.get(m_final["state"], m_final["state"]),
        m_final["task"],
    )
    states = [e for e in events if e["event"] == "state"]
    assert states[0]["state"] == "standby"
    resumed = next(e for e in states if e["state"] == "manipulation")
    assert resumed["manipulation"] == "XT"
    for e in states:  # only XT ever moved
        assert all(v == 0.0 for k, v in e["task"].items() if k != "XT")
    if auth:
        counts = final["stats"]["auth"]
        assert counts["accepted"] > 0 and counts["forged"] == counts["malformed"] == 0
        # Datagrams the first run may have accepted are refused: at most one checkpoint.
        assert counts["stale"] <= CHECKPOINT_EVERY


@pytest.mark.slow
def test_relay_verb_between_master_and_slave_processes(tmp_path):
    slave = SlaveProcess(tmp_path / "s.jsonl", "--idle-exit", "2")
    command = [sys.executable, "-m", "handyman", "link", "relay", "--listen", "udp://127.0.0.1:0"]
    command += ["--to", format_address(slave.address), "--loss", "0.3", "--duplicate", "0.1"]
    command += ["--reorder", "0.1", "--stop", str(FRAMES), "--seed", "4"]
    relay = subprocess.Popen(command, stderr=subprocess.PIPE, text=True)
    master = None
    try:
        line = relay.stderr.readline()
        assert line.startswith("handyman: relay: listening on udp://127.0.0.1:"), line
        address = parse_address(line.split()[4].rstrip(","))
        # The scenario's frames through the faults, then the tail (the resync bound) runs clean.
        master = master_process(address, "--speed", "8", "--log", str(tmp_path / "m.jsonl"))
        assert master.wait(WAIT * 6) == 0  # a liveness limit: 42 s seen on a loaded machine
        # The slave idles out 2 s after the last datagram reached it: the relay has passed
        # on everything by then, so stopping it now loses nothing in flight.
        assert slave.proc.wait(WAIT) == 0
        relay.send_signal(signal.SIGTERM)
        assert relay.wait(WAIT) == 0
        report = relay.stderr.read()
    finally:
        for p in (master, relay):
            if p is not None and p.poll() is None:
                p.kill()
                p.wait(WAIT)
        relay.stderr.close()
        slave.reap()
    m_final = read_jsonl(tmp_path / "m.jsonl")[-1]
    final = slave.events()[-1]
    assert m_final["stats"]["frames"] == FRAMES
    assert m_final["stats"]["sent"] == FRAMES + TAIL
    assert f"{FRAMES + TAIL} datagrams in" in report and "lost 0," not in report
    assert final["task"] == m_final["task"]
    assert final["state"] == {"formation3": "release"}.get(m_final["state"], m_final["state"])
