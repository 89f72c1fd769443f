"""Recording the master: a :class:`~handyman.edges.loops.master.MasterLoop` that also
hands every frame's values to the session recorder.

Stage times (session base, ns): ``glove_read`` when the frame enters the master's path
(after pacing: for a live glove, its arrival), ``recognised`` when the recogniser has
answered, ``sent`` when the datagram has left (:class:`WireTap`).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.gestures.tomlfile import dumps_library
from ...core.link.transport import Sender
from .._closing import Closing
from ..loops.master import MasterLoop
from .records import (
    GloveValues,
    MasterValues,
    RecognitionValues,
    features_record,
    glove_record,
    glove_values,
    link_sent_record,
    master_state_record,
    master_values,
    recognition_record,
    recognition_values,
    task_message,
    timing_record,
)
from .writer import Record, Recorder, host_clock, library_attachment

if TYPE_CHECKING:
    from ...core.frame import GloveFrame
    from ...core.gestures import GestureLibrary
    from ...core.master.machine import MasterStatus
    from ...core.master.pipeline import Recognize
    from ...core.master.session import MasterFrame

__all__ = ["MasterRecording", "RecordingLoop", "WireTap", "master_records"]


class WireTap:
    """The innermost sender, keeping the datagram that went out (sealed or not)."""

    def __init__(self, sender: Sender, now: Callable[[], int]) -> None:
        self.sender = sender
        self.now = now
        self.last: bytes | None = None  # None: the last send failed
        self.at = 0  # when it left (session ns)

    def send(self, data: bytes) -> None:
        """Send ``data`` and keep it."""
        self.last = None
        self.sender.send(data)
        self.at = self.now()
        self.last = data


class _StampedRecognize:
    """The pipeline's recogniser, noting when it answered."""

    def __init__(self, recognize: Recognize, now: Callable[[], int]) -> None:
        self.inner = recognize
        self.now = now
        self.at = 0

    def __call__(self, frame: GloveFrame, status: MasterStatus) -> str | None:
        gesture = self.inner(frame, status)
        self.at = self.now()
        return gesture


def master_records(
    n: int,
    t: float,
    glove: GloveValues | None,
    features: bytes | None,
    state: str | None,
    result: RecognitionValues | None,
    values: MasterValues,
    byte: int,
    data: bytes | None,
    stamps: tuple[int, int, int],
    backlog: int,
) -> list[Record]:
    """Frame ``n``'s records (pure), from plain values (:mod:`.records`). ``glove`` None:
    a tail frame (no glove frame, no recognition); ``stamps``: (glove read, recognised,
    sent) ns."""
    read, recognised, sent = stamps
    recs: list[Record] = []
    if glove is not None:
        recs.append(("/glove/raw", read, glove_record(n, t, glove), n))
        if features is not None:
            recs.append(("/master/features", recognised, features_record(n, features), n))
        if result is not None:
            rec = recognition_record(n, state, result)
            recs.append(("/master/recognition", recognised, rec, n))
    recs.append(
        ("/master/state", recognised, master_state_record(n, t, values, tail=glove is None), n)
    )
    recs.append(("/link/sent", sent, link_sent_record(n, byte, data), n))
    command = task_message(sent, values[0], values[1], values[2], values[10])
    recs.append(("/master/task_command", sent, command, n))
    recs.append(("/master/timing", sent, timing_record(n, read, recognised, sent, backlog), n))
    return recs


