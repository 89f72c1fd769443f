"""One trial's metrics against the operator's ground truth: recall on moving and visible
frames, following, entry, drift, jitter and flicker (:func:`manipulation_metrics`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.features import (
    FEATURE_NAMES,
)
from ...core.vocabulary import Dof
from .. import evaluation as ev
from ..evaluation.expected import motion_threshold, moving_frames
from .config import MANIPULATIONS, SETTLE_S
from .trace import Trace

if TYPE_CHECKING:
    from ...core.gestures import GestureLibrary
    from ...sim.operator import Truth

# -- one trial ---------------------------------------------------------------------------


@dataclass(frozen=True)
class TruthMetrics:
    """What one trial of a manipulation did against the operator's ground truth.

    Attributes:
        moving_recall: recall on the moving frames (per direction).
        visible_recall: recall on the moving frames the glove shows.
        follow: the command's follow per stroke.
        entry_offset_steps: what the command moved before the first stroke, in link
            quantizer steps.
    """

    moving_recall: ev.MovingRecall
    visible_recall: ev.MovingRecall
    follow: ev.Follow
    entry_offset_steps: float

    def as_dict(self) -> dict[str, Any]:
        """The trial's ``metrics`` keys in ``results.json``."""
        return {
            "moving_recall": self.moving_recall.as_dict(),
            "visible_recall": self.visible_recall.as_dict(),
            "follow": self.follow.as_dict(),
            "entry_offset_steps": self.entry_offset_steps,
        }


@dataclass(frozen=True)
class TrialMetrics:
    """Every metric of one trial of a manipulation (:func:`manipulation_metrics`).

    Attributes:
        frames: frames of the trial.
        active_frames: frames labelled with the manipulation.
        drift: commanded motion in the other DoFs while in manipulation, on active frames.
        drift_performing: the same, counted on the active frames only.
        drift_entering: travel in the other DoFs before the first active frame.
        drift_leaving: travel in the other DoFs after the last active frame.
        unintended_recognition: share of the active frames recognised as another
            manipulation.
        jitter, jitter_unquantized, jitter_onset, jitter_later: direction reversals of
            the command (quantized, before the link's quantizer, on the first stroke,
            after it).
        flicker, flicker_onset, flicker_later: drop-outs of the recognised gesture.
        range: the range of motion reached.
        onset_offset: the largest command in the intended DoF before the first stroke.
        truth: the ground-truth metrics, when the trial had the operator's truth.
    """

    frames: int
    active_frames: int
    drift: ev.Drift
    drift_performing: ev.Drift
    drift_entering: float
    drift_leaving: float
    unintended_recognition: float
    jitter: ev.Jitter
    jitter_unquantized: ev.Jitter
    jitter_onset: ev.Jitter
    jitter_later: ev.Jitter
    flicker: ev.Flicker
    flicker_onset: ev.Flicker
    flicker_later: ev.Flicker
    range: ev.Range
    onset_offset: float
    truth: TruthMetrics | None = None

    def as_dict(self) -> dict[str, Any]:
        """The trial's ``metrics`` object in ``results.json``."""
        return {
            "frames": self.frames,
            "active_frames": self.active_frames,
            "drift": self.drift.as_dict(),
            "drift_performing": self.drift_performing.as_dict(),
            "drift_entering": self.drift_entering,
            "drift_leaving": self.drift_leaving,
            "unintended_recognition": self.unintended_recognition,
            "jitter": self.jitter.as_dict(),
            "jitter_unquantized": self.jitter_unquantized.as_dict(),
            "jitter_onset": self.jitter_onset.as_dict(),
            "jitter_later": self.jitter_later.as_dict(),
            "flicker": self.flicker.as_dict(),
            "flicker_onset": self.flicker_onset.as_dict(),
            "flicker_later": self.flicker_later.as_dict(),
            "range": self.range.as_dict(),
            "onset_offset": self.onset_offset,
            **({} if self.truth is None else self.truth.as_dict()),
        }


def _direction_and_limit(dof: Dof, outward: int) -> tuple[int, float]:
    """Which way the command moves when the measuring joint moves ``outward``, and the
    DoF's saturation that way."""
    from ...core.master.displacement import DEFAULT_DOF_SETTINGS

    s = DEFAULT_DOF_SETTINGS[dof]
    direction = 1 if outward * s.gain > 0 else -1
    return direction, (s.upper if direction > 0 else -s.lower)


def truth_metrics(
    trace: Trace, truth: Truth, manipulation: str, library: GestureLibrary
) -> TruthMetrics:
    """The metrics of one trial of ``manipulation`` that need the operator's ground truth:
    recall on its moving frames (:func:`moving_frames`; per direction; a frame is
    recognised when its gesture is the manipulation and the master runs that
    manipulation), follow per stroke, and the entry offset in link quantizer steps
    (:mod:`handyman.apps.evaluation`).

    Gains and limits are :data:`handyman.core.master.displacement.DEFAULT_DOF_SETTINGS` (what the
    master runs with), the measured joint the library's (``trace.measured``).
    """
    from ...core.link.codec import STEP
    from ...core.master.displacement import DEFAULT_DOF_SETTINGS

    if trace.measured is None:
        raise ValueError("the trace has no measured joint counts")
    dof = Dof(manipulation)
    k = ev.DOFS.index(manipulation)
    s = DEFAULT_DOF_SETTINGS[dof]
    mine = (truth.stroke >= 0) & (trace.labels == manipulation)  # (n,)
    stroke = np.where(mine, truth.stroke, -1)
    first = np.flatnonzero(mine)
    counts = trace.joint_counts(manipulation)  # (n,)
    fol = ev.follow(
        trace.sent[:, k],
        counts,
        stroke,
        truth.phase,
        gain=s.gain,
        lower=s.lower,
        upper=s.upper,
        settle=round(SETTLE_S * trace.rate),
        min_change=STEP[dof],
    )
    # a frame counts as recognised when the master's command follows the manipulation's
    # joint on it (the guard's clutch engaged): a gesture reported but not (yet) committed
    # to, by a dwell say, commands nothing
    committed = list(trace.engaged)
    moving = moving_frames(truth, manipulation, library, trace.rate)
    visible = ev.visible_frames(moving & (trace.labels == manipulation), stroke, counts)
    return TruthMetrics(
        moving_recall=ev.moving_recall(committed, trace.labels, truth.phase, manipulation, moving),
        visible_recall=ev.moving_recall(
            committed, trace.labels, truth.phase, manipulation, visible
        ),
        follow=fol,
        entry_offset_steps=ev.entry_offset(
            trace.sent[:, k], int(first[0]) if len(first) else len(trace), STEP[dof]
        ),
    )


