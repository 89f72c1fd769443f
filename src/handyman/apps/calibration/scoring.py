"""How well a library recognises labelled frames: per-gesture recall, in batch."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from ...core.gestures import GestureLibrary
from ..evaluation.expected import gesture_expected

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ["recall"]


def recall(
    lib: GestureLibrary,
    samples: Mapping[str, ArrayLike],
    *,
    counted_by: GestureLibrary | None = None,
    threshold: float | None = None,
) -> tuple[dict[str, float | None], dict[str, int]]:
    """Per-gesture recall of ``lib`` on labelled feature frames, in batch.

    One engine call on every gesture's counted frames gives each output set's strength;
    then, for every master state a gesture is admissible in, a frame is recognised as the
    gesture when its set is the only one of that state's gestures that fires. That is
    :class:`~handyman.core.recognizers.fuzzy.FuzzyRecognizer`'s decision in the state (a lone firing
    set defuzzifies to exactly its code, two firing sets are ambiguous, a library
    invariant) without building one engine per state. A gesture's recall is the fraction
    of its (frame, state) pairs recognised as it.

    Args:
        lib: the library to evaluate.
        samples: gesture -> (n, 22) features.
        counted_by: the library whose motion threshold selects a manipulation's counted
            frames (default ``lib``): pass the base library to compare two libraries
            on the same frames.
        threshold: the motion threshold itself, counts/s (overrides ``counted_by``).

    Returns:
        (gesture -> recall or None without counted frames, gesture -> counted frames).
    """
    ref = counted_by if counted_by is not None else lib
    counted = {}
    for name, F in samples.items():
        X = np.asarray(F, dtype=np.float64)
        counted[name] = X[gesture_expected(ref, name, X, threshold)]
    names = [n for n in counted if len(counted[n])]
    out: dict[str, float | None] = dict.fromkeys(counted)
    if names:
        X = np.vstack([counted[n] for n in names])  # (m, 22)
        fired = lib.fis().engine().set_strengths(X, on_out_of_range="ignore")[0] > 0  # (m, g)
        k = 0
        for name in names:
            m = len(counted[name])
            rows = fired[k : k + m]  # (m_g, g)
            k += m
            col = lib.names.index(name)
            hits = 0
            states = lib.gestures[name].admissible
            for state in states:
                adm = [lib.names.index(n) for n in lib.admissible(state)]
                alone = rows[:, col] & (rows[:, adm].sum(axis=1) == 1)
                hits += int(alone.sum())
            out[name] = hits / (m * len(states))
    return out, {n: len(F) for n, F in counted.items()}


def _weighted(recall: Mapping[str, float | None], frames: Mapping[str, int]) -> float:
    hits = sum((recall[g] or 0.0) * n for g, n in frames.items() if recall[g] is not None)
    total = sum(n for g, n in frames.items() if recall[g] is not None)
    return hits / total if total else 0.0
