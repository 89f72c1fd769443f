"""The joint-target stream of ``handyman slave --joints-out``: where a lab connects its hand.

:class:`JointsStream` stands between the slave loop and the simulated hand
(:class:`~handyman.edges.mujoco.sim.SimRobot`): it passes every target on, and an observer
of the simulation sends the controller's joint targets (:class:`~handyman.core.joints.JointTargets`,
``docs/joints-out.md``) every ``1/rate`` s of simulated time, so the 1 kHz tick pays only
on the ticks that send. A token bucket on the wall clock caps what leaves at ``rate``
records per second (plus a burst of :data:`BURST`): after a stall the simulation catches
up faster than real time, and a driver then gets the newest targets, not a fast replay.
When the stream is closed it sends a ``final`` record with the targets the hand holds.

Destinations (:func:`parse_joints_url`):

* ``udp://HOST:PORT``: one JSON datagram per record (``udp://:PORT`` is 127.0.0.1). A
  loopback destination is sent to from 127.0.0.1; another host only when it is named.
  Sending never blocks: a datagram the socket cannot take, or one refused because nothing
  listens yet, is counted and the stream goes on.
* ``file:PATH`` (or ``file://PATH``): JSON lines; ``-`` or ``stdout:``: JSON lines on
  standard output. Lines are written by a thread of their own from a bounded queue, so a
  slow disk or a reader that stops reading a pipe never stalls the tick (records that do
  not fit are counted as dropped).
"""

from __future__ import annotations

import contextlib
import ipaddress
import queue
import socket
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum
from typing import IO, TYPE_CHECKING, Protocol

from ..core.joints import JointTargets, RecordKind, encode_joints
from ..core.link.transport import Address
from ..core.slave import SlaveStatus, TaskTarget
from ..errors import LinkError, OutputError
from ._closing import Closing
from .net.udp import format_address, parse_address

if TYPE_CHECKING:
    from .mujoco.sim import SimRobot

__all__ = [
    "BURST",
    "DEFAULT_RATE",
    "JointsSink",
    "JointsStats",
    "JointsStream",
    "JointsURL",
    "LineJointsSink",
    "SinkKind",
    "UdpJointsSink",
    "open_joints_sink",
    "parse_joints_url",
]

#: Records per second when no rate is given.
DEFAULT_RATE = 100.0
#: Records the wall-clock limiter lets through back to back (the bucket's depth). The
#: simulation never runs ahead of the slave's clock, so in step with it the bucket stays
#: above ``BURST - 1``: only a catch-up after a stall is held back.
BURST = 3
#: Lines a line sink keeps waiting for its writer (4 s at 100 Hz).
QUEUE = 400
#: Seconds a line sink waits on close for its writer to finish.
CLOSE_WAIT = 2.0


class SinkKind(Enum):
    """Where the records go."""

    UDP = "udp"
    FILE = "file"
    STDOUT = "stdout"


@dataclass(frozen=True)
class JointsURL:
    """A parsed ``--joints-out`` destination.

    Attributes:
        kind: UDP, a file or standard output.
        address: the UDP destination ``(ipv4, port)`` (UDP only).
        path: the file (file only).
    """

    kind: SinkKind
    address: Address | None = None
    path: str | None = None

    def __str__(self) -> str:
        if self.kind is SinkKind.UDP:
            assert self.address is not None
            return format_address(self.address)
        return "standard output" if self.kind is SinkKind.STDOUT else f"file:{self.path}"


def parse_joints_url(text: str, *, what: str = "--joints-out") -> JointsURL:
    """``udp://HOST:PORT``, ``file:PATH``, ``file://PATH``, ``-`` or ``stdout:``.

    Raises:
        LinkError: another scheme, an empty path, no port or port 0, an unknown host; the
            message names ``what`` and the problem.
    """
    if text in ("-", "stdout:"):
        return JointsURL(SinkKind.STDOUT)
    for prefix in ("file://", "file:"):
        if text.startswith(prefix):
            path = text[len(prefix) :]
            if not path:
                raise LinkError(f"{what} {text!r}: no file name (expected file:PATH)")
            return JointsURL(SinkKind.FILE, path=path)
    if not text.startswith("udp://"):
        raise LinkError(
            f"{what} {text!r}: expected udp://HOST:PORT, file:PATH, or - for standard output"
        )
    raw = "udp://127.0.0.1" + text[len("udp://") :] if text.startswith("udp://:") else text
    address = parse_address(raw, what=what)
    if address[1] == 0:
        raise LinkError(f"{what} {text!r}: port 0: the driver's port must be given")
    return JointsURL(SinkKind.UDP, address=address)


