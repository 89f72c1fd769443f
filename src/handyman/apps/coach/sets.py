"""Where a fuzzy set's support, core and peak lie: the geometry the advice is measured in."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ...core.fuzzy.system import MembershipFunction


def _support(mf: MembershipFunction) -> tuple[float, float]:
    p = mf.params
    return float(p[0]), float(p[-1])


def _core(mf: MembershipFunction) -> tuple[float, float]:
    p = mf.params
    return (float(p[1]), float(p[1])) if mf.type == "trimf" else (float(p[1]), float(p[2]))


def _goal(mf: MembershipFunction, x: float) -> float:
    """The whole count nearest to ``x`` with positive membership (x outside the support).
    An open edge (a < b) has degree 0 at the edge; a shoulder (a == b) has degree 1."""
    p = mf.params
    lo, hi = float(p[0]), float(p[-1])
    if x <= lo:
        return lo if p[0] == p[1] else float(math.floor(lo) + 1)
    return hi if p[-1] == p[-2] else float(math.ceil(hi) - 1)


def _peak(mf: MembershipFunction) -> float:
    lo, hi = _core(mf)
    return (lo + hi) / 2.0


def _distance(x: float, interval: tuple[float, float]) -> float:
    lo, hi = interval
    return lo - x if x < lo else (x - hi if x > hi else 0.0)
