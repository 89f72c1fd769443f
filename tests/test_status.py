"""The periodic status of ``handyman master`` and ``handyman slave``: the lines' content from
a snapshot, when they are shown, and two processes on loopback that print them."""

from __future__ import annotations

import io
import os
import queue
import signal
import subprocess
import sys
import threading
from dataclasses import replace
from types import SimpleNamespace

import pytest

from _helpers import WAIT, wait_until
from handyman.core.histogram import DurationSummary
from handyman.core.vocabulary import Dof, TaskPosition
from handyman.edges.loops.status import (
    MasterSnapshot,
    MasterWatch,
    SlaveSnapshot,
    StatusBoard,
    master_line,
    slave_line,
    task_text,
)
from handyman.edges.net.udp import format_address
from link_script import SlaveProcess


def test_task_text_lists_the_non_zero_dofs_with_their_units():
    assert task_text(TaskPosition.ZERO) == "0"
    task = TaskPosition(XR=-12.0, ZT=3.5, PG=0.0, YT=-0.04)
    assert task_text(task) == "XR -12.0 deg, YT -0.0 mm, ZT +3.5 mm"


def test_the_master_line_from_a_snapshot():
    s = MasterSnapshot(
        t=12.345, state="manipulation3", manipulation=Dof.XR, gesture="XR",
        task=TaskPosition(XR=-18.0), frames=1111, sent=1111, send_errors=0,
    )  # fmt: skip
    assert master_line(s) == (
        "handyman: master: state manipulation3 XR; gesture XR; task XR -18.0 deg; "
        "frames 1111; sent 1111 datagrams; glove t 12.3 s"
    )
    s = MasterSnapshot(
        t=0.5, state="standby", manipulation=None, gesture=None, task=TaskPosition.ZERO,
        frames=45, sent=40, send_errors=5, armed=False,
    )  # fmt: skip
    assert master_line(s) == (
        "handyman: master: state standby (disarmed); gesture none yet; task 0; frames 45; "
        "sent 40 datagrams, 5 failed; glove t 0.5 s"
    )


def test_the_slave_line_from_a_snapshot():
    s = SlaveSnapshot(
        t=30.04, state="manipulation", manipulation=Dof.ZT, task=TaskPosition(ZT=7.0),
        received=2700, invalid=3, unknown_peer=1, rejected=None, last_seen=0.012,
        link_lost=False,
    )  # fmt: skip
    assert slave_line(s) == (
        "handyman: slave: state manipulation ZT; task ZT +7.0 mm; link 2700 datagrams, "
        "3 invalid, 1 unknown peer; last seen 12 ms ago; slave t 30.0 s"
    )
    s = SlaveSnapshot(
        t=4.0, state="standby", manipulation=None, task=TaskPosition.ZERO, received=0,
        invalid=0, unknown_peer=0, rejected=2, last_seen=None, link_lost=True,
    )  # fmt: skip
    assert slave_line(s) == (
        "handyman: slave: state standby; task 0; link 0 datagrams, 0 invalid, 0 unknown peer, "
        "2 rejected; last seen never (link lost: holding); slave t 4.0 s"
    )
    # With a simulated hand: its tick time, before the first tick and after.
    hand = replace(s, rejected=None, tick=DurationSummary(0, None, None, None))
    assert "; last seen never (link lost: holding); tick none yet; slave t 4.0 s" in slave_line(
        hand
    )
    hand = replace(hand, tick=DurationSummary(4000, 402e-6, 0.000834, 0.0031))
    assert slave_line(hand) == (
        "handyman: slave: state standby; task 0; link 0 datagrams, 0 invalid, 0 unknown peer; "
        "last seen never (link lost: holding); tick p99 0.83 ms, max 3.10 ms; slave t 4.0 s"
    )


def test_the_master_shows_a_snapshot_once_per_period_of_its_clock():
    now = [0.0]
    session = SimpleNamespace(
        status=SimpleNamespace(state=SimpleNamespace(value="grasp3"), manipulation=None),
        machine=SimpleNamespace(frames=0),
        armed=True,
    )
    loop = SimpleNamespace(session=session, sent=0, send_errors=0)
    out = io.StringIO()
    watch = MasterWatch(StatusBoard("master", out, live=False), loop, 2.0, clock=lambda: now[0])
    gestures = ["grasp3", None, None]
    for k in range(100):  # 100 frames, 1/16 s of the clock apart: due at 2, 4, 6 s
        now[0] = k / 16
        session.machine.frames = loop.sent = k + 1
        frame = SimpleNamespace(gesture=gestures[min(k, 2)], task=TaskPosition.ZERO)
        watch.observe(k / 90, frame)
    watch.close()
    lines = out.getvalue().splitlines()
    assert [line.split("; frames ")[1].split(";")[0] for line in lines] == ["33", "65", "97"]
    assert all("gesture grasp3" in line for line in lines)  # the last one recognised


def test_a_terminal_gets_a_live_display():
    pytest.importorskip("rich")
    out = io.StringIO()
    board = StatusBoard("slave", out, live=True)
    s = SlaveSnapshot(
        t=1.0, state="grasp", manipulation=None, task=TaskPosition.ZERO, received=90,
        invalid=0, unknown_peer=0, rejected=None, last_seen=0.01, link_lost=False,
    )  # fmt: skip
    board.show(s)
    board.show(s)
    board.close()
    text = out.getvalue()
    assert "handyman slave" in text and "90 datagrams" in text
    assert "\x1b[" in text  # redrawn in place
    assert "handyman: slave:" not in text  # not the plain line


class Lines:
    """A process's stderr, line by line, read on a thread (so waits are bounded)."""

    def __init__(self, stream) -> None:
        self.lines: queue.Queue[str] = queue.Queue()
        self.seen: list[str] = []
        self._thread = threading.Thread(target=self._read, args=(stream,), daemon=True)
        self._thread.start()

    def _read(self, stream) -> None:
        for line in stream:
            self.lines.put(line.rstrip("\n"))

    def join(self) -> None:
        """Wait for the end of the stream (the process has exited)."""
        self._thread.join(WAIT)
        assert not self._thread.is_alive()

    def has(self, predicate) -> bool:
        while not self.lines.empty():
            self.seen.append(self.lines.get())
        return any(predicate(line) for line in self.seen)


def test_master_and_slave_print_periodic_status_on_loopback(tmp_path):
    every = ("--status-every", "0.3")
    with SlaveProcess(tmp_path / "slave.jsonl", "--idle-exit", "60", *every) as slave:
        slave_lines = Lines(slave.proc.stderr)
        master = subprocess.Popen(
            [sys.executable, "-m", "handyman", "master", "--glove", "sim://XT?mode=3",
             "--slave", format_address(slave.address), "--speed", "2", *every],
            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True,
        )  # fmt: skip
        try:
            master_lines = Lines(master.stderr)
            assert wait_until(
                lambda: master_lines.has(lambda s: s.startswith("handyman: master: state ")),
                WAIT * 6,
            ), master_lines.seen
            assert wait_until(
                lambda: slave_lines.has(
                    lambda s: (
                        s.startswith("handyman: slave: state ") and "; link 0 datagrams" not in s
                    )
                ),
                WAIT * 3,
            ), slave_lines.seen
        finally:
            master.kill()
            master.wait(WAIT)
            master_lines.join()
            master.stderr.close()
        os.kill(slave.proc.pid, signal.SIGTERM)
        slave.proc.wait(WAIT)
        slave_lines.join()
    line = next(s for s in master_lines.seen if s.startswith("handyman: master: state "))
    assert "; gesture " in line and "; glove t " in line and "datagrams" in line
