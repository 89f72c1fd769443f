"""Metrics of the command while the operator's joint moves: drift in the unintended DoFs,
steady motion, jitter, flicker, strokes, range of motion and repeatability.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.vocabulary import DOFS
from .common import MIN_RUN_FRAMES, _rounded, runs

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray


# -- drift -------------------------------------------------------------------------------


@dataclass(frozen=True)
class Drift:
    """Commanded displacement in the DoFs the operator did not intend to move.

    Attributes:
        intended: the DoF the operator moved.
        total: per unintended DoF, its commanded travel ``Σ|Δv|`` (deg or mm).
        peak: per unintended DoF, ``max|v|`` (deg or mm).
        fraction: fraction of the counted frames on which any unintended DoF is not 0.
        frames: frames counted for ``fraction``.
    """

    intended: str
    total: Mapping[str, float]
    peak: Mapping[str, float]
    fraction: float
    frames: int

    @property
    def any(self) -> bool:
        """True when any unintended DoF moved at all."""
        return any(v > 0 for v in self.peak.values())

    @property
    def total_sum(self) -> float:
        """Travel summed over the unintended DoFs."""
        return float(sum(self.total.values()))

    @property
    def peak_max(self) -> float:
        """The largest peak over the unintended DoFs."""
        return float(max(self.peak.values(), default=0.0))

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "intended": self.intended,
            "total": dict(self.total),
            "peak": dict(self.peak),
            "fraction": self.fraction,
            "frames": self.frames,
        }


def drift(
    task: ArrayLike,
    intended: str,
    *,
    counted: ArrayLike | None = None,
    frames: ArrayLike | None = None,
    dofs: Sequence[str] = DOFS,
) -> Drift:
    """Drift in every DoF but ``intended``.

    Args:
        task: (n, len(dofs)) commanded task position per frame (deg, mm).
        intended: the DoF the operator moved (a name in ``dofs``).
        counted: (n,) bool, the frames whose change from the frame before counts in
            ``total`` (default: all). Leave out the frames where the task position is
            reset on purpose (a release returns it to zero).
        frames: (n,) bool, the frames over which ``fraction`` is taken (default: all).
            ``peak`` always covers every frame.
        dofs: column names of ``task``.

    Raises:
        ValueError: shapes disagree or ``intended`` is not a column.
    """
    v = np.asarray(task, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != len(dofs):
        raise ValueError(f"task must have shape (n, {len(dofs)}), got {v.shape}")
    if intended not in dofs:
        raise ValueError(f"intended DoF {intended!r} is not one of {', '.join(dofs)}")
    n = len(v)
    masks = []
    for name, m in (("counted", counted), ("frames", frames)):
        sel = np.ones(n, dtype=bool) if m is None else np.asarray(m, dtype=bool)
        if sel.shape != (n,):
            raise ValueError(f"{name} must have shape ({n},), got {sel.shape}")
        masks.append(sel)
    counted_m, frames_m = masks
    other = [i for i, d in enumerate(dofs) if d != intended]
    u = v[:, other]  # (n, 6)
    step = np.abs(np.diff(u, axis=0, prepend=u[:1]))  # (n, 6); row k: |v[k] - v[k-1]|
    travel = step[counted_m].sum(axis=0)
    peak = np.abs(u).max(axis=0) if n else np.zeros(len(other))
    moved = np.any(u[frames_m] != 0.0, axis=1)
    names = [dofs[i] for i in other]
    return Drift(
        intended=intended,
        total={k: float(x) for k, x in zip(names, travel, strict=True)},
        peak={k: float(x) for k, x in zip(names, peak, strict=True)},
        fraction=float(moved.mean()) if moved.size else 0.0,
        frames=int(frames_m.sum()),
    )


# -- motion, jitter, flicker -------------------------------------------------------------


def steady_motion(
    rate: ArrayLike,
    *,
    threshold: float,
    active: ArrayLike | None = None,
    min_frames: int = MIN_RUN_FRAMES,
) -> NDArray[np.int8]:
    """Direction of steady motion per frame: +1, -1, or 0 (not moving steadily).

    Args:
        rate: (n,) the measuring joint's rate (counts/s).
        threshold: smallest ``|rate|`` that counts as moving (counts/s).
        active: (n,) bool, frames on which the operator performs the manipulation
            (default: all).
        min_frames: shortest run of one direction that counts.
    """
    r = np.asarray(rate, dtype=np.float64)
    direction = (np.sign(r) * (np.abs(r) >= threshold)).astype(np.int8)  # (n,)
    if active is not None:
        direction[~np.asarray(active, dtype=bool)] = 0
    out = np.zeros_like(direction)
    for sign in (1, -1):
        for a, b in runs(direction == sign):
            if b - a >= min_frames:
                out[a:b] = sign
    return out


@dataclass(frozen=True)
class Jitter:
    """Sign changes of the commanded displacement during steady motion.

    Attributes:
        sign_changes: reversals of the increment's sign within runs of steady motion.
        seconds: duration of steady motion.
        per_second: ``sign_changes / seconds`` (0 when there was no steady motion).
    """

    sign_changes: int
    seconds: float
    per_second: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return _rounded(asdict(self))


def jitter(values: ArrayLike, steady: ArrayLike, rate_hz: float) -> Jitter:
    """Jitter of one DoF's commanded values.

    Args:
        values: (n,) commanded displacement of the intended DoF.
        steady: (n,) nonzero on frames of steady motion (:func:`steady_motion`); each run
            of one nonzero value is a run of its own.
        rate_hz: frame rate.
    """
    v = np.asarray(values, dtype=np.float64)
    s = np.asarray(steady)
    if v.shape != s.shape or v.ndim != 1:
        raise ValueError(f"values and steady must both be (n,), got {v.shape} and {s.shape}")
    changes = 0
    frames = 0
    for sign in (1, -1):
        for a, b in runs(s == sign):
            frames += b - a
            d = np.sign(np.diff(v[a:b]))
            d = d[d != 0]
            changes += int(np.count_nonzero(d[1:] != d[:-1]))
    seconds = frames / rate_hz
    return Jitter(changes, seconds, changes / seconds if seconds > 0 else 0.0)


@dataclass(frozen=True)
class Flicker:
    """Dropouts of the intended gesture during steady motion.

    Attributes:
        dropouts: times the recognised gesture went from the intended one to anything
            else within a run of steady motion.
        seconds: duration of steady motion.
        per_second: ``dropouts / seconds``.
        recognised: fraction of steady frames recognised as the intended gesture.
    """

    dropouts: int
    seconds: float
    per_second: float
    recognised: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return _rounded(asdict(self))


def flicker(
    gestures: Sequence[str | None], intended: str, steady: ArrayLike, rate_hz: float
) -> Flicker:
    """Flicker of the recognised gesture against ``intended`` on steady frames."""
    s = np.asarray(steady)
    hit = np.array([g == intended for g in gestures], dtype=bool)
    if hit.shape != s.shape:
        raise ValueError(f"gestures and steady disagree: {hit.shape} vs {s.shape}")
    drops = 0
    frames = 0
    good = 0
    for sign in (1, -1):
        for a, b in runs(s == sign):
            h = hit[a:b]
            frames += b - a
            good += int(h.sum())
            drops += int(np.count_nonzero(h[:-1] & ~h[1:]))
    seconds = frames / rate_hz
    return Flicker(
        drops,
        seconds,
        drops / seconds if seconds > 0 else 0.0,
        good / frames if frames else 0.0,
    )


# -- strokes, range of motion, repeatability ---------------------------------------------


def strokes(steady: ArrayLike, direction: int, end: int | None = None) -> list[tuple[int, int]]:
    """``[start, stop)`` of each stroke: an outward run up to the next outward run.

    Args:
        steady: (n,) steady-motion direction per frame (:func:`steady_motion`).
        direction: +1 or -1, the outward direction of the measuring joint.
        end: where the last stroke stops (default: after the last return run, or the
            outward run itself when none follows).
    """
    s = np.asarray(steady)
    out_runs = runs(s == direction)
    back_runs = runs(s == -direction)
    result = []
    for i, (a, b) in enumerate(out_runs):
        if i + 1 < len(out_runs):
            stop = out_runs[i + 1][0]
        elif end is not None:
            stop = end
        else:
            later = [d for c, d in back_runs if c >= b]
            stop = later[0] if later else b
        result.append((a, stop))
    return result


@dataclass(frozen=True)
class Range:
    """Range of motion reached in the intended DoF, stroke by stroke.

    A stroke's *peak* is the farthest the command got in the direction of motion
    (``max(direction · v)`` over the stroke, at least 0): the pose the robot was actually
    sent to. Its *excursion* is ``max − min`` over the stroke: how far the command
    followed the hand out and back, whatever offset it started from.

    Attributes:
        peak: the largest stroke peak (deg or mm).
        mean: the mean stroke peak.
        limit: the DoF's saturation in the direction of motion (deg or mm).
        reach: ``mean / limit`` (at most 1: the command saturates at the limit).
        strokes: strokes counted.
        peaks: each stroke's peak.
        excursions: each stroke's excursion.
    """

    peak: float
    mean: float
    limit: float
    reach: float
    strokes: int
    peaks: tuple[float, ...]
    excursions: tuple[float, ...]

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        d = _rounded(asdict(self))
        d["peaks"] = list(self.peaks)
        d["excursions"] = list(self.excursions)
        return d


def range_of_motion(
    values: ArrayLike,
    stroke_spans: Sequence[tuple[int, int]],
    limit: float,
    direction: int = 1,
) -> Range:
    """Stroke peaks and excursions of the intended DoF's commanded values.

    Args:
        values: (n,) the intended DoF's command.
        stroke_spans: from :func:`strokes`.
        limit: the DoF's saturation in the direction of motion (> 0).
        direction: +1 when the command grows as the operator moves out, -1 when it falls.
    """
    v = np.asarray(values, dtype=np.float64)
    spans = [(a, b) for a, b in stroke_spans if b > a]
    peaks = tuple(max(0.0, float((direction * v[a:b]).max())) for a, b in spans)
    exc = tuple(float(v[a:b].max() - v[a:b].min()) for a, b in spans)
    mean = float(np.mean(peaks)) if peaks else 0.0
    return Range(
        peak=max(peaks, default=0.0),
        mean=mean,
        limit=float(limit),
        reach=mean / limit if limit > 0 else 0.0,
        strokes=len(peaks),
        peaks=peaks,
        excursions=exc,
    )


@dataclass(frozen=True)
class Repeatability:
    """How alike repeated strokes are.

    Attributes:
        stroke_sd: standard deviation of stroke peaks within a trial, averaged over the
            trials with at least two strokes (deg or mm); None when there are none.
        trial_sd: standard deviation of the trials' mean stroke peaks; None with fewer
            than two trials that have strokes.
        mean: mean of all stroke peaks.
        cv: ``stroke_sd / mean`` (None when undefined).
        trials: trials with at least one stroke.
    """

    stroke_sd: float | None
    trial_sd: float | None
    mean: float
    cv: float | None
    trials: int

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return _rounded(asdict(self))


def repeatability(peaks_per_trial: Sequence[Sequence[float]]) -> Repeatability:
    """Spread of stroke peaks (sample standard deviations, ``ddof=1``)."""
    trials = [np.asarray(p, dtype=np.float64) for p in peaks_per_trial if len(p)]
    within = [float(np.std(p, ddof=1)) for p in trials if len(p) >= 2]
    stroke_sd = float(np.mean(within)) if within else None
    means = [float(p.mean()) for p in trials]
    trial_sd = float(np.std(means, ddof=1)) if len(means) >= 2 else None
    allp = np.concatenate(trials) if trials else np.zeros(0)
    mean = float(allp.mean()) if len(allp) else 0.0
    cv = stroke_sd / mean if stroke_sd is not None and mean > 0 else None
    return Repeatability(stroke_sd, trial_sd, mean, cv, len(trials))
