"""Which frames count, and for which gesture: the motion thresholds, the frames a
manipulation's joint moves, and the frames on which a gesture is the right answer
(used by calibration and the coach as well as the experiments; the library and the
operator's truth in, frame masks out).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ...core.features import (
    ANGLE_INPUTS,
    FEATURE_NAMES,
)
from .truth import moving_frames as _moving_frames

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from ...core.gestures import GestureLibrary
    from ...sim.operator import Truth
    from ..experiments.trace import Trace


def motion_threshold(library: GestureLibrary) -> float:
    """The rate (counts/s) at which the library's rules start to see motion: the smallest
    foot of the rate sets (the command algorithm's default threshold too)."""
    rate_var = library.inputs[len(ANGLE_INPUTS)]
    return float(min(abs(v) for mf in rate_var.mfs for v in (mf.params[0], mf.params[-1])))


def moving_floor(library: GestureLibrary, rate_hz: float) -> float:
    """The slowest intended joint speed (counts/s) on which a recogniser can be asked to
    see a manipulation: the larger of the estimator's motion floor (the slowest rate a
    joint at rest can reach, :func:`handyman.core.features.motion_floor`) and the library's
    :func:`motion_threshold` (below it no moving rate set fires)."""
    from ...core.features import motion_floor

    return max(motion_floor(rate_hz), motion_threshold(library))


def moving_frames(
    truth: Truth, manipulation: str, library: GestureLibrary, rate_hz: float
) -> NDArray[np.bool_]:
    """(n,) stroke frames on which every joint whose rate ``manipulation``'s rules test
    moves, by the operator's intent, at :func:`moving_floor` or faster
    (:func:`handyman.apps.evaluation.moving_frames`)."""
    from ...sim.operator import JOINTS

    motion = library.gestures[manipulation].motion
    if motion is None:
        raise ValueError(f"{manipulation!r} is not a manipulation gesture")
    cols = [JOINTS.index(j) for j in motion.rates]
    return _moving_frames(
        truth.phase, truth.joints[:, cols], rate_hz, moving_floor(library, rate_hz)
    )


def gesture_expected(
    library: GestureLibrary,
    name: str,
    features: NDArray[np.float64],
    threshold: float | None = None,
) -> NDArray[np.bool_]:
    """(n,) frames of gesture ``name`` on which it is the right answer: all of a static
    gesture's; a manipulation's only while every tested joint moves at ``threshold``
    counts/s or faster (default :func:`motion_threshold`), because while its posture is
    held still no gesture is the right answer. ``features``: (n, 22)."""
    ok = np.ones(len(features), dtype=bool)
    motion = library.gestures[name].motion
    if motion is not None:
        t = motion_threshold(library) if threshold is None else threshold
        for j in motion.rates:
            ok &= np.abs(features[:, FEATURE_NAMES.index(f"D_{j}")]) >= t
    return ok


def session_counted(trace: Trace, library: GestureLibrary) -> NDArray[np.bool_]:
    """Frames of a mixed session that count for recognition: labelled with a gesture,
    and expected (:func:`gesture_expected`) there."""
    threshold = motion_threshold(library)
    counted = np.isin(trace.labels, library.names)
    for name in library.names:
        m = trace.labels == name
        counted[m] &= gesture_expected(library, name, trace.features[m], threshold)
    return counted