class RecordingLoop(MasterLoop):
    """``loop``, every frame recorded (:func:`master_records`): frames go through
    ``loop``'s own methods (a subclass's capture included), counters are ``loop``'s."""

    def __init__(self, loop: MasterLoop, recording: MasterRecording, tap: WireTap) -> None:
        # Not MasterLoop.__init__: the counters stay on ``loop`` (properties below).
        self.inner = loop
        self.pipeline = loop.pipeline
        self.recording = recording
        self.tap = tap
        self.now = recording.clock.now
        self._stamped = _StampedRecognize(loop.pipeline.recognize, self.now)
        self.pipeline.recognize = self._stamped
        self.n = 0
        self._t = 0.0

    @property
    def sender(self) -> Sender:  # type: ignore[override]
        """``loop``'s sender."""
        return self.inner.sender

    @property
    def sent(self) -> int:  # type: ignore[override]
        """``loop``'s count of datagrams sent."""
        return self.inner.sent

    @property
    def send_errors(self) -> int:  # type: ignore[override]
        """``loop``'s count of failed sends."""
        return self.inner.send_errors

    @property
    def refused(self) -> int:  # type: ignore[override]
        """``loop``'s count of refused sends."""
        return self.inner.refused

    @property
    def last_error(self) -> str | None:  # type: ignore[override]
        """``loop``'s last send error."""
        return self.inner.last_error

    def _put(self, frame: GloveFrame | None, out: MasterFrame, read: int) -> MasterFrame:
        tap = self.tap
        sent = tap.at if tap.last is not None else self.now()
        inner = self._stamped.inner
        glove = features = result = state = None
        if frame is not None:  # plain values only: they are pickled to the recorder
            glove = glove_values(frame)
            f = getattr(inner, "features", None)
            features = None if f is None else np.asarray(f, dtype=np.float64).tobytes()
            r = getattr(inner, "result", None)
            result = None if r is None else recognition_values(r)
            st = getattr(inner, "state", None)  # the MasterState it recognised in
            state = None if st is None else st.value
        recorder = self.recording.recorder
        recorder.put(
            master_records,
            self.n,
            self._t,
            glove,
            features,
            state,
            result,
            master_values(out),
            out.byte,
            tap.last,
            (read, self._stamped.at if frame is not None else read, sent),
            recorder.backlog,
        )
        self.n += 1
        return out

    def process(self, frame: GloveFrame) -> MasterFrame:
        """As ``loop.process``, recorded."""
        read, self._t = self.now(), frame.t
        return self._put(frame, self.inner.process(frame), read)

    def resume(self, frame: GloveFrame) -> MasterFrame:
        """As ``loop.resume``, recorded."""
        read, self._t = self.now(), frame.t
        return self._put(frame, self.inner.resume(frame), read)

    def hold(self, raw: Any) -> MasterFrame:
        """As ``loop.hold`` (a tail frame), recorded."""
        read = self.now()
        self._t += 1.0 / float(self.recording.info.get("rate", 90.0))
        return self._put(None, self.inner.hold(raw), read)


class MasterRecording(Closing):
    """The master's session file being recorded.

    Args:
        path: the ``.mcap`` file.
        library: the gesture library in use (stored in the file with its SHA-256).
        info: what ran (engine, glove URL, rate, sensors, speed, ...), stored as metadata.
        notice: told when the recorder falls behind and catches up.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        library: GestureLibrary,
        info: dict[str, Any],
        notice: Callable[[str], None] | None = None,
    ) -> None:
        self.clock = host_clock()
        rate = float(info.get("rate", 90.0))
        self.recorder = Recorder(
            path, side="master", behind=int(rate), notice=notice, clock=self.clock.now
        )
        sha, text = library_attachment(dumps_library(library))
        self.recorder.call(
            "attach", "library.toml", "application/toml", text.encode(), self.clock.now()
        )
        self.info = {**info, "library_sha256": sha, "library_source": str(library.source)}
        self.started = self.clock.now()
        self.loop: RecordingLoop | None = None

    def tap(self, sender: Sender) -> WireTap:
        """Wrap the innermost sender (below any sealing), so the file has what went out."""
        self._tap = WireTap(sender, self.clock.now)
        return self._tap

    def wrap(self, loop: MasterLoop) -> RecordingLoop:
        """The recording loop around ``loop`` (after :meth:`tap`)."""
        self.loop = RecordingLoop(loop, self, self._tap)
        return self.loop

    def close(self) -> None:
        """Write what is queued, the metadata, and finish the file."""
        self.recorder.finish(self.clock, self.started, self.info)
