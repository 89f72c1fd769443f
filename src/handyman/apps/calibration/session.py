"""What a calibration session asks for and the frames it keeps: the plan of gestures, and
feature frames per gesture from a labelled recording (despiked, each run settled).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ...core.features import compute_features
from ...core.gestures import KINDS, GestureLibrary
from ...errors import RecordingError
from ...sim.scenarios import resolve_gesture
from ..evaluation import runs

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from ...edges.glove.recording import Recording

__all__ = ["MIN_FRAMES", "SETTLE_SECONDS", "TIME_EPS", "despike", "plan", "samples_from_recording"]

#: Seconds dropped at the start of each recorded run: the rate estimator's long windows
#: (45 and 25 frames, :data:`handyman.core.features.RATE_WINDOWS`) still see the move into the
#: posture. Measured on subjects 1, 3, 5 (fit 3, seed 1): the held hand's 99.99th
#: percentile rate is 61-120 counts/s after 0.25 s, up to 11.5 after 0.5 s, 0 after 0.75 s.
SETTLE_SECONDS = 0.75
#: Seconds of slack when ``seconds`` of frames are taken (frame times are floats).
TIME_EPS = 1e-9
#: Fewest frames a gesture needs after settling: ``handyman calibrate --seconds 1`` (its
#: shortest) leaves 22 at 90 Hz after the 0.75 s settle.
MIN_FRAMES = 20


def plan(lib: GestureLibrary, mode: int | None = None) -> tuple[str, ...]:
    """The gestures a calibration session asks for, in the order it asks.

    Standby first, then the formations, the grasps and the manipulations (file order
    within each kind). ``mode`` 2, 3 or 5 keeps the gestures that finger mode uses (its
    formation and grasp, the manipulations admissible in its manipulation state) and the
    pistol grip's; None keeps every gesture.
    """
    if mode is None:
        wanted = set(lib.names)
    else:
        wanted = {"standby", resolve_gesture("@formation", mode), resolve_gesture("@grasp", mode)}
        for name, g in lib.gestures.items():
            states = set(g.admissible)
            manipulation = {f"manipulation{mode}", "manipulation_pistol"} & states
            if (g.kind == "manipulation" and manipulation) or (
                g.kind == "grasp" and "manipulation_pistol" in states
            ):
                wanted.add(name)
    order = {k: i for i, k in enumerate(KINDS)}
    names = [n for n in lib.names if n in wanted]
    return tuple(sorted(names, key=lambda n: order[lib.gestures[n].kind]))


# ====================================================================== samples
def despike(raw: ArrayLike) -> NDArray[np.int64]:
    """Counts with one-sample spikes removed: a running median of 3 frames per sensor.

    A value that jumps away for one frame and back is replaced by its neighbours'; steps,
    ramps and strokes (monotone over three frames) pass unchanged, and so do the first
    and the last frame.

    Args:
        raw: (n, k) counts, consecutive frames.

    Returns:
        (n, k) int64 counts.
    """
    x = np.asarray(raw).astype(np.int64)  # (n, k)
    out = x.copy()
    if len(x) >= 3:
        out[1:-1] = np.median(np.stack([x[:-2], x[1:-1], x[2:]]), axis=0).astype(np.int64)
    return out


def samples_from_recording(
    recording: Recording,
    names: Sequence[str],
    *,
    seconds: float | None = None,
    settle: float = SETTLE_SECONDS,
    min_frames: int = MIN_FRAMES,
    spikes: bool = True,
) -> dict[str, NDArray[np.float64]]:
    """Feature frames per gesture from a labelled calibration recording.

    Features are computed over the whole recording (so rates are continuous), from its
    counts with one-sample spikes removed (:func:`despike`; ``spikes=False`` keeps them):
    calibration fits the person, not the glove's read-out glitches. With
    ``seconds``, a gesture keeps only the first ``seconds`` of its first run of frames
    (what ``handyman calibrate --seconds`` records from a labelled source); then each run
    loses its first ``settle`` seconds.

    Returns:
        gesture -> (n, 22) features, for every name in ``names``.

    Raises:
        RecordingError: the recording has no labels, or too few frames of a gesture;
            names the file and the ``label`` column.
    """
    src = recording.source or recording.meta.get("source") or "<recording>"
    if recording.labels is None:
        raise RecordingError(
            "a calibration recording needs a label column (the gesture held on each frame)",
            source=src,
            column="label",
        )
    raw = despike(recording.raw) if spikes else recording.raw
    features = compute_features(raw, recording.rate)  # (n, 22)
    drop = round(settle * recording.rate)
    out: dict[str, NDArray[np.float64]] = {}
    for name in names:
        spans = runs(recording.labels == name)
        if seconds is not None:
            # Only the first run, its first `seconds` (t never decreases: a prefix).
            spans = [
                (a, a + int(np.sum(recording.t[a:b] < recording.t[a] + seconds - TIME_EPS)))
                for a, b in spans[:1]
            ]
        keep = np.zeros(len(recording), dtype=bool)
        for a, b in spans:
            keep[a + drop : b] = True  # each run settles first
        n = int(keep.sum())
        if n < min_frames:
            what = "no frames" if not spans else f"only {n} frames after settling"
            raise RecordingError(
                f"{what} labelled {name!r}; calibration needs at least {min_frames} of every "
                f"gesture it asks for ({', '.join(names)})",
                source=src,
                column="label",
            )
        out[name] = features[keep]
    return out
