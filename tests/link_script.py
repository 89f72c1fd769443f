"""Shared by the link tests: scripted operator sessions, a seeded lossy relay (in
process), the fault-injecting UDP relay in a thread, a robot that records its targets,
``run_slave`` in a thread and ``handyman slave`` as a process.

A script is a list of ``(gesture, raw)`` frames: the gesture the recognizer would report
and the raw glove counts behind it, with the measured joint moving during manipulations.
"""

from __future__ import annotations

import random
import subprocess
import sys
import threading
import time
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from _helpers import read_jsonl, wait_until
from handyman.core.frame import GloveFrame
from handyman.core.link.faults import FaultModel
from handyman.core.master.session import sensor_index_from_library
from handyman.core.slave import SlaveConfig, SlaveMachine, TaskTarget
from handyman.core.vocabulary import Dof
from handyman.edges.library import load_library
from handyman.edges.loops.runner import JsonLog, run_slave
from handyman.edges.net.relay import UdpRelay
from handyman.edges.net.udp import UdpReceiver, parse_address

#: Per DoF, the frame position of the joint the shipped library measures it on.
INDEX = sensor_index_from_library(load_library())
NEUTRAL = 120
LOOPBACK = ("127.0.0.1", 0)
WAIT = 15.0  # s: bounds every wait here; the tests' datagrams arrive in milliseconds
# Threads in these tests may be starved for a while on a busy machine; a watchdog that
# fired then would test the machine, not the link (test_slave.py tests the watchdog).
CALM = 5.0

Frame = tuple[str | None, np.ndarray]


class Script:
    """Builds a session frame by frame; the glove posture persists between calls."""

    def __init__(self) -> None:
        self.raw = np.full(22, NEUTRAL, dtype=np.uint8)
        self.frames: list[Frame] = []

    def hold(self, gesture: str | None, n: int) -> Script:
        self.frames += [(gesture, self.raw.copy()) for _ in range(n)]
        return self

    def ramp(self, dof: Dof, delta: int, n: int, gaps: Iterable[int] = ()) -> Script:
        """``n`` frames of the DoF's gesture moving its joint by ``delta`` counts."""
        joint = INDEX[dof]
        start = int(self.raw[joint])
        skip = set(gaps)
        for i in range(n):
            self.raw[joint] = start + round(delta * (i + 1) / n)
            self.frames.append((None if i in skip else dof.value, self.raw.copy()))
        return self


def scripted(frames: list[Frame], dt: float = 0.001):
    """Glove frames ``dt`` apart and a recognizer that reports the script's gesture for
    each: the (gloves, recognize) a :class:`MasterLoop` and ``run_master`` take."""
    gloves = [GloveFrame(i * dt, raw) for i, (_, raw) in enumerate(frames)]
    gestures = {f.t: g for f, (g, _) in zip(gloves, frames, strict=True)}
    return gloves, lambda frame, status: gestures[frame.t]


def three_finger_manipulation() -> Script:
    """Standby → 3-finger formation → grasp → XR, XT, YT, ZR, XR again, ZT; ends manipulating."""
    return (
        Script()
        .hold("standby", 10)
        .hold("formation3", 10)
        .hold("grasp3", 10)
        .ramp(Dof.XR, 20, 30, gaps=(5, 6, 17))
        .hold("grasp3", 5)  # a pause: the grasp posture keeps the type
        .ramp(Dof.XT, -20, 25)
        .ramp(Dof.YT, 16, 20, gaps=(3,))
        .ramp(Dof.ZR, -12, 20)
        .ramp(Dof.XR, 6, 10)
        .ramp(Dof.ZT, 14, 20)
        .hold(None, 5)
    )


def full_session() -> Script:
    """A session through every mode, back to standby at the end."""
    return (
        three_finger_manipulation()
        .hold("formation3", 15)  # release
        .hold("formation2", 10)
        .hold("grasp2", 10)
        .ramp(Dof.YR, 10, 20)
        .hold("ZR", 3)  # not admissible in two-finger mode
        .ramp(Dof.ZT, -8, 15)
        .hold("formation2", 10)
        .hold("standby", 10)
        .hold("grasp_pistol", 10)
        .ramp(Dof.PG, 14, 20)
        .ramp(Dof.PG, -20, 10)
        .hold("standby", 10)
        .hold("grasp5", 10)
        .ramp(Dof.YR, -9, 15)
        .hold("standby", 15)
    )