def manipulation_metrics(
    trace: Trace, manipulation: str, library: GestureLibrary, truth: Truth | None = None
) -> TrialMetrics:
    """Every metric of one trial in which the operator performs ``manipulation``.

    The frames labelled ``manipulation`` are the ones the operator performs it on; steady
    motion is taken on the rate of the joint the DoF is measured on. With the operator's
    ``truth``, also :func:`truth_metrics`.
    """
    motion = library.gestures[manipulation].motion
    if motion is None:
        raise ValueError(f"{manipulation!r} is not a manipulation gesture")
    k = ev.DOFS.index(manipulation)
    active = trace.labels == manipulation  # (n,)
    rate = trace.features[:, FEATURE_NAMES.index(f"D_{motion.measured_on}")]
    idx = np.flatnonzero(active)
    end = int(idx[-1]) + 1 if len(idx) else 0
    first_active = int(idx[0]) if len(idx) else 0
    frame = np.arange(len(trace))
    # With the truth, steady motion starts at the first stroke: the labelled frames begin
    # while the hand still settles into the posture (overshoot, the rate's release window),
    # motion that is not a stroke of the manipulation.
    performing = active
    if truth is not None:
        begun = np.flatnonzero(active & (truth.stroke >= 0))
        performing = active & (frame >= (begun[0] if len(begun) else end))
    steady = ev.steady_motion(rate, threshold=motion_threshold(library), active=performing)
    # Outward is the library's direction, not the first motion seen: the labelled frames
    # begin while the rate still carries the tail of the move into the posture, which can
    # run the other way (the pistol grip's index straightening before its first pull).
    outward = motion.direction(motion.measured_on)
    spans = ev.strokes(steady, outward, end=end)
    onset = np.zeros(len(trace), dtype=bool)
    if spans:
        onset[spans[0][0] : spans[0][1]] = True
    later = (steady != 0) & ~onset & active
    values = trace.sent[:, k]
    # A release returns the task position to zero on purpose: only changes made while the
    # master stays in manipulation count as drift.
    manipulating = np.array([s.startswith("manipulation") for s in trace.states])
    # Commanded in the intended DoF before the operator's first stroke: the hand moving
    # into the manipulation posture, taken as the manipulation itself.
    before = manipulating & (frame < (spans[0][0] if spans else end))
    direction, limit = _direction_and_limit(Dof(manipulation), outward)
    others = [m for m in MANIPULATIONS if m != manipulation]
    unintended = np.array([g in others for g in trace.gestures]) & active
    return TrialMetrics(
        frames=len(trace),
        active_frames=int(active.sum()),
        drift=ev.drift(trace.sent, manipulation, counted=manipulating, frames=active),
        drift_performing=ev.drift(
            trace.sent, manipulation, counted=manipulating & active, frames=active
        ),
        drift_entering=ev.drift(
            trace.sent, manipulation, counted=manipulating & (frame < first_active)
        ).total_sum,
        drift_leaving=ev.drift(
            trace.sent, manipulation, counted=manipulating & (frame >= end)
        ).total_sum,
        unintended_recognition=float(unintended.sum() / active.sum()) if active.any() else 0.0,
        jitter=ev.jitter(values, steady, trace.rate),
        jitter_unquantized=ev.jitter(trace.task[:, k], steady, trace.rate),
        jitter_onset=ev.jitter(values, np.where(onset, steady, 0), trace.rate),
        jitter_later=ev.jitter(values, np.where(later, steady, 0), trace.rate),
        flicker=ev.flicker(trace.gestures, manipulation, steady, trace.rate),
        flicker_onset=ev.flicker(
            trace.gestures, manipulation, np.where(onset, steady, 0), trace.rate
        ),
        flicker_later=ev.flicker(
            trace.gestures, manipulation, np.where(later, steady, 0), trace.rate
        ),
        range=ev.range_of_motion(values, spans, limit, direction),
        onset_offset=float(np.abs(values[before]).max()) if before.any() else 0.0,
        truth=None if truth is None else truth_metrics(trace, truth, manipulation, library),
    )


_RECALL_FIELDS = ("frames", "hits", "frames_out", "hits_out", "frames_back", "hits_back")


def _pooled_follow(follows: list[ev.Follow], direction: int | None = None) -> float | None:
    """Share of the measured strokes followed, pooled over trials."""
    got = [
        f >= x.target
        for x in follows
        for f, d in zip(x.follow, x.direction, strict=True)
        if f is not None and (direction is None or d == direction)
    ]
    return float(np.mean(got)) if got else None