@dataclass
class JointsStats:
    """Counters of a stream.

    Attributes:
        sent: records handed to the sink (the final one included).
        limited: records the wall-clock limiter held back (the simulation catching up).
        dropped: records the sink could not take (a full socket buffer or line queue).
        unreachable: datagrams refused because nothing listened at the destination.
        failed: datagrams the operating system refused for another reason (no route to a
            remote host, ...); ``problem`` says why the first one was.
    """

    sent: int = 0
    limited: int = 0
    dropped: int = 0
    unreachable: int = 0
    failed: int = 0
    problem: str | None = None


class JointsSink(Protocol):
    """Where encoded records go; :meth:`send` never blocks."""

    def send(self, text: str, stats: JointsStats) -> None:
        """Send one record's JSON text, counting what could not be sent in ``stats``."""
        ...

    def close(self) -> None:
        """Flush and release the destination."""
        ...


class UdpJointsSink(Closing):
    """One datagram per record to ``address``, from 127.0.0.1 when it is a loopback one.

    Raises:
        LinkError: the socket cannot be created, bound or connected.
    """

    def __init__(self, address: Address) -> None:
        self.address = address
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            if ipaddress.ip_address(address[0]).is_loopback:
                self._sock.bind(("127.0.0.1", 0))
            self._sock.connect(address)  # so that "port unreachable" is reported, and counted
        except OSError as exc:
            self._sock.close()
            raise LinkError(
                f"--joints-out {format_address(address)}: cannot send there: {exc.strerror}"
            ) from None
        self._sock.setblocking(False)

    def send(self, text: str, stats: JointsStats) -> None:
        """Send one datagram; what cannot be sent is counted, never raised: the tick that
        sends must not fail on the driver's account."""
        try:
            self._sock.send(text.encode())
        except BlockingIOError:
            stats.dropped += 1
        except ConnectionRefusedError:  # the answer to an earlier datagram: nothing listens
            stats.unreachable += 1
        except OSError as exc:
            stats.failed += 1
            stats.problem = stats.problem or str(exc.strerror or exc)

    def close(self) -> None:
        """Close the socket."""
        self._sock.close()


class LineJointsSink(Closing):
    """JSON lines to ``out``, written by a thread of its own from a bounded queue.

    Args:
        out: the text stream (a file opened for writing, or standard output).
        own: close ``out`` in :meth:`close` (not standard output).
        name: the destination, for messages.
    """

    def __init__(self, out: IO[str], *, own: bool, name: str) -> None:
        self._out = out
        self._own = own
        self._name = name
        self._queue: queue.Queue[str | None] = queue.Queue(QUEUE)
        self._error: str | None = None
        self._closed = False
        self._thread = threading.Thread(target=self._write, name="joints-out", daemon=True)
        self._thread.start()

    def _write(self) -> None:
        while (line := self._queue.get()) is not None:
            if self._error is not None:
                continue
            try:
                self._out.write(line + "\n")
                self._out.flush()
            except (OSError, ValueError) as exc:  # ValueError: the file was closed under us
                self._error = str(getattr(exc, "strerror", None) or exc)

    def send(self, text: str, stats: JointsStats) -> None:
        """Queue one line; a full queue drops it (counted)."""
        try:
            self._queue.put_nowait(text)
        except queue.Full:
            stats.dropped += 1

    def close(self) -> None:
        """Write what is queued, stop the writer and close the file (once).

        Raises:
            OutputError: a line could not be written.
        """
        if self._closed:
            return
        self._closed = True
        with contextlib.suppress(queue.Full):  # a full queue: the writer is stuck (below)
            self._queue.put(None, timeout=CLOSE_WAIT)
        self._thread.join(CLOSE_WAIT)
        if self._thread.is_alive():  # blocked in a write: a pipe nobody reads any more
            raise OutputError(
                f"the joint targets' reader stopped reading ({self._queue.qsize()} lines not "
                "written)",
                path=self._name,
            )
        if self._own:
            with contextlib.suppress(OSError):
                self._out.close()
        if self._error is not None:
            raise OutputError(f"cannot write the joint targets: {self._error}", path=self._name)


