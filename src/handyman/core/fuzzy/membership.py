"""Membership functions with MATLAB Fuzzy Logic Toolbox semantics.

Each function takes ``x`` (any shape) and the parameters in MATLAB's order and returns
the membership degree with the shape of ``x``. Edge cases follow MathWorks' legacy
``fis.c`` (see ``docs/fuzzy-engine.md``): for example ``trimf`` with ``a == b`` is 1 at
``x == a`` and 0 for ``x < a`` (a left shoulder that does not extend past ``a``).

Parameter validity (``a <= b <= c`` for ``trimf`` and so on) is checked by
:func:`check_params`, not by the evaluators, so the hot path stays branch-free.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["MF_TYPES", "PARAM_COUNTS", "check_params", "evaluate_mf"]

Array = NDArray[np.float64]


def _div(num: Array, den: float) -> Array:
    # Only called where den != 0 (guarded by the callers' edge-case branches).
    return num / den


def trimf(x: Array, a: float, b: float, c: float) -> Array:
    """Triangle with feet ``a``, ``c`` and peak ``b``."""
    y = np.zeros_like(x)
    if a == b == c:
        y[x == a] = 1.0
        return y
    if a != b:
        m = (a < x) & (x < b)
        y[m] = _div(x[m] - a, b - a)
    if b != c:
        m = (b < x) & (x < c)
        y[m] = _div(c - x[m], c - b)
    y[x == b] = 1.0
    return y


def trapmf(x: Array, a: float, b: float, c: float, d: float) -> Array:
    """Trapezoid with feet ``a``, ``d`` and shoulders ``b``, ``c``."""
    y1 = np.ones_like(x)
    y1[x < a] = 0.0
    if a != b:
        m = (a <= x) & (x < b)
        y1[m] = _div(x[m] - a, b - a)
    y2 = np.ones_like(x)
    y2[x > d] = 0.0
    if c != d:
        m = (c < x) & (x <= d)
        y2[m] = _div(d - x[m], d - c)
    return np.minimum(y1, y2)


def gaussmf(x: Array, sigma: float, c: float) -> Array:
    """Gaussian; note MATLAB's order: sigma first, then centre."""
    out: Array = np.exp(-((x - c) ** 2) / (2.0 * sigma**2))
    return out


def gauss2mf(x: Array, s1: float, c1: float, s2: float, c2: float) -> Array:
    """Two-sided Gaussian: left flank gauss(s1, c1), right flank gauss(s2, c2)."""
    left = np.where(x >= c1, 1.0, gaussmf(x, s1, c1))
    right = np.where(x <= c2, 1.0, gaussmf(x, s2, c2))
    out: Array = left * right
    return out


def gbellmf(x: Array, a: float, b: float, c: float) -> Array:
    """Generalised bell ``1 / (1 + |(x - c) / a|^(2b))``."""
    t = np.abs((x - c) / a)
    with np.errstate(divide="ignore", over="ignore"):
        p = t ** (2.0 * b)
    # fis.c at x == c: 0.5 if b == 0, 0 if b < 0 (0**negative is inf), else 1.
    out: Array = 1.0 / (1.0 + p)
    return out


def _sig(x: Array, a: float, c: float) -> Array:
    with np.errstate(over="ignore"):
        out: Array = 1.0 / (1.0 + np.exp(-a * (x - c)))
        return out


def sigmf(x: Array, a: float, c: float) -> Array:
    """Sigmoid ``1 / (1 + exp(-a (x - c)))``."""
    return _sig(x, a, c)


def dsigmf(x: Array, a1: float, c1: float, a2: float, c2: float) -> Array:
    """Absolute difference of two sigmoids."""
    out: Array = np.abs(_sig(x, a1, c1) - _sig(x, a2, c2))
    return out


def psigmf(x: Array, a1: float, c1: float, a2: float, c2: float) -> Array:
    """Product of two sigmoids."""
    return _sig(x, a1, c1) * _sig(x, a2, c2)


