"""The guided calibration session ``handyman calibrate`` runs: prompts, countdowns, recording.

:class:`CalibrationSession` reads a glove source, prompts for each gesture of the plan
(:func:`handyman.apps.calibration.plan`), waits for the operator (``ready``), counts down
while the hand moves into the posture and records the gesture's frames while a live line
(``line``) shows what the base library recognises now and how strongly the target gesture
fires. Every frame read is kept, relabelled (the prompted gesture while recording,
:data:`TRANSITION` otherwise), and written as it arrives to the session's recording.

A source whose frames carry labels (``sim://``, a labelled recording) is followed by its
labels instead of the clock: the countdown lasts until the frames show the prompted
gesture, and the recording stops early if the gesture ends first.

:func:`session_settings` reads the mode and seconds back from a session's recording,
:func:`library_header` gives the comment lines of the user library a session writes.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Protocol, TextIO

from ..errors import RecordingError

if TYPE_CHECKING:
    from ..core.frame import GloveFrame
    from ..core.gestures import GestureLibrary
    from ..core.recognizers.fuzzy import Recognizer
    from ..edges.glove.recording import Recording, RecordingWriter
    from ..edges.glove.source import GloveSource
    from .calibration import Calibration

__all__ = [
    "DEFAULT_MODE",
    "DEFAULT_SECONDS",
    "RECORDING_SUFFIX",
    "TRANSITION",
    "CalibrationSession",
    "LiveDisplay",
    "NoAnswer",
    "SessionSettings",
    "library_header",
    "recording_path",
    "session_settings",
]

TRANSITION = "transition"  # label of frames read but not recorded (as the virtual operator's)
BAR = 10  # characters of the live strength bar
RECORDING_SUFFIX = ".recording.csv"  # the session's recording, next to the library by default
DEFAULT_MODE = "all"
DEFAULT_SECONDS = 3.0
_SESSION_META = re.compile(r"mode (\S+), (\S+) s each")  # the recording's "calibration" line


class NoAnswer(Exception):
    """Standard input closed while waiting for the operator."""


class LiveDisplay(Protocol):
    """A status line rewritten in place (:class:`handyman.cli.glove.LiveLine`)."""

    def show(self, text: str, key: float, *, force: bool = False) -> None:
        """Show ``text``; ``key`` is the frame's time."""
        ...

    def done(self) -> None:
        """End the line."""
        ...


@dataclass(frozen=True)
class SessionSettings:
    """What a session records.

    Attributes:
        glove: the glove source's URL (in messages and the recording's metadata).
        mode: finger mode whose gestures are calibrated, ``"2"``, ``"3"``, ``"5"`` or ``"all"``.
        seconds: seconds recorded per gesture.
        countdown: seconds to move into each posture (a labelled source is followed by
            its labels instead).
        save_recording: the session's recording, written as frames arrive (None: none).
    """

    glove: str
    mode: str
    seconds: float
    countdown: float
    save_recording: str | None


def recording_path(out: Path) -> Path:
    """The session's recording next to the user library: ``me.toml`` -> ``me.recording.csv``."""
    return out.with_suffix(RECORDING_SUFFIX)


def session_settings(
    recording: Recording, source: str, mode: str | None, seconds: float | None
) -> tuple[str, float]:
    """The finger mode and seconds per gesture of the session ``recording`` (read from
    ``source``) was made with, unless given (``mode``, ``seconds``).

    Raises:
        RecordingError: the recording's ``calibration`` line names no finger mode or no
            number of seconds.
    """
    m = _SESSION_META.fullmatch(recording.meta.get("calibration", ""))
    mode_text, seconds_text = (
        (m.group(1), m.group(2)) if m else (DEFAULT_MODE, str(DEFAULT_SECONDS))
    )
    mode = mode or mode_text
    if mode not in ("2", "3", "5", "all"):
        raise RecordingError(
            f"'calibration: mode {mode}, ...' names no finger mode (2, 3, 5 or all)",
            source=source,
        )
    if seconds is None:
        try:
            seconds = float(seconds_text)
        except ValueError:
            raise RecordingError(
                f"'calibration: ..., {seconds_text} s each' is not a number of seconds",
                source=source,
            ) from None
    return mode, seconds


def library_header(
    base: GestureLibrary,
    result: Calibration,
    names: Sequence[str],
    seconds: float,
    who: str,
) -> list[str]:
    """The comment lines of the user library fitted from ``who``'s session: when, glove,
    base library, gestures and the recall before and after."""
    return [
        f"User library written by `handyman calibrate` on "
        f"{datetime.now(UTC).isoformat(timespec='seconds')}",
        f"glove: {who}",
        f"base library: {base.source}",
        f"gestures: {', '.join(names)} ({seconds:g} s each)",
        f"recall on the calibration frames: default {result.accuracy_before:.3f}, "
        f"calibrated {result.accuracy_after:.3f}",
        *result.notes,
    ]


