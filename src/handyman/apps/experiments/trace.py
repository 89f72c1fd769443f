"""One master run over a recording, frame by frame: :class:`Trace`, the record every
front end builds (:class:`TraceRecorder`) and :func:`trace_master`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ...core.features import compute_features, despike
from ...core.master.pipeline import MasterPipeline
from ...core.master.session import sensor_index_from_library
from ...core.vocabulary import Dof
from ...edges.loops.runner import MasterLoop
from .. import evaluation as ev

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from ...core.gestures import GestureLibrary
    from ...core.link.transport import Sender
    from ...core.master.guard import GuardConfig
    from ...core.master.session import LinkConfig, MasterFrame, MasterSession
    from ...core.recognizers.fuzzy import Recognizer
    from ...edges.glove.recording import Recording


class _NullSender:
    """Counts datagrams instead of sending them (offline experiments)."""

    def __init__(self) -> None:
        self.sent = 0

    def send(self, data: bytes) -> None:
        self.sent += 1


@dataclass(frozen=True, eq=False)
class Trace:
    """One master run, frame by frame (arrays batch first).

    Attributes:
        t: (n,) frame times, s.
        rate: frame rate, Hz.
        labels: (n,) ground-truth labels ("" when unlabelled).
        gestures: (n,) recognised gesture per frame, None for none.
        states: (n,) the master's state name after the frame.
        manipulation: (n,) the manipulation type after the frame, None outside
            manipulation.
        task: (n, 7) the displacement processor's task position (deg, mm), before
            quantization; columns :data:`handyman.apps.evaluation.DOFS`.
        sent: (n, 7) the task position as sent on the link (quantized).
        bytes: (n,) the byte sent for each frame.
        features: (n, 22) the frames' features.
        latency: (n,) seconds spent in the master's per-frame path, or None.
        measured: (n, 7) raw glove count of the joint each DoF is measured on (the
            displacement processor's input), or None.
        events: the guard's reports, (frame index, event name) in order
            (:class:`~handyman.core.master.guard.GuardEvent`: ``armed``, ``glove_mismatch``, ...).
        engaged: (n,) the manipulation whose command followed its joint on the frame
            (the guard's clutch engaged), None on other frames.
    """

    t: NDArray[np.float64]
    rate: float
    labels: NDArray[np.str_]
    gestures: tuple[str | None, ...]
    states: tuple[str, ...]
    manipulation: tuple[str | None, ...]
    task: NDArray[np.float64]
    sent: NDArray[np.float64]
    bytes: NDArray[np.uint8]
    features: NDArray[np.float64]
    latency: NDArray[np.float64] | None = None
    measured: NDArray[np.float64] | None = None
    events: tuple[tuple[int, str], ...] = ()
    engaged: tuple[str | None, ...] = ()

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def joint_counts(self, dof: str) -> NDArray[np.float64]:
        """(n,) the raw count of the joint ``dof`` is measured on, without the glove's
        one-sample spikes (a spike is no joint motion): what the metrics against the
        operator's truth compare the command with."""
        if self.measured is None:
            raise ValueError("the trace has no measured joint counts")
        k = ev.DOFS.index(dof)
        return despike(self.measured[:, k : k + 1])[:, 0].astype(np.float64)


class TraceRecorder:
    """Builds a :class:`Trace` frame by frame: every front end that runs the master over
    a recording (:func:`trace_master`, the demo's live run) records it the same way."""

    def __init__(self) -> None:
        self._frames: list[MasterFrame] = []
        self._task: list[list[float]] = []  # (n, 7) the processor's task, before quantizing
        self._latency: list[float] = []

    def __len__(self) -> int:
        return len(self._frames)

    def add(self, out: MasterFrame, session: MasterSession, latency: float | None = None) -> None:
        """Record one frame's output, ``session``'s task after it and, when measured, the
        seconds the frame spent in the master's path."""
        task = session.processor.task
        self._frames.append(out)
        self._task.append([task[d] for d in Dof])
        if latency is not None:
            self._latency.append(latency)

    def trace(self, recording: Recording, library: GestureLibrary) -> Trace:
        """The trace of ``recording``'s frames (frames recorded past its end, such as the
        link's tail, are left out); ``library`` names the joints each DoF is measured on."""
        n = len(recording)
        frames = self._frames[:n]
        dofs = tuple(Dof)
        index = sensor_index_from_library(library, recording.sensors)
        labels = recording.labels if recording.labels is not None else np.full(n, "", dtype=str)
        return Trace(
            t=recording.t,
            rate=recording.rate,
            labels=labels,
            gestures=tuple(f.gesture for f in frames),
            states=tuple(f.step.status.state.value for f in frames),
            manipulation=tuple(
                None if f.step.status.manipulation is None else f.step.status.manipulation.value
                for f in frames
            ),
            task=np.array(self._task[:n], dtype=np.float64).reshape(n, len(dofs)),
            sent=np.array([[f.task[d] for d in dofs] for f in frames], dtype=np.float64).reshape(
                n, len(dofs)
            ),
            bytes=np.array([f.byte for f in frames], dtype=np.uint8),
            features=compute_features(recording.raw, recording.rate),
            latency=np.array(self._latency[:n]) if self._latency else None,
            measured=np.stack(
                [recording.raw[:, index[d]] if d in index else np.zeros(n) for d in dofs], axis=1
            ).astype(np.float64),
            events=tuple((i, e.value) for i, f in enumerate(frames) for e in f.events),
            engaged=tuple(None if f.engaged is None else f.engaged.value for f in frames),
        )


def trace_master(
    recording: Recording,
    recognizer: Recognizer,
    library: GestureLibrary,
    *,
    sender: Sender | None = None,
    timed: bool = False,
    guard: GuardConfig | None = None,
    link: LinkConfig | None = None,
) -> Trace:
    """Run the master's per-frame path over ``recording`` and record every frame.

    Args:
        recording: the glove frames.
        recognizer: the recogniser (reset here; its engines should be prepared).
        library: the gesture library (for the displacement sensors).
        sender: where the bytes go (default: nowhere, only counted).
        timed: measure each frame's time in the path (recognise, step, send).
        guard: the master's guard (default :class:`~handyman.core.master.guard.GuardConfig`: on).
        link: the link's schedule (default :class:`~handyman.core.master.session.LinkConfig`).
    """
    recognizer.reset()
    pipeline = MasterPipeline.for_library(
        library, recognizer, rate=recording.rate, sensors=recording.sensors, guard=guard, link=link
    )
    loop = MasterLoop.around(pipeline, sender or _NullSender())
    recorder = TraceRecorder()
    clock = time.perf_counter
    for frame in recording.frames():
        if timed:
            t0 = clock()
            out = loop.process(frame)
            recorder.add(out, pipeline.session, clock() - t0)
        else:
            recorder.add(loop.process(frame), pipeline.session)
    return recorder.trace(recording, library)
