"""A periodic status for a person watching ``handyman master`` and ``handyman slave``.

A snapshot (:class:`MasterSnapshot`, :class:`SlaveSnapshot`) holds what is worth seeing
during a run: the task state, the last recognised gesture (master), the task position
(its non-zero DoFs with their units), the traffic and the link's health, the simulated
hand's tick time (slave, ``--robot sim``), and the time.
:func:`master_line` and :func:`slave_line` format one as a single plain line.

:class:`StatusBoard` shows snapshots on standard error: on a terminal as a compact live
display (``rich``, the ``ui`` extra, imported only then) redrawn in place, otherwise (or
without ``rich``) as one plain line per period, so standard output stays free for a log.

Neither side's hot path formats anything. The master calls :meth:`MasterWatch.observe`
with each frame (it keeps a reference; formatting happens at most once per period). The
slave's loop is not touched: :class:`SlaveWatch` reads the slave machine's counters from
a thread of its own every period (a read of a few attributes; the figures may be a tick
apart, which a display does not mind).
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TextIO

from ...core.vocabulary import Dof, TaskPosition

if TYPE_CHECKING:
    from ...core.histogram import DurationHistogram, DurationSummary
    from ...core.master.session import MasterFrame
    from ...core.slave import SlaveMachine
    from ..net.auth import Opener
    from .master import MasterLoop

__all__ = [
    "MasterSnapshot",
    "MasterWatch",
    "SlaveSnapshot",
    "SlaveWatch",
    "StatusBoard",
    "master_line",
    "slave_line",
    "task_text",
    "tick_text",
]


@dataclass(frozen=True)
class MasterSnapshot:
    """What the master shows.

    Attributes:
        t: glove time of the last frame (s).
        state: the master's task state (``standby``, ``grasp3``, ...).
        manipulation: the manipulated DoF, or None.
        gesture: the last gesture recognised (on any frame so far), or None.
        task: the task position as sent (deg, mm).
        frames: glove frames processed.
        sent: datagrams sent.
        send_errors: sends that failed.
        armed: whether the guard lets gestures through.
    """

    t: float
    state: str
    manipulation: Dof | None
    gesture: str | None
    task: TaskPosition
    frames: int
    sent: int
    send_errors: int = 0
    armed: bool = True


@dataclass(frozen=True)
class SlaveSnapshot:
    """What the slave shows.

    Attributes:
        t: seconds since the slave started.
        state: the slave's task state.
        manipulation: the manipulated DoF, or None.
        task: the commanded task position (deg, mm).
        received: datagrams received.
        invalid: datagrams that were not a valid word.
        unknown_peer: datagrams from a sender other than the paired master.
        rejected: authenticated mode: datagrams refused (forged, replayed, stale,
            malformed); None in plain mode.
        last_seen: seconds since the last valid byte, or None before the first.
        link_lost: the watchdog expired.
        tick: the simulated hand's tick times since start (``SimStats.ticks``), or None
            without a simulated hand.
    """

    t: float
    state: str
    manipulation: Dof | None
    task: TaskPosition
    received: int
    invalid: int
    unknown_peer: int
    rejected: int | None
    last_seen: float | None
    link_lost: bool
    tick: DurationSummary | None = None


def task_text(task: TaskPosition) -> str:
    """The non-zero DoFs with their units (``XR -12.0 deg, ZT +3.5 mm``); ``0`` when all
    are zero (the grasp pose)."""
    parts = [f"{d.value} {task[d]:+.1f} {d.unit}" for d in Dof if task[d] != 0.0]
    return ", ".join(parts) or "0"


def _state(state: str, manipulation: Dof | None) -> str:
    return state if manipulation is None else f"{state} {manipulation.value}"


def _age(seconds: float | None) -> str:
    if seconds is None:
        return "never"
    return f"{seconds * 1000:.0f} ms ago" if seconds < 1 else f"{seconds:.1f} s ago"


def tick_text(tick: DurationSummary) -> str:
    """A tick summary for a person: ``p99 0.83 ms, max 2.41 ms`` (``none yet`` before the
    first tick)."""
    if tick.p99 is None or tick.max is None:
        return "none yet"
    return f"p99 {tick.p99 * 1e3:.2f} ms, max {tick.max * 1e3:.2f} ms"


def _master_fields(s: MasterSnapshot) -> list[tuple[str, str]]:
    return [
        ("state", _state(s.state, s.manipulation) + ("" if s.armed else " (disarmed)")),
        ("gesture", s.gesture or "none yet"),
        ("task", task_text(s.task)),
        ("frames", str(s.frames)),
        ("sent", f"{s.sent} datagrams" + (f", {s.send_errors} failed" if s.send_errors else "")),
        ("glove t", f"{s.t:.1f} s"),
    ]


def _slave_fields(s: SlaveSnapshot) -> list[tuple[str, str]]:
    link = f"{s.received} datagrams, {s.invalid} invalid, {s.unknown_peer} unknown peer"
    if s.rejected is not None:
        link += f", {s.rejected} rejected"
    fields = [
        ("state", _state(s.state, s.manipulation)),
        ("task", task_text(s.task)),
        ("link", link),
        ("last seen", _age(s.last_seen) + (" (link lost: holding)" if s.link_lost else "")),
    ]
    if s.tick is not None:
        fields.append(("tick", tick_text(s.tick)))
    return [*fields, ("slave t", f"{s.t:.1f} s")]


def master_line(s: MasterSnapshot) -> str:
    """One plain status line of the master."""
    return "handyman: master: " + "; ".join(f"{k} {v}" for k, v in _master_fields(s))


def slave_line(s: SlaveSnapshot) -> str:
    """One plain status line of the slave."""
    return "handyman: slave: " + "; ".join(f"{k} {v}" for k, v in _slave_fields(s))


class StatusBoard:
    """Shows snapshots on ``stream``: a live display on a terminal, plain lines otherwise.

    Args:
        role: ``"master"`` or ``"slave"`` (the live display's title).
        stream: where to show them (default: standard error).
        live: a live display (``rich``) rather than lines; default: when ``stream`` is a
            terminal and ``rich`` can be imported.
    """

    def __init__(self, role: str, stream: TextIO | None = None, live: bool | None = None) -> None:
        self.role = role
        self.stream = stream if stream is not None else sys.stderr
        if live is None:
            live = self.stream.isatty() and _has_rich()
        self._live: Any = None
        if live:
            from rich.console import Console
            from rich.live import Live

            console = Console(file=self.stream, force_terminal=True)
            # Redrawn only when shown (no refresh thread); other stderr lines print above.
            self._live = Live(console=console, auto_refresh=False, redirect_stdout=False)
            self._live.start()

    @property
    def live(self) -> bool:
        """Whether snapshots are drawn as a live display."""
        return self._live is not None

    def show(self, snapshot: MasterSnapshot | SlaveSnapshot) -> None:
        """Show ``snapshot`` (redraw the display, or write one line)."""
        master = isinstance(snapshot, MasterSnapshot)
        if self._live is None:
            line = master_line(snapshot) if master else slave_line(snapshot)  # type: ignore[arg-type]
            print(line, file=self.stream, flush=True)
            return
        from rich.text import Text

        fields = _master_fields(snapshot) if master else _slave_fields(snapshot)  # type: ignore[arg-type]
        # Styled text, not a rich Table: a Table's layout made each redraw about eight times
        # slower (docs/performance.md), time the slave's thread waits for the interpreter.
        text = Text(f"handyman {self.role}", style="italic")
        width = max(len(key) for key, _ in fields) + 2
        for key, value in fields:
            text.append("\n")
            text.append(key.ljust(width), style="bold")
            text.append(value)
        self._live.update(text, refresh=True)

    def close(self) -> None:
        """End the live display, leaving its last state on screen."""
        if self._live is not None:
            self._live.stop()
            self._live = None


def _has_rich() -> bool:
    try:
        import rich  # noqa: F401  (the ui extra)
    except ImportError:
        return False
    return True


class MasterWatch:
    """The master's status: :meth:`observe` each frame; every ``every`` seconds of
    ``clock`` the board shows a snapshot, and :meth:`close` shows the last one.

    Args:
        board: where snapshots go.
        loop: the master loop (its session and counters).
        every: seconds between snapshots (> 0).
        clock: monotonic seconds (injected by tests).
    """

    def __init__(
        self,
        board: StatusBoard,
        loop: MasterLoop,
        every: float,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.board = board
        self.loop = loop
        self.every = every
        self.clock = clock
        self._due = clock() + every
        self._t = 0.0
        self._out: MasterFrame | None = None
        self._gesture: str | None = None

    def observe(self, t: float, out: MasterFrame) -> None:
        """Take the frame at glove time ``t``; show a snapshot when one is due."""
        self._t, self._out = t, out
        if out.gesture is not None:
            self._gesture = out.gesture
        if self.clock() >= self._due:
            self._due = self.clock() + self.every
            self.board.show(self.snapshot())

    def snapshot(self) -> MasterSnapshot:
        """The master now."""
        session = self.loop.session
        status = session.status
        return MasterSnapshot(
            t=self._t,
            state=status.state.value,
            manipulation=status.manipulation,
            gesture=self._gesture,
            task=self._out.task if self._out is not None else TaskPosition.ZERO,
            frames=session.machine.frames,
            sent=self.loop.sent,
            send_errors=self.loop.send_errors,
            armed=session.armed,
        )

    def close(self) -> None:
        """End the display (a live one keeps its last state on screen)."""
        if self.board.live and self._out is not None:
            self.board.show(self.snapshot())
        self.board.close()


class SlaveWatch:
    """The slave's status, read from a thread of its own every ``every`` seconds while
    the slave's loop runs undisturbed. A context manager: the thread runs inside it.

    Args:
        board: where snapshots go.
        machine: the slave machine the loop drives.
        every: seconds between snapshots (> 0).
        start: the slave's start on ``clock``.
        opener: authenticated mode's opener (its rejections are shown), or None.
        ticks: the simulated hand's tick times (``SimRobot.stats.ticks``), or None.
        clock: monotonic seconds.
    """

    def __init__(
        self,
        board: StatusBoard,
        machine: SlaveMachine,
        every: float,
        *,
        start: float,
        opener: Opener | None = None,
        ticks: DurationHistogram | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.board = board
        self.machine = machine
        self.every = every
        self.start = start
        self.opener = opener
        self.ticks = ticks
        self.clock = clock
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="slave-status", daemon=True)

    def snapshot(self) -> SlaveSnapshot:
        """The slave now."""
        m = self.machine
        now = self.clock()
        target, stats, last = m.target, m.stats, m.last_valid
        return SlaveSnapshot(
            t=now - self.start,
            state=target.state.value,
            manipulation=target.manipulation,
            task=target.task,
            received=stats.received,
            invalid=stats.invalid,
            unknown_peer=stats.unknown_peer,
            rejected=None if self.opener is None else self.opener.stats.rejected,
            last_seen=None if last is None else max(0.0, now - last),
            link_lost=target.link_lost,
            tick=None if self.ticks is None else self.ticks.summary(),
        )

    def _run(self) -> None:
        while not self._stop.wait(self.every):
            self.board.show(self.snapshot())

    def __enter__(self) -> SlaveWatch:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        if self.board.live:
            self.board.show(self.snapshot())
        self.board.close()
