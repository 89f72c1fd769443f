"""Recognition (the confusion matrix, precision and recall) and the master's activations."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .common import ACTIVATION_KINDS, NONE

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray


# -- recognition -------------------------------------------------------------------------


@dataclass(frozen=True)
class Recognition:
    """Confusion of labelled against recognised gestures.

    Attributes:
        classes: labelled gestures, the rows.
        predicted: recognised gestures and :data:`NONE`, the columns.
        matrix: (len(classes), len(predicted)) frame counts.
        precision: per class, frames correctly recognised / frames recognised as it
            (None when never recognised).
        recall: per class, frames correctly recognised / frames labelled with it (None
            when never labelled).
        frames: frames counted.
    """

    classes: tuple[str, ...]
    predicted: tuple[str, ...]
    matrix: NDArray[np.int64]
    precision: Mapping[str, float | None]
    recall: Mapping[str, float | None]
    frames: int

    @property
    def accuracy(self) -> float:
        """Fraction of counted frames recognised as their label."""
        hits = sum(int(self.matrix[i, self.predicted.index(c)]) for i, c in enumerate(self.classes))
        return hits / self.frames if self.frames else 0.0

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "classes": list(self.classes),
            "predicted": list(self.predicted),
            "matrix": self.matrix.tolist(),
            "precision": dict(self.precision),
            "recall": dict(self.recall),
            "frames": self.frames,
            "accuracy": self.accuracy,
        }


def confusion(
    labels: Sequence[str],
    gestures: Sequence[str | None],
    classes: Sequence[str],
    *,
    counted: ArrayLike | None = None,
) -> Recognition:
    """Confusion matrix and per-gesture precision/recall.

    Args:
        labels: (n,) ground truth per frame; frames whose label is not in ``classes`` are
            not counted (transitions, for example).
        gestures: (n,) recognised gesture per frame, None for none.
        classes: the gesture names (rows; the columns add :data:`NONE`).
        counted: (n,) bool, further restricts the frames counted.
    """
    if len(labels) != len(gestures):
        raise ValueError(f"{len(labels)} labels for {len(gestures)} gestures")
    cls = tuple(classes)
    pred = (*cls, NONE)
    row = {c: i for i, c in enumerate(cls)}
    col = {c: i for i, c in enumerate(pred)}
    keep = np.ones(len(labels), dtype=bool) if counted is None else np.asarray(counted, bool)
    m = np.zeros((len(cls), len(pred)), dtype=np.int64)
    for lab, g, k in zip(labels, gestures, keep, strict=True):
        if k and lab in row:
            m[row[lab], col.get(g or NONE, col[NONE])] += 1
    precision: dict[str, float | None] = {}
    recall: dict[str, float | None] = {}
    for c, i in row.items():
        got, labelled = int(m[:, col[c]].sum()), int(m[i].sum())
        precision[c] = m[i, col[c]] / got if got else None
        recall[c] = m[i, col[c]] / labelled if labelled else None
    return Recognition(cls, pred, m, precision, recall, int(m.sum()))


# -- activations -------------------------------------------------------------------------


@dataclass(frozen=True)
class Activations:
    """Commands the master issued.

    Attributes:
        counts: per kind in :data:`ACTIVATION_KINDS`, status changes into that kind (for
            manipulation: entering it or changing the manipulation type).
        minutes: duration.
        per_minute: per kind, ``counts / minutes``; ``"total"`` sums the kinds.
    """

    counts: Mapping[str, int]
    minutes: float
    per_minute: Mapping[str, float]

    @property
    def total(self) -> int:
        """All commands issued."""
        return sum(self.counts.values())

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "counts": dict(self.counts),
            "total": self.total,
            "minutes": self.minutes,
            "per_minute": dict(self.per_minute),
        }


def state_kind(state: str) -> str:
    """The kind of a master state name: ``manipulation3`` → ``manipulation``."""
    for kind in ("standby", "formation", "grasp", "manipulation"):
        if state.startswith(kind):
            return kind
    raise ValueError(f"not a master state: {state!r}")


def activations(
    states: Sequence[str], manipulation: Sequence[str | None], rate_hz: float
) -> Activations:
    """Count commands from the master's per-frame status.

    Every change of (state, manipulation type) into a formation, grasp or manipulation
    state is one command of that kind; the run starts in standby.

    Args:
        states: (n,) the master state's name per frame.
        manipulation: (n,) the manipulation type per frame, None outside manipulation.
        rate_hz: frame rate.
    """
    if len(states) != len(manipulation):
        raise ValueError(f"{len(states)} states for {len(manipulation)} types")
    counts = dict.fromkeys(ACTIVATION_KINDS, 0)
    prev: tuple[str, str | None] = ("standby", None)
    for s, m in zip(states, manipulation, strict=True):
        cur = (s, m)
        if cur != prev:
            kind = state_kind(s)
            if kind in counts:
                counts[kind] += 1
        prev = cur
    minutes = len(states) / rate_hz / 60.0
    per = {k: (v / minutes if minutes > 0 else 0.0) for k, v in counts.items()}
    per["total"] = sum(counts.values()) / minutes if minutes > 0 else 0.0
    return Activations(counts, minutes, per)
