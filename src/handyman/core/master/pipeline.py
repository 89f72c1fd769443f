"""The master's per-frame path, in one object: glove frame → features → recognise →
guard and session → the byte for the link.

Every front end (``handyman master``, ``handyman recognize``, the demo, the experiments)
builds it with :meth:`MasterPipeline.for_library`; the master loop
(:class:`handyman.edges.loops.runner.MasterLoop`) wraps it with a sender. Pure: values in,
values out.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Protocol

from .session import MasterSession

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..frame import GloveFrame
    from ..gestures import GestureLibrary
    from ..vocabulary import MasterState
    from .guard import GuardConfig
    from .machine import MasterStatus
    from .session import LinkConfig, MasterFrame

__all__ = ["FrameRecognizer", "MasterPipeline", "Recognize", "recognize_with"]

#: The recognizer as the master sees it: (frame, current master status) → gesture.
Recognize = Callable[["GloveFrame", "MasterStatus"], "str | None"]


class _StepRecognizer(Protocol):
    def step(self, features: Any, state: MasterState | None = None) -> Any: ...


class _Extractor(Protocol):
    def push(self, raw_frame: Any) -> Any: ...


class FrameRecognizer:
    """A :data:`Recognize` from a recognizer and a feature extractor; it keeps the last
    frame's features and recognition (``handyman recognize`` writes them out)."""

    def __init__(self, recognizer: _StepRecognizer, extractor: _Extractor) -> None:
        self.recognizer = recognizer
        self.extractor = extractor
        self.features: Any = None  # (22,) of the last frame
        self.result: Any = None  # its Recognition
        self.state: MasterState | None = None  # the master state it was recognised in

    def __call__(self, frame: GloveFrame, status: MasterStatus) -> str | None:
        """The frame's gesture in the master's current ``status``."""
        self.features = self.extractor.push(frame.values)
        self.state = status.state
        self.result = self.recognizer.step(self.features, self.state)
        gesture: str | None = self.result.gesture
        return gesture


def recognize_with(recognizer: _StepRecognizer, extractor: _Extractor) -> FrameRecognizer:
    """The master's :data:`Recognize` from a recognizer (``handyman.core.recognizers``) and a
    feature extractor (:class:`handyman.core.features.FeatureExtractor`)."""
    return FrameRecognizer(recognizer, extractor)


class MasterPipeline:
    """One glove frame in, one :class:`~handyman.core.master.session.MasterFrame` out.

    Args:
        recognize: the frame's gesture in the master's current status (usually a
            :class:`FrameRecognizer`).
        session: the master after recognition (guard, state machine, displacement, link
            schedule).
    """

    def __init__(self, recognize: Recognize, session: MasterSession) -> None:
        self.recognize = recognize
        self.session = session

    @classmethod
    def for_library(
        cls,
        library: GestureLibrary,
        recognizer: _StepRecognizer,
        *,
        rate: float,
        sensors: int,
        guard: GuardConfig | None = None,
        link: LinkConfig | None = None,
    ) -> MasterPipeline:
        """The pipeline every front end runs: features at the glove's ``rate`` over its
        ``sensors``, ``recognizer``, and :meth:`MasterSession.for_library` with ``guard``
        and ``link`` (default :class:`LinkConfig`).

        Raises:
            LibraryError: the library does not fit the master.
        """
        from ..features import FeatureExtractor

        return cls(
            recognize_with(recognizer, FeatureExtractor(rate, sensors=sensors)),
            MasterSession.for_library(library, sensors=sensors, rate=rate, guard=guard, link=link),
        )

    @property
    def status(self) -> MasterStatus:
        """The master's current status."""
        return self.session.status

    def process(self, frame: GloveFrame) -> MasterFrame:
        """Recognise ``frame`` and step the session on it."""
        gesture = self.recognize(frame, self.session.status)
        return self.session.step(gesture, frame.values, frame.button)

    def resume(self, frame: GloveFrame) -> MasterFrame:
        """Like :meth:`process`, but any gesture other than ``standby`` counts as none:
        after a glove fault nothing moves until the operator shows standby."""
        gesture = self.recognize(frame, self.session.status)
        applied = "standby" if gesture == "standby" else None
        return self.session.step(applied, frame.values, frame.button)

    def hold(self, raw: ArrayLike) -> MasterFrame:
        """A frame without a gesture (the tail after the source ends)."""
        return self.session.step(None, raw)