class CalibrationSession:
    """Reads the glove, prompts, and keeps every frame read (relabelled).

    Args:
        source: the glove.
        lib: the base library (the live line's recognition).
        recognizer: a recognizer of ``lib``.
        settings: what to record.
        line: the live line.
        err: where prompts go.
        ready: waits until the operator is ready; False when no answer can come
            (:class:`NoAnswer`). None: do not wait (run unattended).
    """

    def __init__(
        self,
        source: GloveSource,
        lib: GestureLibrary,
        recognizer: Recognizer,
        settings: SessionSettings,
        *,
        line: LiveDisplay,
        err: TextIO,
        ready: Callable[[], bool] | None = None,
    ) -> None:
        from ..core.features import FeatureExtractor

        self.source = source
        self.frames_in = iter(source)
        self.lib = lib
        self.recognizer = recognizer
        self.settings = settings
        self.err = err
        self.ready = ready
        self.line = line
        self.extractor = FeatureExtractor(source.rate, sensors=source.sensors)
        self.frames: list[GloveFrame] = []
        self.writer: RecordingWriter | None = None
        self.labelled: bool | None = None  # known from the first frame
        self._pending: GloveFrame | None = None  # read, not yet taken

    def run(self, names: Sequence[str]) -> None:
        """Every gesture of ``names`` in turn (:meth:`gesture`).

        Raises:
            NoAnswer: ``ready`` said no answer can come.
            RecordingError: the source ended before the last gesture.
        """
        for k, name in enumerate(names, 1):
            self.gesture(name, f"[{k}/{len(names)}]")

    # ------------------------------------------------------------------ frames
    def _peek(self) -> GloveFrame | None:
        """The next frame, not yet taken; None at the end of the source."""
        if self._pending is None:
            self._pending = next(self.frames_in, None)
            if self._pending is not None and self.labelled is None:
                self.labelled = self._pending.label is not None
        return self._pending

    def _first(self, gesture: str) -> GloveFrame:
        frame = self._peek()
        if frame is None:
            self.line.done()
            recording = getattr(self.source, "recording", None)
            raise RecordingError(
                f"the source ended before {gesture}: calibration needs every gesture of the plan",
                source=getattr(recording, "source", None) or self.settings.glove,
                column="label" if self.labelled else None,
            )
        return frame

    def _take(self, gesture: str, label: str, text: str) -> None:
        """Keep the pending frame with ``label`` and show the live line for it."""
        from ..core.frame import GloveFrame
        from ..edges.glove.recording import RecordingWriter

        frame = self._pending
        assert frame is not None
        self._pending = None
        kept = GloveFrame(frame.t, frame.values, frame.status, frame.button, label)
        self.frames.append(kept)
        if self.settings.save_recording:
            if self.writer is None:
                cfg = self.settings
                self.writer = RecordingWriter(
                    self.settings.save_recording,
                    self.source.sensors,
                    button=frame.button is not None,
                    label=True,
                    meta={
                        "source": self.settings.glove,
                        "rate": f"{self.source.rate:g}",
                        "recorded": datetime.now(UTC).isoformat(timespec="seconds"),
                        "calibration": f"mode {cfg.mode}, {cfg.seconds:g} s each",
                    },
                )
            self.writer.write(kept)
        state = self.lib.gestures[gesture].admissible[0]
        res = self.recognizer.step(self.extractor.push(frame.values), state)
        s = float(res.strengths[gesture])
        bar = "#" * round(BAR * s) + "-" * (BAR - round(BAR * s))
        self.line.show(f"  {text}  {gesture} [{bar}] {s:4.2f}  now: {res.gesture or '-'}", frame.t)

    # ------------------------------------------------------------------ steps
    def gesture(self, name: str, counter: str) -> None:
        """Prompt for gesture ``name``, wait, count down, record."""
        from .calibration import TIME_EPS

        g = self.lib.gestures[name]
        if g.motion is None:
            what = f"hold {name}"
        else:
            moving = ", ".join(j for j, _ in g.motion.joints)
            what = f"take the {name} posture, then move {moving} back and forth"
        print(f"{counter} {what}: {g.description}", file=self.err)
        if self.ready is not None and not self.ready():
            raise NoAnswer
        frame = self._first(name)
        if self.labelled:
            while frame.label != name:  # the operator moves into the posture
                self._take(name, TRANSITION, "get ready")
                frame = self._first(name)
        else:
            t_go = frame.t + self.settings.countdown
            while frame.t < t_go:
                self._take(name, TRANSITION, f"in {t_go - frame.t:3.1f} s")
                frame = self._first(name)
        t0 = last = frame.t
        now: GloveFrame | None = frame
        while now is not None and now.t < t0 + self.settings.seconds - TIME_EPS:
            if self.labelled and now.label != name:
                break
            self._take(name, name, f"recording {now.t - t0:3.1f}/{self.settings.seconds:g} s")
            last = now.t
            now = self._peek()
        self.line.done()
        short = last + 1.0 / self.source.rate < t0 + self.settings.seconds - TIME_EPS
        if short and (now is None or (self.labelled and now.label != name)):
            ended = "the source ended" if now is None else f"{name} ended"
            print(f"  {ended} after {last - t0:.1f} of {self.settings.seconds:g} s", file=self.err)

    def close(self) -> None:
        """Close the saved recording (every frame so far is in it)."""
        self.line.done()
        if self.writer is not None:
            self.writer.close()
