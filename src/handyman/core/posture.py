"""Posture matching: which gesture's posture the hand holds, from the joint angles alone.

The master's guard (:mod:`handyman.core.master.guard`) needs to know, on every frame,
whether the hand holds a gesture's *posture* even when the recogniser reports nothing: a
manipulation is recognised only while its joint moves, so a hand held still in the XR
posture gives no gesture, yet it is where the next stroke starts.

A gesture's posture strength is its rules' firing strength with the rate terms left out,
under the FIS's own semantics: per constrained joint the largest membership of its
accepted labels (the rules are the product of the labels, and AND distributes over that
max), combined over the joints with the FIS's AND (min, or prod), using the library's
membership functions. Joints a gesture leaves out are don't care.

A posture is **held** when it fires, its strength is at least ``threshold`` (default
0.5) and no other
posture of the same family (static gestures: standby, formations, grasps; manipulation
postures) among the candidates reaches it. The families are kept apart because a
manipulation's posture may contain a static one (:attr:`PostureMatcher.nested`: PG's
posture is the pistol grasp's with the index free, the trigger starting from the grasp's
straight index), so both may be held at once; what tells the grasp from the pull is the
grasp's still index, a rate term, not a posture term.

Pure and numpy-only; :meth:`PostureMatcher.strengths` works on a batch, and
:meth:`PostureMatcher.held_one` is the per-frame path in Python floats (the same
arithmetic, the same numbers). The per-frame path can also carry hysteresis (``keep``): a
posture held on the previous frame stays held while it still fires, so one resting near
the threshold does not flicker.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from operator import itemgetter
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from .features import ANGLE_INPUTS
from .gestures import GestureLibrary
from .vocabulary import MASTER_STATES

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = ["HELD_STRENGTH", "HeldPostures", "PostureMatcher"]

#: A posture counts as held from this strength on (and only when it is the only one).
HELD_STRENGTH = 0.5
COUNTS = 256  # raw 8-bit glove counts: 0..255


@dataclass(frozen=True)
class HeldPostures:
    """Per frame, the held posture of each family (gesture indices, -1 for none).

    Attributes:
        static: (n,) index into :attr:`PostureMatcher.names` of the held static posture.
        manipulation: (n,) index of the held manipulation posture.
    """

    static: NDArray[np.intp]
    manipulation: NDArray[np.intp]


def _mf_one(kind: str, p: tuple[float, ...], x: float) -> float:
    """``trimf``/``trapmf`` of one value, as :mod:`handyman.core.fuzzy.membership` computes it."""
    if kind == "trimf":
        a, b, c = p
        if a == b == c:
            return 1.0 if x == a else 0.0
        if x == b:
            return 1.0
        if a != b and a < x < b:
            return (x - a) / (b - a)
        if b != c and b < x < c:
            return (c - x) / (c - b)
        return 0.0
    a, b, c, d = p  # trapmf: the minimum of the two shoulders
    y1 = 0.0 if x < a else (x - a) / (b - a) if (a != b and x < b) else 1.0
    y2 = 0.0 if x > d else (d - x) / (d - c) if (c != d and c < x) else 1.0
    return min(y1, y2)


class PostureMatcher:
    """Posture strengths and held postures for a gesture library.

    Args:
        library: the gesture library (its angle sets and gestures' postures).
        threshold: the strength from which a posture is held, in [0, 1]; a posture must
            fire (strength > 0) in any case, so 0 is the FIS's own view.

    Attributes:
        nested: (static, manipulation) gesture index pairs whose manipulation posture
            contains the static one (fires at least as strongly wherever it fires).
    """

    def __init__(self, library: GestureLibrary, threshold: float = HELD_STRENGTH) -> None:
        if not 0.0 <= threshold <= 1.0:
            raise ValueError(f"threshold must be in [0, 1], got {threshold}")
        self.threshold = threshold
        self.names: tuple[str, ...] = library.names
        self.manipulation: NDArray[np.bool_] = np.array(
            [library.gestures[n].motion is not None for n in self.names]
        )  # (g,)
        self._prod = library.fis().and_method == "prod"
        self.nested: frozenset[tuple[int, int]] = _nested(library, self.names)
        sets = {v.name: {mf.name: mf for mf in v.mfs} for v in library.inputs}
        pairs: dict[tuple[int, str], int] = {}  # (angle column, label) -> column of M
        self._mfs: list[tuple[int, str, tuple[float, ...]]] = []
        self._terms: list[tuple[tuple[int, ...], ...]] = []  # per gesture, per joint: columns
        for name in self.names:
            joints = []
            for j, joint in enumerate(ANGLE_INPUTS):
                labels = library.gestures[name].posture.get(joint)
                if not labels:
                    continue
                cols = []
                for label in labels:
                    key = (j, label)
                    if key not in pairs:
                        mf = sets[joint][label]
                        pairs[key] = len(self._mfs)
                        self._mfs.append((j, mf.type, mf.params))
                    cols.append(pairs[key])
                joints.append(tuple(cols))
            self._terms.append(tuple(joints))
        self._mf_objects = [sets[ANGLE_INPUTS[j]][lbl] for (j, lbl) in pairs]
        # Candidates per master state (None: every gesture), split by family.
        cand: dict[str | None, NDArray[np.bool_]] = {None: np.ones(len(self.names), dtype=bool)}
        for state in MASTER_STATES:
            cand[state] = np.array([library.gestures[n].admissible_in(state) for n in self.names])
        self._candidates: Mapping[str | None, NDArray[np.bool_]] = MappingProxyType(cand)
        # Per state, one plan per family: the guard often needs only one of them.
        self._plans: Mapping[str | None, tuple[_Plan, _Plan]] = MappingProxyType(
            {
                state: (self._plan(mask & ~self.manipulation), self._plan(mask & self.manipulation))
                for state, mask in cand.items()
            }
        )

    def _plan(self, candidates: NDArray[np.bool_]) -> _Plan:
        """The per-frame work for one candidate set: only the sets and terms it needs."""
        gestures = np.flatnonzero(candidates).tolist()
        terms: dict[tuple[int, ...], int] = {}
        for g in gestures:
            for cols in self._terms[g]:
                terms.setdefault(cols, len(terms))
        mfs: dict[int, int] = {}
        for cols in terms:
            for c in cols:
                mfs.setdefault(c, len(mfs))
        gestures_plan = tuple(
            (g, itemgetter(*idx) if idx else None, len(idx) == 1)
            for g in gestures
            for idx in [tuple(terms[c] for c in self._terms[g])]
        )
        sets = tuple(self._mfs[c] for c in mfs)
        # Triangles with a < b < c (every set of the shipped library) take the inline path.
        plain = all(k == "trimf" and p[0] < p[1] < p[2] for _, k, p in sets)
        # Raw glove counts are integers 0..255: each term's value for every count, once.
        tables = tuple(
            (
                self._mfs[cols[0]][0],
                tuple(
                    max(_mf_one(self._mfs[c][1], self._mfs[c][2], float(x)) for c in cols)
                    for x in range(COUNTS)
                ),
            )
            for cols in terms
        )
        return _Plan(
            tables=tables,
            mfs=sets,
            triangles=tuple((j, p[0], p[1], p[2]) for j, _, p in sets) if plain else None,
            terms=tuple(tuple(mfs[c] for c in cols) for cols in terms),
            gestures=gestures_plan,
        )

    # -- batch ---------------------------------------------------------------------------
    def strengths(self, angles: ArrayLike) -> NDArray[np.float64]:
        """(n, 10) joint angles in :data:`~handyman.core.features.ANGLE_INPUTS` order (raw
        counts; a (n, 22) feature matrix works too) → (n, g) posture strengths."""
        x = np.asarray(angles, dtype=np.float64)
        if x.ndim != 2 or x.shape[1] < len(ANGLE_INPUTS):
            raise ValueError(f"angles must have shape (n, {len(ANGLE_INPUTS)}), got {x.shape}")
        m = np.empty((x.shape[0], len(self._mfs)))  # (n, pairs)
        for k, ((j, _, _), mf) in enumerate(zip(self._mfs, self._mf_objects, strict=True)):
            m[:, k] = mf(x[:, j])
        out = np.ones((x.shape[0], len(self.names)))  # (n, g)
        for g, joints in enumerate(self._terms):
            for cols in joints:
                term = m[:, cols[0]] if len(cols) == 1 else m[:, list(cols)].max(axis=1)
                out[:, g] = out[:, g] * term if self._prod else np.minimum(out[:, g], term)
        return out

    def held(self, strengths: ArrayLike, state: str | None = None) -> HeldPostures:
        """Held postures from (n, g) :meth:`strengths`, among the gestures admissible in
        master ``state`` (None: all)."""
        s = np.asarray(strengths, dtype=np.float64)
        candidates = self._candidates[_checked(state)][None, :]  # (1, g)
        over = (s >= self.threshold) & (s > 0.0) & candidates  # (n, g)
        out = []
        for family in (~self.manipulation, self.manipulation):
            f = over & family[None, :]
            one = f.sum(axis=1) == 1
            out.append(np.where(one, np.argmax(f, axis=1), -1).astype(np.intp))
        return HeldPostures(static=out[0], manipulation=out[1])

    # -- one frame -----------------------------------------------------------------------
    def strengths_one(self, angles: Sequence[float]) -> list[float]:
        """One frame's ten angles (Python numbers) → the g posture strengths."""
        strengths = [0.0] * len(self.names)
        for plan in self._plans[None]:
            terms = self._term_values(plan, angles)
            for g, get, single in plan.gestures:
                strengths[g] = self._fold(get, single, terms)
        return strengths

    def held_one(
        self,
        angles: Sequence[float],
        state: str | None = None,
        keep: tuple[int, int] = (-1, -1),
    ) -> tuple[int, int]:
        """One frame → (held static posture, held manipulation posture), gesture indices
        or -1, among the gestures admissible in ``state``.

        ``keep``: per family, the posture held on the previous frame (-1: none). It stays
        held while it still fires (strength > 0) and no other posture of its family
        reaches the threshold: hysteresis, so that a posture resting near the threshold
        does not flicker. With the default, the same answer as :meth:`held`.
        """
        static, manipulation = self._plans[_checked(state)]
        return self.held_family(static, angles, keep[0]), self.held_family(
            manipulation, angles, keep[1]
        )

    def plans(self, state: str | None) -> tuple[_Plan, _Plan]:
        """The (static, manipulation) plans of ``state`` for :meth:`held_family`."""
        return self._plans[_checked(state)]

    def held_family(
        self, plan: _Plan, angles: Sequence[float], keep: int = -1, *, counts: bool = False
    ) -> int:
        """The held posture of one family (a plan from :meth:`plans`), or -1; ``keep`` as
        in :meth:`held_one`. The guard's per-frame path, when it needs one family only.

        ``counts``: the angles are raw glove counts, Python ints in 0..255; their terms are
        then looked up in tables built from the same arithmetic (the same numbers).
        """
        if not plan.gestures:
            return -1
        if counts:
            terms = [table[int(angles[j])] for j, table in plan.tables]
        else:
            terms = self._term_values(plan, angles)
        thr = self.threshold
        found, ambiguous, kept_fires = -1, False, False
        combine = math.prod if self._prod else min
        for g, get, single in plan.gestures:
            v = 1.0 if get is None else get(terms) if single else combine(get(terms))
            if v > 0.0:
                if g == keep:
                    kept_fires = True
                if v >= thr:
                    if found >= 0:
                        ambiguous = True
                    found = g
        if ambiguous:
            return -1
        return keep if found < 0 and kept_fires else found

    @staticmethod
    def _term_values(plan: _Plan, angles: Sequence[float]) -> list[float]:
        if plan.triangles is not None:  # the usual case, inline: no call per set
            m = []
            for j, a, b, c in plan.triangles:
                x = angles[j]
                if x <= a or x >= c:  # most sets, most of the time
                    m.append(0.0)
                elif x == b:
                    m.append(1.0)
                elif x < b:
                    m.append((x - a) / (b - a))
                else:
                    m.append((c - x) / (c - b))
        else:
            m = [_mf_one(kind, p, float(angles[j])) for j, kind, p in plan.mfs]
        return [m[c[0]] if len(c) == 1 else max([m[k] for k in c]) for c in plan.terms]

    def _fold(self, get: Any, single: bool, terms: list[float]) -> float:
        if get is None:
            return 1.0
        if single:
            value: float = get(terms)
            return value
        return math.prod(get(terms)) if self._prod else min(get(terms))


@dataclass(frozen=True)
class _Plan:
    mfs: tuple[tuple[int, str, tuple[float, ...]], ...]  # (angle column, type, params)
    triangles: tuple[tuple[int, float, float, float], ...] | None  # (column, a, b, c)
    terms: tuple[tuple[int, ...], ...]  # per term: indices into mfs (max over them)
    gestures: tuple[tuple[int, Any, bool], ...]  # (gesture, getter of its terms, one term)
    tables: tuple[tuple[int, tuple[float, ...]], ...]  # per term: (angle column, by count)


def _nested(library: GestureLibrary, names: tuple[str, ...]) -> frozenset[tuple[int, int]]:
    """(static, manipulation) index pairs where the manipulation's posture contains the
    static one: every joint the manipulation constrains, the static gesture constrains to
    some of the same labels, so wherever the static posture fires the manipulation's fires
    at least as strongly (each of its terms is a max over more labels, and it has fewer)."""
    g = library.gestures
    return frozenset(
        (i, k)
        for i, s in enumerate(names)
        for k, m in enumerate(names)
        if g[s].motion is None
        and g[m].motion is not None
        and all(
            set(g[s].posture.get(joint) or ()) <= set(labels)
            for joint, labels in g[m].posture.items()
            if labels
        )
    )


def _checked(state: str | None) -> str | None:
    if state is not None and state not in MASTER_STATES:
        raise ValueError(f"unknown master state {state!r} (known: {', '.join(MASTER_STATES)})")
    return state
