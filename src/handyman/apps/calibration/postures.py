"""Fitting one angle joint's sets to a person: gain and offset (step 1), coverage of each
recorded label's range (step 2), and the blend between base, step 1 and step 2 that a
back-off walks (:mod:`handyman.apps.calibration`, steps 1 to 3).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ...core.features import ANGLE_INPUTS
from ...core.fuzzy.system import MembershipFunction, Variable
from ...core.gestures import GestureLibrary

__all__ = ["COVER", "GAIN_LIMITS", "MARGIN"]

#: Membership a recorded value must at least have in its label's fitted set. Any
#: membership above 0 fires the set; this keeps a recorded value off the set's foot.
COVER = 0.1
#: Counts added on both sides of a label's recorded range before it is covered: another
#: session of the same person holds a posture about this much differently (the virtual
#: operator's trial-to-trial spread is 1.5 counts σ, its slow drift up to 3 counts).
MARGIN = 5.0
#: Limits of a joint's fitted gain; beyond them the recording is not of the gestures asked.
GAIN_LIMITS = (0.25, 4.0)
_QUANTILES = (0.5, 99.5)
_SHIFT_EPS = 1e-6  # counts


def _core(params: Sequence[float]) -> tuple[float, float]:
    """(left, right) end of a trimf/trapmf core."""
    return (params[1], params[1]) if len(params) == 3 else (params[1], params[2])


def _clip_params(params: Sequence[float], lo: float, hi: float) -> tuple[float, ...]:
    return tuple(float(min(max(p, lo), hi)) for p in params)


def _mu(params: Sequence[float], x: NDArray[np.float64]) -> NDArray[np.float64]:
    return MembershipFunction("x", "trimf" if len(params) == 3 else "trapmf", tuple(params))(x)


def _cover(
    params: Sequence[float], lo: float, hi: float, rng: tuple[float, float]
) -> tuple[float, ...]:
    """Step 2: ``params`` changed as little as possible so that all of [lo, hi] has
    membership >= COVER: unchanged if it does already, else shifted, else centred on
    [lo, hi] and widened; clipped to ``rng``."""
    left, right = _core(params)
    a, d = params[0], params[-1]
    # A shift t keeps the shape. mu(lo) >= COVER needs t <= t_max (lo on the rising side
    # or the core; on the falling side mu(hi) <= mu(lo) binds), mu(hi) >= COVER t >= t_min.
    t_max = lo - a - COVER * (left - a)
    t_min = hi - d + COVER * (d - right)
    if t_min <= 0.0 <= t_max:
        return _clip_params(params, *rng)
    # Stop a hair inside the bound: a shoulder (a == b) shifted exactly onto lo by a
    # rounded t could miss it.
    t_min, t_max = t_min + _SHIFT_EPS, t_max - _SHIFT_EPS
    if t_min <= t_max:
        t = min(max(0.0, t_min), t_max)
        return _clip_params([v + t for v in params], *rng)
    shift = (lo + hi) / 2.0 - (left + right) / 2.0
    p = [v + shift for v in params]
    left, right = left + shift, right + shift
    if lo < left:
        p[0] = min(p[0], (lo - COVER * left) / (1.0 - COVER))
    if hi > right:
        p[-1] = max(p[-1], (hi - COVER * right) / (1.0 - COVER))
    return _clip_params(p, *rng)


def _blend(
    base: Sequence[float], step1: Sequence[float], step2: Sequence[float], level: float
) -> tuple[float, ...]:
    if level >= 1.0:
        t = level - 1.0
        return tuple(s1 + t * (s2 - s1) for s1, s2 in zip(step1, step2, strict=True))
    return tuple(b + level * (s1 - b) for b, s1 in zip(base, step1, strict=True))


@dataclass
class _JointPlan:
    gain: float
    offset: float
    labels: tuple[str, ...]
    base: list[tuple[float, ...]]
    step1: list[tuple[float, ...]]
    step2: list[tuple[float, ...]]


def _fit_joint(
    var: Variable,
    lib: GestureLibrary,
    samples: Mapping[str, NDArray[np.float64]],
    notes: list[str],
) -> _JointPlan:
    col = ANGLE_INPUTS.index(var.name)
    labels = [mf.name for mf in var.mfs]
    base = [mf.params for mf in var.mfs]
    rng = var.range
    single: dict[str, list[NDArray[np.float64]]] = {lbl: [] for lbl in labels}
    multi: list[tuple[tuple[str, ...], NDArray[np.float64]]] = []
    for name, F in samples.items():
        accepted = lib.gestures[name].posture.get(var.name)
        if not accepted:
            continue
        x = F[:, col]
        if len(accepted) == 1:
            single[accepted[0]].append(x)
        else:
            multi.append((accepted, x))
    # Step 1: a line through (base core centre, recorded centre) of each recorded label.
    pts = [
        (sum(_core(base[labels.index(lbl)])) / 2.0, float(np.mean([np.median(x) for x in xs])))
        for lbl, xs in single.items()
        if xs
    ]
    used = tuple(lbl for lbl, xs in single.items() if xs)
    gain, offset = 1.0, 0.0
    if len(pts) >= 2:
        bx, ux = np.array(pts).T
        gain = float(np.polyfit(bx, ux, 1)[0])
        lo_g, hi_g = GAIN_LIMITS
        if not lo_g <= gain <= hi_g:
            notes.append(
                f"{var.name}: fitted gain {gain:.2f} is outside {lo_g:g}..{hi_g:g}; clipped"
            )
            gain = min(max(gain, lo_g), hi_g)
        offset = float(np.mean(ux - gain * bx))
    elif pts:
        offset = pts[0][1] - pts[0][0]
    step1 = [_clip_params([gain * v + offset for v in p], *rng) for p in base]
    # Step 2: cover each label's recorded range; several accepted labels: the best holder.
    pooled: dict[str, list[NDArray[np.float64]]] = {lbl: list(xs) for lbl, xs in single.items()}
    for accepted, x in multi:
        idx = [labels.index(lbl) for lbl in accepted]
        mu = np.stack([_mu(step1[i], x) for i in idx])  # (k, n)
        best = np.argmax(mu, axis=0)
        for k, lbl in enumerate(accepted):
            if np.any(best == k):
                pooled[lbl].append(x[best == k])
    step2 = list(step1)
    for i, lbl in enumerate(labels):
        xs = [x for x in pooled[lbl] if len(x)]
        if not xs:
            continue
        lo = min(float(np.percentile(x, _QUANTILES[0])) for x in xs) - MARGIN
        hi = max(float(np.percentile(x, _QUANTILES[1])) for x in xs) + MARGIN
        step2[i] = _cover(step1[i], lo, hi, rng)
    return _JointPlan(gain, offset, used, base, step1, step2)