@dataclass
class LossyRelay:
    """Loses, duplicates and reorders datagrams with a seeded generator.

    Each datagram is lost with probability ``loss``; a kept one is doubled with ``dup``;
    with ``reorder`` it is held back and released right after the next datagram that
    passes, so it crosses one datagram (with that one's duplicate, if any). After
    ``lossless_after`` datagrams (or once ``lossless`` is set) everything passes in order.
    """

    seed: int
    loss: float = 0.2
    dup: float = 0.1
    reorder: float = 0.1
    lossless: bool = False  # set to pass everything from now on
    lossless_after: int | None = None
    log: list[tuple[str, int]] = field(default_factory=list)
    seen: int = 0
    _held: list[bytes] = field(default_factory=list)

    def __post_init__(self) -> None:
        self._rng = random.Random(self.seed)

    def feed(self, data: bytes) -> list[bytes]:
        """The datagrams to forward now, in order, for one that came in."""
        rng = self._rng
        self.seen += 1
        if self.lossless_after is not None and self.seen > self.lossless_after:
            self.lossless = True
        if self.lossless:
            out, self._held = [*self._held, data], []
            return out
        if rng.random() < self.loss:
            self.log.append(("lost", data[0] if data else -1))
            return []
        copies = [data, data] if rng.random() < self.dup else [data]
        if len(copies) == 2:
            self.log.append(("duplicated", data[0]))
        if not self._held and rng.random() < self.reorder:
            self._held = copies
            self.log.append(("delayed", data[0]))
            return []
        out, self._held = [*copies, *self._held], []
        return out


class Robot:
    """A robot that remembers every target it is given, with the monotonic time it came."""

    def __init__(self) -> None:
        self.timed: list[tuple[float, TaskTarget]] = []

    def update(self, target: TaskTarget, t: float) -> None:
        self.timed.append((time.monotonic(), target))

    @property
    def targets(self) -> list[TaskTarget]:
        """Every target, in order (the slave gives one per datagram and per poll)."""
        return [x for _, x in self.timed]

    @property
    def changes(self) -> list[TaskTarget]:
        """The targets without repeats: what the robot was told to do, however often the
        slave ticked meanwhile."""
        out: list[TaskTarget] = []
        for x in self.targets:
            if not out or out[-1] != x:
                out.append(x)
        return out


class SlaveThread:
    """``run_slave`` in a thread on a real UDP socket on 127.0.0.1 (a free port).

    ``config`` goes to :class:`SlaveConfig`; ``opener`` (authenticated mode) to
    ``run_slave``. :attr:`summary` is the run's summary once it ended.
    """

    def __init__(self, log_path=None, watchdog: float = CALM, *, opener=None, **config) -> None:
        self.receiver = UdpReceiver(LOOPBACK)
        self.start = time.monotonic()
        self.machine = SlaveMachine(SlaveConfig(watchdog=watchdog, **config), start=self.start)
        self.robot = Robot()
        self.opener = opener
        self._stop = threading.Event()
        self.log = JsonLog(log_path)
        self.summary = None
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        self.summary = run_slave(
            self.receiver,
            self.machine,
            log=self.log,
            stop=self._stop,
            start=self.start,
            robot=self.robot,
            opener=self.opener,
        )

    @property
    def address(self):
        return self.receiver.address

    def close(self) -> None:
        """Stop the slave, wait for its thread and release the socket and the log."""
        self._stop.set()
        self.thread.join(WAIT)
        self.log.close()
        self.receiver.close()

    def finish(self, expect_received: int):
        """Wait until the slave has received ``expect_received`` datagrams (the callers
        check the count), stop it; its summary."""
        wait_until(lambda: self.machine.stats.received >= expect_received, WAIT)
        self.close()
        assert not self.thread.is_alive()
        return self.summary


class RelayThread:
    """The core's fault-injecting UDP relay on 127.0.0.1, run in a thread."""

    def __init__(self, destination, model: FaultModel, *, record: bool = False) -> None:
        self.relay = UdpRelay(("127.0.0.1", 0), destination, model, record=record)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.relay.run, args=(self.stop,), daemon=True)
        self.thread.start()

    @property
    def address(self):
        return self.relay.address

    @property
    def passed(self) -> int:
        return self.relay.forwarded

    def close(self, expect_seen: int) -> None:
        """Wait until the relay has seen ``expect_seen`` datagrams, then stop it."""
        wait_until(lambda: self.relay.stats.seen >= expect_seen, WAIT)  # the callers count
        self.stop.set()
        self.thread.join(WAIT)
        assert not self.thread.is_alive()
        self.relay.close()


class SlaveProcess:
    """``handyman slave`` as a process (on 127.0.0.1:0 unless ``listen`` says otherwise),
    logging to ``log``; as a context manager it is always reaped and its pipe closed."""

    def __init__(self, log, *extra: str, listen: str = "udp://127.0.0.1:0") -> None:
        self.log = log
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "handyman", "slave", "--listen", listen, "--log", str(log),
             *extra],
            stderr=subprocess.PIPE,
            text=True,
        )  # fmt: skip
        line = self.proc.stderr.readline()
        assert line.startswith("handyman: slave: listening on udp://127.0.0.1:"), line
        self.address = parse_address(line.rsplit(" ", 1)[1].strip())
        self.stderr = ""

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.reap()

    def wait(self) -> int:
        """Wait for the process to exit by itself; keeps what it wrote to stderr."""
        code = self.proc.wait(WAIT)
        self.stderr = self.proc.stderr.read()
        return code

    def reap(self) -> None:
        """Kill the process if it still runs, and close its pipe."""
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(WAIT)
        self.proc.stderr.close()

    def events(self) -> list[dict]:
        """The log's events so far ([] before the log exists)."""
        if not self.log.exists():
            return []
        return read_jsonl(self.log)