def smf(x: Array, a: float, b: float) -> Array:
    """S-shaped spline from 0 at ``a`` to 1 at ``b`` (a step at the midpoint if a >= b)."""
    if a >= b:
        return np.where(x >= (a + b) / 2.0, 1.0, 0.0)
    y = np.zeros_like(x)
    mid = (a + b) / 2.0
    m1 = (a < x) & (x <= mid)
    y[m1] = 2.0 * ((x[m1] - a) / (b - a)) ** 2
    m2 = (mid < x) & (x <= b)
    y[m2] = 1.0 - 2.0 * ((b - x[m2]) / (b - a)) ** 2
    y[x > b] = 1.0
    return y


def zmf(x: Array, a: float, b: float) -> Array:
    """Z-shaped spline from 1 at ``a`` to 0 at ``b`` (a step at the midpoint if a >= b)."""
    if a >= b:
        return np.where(x <= (a + b) / 2.0, 1.0, 0.0)
    y = np.ones_like(x)
    mid = (a + b) / 2.0
    m1 = (a <= x) & (x <= mid)
    y[m1] = 1.0 - 2.0 * ((x[m1] - a) / (b - a)) ** 2
    m2 = (mid < x) & (x <= b)
    y[m2] = 2.0 * ((b - x[m2]) / (b - a)) ** 2
    y[x > b] = 0.0
    return y


def pimf(x: Array, a: float, b: float, c: float, d: float) -> Array:
    """Pi-shaped: ``smf(x; a, b) * zmf(x; c, d)``."""
    return smf(x, a, b) * zmf(x, c, d)


_EVALUATORS: dict[str, Callable[..., Array]] = {
    "trimf": trimf,
    "trapmf": trapmf,
    "gaussmf": gaussmf,
    "gauss2mf": gauss2mf,
    "gbellmf": gbellmf,
    "sigmf": sigmf,
    "dsigmf": dsigmf,
    "psigmf": psigmf,
    "smf": smf,
    "zmf": zmf,
    "pimf": pimf,
}

#: Number of parameters of each input/Mamdani-output MF type.
PARAM_COUNTS: dict[str, int] = {
    "trimf": 3,
    "trapmf": 4,
    "gaussmf": 2,
    "gauss2mf": 4,
    "gbellmf": 3,
    "sigmf": 2,
    "dsigmf": 4,
    "psigmf": 4,
    "smf": 2,
    "zmf": 2,
    "pimf": 4,
}

#: MF types that can be evaluated on an input (Sugeno ``constant``/``linear`` are extra).
MF_TYPES: tuple[str, ...] = tuple(sorted(_EVALUATORS))


def check_params(mf_type: str, params: Sequence[float]) -> str | None:
    """Return a description of what is wrong with ``params`` for ``mf_type``, or None.

    The parameter *count* is checked by the caller (it differs for Sugeno outputs);
    this checks the values, with the same rules as MATLAB / legacy fis.c.
    """
    p = [float(v) for v in params]
    if not all(np.isfinite(p)):
        return f"{mf_type} parameters must be finite, got {p}"
    if mf_type == "trimf" and not (p[0] <= p[1] <= p[2]):
        return f"trimf needs a <= b <= c, got [{p[0]:g} {p[1]:g} {p[2]:g}]"
    if mf_type == "trapmf" and not (p[0] <= p[1] <= p[2] <= p[3]):
        return f"trapmf needs a <= b <= c <= d, got [{p[0]:g} {p[1]:g} {p[2]:g} {p[3]:g}]"
    if mf_type == "gaussmf" and p[0] == 0:
        return "gaussmf sigma must not be 0"
    if mf_type == "gauss2mf" and (p[0] == 0 or p[2] == 0):
        return "gauss2mf sigmas must not be 0"
    if mf_type == "gbellmf" and p[0] == 0:
        return "gbellmf width a must not be 0"
    return None


def evaluate_mf(mf_type: str, params: Sequence[float], x: ArrayLike) -> Array:
    """Evaluate one membership function at ``x`` (any shape), returning float64."""
    try:
        fn = _EVALUATORS[mf_type]
    except KeyError:
        raise ValueError(f"unknown membership function type {mf_type!r}") from None
    arr = np.asarray(x, dtype=np.float64)
    flat = np.atleast_1d(arr).astype(np.float64, copy=True)
    y = fn(flat, *[float(v) for v in params])
    return y.reshape(arr.shape)
