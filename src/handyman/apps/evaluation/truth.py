"""Metrics against the operator's ground truth: moving and visible frames, moving recall,
following and the entry offset.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import asdict, astuple, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .common import FOLLOW_TARGET, PHASE_BACK, PHASE_OUT, runs

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray


# -- against the operator's ground truth -------------------------------------------------


def _ratio(hits: int, frames: int) -> float | None:
    return hits / frames if frames else None


@dataclass(frozen=True)
class MovingRecall:
    """Recognition on the frames where the operator performs strokes of a manipulation.

    Attributes:
        frames, hits: stroke frames labelled with the manipulation, and those of them
            recognised as it; ``*_out`` / ``*_back`` the same per direction.
        recall, recall_out, recall_back: ``hits / frames`` (None without frames).
    """

    frames: int
    hits: int
    frames_out: int
    hits_out: int
    frames_back: int
    hits_back: int

    @property
    def recall(self) -> float | None:
        """Share of all stroke frames recognised."""
        return _ratio(self.hits, self.frames)

    @property
    def recall_out(self) -> float | None:
        """Share of the outward strokes' frames recognised."""
        return _ratio(self.hits_out, self.frames_out)

    @property
    def recall_back(self) -> float | None:
        """Share of the return strokes' frames recognised."""
        return _ratio(self.hits_back, self.frames_back)

    def __add__(self, other: MovingRecall) -> MovingRecall:
        return MovingRecall(*(a + b for a, b in zip(astuple(self), astuple(other), strict=True)))

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            **asdict(self),
            "recall": self.recall,
            "recall_out": self.recall_out,
            "recall_back": self.recall_back,
        }


def moving_frames(
    phase: ArrayLike, positions: ArrayLike, rate_hz: float, floor: float
) -> NDArray[np.bool_]:
    """(n,) stroke frames (phase out or back) on which every joint of ``positions`` moves
    at ``floor`` counts/s or faster.

    Args:
        phase: (n,) ground-truth phase.
        positions: (n, j) intended positions of the joints that must move, counts.
        rate_hz: frame rate, Hz.
        floor: the slowest speed that counts as motion, counts/s.
    """
    ph = np.asarray(phase)
    x = np.asarray(positions, dtype=np.float64)
    if ph.ndim != 1 or x.ndim != 2 or len(x) != len(ph):
        raise ValueError(f"phase must be (n,) and positions (n, j), got {ph.shape}, {x.shape}")
    stroke = (ph == PHASE_OUT) | (ph == PHASE_BACK)
    if len(x) < 2 or x.shape[1] == 0:
        return stroke
    speed = np.abs(np.gradient(x, axis=0)) * rate_hz  # (n, j) central differences
    return stroke & np.all(speed >= floor, axis=1)


#: Counts: a stroke frame is *visible* once the measured joint's reading has left the
#: stroke's first reading by this much (a held joint's read-out toggles between two
#: adjacent counts, so a 1-count change is not yet motion the glove shows).
VISIBLE_COUNTS = 2


def visible_frames(
    moving: ArrayLike, stroke: ArrayLike, counts: ArrayLike, threshold: int = VISIBLE_COUNTS
) -> NDArray[np.bool_]:
    """(n,) the ``moving`` frames on which the glove already shows the stroke: from the
    first frame whose reading differs from the stroke's first reading by ``threshold``
    counts or more, to the stroke's end.

    No causal recogniser can report a stroke before its reading moves: the frames before
    that are the limit of the sensor (8-bit read-out with hysteresis), not of recognition.

    Args:
        moving: (n,) the frames that count (:func:`moving_frames`).
        stroke: (n,) ground-truth stroke number, -1 outside strokes.
        counts: (n,) raw count of the joint the stroke is measured on.
        threshold: counts.
    """
    mv = np.asarray(moving, dtype=bool)
    st = np.asarray(stroke)
    c = np.asarray(counts, dtype=np.float64)
    if not (mv.shape == st.shape == c.shape) or mv.ndim != 1:
        raise ValueError(
            f"moving, stroke and counts must all be (n,), got {mv.shape}, {st.shape}, {c.shape}"
        )
    seen = np.zeros(mv.shape, dtype=bool)
    for k in np.unique(st[st >= 0]):
        idx = np.flatnonzero(st == k)
        seen[idx] = np.maximum.accumulate(np.abs(c[idx] - c[idx[0]]) >= threshold)
    return mv & seen


