"""What every glove source is: an iterator of frames with a size, a rate and counters.

:func:`handyman.edges.glove.open_glove` returns a :class:`GloveSource`. It is a context manager
and an iterator of :class:`~handyman.core.frame.GloveFrame`; iteration ends when a
finite source (a recording, a scenario) runs out, and raises
:class:`~handyman.errors.GloveDisconnected` when a live glove stops answering.

Sources that play stored frames pace them with a :class:`Clock`, injected so that tests
never sleep.
"""

from __future__ import annotations

import time
from abc import abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

from .._closing import Closing

if TYPE_CHECKING:
    from ...core.frame import GloveFrame
    from .recording import Recording

__all__ = ["ArraySource", "Clock", "GloveSource", "GloveStats", "SystemClock"]


class Clock(Protocol):
    """Monotonic time and sleeping, in seconds."""

    def now(self) -> float:
        """Current time."""
        ...

    def sleep(self, seconds: float) -> None:
        """Block for ``seconds``."""
        ...


class SystemClock:
    """The real clock: :func:`time.monotonic` and :func:`time.sleep`."""

    def now(self) -> float:
        """Current monotonic time."""
        return time.monotonic()

    def sleep(self, seconds: float) -> None:
        """Sleep (non-positive durations return at once)."""
        if seconds > 0:
            time.sleep(seconds)


@dataclass(frozen=True)
class GloveStats:
    """Counters of a source since it was opened.

    Attributes:
        frames: frames delivered.
        resyncs: times the byte parser lost the frame boundary and hunted for the next one.
        bytes_discarded: bytes that belonged to no delivered frame or recognised reply.
        sample_errors: frames the glove itself flagged with a sample error (``e s``);
            their values are not delivered.
    """

    frames: int = 0
    resyncs: int = 0
    bytes_discarded: int = 0
    sample_errors: int = 0

    def __str__(self) -> str:
        return (
            f"{self.frames} frames, {self.resyncs} resyncs, "
            f"{self.bytes_discarded} bytes discarded, {self.sample_errors} sample errors"
        )


class GloveSource(Closing):
    """Base class of glove sources.

    Attributes:
        url: the URL the source was opened from.
        sensors: sensors per frame (22 or 18).
        rate: nominal frame rate in Hz.
    """

    url: str
    sensors: int
    rate: float

    def __init__(self, url: str, sensors: int, rate: float) -> None:
        self.url = url
        self.sensors = sensors
        self.rate = rate
        self._delivered = 0
        self._closed = False

    def __iter__(self) -> GloveSource:
        return self

    def __next__(self) -> GloveFrame:
        if self._closed:
            raise StopIteration
        frame = self._read()
        self._delivered += 1
        return frame

    @abstractmethod
    def _read(self) -> GloveFrame:
        """The next frame; raise StopIteration at the end of a finite source."""

    @property
    def stats(self) -> GloveStats:
        """Counters since opening (sources without a byte stream count frames only)."""
        return GloveStats(frames=self._delivered)

    @property
    def closed(self) -> bool:
        """True once :meth:`close` was called."""
        return self._closed

    def close(self) -> None:
        """Release the source; iteration stops. Closing twice is harmless."""
        self._closed = True

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.url} sensors={self.sensors} rate={self.rate:g}>"


class ArraySource(GloveSource):
    """Frames from a :class:`~handyman.edges.glove.recording.Recording`, paced on its ``t``.

    ``speed`` 1.0 plays in real time, 2.0 twice as fast, 0 as fast as frames are read.
    Frame ``i`` is released when ``(t[i] - t[0]) / speed`` seconds have passed on
    ``clock`` since the first frame was read.
    """

    def __init__(
        self, url: str, recording: Recording, *, speed: float = 1.0, clock: Clock | None = None
    ) -> None:
        super().__init__(url, recording.sensors, recording.rate)
        if speed < 0:
            raise ValueError(f"speed must be >= 0, got {speed}")
        self.recording = recording
        self.speed = speed
        self._clock = clock or SystemClock()
        self._i = 0
        self._origin: float | None = None

    def _read(self) -> GloveFrame:
        rec = self.recording
        if self._i >= len(rec):
            raise StopIteration
        i = self._i
        self._i += 1
        if self.speed > 0:
            if self._origin is None:
                self._origin = self._clock.now()
            due = self._origin + (rec.t[i] - rec.t[0]) / self.speed
            self._clock.sleep(due - self._clock.now())
        return rec.frame(i)
