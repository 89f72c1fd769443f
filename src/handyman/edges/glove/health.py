"""Is the glove still telling the truth? A monitor of the frame stream, and a guard that
keeps a live glove open.

:class:`GloveMonitor` is pure: one call per frame (raw values and the number of broken
frames the byte parser saw since the previous one) says whether the glove is healthy. It
declares a fault when

* **frozen**: ``frozen_frames`` identical frames in a row (real sensors always jitter, so
  a long run of identical frames is a stuck glove or driver);
* **saturated**: a sensor at a rail (1 or 254) for ``rail_frames`` frames in a row (a
  joint can reach the rail, but not stay there: a broken or unplugged sensor can), or at
  once when it *jumps* onto a rail, by more than ``jump_counts`` in one frame (faster
  than a finger moves: a sensor or wire failing); such a sensor stays suspect until it
  leaves the rail. Without the jump rule a manipulation measured on that sensor would
  drive its DoF to the end of its range before the slow rule fires;
* **corrupt**: more than ``corrupt_limit`` broken frames (parser resyncs, ``e s`` frames)
  among the last ``corrupt_window`` frames;
* **disconnected**: the source raised :class:`~handyman.errors.GloveDisconnected`
  (timeout, ``e g`` reply, port gone): :meth:`GloveMonitor.lost`.

A fault clears after ``recover_frames`` consecutive frames that are clean at half the
thresholds (fewer than half as many identical frames, sensors at a rail, broken frames),
so a glove hovering at a threshold does not flap.

:class:`GuardedGlove` is the adapter the master runs on: it iterates a source through
the monitor and yields frames while the glove is healthy, one :class:`GloveFault` when it
stops being so, then nothing until one :class:`GloveRecovered`. On a disconnect it
closes the source and reopens it with exponential backoff (``serial://`` reconnects).
What the master does with these is in :func:`handyman.edges.loops.runner.run_master`.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from ...core.frame import GloveFrame
from ...core.sensors import RAW_MAX, RAW_MIN, sensor_names
from ...errors import GloveError
from .._closing import Closing

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from .source import GloveSource

__all__ = [
    "FaultReason",
    "GloveFault",
    "GloveMonitor",
    "GloveRecovered",
    "GuardedGlove",
    "HealthConfig",
]

FaultReason = Literal["disconnected", "frozen", "saturated", "corrupt"]


@dataclass(frozen=True)
class HealthConfig:
    """Thresholds of :class:`GloveMonitor`, in frames (defaults: seconds at 90 Hz).

    Attributes:
        frozen_frames: identical frames in a row that make a frozen glove (90: 1 s).
        rail_frames: frames in a row a sensor may sit at 1 or 254 (90: 1 s).
        corrupt_window: frames over which broken frames are counted (90: 1 s).
        corrupt_limit: broken frames in the window above which the line is corrupt (9:
            one in ten).
        recover_frames: consecutive clean frames after which a fault clears (45: 0.5 s).
        jump_counts: a change of one sensor between two frames above which landing on a
            rail is a fault at once (64 counts in 11 ms is far faster than any joint).
    """

    frozen_frames: int = 90
    rail_frames: int = 90
    corrupt_window: int = 90
    corrupt_limit: int = 9
    recover_frames: int = 45
    jump_counts: int = 64

    def __post_init__(self) -> None:
        for name in ("frozen_frames", "rail_frames", "corrupt_window", "recover_frames"):
            if getattr(self, name) < 2:
                raise ValueError(f"{name} must be at least 2 frames, got {getattr(self, name)}")
        if not 1 <= self.jump_counts <= RAW_MAX - RAW_MIN:
            raise ValueError(
                f"jump_counts must be in 1..{RAW_MAX - RAW_MIN}, got {self.jump_counts}"
            )
        if not 0 <= self.corrupt_limit < self.corrupt_window:
            raise ValueError(
                f"corrupt_limit must be in 0..corrupt_window-1, got {self.corrupt_limit}"
            )


@dataclass(frozen=True)
class GloveFault:
    """The glove stopped being trustworthy.

    Attributes:
        reason: ``"disconnected"``, ``"frozen"``, ``"saturated"`` or ``"corrupt"``.
        detail: what was seen, in words.
    """

    reason: FaultReason
    detail: str


@dataclass(frozen=True)
class GloveRecovered:
    """The glove is healthy again.

    Attributes:
        fault: the fault it recovered from.
        seconds: time from the fault to the recovery (wall clock).
        reopens: times the source was reopened meanwhile.
    """

    fault: GloveFault
    seconds: float
    reopens: int


class GloveMonitor:
    """Watches one frame stream; see the module docstring for the rules.

    Attributes:
        fault: the current fault, or None while the glove is healthy.
        faults: faults declared since construction.
    """

    def __init__(self, config: HealthConfig | None = None) -> None:
        self.config = config or HealthConfig()
        self.fault: GloveFault | None = None
        self.faults = 0
        self._clean = 0
        self.restart()

    def restart(self) -> None:
        """Forget the stream so far (a reopened source starts afresh); keeps the fault."""
        self._previous: NDArray[np.uint8] | None = None
        self._identical = 0  # frames in the current run of identical frames
        self._rail: NDArray[np.int64] | None = None  # (n_sensors,) frames at a rail in a row
        self._suspect: NDArray[np.bool_] | None = None  # (n_sensors,) jumped onto a rail
        self._broken: deque[int] = deque(maxlen=self.config.corrupt_window)
        self._broken_sum = 0

    def lost(self, detail: str) -> GloveFault:
        """The source is gone (timeout, unplugged, closed port): a ``disconnected`` fault."""
        self.restart()
        self._declare(GloveFault("disconnected", detail))
        assert self.fault is not None
        return self.fault

    def check(self, values: NDArray[np.uint8], broken: int = 0) -> GloveFault | None:
        """Take one frame's raw values (n_sensors,) and the broken frames since the last
        one; returns the current fault, or None when the glove is healthy."""
        c = self.config
        previous = self._previous
        if previous is not None and previous.shape != values.shape:
            self.restart()
            previous = None
        same = previous is not None and np.array_equal(values, previous)
        self._identical = self._identical + 1 if same else 1
        self._previous = values
        at_rail = (values <= RAW_MIN) | (values >= RAW_MAX)
        if self._rail is None or self._suspect is None:
            self._rail = np.zeros(values.shape, dtype=np.int64)
            self._suspect = np.zeros(values.shape, dtype=np.bool_)
        self._rail = np.where(at_rail, self._rail + 1, 0)
        if previous is not None:
            jumped = np.abs(values.astype(np.int16) - previous) > c.jump_counts
            self._suspect |= jumped & at_rail
        self._suspect &= at_rail
        if len(self._broken) == self._broken.maxlen:
            self._broken_sum -= self._broken[0]
        self._broken.append(broken)
        self._broken_sum += broken
        # Clean is half the thresholds; a run of identical frames counts its first frame,
        # so at least 2 (frozen_frames of 2 or 3 would halve to 1, which every frame
        # reaches: the fault would never clear).
        half = (max(2, c.frozen_frames // 2), c.rail_frames // 2, c.corrupt_limit // 2)
        if self.fault is None:
            found = self._problem(c.frozen_frames, c.rail_frames, c.corrupt_limit, values)
            if found is not None:
                self._declare(found)
        elif self._problem(*half) is None:
            self._clean += 1
            if self._clean >= c.recover_frames:
                self.fault = None
        else:
            self._clean = 0
        return self.fault

    def _declare(self, fault: GloveFault) -> None:
        if self.fault is None:
            self.faults += 1
        self.fault = fault
        self._clean = 0

    def _problem(
        self, frozen: int, rail: int, corrupt: int, values: NDArray[np.uint8] | None = None
    ) -> GloveFault | None:
        assert self._rail is not None and self._suspect is not None
        if self._identical >= frozen:
            return GloveFault("frozen", f"{self._identical} identical frames in a row")
        worst = int(np.argmax(self._rail))
        jumped = bool(self._suspect.any())
        if jumped or self._rail[worst] >= rail:
            if jumped:
                worst = int(np.argmax(self._suspect))
            n = self._rail.shape[0]
            name = sensor_names(n)[worst] if n in (18, 22) else f"#{worst}"
            value = "" if values is None else f" {int(values[worst])}"
            what = f"jumped to{value}" if jumped else f"at{value} for {self._rail[worst]} frames"
            return GloveFault("saturated", f"sensor {name} {what}")
        if self._broken_sum > corrupt:
            return GloveFault(
                "corrupt",
                f"{self._broken_sum} broken frames in the last {len(self._broken)}",
            )
        return None


class GuardedGlove(Closing):
    """A glove source under a :class:`GloveMonitor`, reopened when it disconnects.

    Iterating yields :class:`GloveFrame` while the glove is healthy, a :class:`GloveFault`
    when it turns faulty, nothing while it stays so (frames are read and checked, not
    passed on), and a :class:`GloveRecovered` before frames flow again. It ends when the
    source ends, when ``stop`` is set, or, without ``reopen``, after a disconnect.

    Frame times stay on one clock across reopens (a reopened source counts from zero).

    Args:
        source: the opened source.
        reopen: opens the source again (None: a disconnect is final).
        monitor: the rules (default thresholds if None).
        backoff: (first, longest) wait in seconds between reopen attempts; it doubles.
        stop: set it to end the iteration (it also cuts a backoff wait short).
        notice: called with a line of text on the first reopen failure of each distinct
            error during one outage (None: silent), so a long outage says why it lasts.

    Attributes:
        source: the current source (it changes on reopen).
        reopens: successful reopens.
        attempts: failed reopen attempts.
        last_error: the last reopen error, in words.
    """

    def __init__(
        self,
        source: GloveSource,
        reopen: Callable[[], GloveSource] | None = None,
        monitor: GloveMonitor | None = None,
        *,
        backoff: tuple[float, float] = (0.1, 2.0),
        stop: threading.Event | None = None,
        notice: Callable[[str], None] | None = None,
    ) -> None:
        if not 0 < backoff[0] <= backoff[1]:
            raise ValueError(
                f"backoff must be (first, longest) with 0 < first <= longest: {backoff}"
            )
        self.source = source
        self.reopen = reopen
        self.monitor = monitor or GloveMonitor()
        self.backoff = backoff
        self.stop = stop or threading.Event()
        self.notice = notice
        self.reopens = 0
        self.attempts = 0
        self.last_error = ""
        self.sensors = source.sensors
        self.rate = source.rate
        self._epoch = time.monotonic()
        self._offset = 0.0

    def __iter__(self) -> Iterator[GloveFrame | GloveFault | GloveRecovered]:
        monitor = self.monitor
        since = 0.0
        broken_seen = self._broken()
        while not self.stop.is_set():
            try:
                frame = next(self.source)
            except StopIteration:
                return
            except GloveError as exc:
                was = monitor.fault
                fault = monitor.lost(str(exc))
                if was is None:
                    since = time.monotonic()
                    yield fault
                if self.reopen is None or not self._reopen():
                    return
                broken_seen = self._broken()
                continue
            broken = self._broken()
            was = monitor.fault
            now_fault = monitor.check(frame.values, broken - broken_seen)
            broken_seen = broken
            if was is None and now_fault is not None:
                since = time.monotonic()
                yield now_fault
            elif was is not None and now_fault is None:
                yield GloveRecovered(was, time.monotonic() - since, self.reopens)
            if now_fault is None:
                yield self._retime(frame)

    def _broken(self) -> int:
        s = self.source.stats
        return s.resyncs + s.sample_errors

    def _retime(self, frame: GloveFrame) -> GloveFrame:
        if not self._offset:
            return frame
        return GloveFrame(
            frame.t + self._offset, frame.values, frame.status, frame.button, frame.label
        )

    def _reopen(self) -> bool:
        """Close the source and open it again until it works or ``stop`` is set.

        The monitor needs no restart here: :meth:`GloveMonitor.lost` did it, and no frame
        reaches the monitor between that and the reopen."""
        assert self.reopen is not None
        self.source.close()
        delay = self.backoff[0]
        seen: set[str] = set()  # errors already told in this outage
        while not self.stop.wait(delay):
            try:
                source = self.reopen()
            except GloveError as exc:
                error = str(exc)
            else:
                if (source.sensors, source.rate) == (self.sensors, self.rate):
                    self.source = source
                    self.reopens += 1
                    self._offset = time.monotonic() - self._epoch
                    return True
                source.close()  # another glove, or other settings: keep trying
                error = (
                    f"reopened glove has {source.sensors} sensors at {source.rate:g} Hz, "
                    f"was {self.sensors} at {self.rate:g} Hz"
                )
            self.attempts += 1
            self.last_error = error
            if self.notice is not None and error not in seen:
                self.notice(f"glove reopen failed, retrying: {error}")
            seen.add(error)
            delay = min(2 * delay, self.backoff[1])
        return False

    def close(self) -> None:
        """Close the current source."""
        self.source.close()
