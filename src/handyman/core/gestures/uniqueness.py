"""The uniqueness proof (``handyman gestures check``): how strongly two gestures can fire
on one frame, exactly, from the membership functions, and a frame that attains it.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..fuzzy.system import MembershipFunction, Variable
from .model import PIECEWISE_LINEAR, GestureLibrary, _core_centre

__all__ = [
    "DEFAULT_THRESHOLD",
    "OverlapReport",
    "Witness",
    "check_uniqueness",
    "overlap_point",
    "set_overlap",
    "witness_frame",
]

#: Default of ``handyman gestures check``: the largest joint firing strength two gestures
#: admissible in one state may reach. Neighbouring Table 3.2 sets cross at up to 0.128
#: (PBase "5"/"45"), gestures that share a label reach 1.
DEFAULT_THRESHOLD = 0.15

Array = NDArray[np.float64]


def _breakpoints(mf: MembershipFunction) -> Array:
    """The sorted distinct breakpoints of a trimf/trapmf set (its support's ends among
    them)."""
    return np.unique(np.asarray(mf.params, dtype=np.float64))


def set_overlap(a: MembershipFunction, b: MembershipFunction) -> float:
    """``max_x min(mu_a(x), mu_b(x))``, exactly, for two trimf/trapmf sets.

    Both sets are piecewise linear and continuous on their closed supports (a MATLAB
    shoulder jumps only at the support's edge), so on the supports' intersection
    ``min(mu_a, mu_b)`` is piecewise linear and concave between breakpoints: the maximum
    is at a breakpoint of either set or where the two cross between breakpoints.
    """
    return overlap_point(a, b)[1]


def overlap_point(a: MembershipFunction, b: MembershipFunction) -> tuple[float, float]:
    """``(x, value)``: where ``min(mu_a, mu_b)`` is largest, and that value (see
    :func:`set_overlap`). For disjoint sets the value is 0 and ``x`` a support edge."""
    for mf in (a, b):
        if mf.type not in PIECEWISE_LINEAR:
            raise ValueError(f"exact overlap needs trimf/trapmf, got {mf.type}")
    ax, bx = _breakpoints(a), _breakpoints(b)
    lo, hi = max(ax[0], bx[0]), min(ax[-1], bx[-1])
    if lo > hi:
        return float(lo), 0.0

    # Degrees from the sets themselves (MATLAB's formulas, ratios of differences): an
    # interpolation through the knots divides by the knots' spacing, which overflows when
    # two knots are a subnormal distance apart.
    inner = [k[(k > lo) & (k < hi)] for k in (ax, bx)]
    pts = np.unique(np.concatenate([[lo, hi], *inner]))
    d = a(pts) - b(pts)
    cand = [pts]
    if len(pts) > 1:
        d0, d1 = d[:-1], d[1:]
        cross = (d0 * d1) < 0
        t = d0[cross] / (d0[cross] - d1[cross])
        cand.append(pts[:-1][cross] + t * (pts[1:][cross] - pts[:-1][cross]))
    x = np.concatenate(cand)
    both = np.minimum(a(x), b(x))
    k = int(np.argmax(both))
    return float(x[k]), float(both[k])


def _overlap_tables(inputs: Sequence[Variable]) -> list[Array]:
    """Per input, (k+1, k+1) table of set overlaps; index 0 is don't care (overlap = the
    other set's height, 1 for these normal sets)."""
    tables = []
    for v in inputs:
        k = len(v.mfs)
        t = np.ones((k + 1, k + 1))
        for i, j in itertools.product(range(k), repeat=2):
            t[i + 1, j + 1] = set_overlap(v.mfs[i], v.mfs[j])
        tables.append(t)
    return tables


@dataclass(frozen=True)
class Witness:
    """Where two gestures come closest to firing together.

    Attributes:
        input: the input that limits the best rule pair: where the two are told apart.
        value: the pair's overlap (the best rule pair's joint strength).
        rules: indices of the two rules in :meth:`GestureLibrary.rules_for` of each gesture.
    """

    input: str
    value: float
    rules: tuple[int, int]


@dataclass(frozen=True)
class OverlapReport:
    """Result of :func:`check_uniqueness`.

    Attributes:
        names: gesture names, the order of the matrix rows and columns.
        matrix: (g, g) largest strength with which both gestures of a pair can fire on one
            frame (1 on the diagonal).
        shared: (g, g) True where the two gestures are admissible in a common state.
        threshold: the largest value a shared pair may reach.
        witness: for each pair (a, b), a before b in ``names``, with a positive value.
    """

    names: tuple[str, ...]
    matrix: Array
    shared: NDArray[np.bool_]
    threshold: float
    witness: Mapping[tuple[str, str], Witness] = field(hash=False)

    def value(self, a: str, b: str) -> float:
        """The overlap of gestures ``a`` and ``b``."""
        return float(self.matrix[self.names.index(a), self.names.index(b)])

    @property
    def violations(self) -> list[tuple[str, str, float]]:
        """Pairs admissible in a common state whose overlap exceeds the threshold."""
        out = []
        for i, j in itertools.combinations(range(len(self.names)), 2):
            if self.shared[i, j] and self.matrix[i, j] > self.threshold:
                out.append((self.names[i], self.names[j], float(self.matrix[i, j])))
        return out

    @property
    def ok(self) -> bool:
        """True when no shared pair exceeds the threshold."""
        return not self.violations

    def worst(self, *, shared_only: bool = True) -> tuple[str, str] | None:
        """The pair with the largest overlap (sharing a state, unless ``shared_only`` is
        False), or None when every such pair is disjoint."""
        best: tuple[float, str, str] | None = None
        for (a, b), w in self.witness.items():
            if shared_only and not self.shared[self.names.index(a), self.names.index(b)]:
                continue
            if best is None or w.value > best[0]:
                best = (w.value, a, b)
        return None if best is None else (best[1], best[2])

    def max_shared(self) -> float:
        """Largest overlap among pairs admissible in a common state (0 if none)."""
        off = self.shared & ~np.eye(len(self.names), dtype=bool)
        return float(self.matrix[off].max()) if off.any() else 0.0

    def max_any(self) -> float:
        """Largest overlap among all pairs, shared state or not."""
        off = ~np.eye(len(self.names), dtype=bool)
        return float(self.matrix[off].max()) if off.any() else 0.0


def check_uniqueness(lib: GestureLibrary, threshold: float = DEFAULT_THRESHOLD) -> OverlapReport:
    """For every pair of gestures, the largest strength with which both can fire on one frame.

    Rules are AND (min) over inputs treated as independent, so for rules r, s the largest
    common strength is ``min_i max_x min(mu_ri(x), mu_si(x))`` (a don't-care term is 1),
    and a pair's value is its maximum over rule pairs. The per-set overlap is exact
    (:func:`set_overlap`). Treating the inputs as independent can only over-estimate, so
    a pair under the threshold is proven to stay under it on every frame; the bound is
    attained by :func:`witness_frame`.
    """
    names = lib.names
    tables = _overlap_tables(lib.inputs)
    codes = {n: _codes(lib, n) for n in names}
    g = len(names)
    matrix = np.eye(g)
    witness: dict[tuple[str, str], Witness] = {}
    for i, j in itertools.combinations(range(g), 2):
        a, b = codes[names[i]], codes[names[j]]  # (ra, 22), (rb, 22)
        per_input = np.stack(
            [tables[k][a[:, k][:, None], b[:, k][None, :]] for k in range(len(tables))]
        )  # (22, ra, rb)
        joint = per_input.min(axis=0)  # (ra, rb)
        ra, rb = np.unravel_index(int(np.argmax(joint)), joint.shape)
        value = float(joint[ra, rb])
        matrix[i, j] = matrix[j, i] = value
        if value > 0:
            k = int(np.argmin(per_input[:, ra, rb]))
            witness[(names[i], names[j])] = Witness(lib.inputs[k].name, value, (int(ra), int(rb)))
    shared = np.array(
        [
            [bool(set(lib.gestures[p].admissible) & set(lib.gestures[q].admissible)) for q in names]
            for p in names
        ]
    )
    return OverlapReport(names, matrix, shared, float(threshold), witness)


def _codes(lib: GestureLibrary, name: str) -> NDArray[np.intp]:
    return np.array([r.antecedent for r in lib.rules_for(name)], dtype=np.intp)


def witness_frame(lib: GestureLibrary, report: OverlapReport, a: str, b: str) -> Array:
    """A (22,) feature frame on which gestures ``a`` and ``b`` both fire with the strength
    ``report`` gives for the pair: the bound is attained, not just an upper limit.

    Each input takes the point where the best rule pair's two sets overlap most (the peak
    of the one set when the other rule does not care; the neutral value, or rate 0, when
    neither does).

    Raises:
        ValueError: the two gestures cannot fire together (overlap 0).
    """
    key = (a, b) if (a, b) in report.witness else (b, a)
    if key not in report.witness:
        raise ValueError(f"{a} and {b} cannot fire on the same frame")
    w = report.witness[key]
    ra = lib.rules_for(key[0])[w.rules[0]].antecedent
    rb = lib.rules_for(key[1])[w.rules[1]].antecedent
    x = np.zeros(len(lib.inputs))
    for k, (var, ca, cb) in enumerate(zip(lib.inputs, ra, rb, strict=True)):
        if ca and cb:
            x[k] = overlap_point(var.mfs[ca - 1], var.mfs[cb - 1])[0]
        elif ca or cb:
            x[k] = _core_centre(var.mfs[max(ca, cb) - 1])
        elif var.name in lib.neutral:
            x[k] = lib.neutral[var.name]
    return x