def moving_recall(
    gestures: Sequence[str | None],
    labels: Sequence[str] | NDArray[np.str_],
    phase: ArrayLike,
    intended: str,
    moving: ArrayLike | None = None,
) -> MovingRecall:
    """Recall of ``intended`` on its stroke frames.

    Args:
        gestures: (n,) recognised gesture per frame, None for none.
        labels: (n,) ground-truth label per frame.
        phase: (n,) ground-truth phase (:data:`PHASE_OUT`, :data:`PHASE_BACK`, else not a
            stroke).
        intended: the manipulation performed.
        moving: (n,) the stroke frames that count (:func:`moving_frames`); None for all.
    """
    ph = np.asarray(phase)
    lab = np.asarray(labels)
    hit = np.fromiter((g == intended for g in gestures), dtype=bool, count=len(gestures))
    mv = np.ones(ph.shape, dtype=bool) if moving is None else np.asarray(moving, dtype=bool)
    if not (ph.shape == lab.shape == hit.shape == mv.shape) or ph.ndim != 1:
        raise ValueError(
            "gestures, labels, phase and moving must all be (n,), got "
            f"{hit.shape}, {lab.shape}, {ph.shape}, {mv.shape}"
        )
    mine = (lab == intended) & mv
    out, back = mine & (ph == PHASE_OUT), mine & (ph == PHASE_BACK)
    no, nb = int(out.sum()), int(back.sum())
    ho, hb = int((hit & out).sum()), int((hit & back).sum())
    return MovingRecall(no + nb, ho + hb, no, ho, nb, hb)


@dataclass(frozen=True)
class Follow:
    """How the command followed each stroke (see the module docstring).

    Attributes:
        follow: per stroke, commanded change / perfect change; None when the perfect
            change is below the smallest measurable change (a saturated or tiny stroke).
        direction: per stroke, +1 outward, -1 back.
        commanded: per stroke, the command's change (task units).
        ideal: per stroke, the perfect follower's change (task units).
        saturated: strokes whose perfect change the DoF's limit clipped to almost nothing.
        saturated_first: the command sat at the limit the first stroke moves towards
            before that stroke began (a trigger already fully pulled before the first
            pull).
        target: the follow a stroke needs to count as followed.
    """

    follow: tuple[float | None, ...]
    direction: tuple[int, ...]
    commanded: tuple[float, ...]
    ideal: tuple[float, ...]
    saturated: int
    saturated_first: bool
    target: float = FOLLOW_TARGET

    def _share(self, direction: int | None) -> tuple[int, int]:
        vals = [
            f
            for f, d in zip(self.follow, self.direction, strict=True)
            if f is not None and (direction is None or d == direction)
        ]
        return sum(f >= self.target for f in vals), len(vals)

    @property
    def measured(self) -> int:
        """Strokes with a follow value."""
        return self._share(None)[1]

    @property
    def followed(self) -> int:
        """Strokes followed at least :attr:`target`."""
        return self._share(None)[0]

    @property
    def fraction(self) -> float | None:
        """Share of the measured strokes followed (None without any)."""
        return _ratio(*self._share(None))

    @property
    def fraction_out(self) -> float | None:
        """Share of the measured outward strokes followed."""
        return _ratio(*self._share(1))

    @property
    def fraction_back(self) -> float | None:
        """Share of the measured return strokes followed."""
        return _ratio(*self._share(-1))

    @property
    def median(self) -> float | None:
        """Median follow over the measured strokes."""
        vals = [f for f in self.follow if f is not None]
        return float(np.median(vals)) if vals else None

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "follow": list(self.follow),
            "direction": list(self.direction),
            "commanded": list(self.commanded),
            "ideal": list(self.ideal),
            "strokes": len(self.follow),
            "measured": self.measured,
            "followed": self.followed,
            "fraction": self.fraction,
            "fraction_out": self.fraction_out,
            "fraction_back": self.fraction_back,
            "median": self.median,
            "saturated": self.saturated,
            "saturated_first": self.saturated_first,
            "target": self.target,
        }