def open_joints_sink(url: JointsURL) -> UdpJointsSink | LineJointsSink:
    """The sink for ``url``.

    Raises:
        LinkError: the UDP socket cannot be set up.
        OutputError: the file cannot be opened.
    """
    if url.kind is SinkKind.UDP:
        assert url.address is not None
        return UdpJointsSink(url.address)
    if url.kind is SinkKind.STDOUT:
        return LineJointsSink(sys.stdout, own=False, name="-")
    assert url.path is not None
    try:
        out = open(url.path, "w", encoding="utf-8")  # noqa: SIM115  (closed by the sink)
    except OSError as exc:
        raise OutputError(f"cannot open: {exc.strerror or exc}", path=url.path) from None
    return LineJointsSink(out, own=True, name=url.path)


class JointsStream(Closing):
    """The simulated hand with its joint targets streamed to ``sink``: a slave ``Robot``.

    Args:
        sim: the simulated hand; its joint names come from its MJCF.
        sink: where the records go; closed by :meth:`close`.
        rate: records per second (> 0, at most the controller's tick rate).
        clock: the wall clock of the limiter (monotonic seconds).

    Raises:
        ValueError: ``rate`` is not positive or above the controller's tick rate.
    """

    def __init__(
        self,
        sim: SimRobot,
        sink: JointsSink,
        rate: float = DEFAULT_RATE,
        *,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        top = 1.0 / sim.model.opt.timestep
        if not 0.0 < rate <= top:
            raise ValueError(f"rate {rate:g} Hz: must be > 0 and at most the tick rate {top:g} Hz")
        self.sim = sim
        self.rate = rate
        self.stats = JointsStats()
        self._sink = sink
        self._names = sim.joint_names
        self._clock = clock
        self._tokens = float(BURST)
        self._refilled: float | None = None
        self._target: TaskTarget | None = None
        self._seq = 0
        self._closed = False
        sim.add_observer(self._observe, 1.0 / rate, spaced=True)

    def update(self, target: TaskTarget, t: float) -> None:
        """Pass the slave's target on to the simulated hand (which steps, and sends)."""
        self._target = target
        self.sim.update(target, t)

    def record(self, kind: RecordKind = RecordKind.TARGETS) -> JointTargets:
        """The record of the targets now (not sent, not numbered past the last one)."""
        target, cmd = self._target, self.sim.command
        status = SlaveStatus() if target is None else target.status
        if cmd is not None:
            holding = cmd.holding
        else:  # before the first tick: nothing commanded yet, the standby pose
            holding = target is None or target.holding or target.link_lost
        return JointTargets(
            kind=kind,
            seq=self._seq,
            t=round(self.sim.slave_time, 6),  # a whole number of µs, as the logs' t
            state=status.state,
            mode=status.mode,
            manipulation=status.manipulation,
            phase=None if cmd is None else cmd.phase,
            holding=holding or kind is RecordKind.FINAL,
            link_lost=target is not None and target.link_lost,
            names=self._names,
            q=tuple(self.sim.joint_targets().tolist()),
        )

    def _send(self, kind: RecordKind) -> None:
        self._sink.send(encode_joints(self.record(kind)), self.stats)
        self._seq += 1
        self.stats.sent += 1

    def _observe(self, sim: SimRobot) -> None:
        now = self._clock()
        if self._refilled is not None:
            self._tokens = min(float(BURST), self._tokens + (now - self._refilled) * self.rate)
        self._refilled = now
        if self._tokens < 1.0:
            self.stats.limited += 1
            return
        self._tokens -= 1.0
        self._send(RecordKind.TARGETS)

    def close(self) -> None:
        """Send the final record (the targets held now) and close the sink (once)."""
        if self._closed:
            return
        self._closed = True
        try:
            self._send(RecordKind.FINAL)
        finally:
            self._sink.close()