def follow(
    values: ArrayLike,
    counts: ArrayLike,
    stroke: ArrayLike,
    phase: ArrayLike,
    *,
    gain: float,
    lower: float,
    upper: float,
    settle: int,
    min_change: float,
    edge: int = 3,
    target: float = FOLLOW_TARGET,
) -> Follow:
    """Follow of every stroke of one DoF.

    A stroke is the run of frames with one ``stroke`` number (>= 0). The command's change
    runs from the frame before the stroke to the last frame of the stroke's *settling
    window*: the stroke and up to ``settle`` held frames after it (phase 0, before any
    transition or next stroke), because the command lags the hand by the rate
    estimator's window. The measured joint's change is the mean of up to ``edge`` held
    frames after the stroke minus the mean of up to ``edge`` held frames before it (the
    stroke's own end frames when none are held), which keeps one frame of glove noise out
    of the reference.

    Args:
        values: (n,) the DoF's command (task units), as sent.
        counts: (n,) the measured joint's raw glove count.
        stroke: (n,) ground-truth stroke number per frame, -1 outside strokes.
        phase: (n,) ground-truth phase (0 held, 1 transition, :data:`PHASE_OUT`,
            :data:`PHASE_BACK`).
        gain: the DoF's task units per count (signed).
        lower, upper: the DoF's saturation (task units).
        settle: held frames after a stroke in which the command may still catch up.
        min_change: the smallest perfect change that is scored (task units, e.g. one
            link quantizer step); smaller ones are not scored.
        edge: frames averaged at each end for the joint's change.
        target: the follow that counts as followed.
    """
    v = np.asarray(values, dtype=np.float64)
    c = np.asarray(counts, dtype=np.float64)
    s = np.asarray(stroke)
    ph = np.asarray(phase)
    n = len(v)
    if not (v.shape == c.shape == s.shape == ph.shape == (n,)):
        raise ValueError(
            f"values, counts, stroke and phase must all be (n,), got {v.shape}, {c.shape}, "
            f"{s.shape}, {ph.shape}"
        )
    held = (s < 0) & (ph == 0)  # (n,)
    spans = [(a, b) for a, b in runs(s >= 0)]
    # one run may hold two strokes back to back (no pause): split where the number changes
    split: list[tuple[int, int]] = []
    for a, b in spans:
        cuts = [a, *(a + 1 + np.flatnonzero(np.diff(s[a:b]) != 0)).tolist(), b]
        split += [(int(x), int(y)) for x, y in itertools.pairwise(cuts)]
    fol: list[float | None] = []
    dirs: list[int] = []
    cmd: list[float] = []
    ideal: list[float] = []
    saturated = 0
    saturated_first = False
    for i, (a, b) in enumerate(split):
        nxt = split[i + 1][0] if i + 1 < len(split) else n
        before = [k for k in range(max(a - edge, 0), a) if held[k]]
        e = b
        while e < min(nxt, b + settle) and held[e]:
            e += 1
        after = list(range(b, min(e, b + edge)))
        c0 = float(c[before].mean()) if before else float(c[a])
        c1 = float(c[after].mean()) if after else float(c[b - 1])
        v0 = float(v[a - 1]) if a > 0 else float(v[a])
        want = gain * (c1 - c0)
        best = float(np.clip(v0 + want, lower, upper)) - v0
        got = float(v[e - 1]) - v0
        dirs.append(1 if int(ph[a]) == PHASE_OUT else -1)
        cmd.append(got)
        ideal.append(best)
        if abs(best) < min_change:
            fol.append(None)
            if abs(want) >= min_change:
                saturated += 1
                saturated_first = saturated_first or i == 0
        else:
            fol.append(got / best)
    return Follow(
        tuple(fol), tuple(dirs), tuple(cmd), tuple(ideal), saturated, saturated_first, target
    )


def entry_offset(values: ArrayLike, first_stroke: int, step: float) -> float:
    """The largest ``|command|`` before frame ``first_stroke``, in link quantizer steps.

    Args:
        values: (n,) the intended DoF's command (task units).
        first_stroke: the frame the operator's first stroke starts on.
        step: the link's quantizer step for the DoF (task units, > 0).
    """
    if not step > 0:
        raise ValueError(f"step must be positive, got {step}")
    v = np.asarray(values, dtype=np.float64)[: max(first_stroke, 0)]
    return float(np.abs(v).max() / step) if v.size else 0.0
