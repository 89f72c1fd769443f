"""Fitting the rate sets to a person: the held hand's rate noise, the stroke speeds, the
motion floor and the map of the rate ladder (:mod:`handyman.apps.calibration`, "The rate
sets").
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ...core.features import ANGLE_INPUTS, FEATURE_NAMES, RATE_INPUTS, compute_features
from ...core.fuzzy.system import MembershipFunction, Variable
from ...core.gestures import GestureLibrary
from ..evaluation.expected import motion_threshold
from .postures import _clip_params

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "NOISE_PERCENTILE",
    "RATE_SCALE_LIMITS",
    "SPEED_TO_FOOT",
    "TOP_MARGIN",
    "held_rate_noise",
    "quantum_rate",
]

#: Percentile of the held hand's rates (despiked counts, :func:`despike`) the fitted
#: motion floor must clear: the shipped library's own design rule (docs/gestures.md).
NOISE_PERCENTILE = 99.99
#: A manipulation's stroke speed (90th percentile of its tested joints' rate) over the
#: motion floor: the ratio the earlier shipped ladder was designed with (150 counts/s
#: strokes, floor at 50).
SPEED_TO_FOOT = 3.0
#: How far past this person's fastest recorded stroke rate the rate ladder must reach.
TOP_MARGIN = 1.25
#: Limits of the fitted motion floor over the base library's (1.2 to 12 counts/s for the
#: shipped floor of 4; with its still set only the upper limit can bind).
RATE_SCALE_LIMITS = (0.3, 3.0)


def _tested_rate_columns(lib: GestureLibrary) -> list[int]:
    """Feature columns of the rate inputs some manipulation's rules test."""
    tested = {f"D_{j}" for g in lib.gestures.values() if g.motion for j in g.motion.rates}
    return [FEATURE_NAMES.index(n) for n in RATE_INPUTS if n in tested]


def held_rate_noise(lib: GestureLibrary, samples: Mapping[str, ArrayLike]) -> float | None:
    """The held hand's rate noise, counts/s: the :data:`NOISE_PERCENTILE` percentile of
    ``|rate|`` over the static gestures' frames, on the rate inputs some manipulation of
    ``lib`` tests (only those fire a rule). None when no static gesture is in ``samples``.

    Pass frames computed from despiked counts (:func:`samples_from_recording` does):
    a single one-sample spike of h counts is a rate of about 10·h counts/s for six frames
    of the shipped estimator, and would set this percentile on its own.
    """
    cols = _tested_rate_columns(lib)
    held = [
        np.abs(np.asarray(F, dtype=np.float64)[:, cols]).ravel()
        for n, F in samples.items()
        if lib.gestures[n].is_static
    ]
    if not held or not cols:
        return None
    return float(np.percentile(np.concatenate(held), NOISE_PERCENTILE))


def quantum_rate(rate_hz: float) -> float:
    """The largest ``|rate|`` :func:`handyman.core.features.compute_features` gives for a
    one-count step: what an 8-bit count flipping once (quantisation, a glove's read-out
    hysteresis) looks like to the rate inputs, counts/s."""
    n = max(int(4 * rate_hz), 8)  # long enough for a long estimator window to fill
    raw = np.full((2 * n, len(FEATURE_NAMES)), 128, dtype=np.int64)  # (2n, 22)
    raw[n:] += 1
    rates = compute_features(raw, rate_hz)[n // 2 :, len(ANGLE_INPUTS) :]  # after the start
    return float(np.max(np.abs(rates)))


@dataclass(frozen=True)
class _RateFit:
    noise: float | None
    speeds: dict[str, float]
    floor0: float
    floor: float
    slope: float

    def apply(self, var: Variable) -> tuple[MembershipFunction, ...]:
        """``var``'s sets through ``|v| -> floor + (|v| - floor0) · slope``."""
        lo, hi = var.range
        out = []
        for mf in var.mfs:
            p = [
                v
                if v in (lo, hi)
                else float(np.sign(v)) * (self.floor + (abs(v) - self.floor0) * self.slope)
                for v in mf.params
            ]
            out.append(MembershipFunction(mf.name, mf.type, _clip_params(p, lo, hi)))
        return tuple(out)


def _rate_fit(
    lib: GestureLibrary,
    samples: Mapping[str, NDArray[np.float64]],
    rate_hz: float,
    notes: list[str],
) -> _RateFit:
    """The person's motion floor and stroke speeds, and the rate map that follows."""
    floor0 = motion_threshold(lib)
    held = held_rate_noise(lib, samples)
    quantum = quantum_rate(rate_hz)
    noise = None if held is None else max(held, quantum)
    speeds: dict[str, float] = {}
    fastest = 0.0
    for name, F in samples.items():
        motion = lib.gestures[name].motion
        if motion is not None:
            cols = [FEATURE_NAMES.index(f"D_{j}") for j in motion.rates]
            r = np.abs(F[:, cols])  # (n, j)
            speeds[name] = float(np.percentile(r.min(axis=1), 90))
            fastest = max(fastest, float(np.percentile(r.max(axis=1), 99)))
    same = _RateFit(noise, speeds, floor0, floor0, 1.0)
    if noise is None or not speeds:
        notes.append("rates: not fitted (needs held postures and manipulations recorded)")
        return same
    if floor0 <= 0.0:
        notes.append("rates: not fitted (a base rate set reaches 0: no motion floor to move)")
        return same
    slowest = min(speeds, key=lambda n: speeds[n])
    var = lib.inputs[len(ANGLE_INPUTS)]
    # A still set (covering 0) is the estimator's own "at rest": the floor is its foot
    # and never goes below it (the map keeps still and moving sets apart).
    lowest = floor0 if any(mf.params[0] < 0 < mf.params[-1] for mf in var.mfs) else 0.0
    floor = max(noise, lowest, min(floor0, speeds[slowest] / SPEED_TO_FOOT))
    lo_s, hi_s = RATE_SCALE_LIMITS
    if not lo_s <= floor / floor0 <= hi_s:
        notes.append(
            f"rates: fitted floor {floor:.1f} is outside {lo_s:g}..{hi_s:g} times the base "
            f"floor {floor0:g}; clipped"
        )
        floor = min(max(floor, lo_s * floor0), hi_s * floor0)
    slope = floor / floor0
    edge = min(abs(v) for v in var.range)
    top = max(abs(v) for mf in var.mfs for v in mf.params)  # the ladder's outer end
    want = min(TOP_MARGIN * fastest, edge)
    if top < edge and top > floor0 and floor + (top - floor0) * slope < want:
        slope = (want - floor) / (top - floor0)
        notes.append(
            f"rates: ladder stretched to end at {want:.0f} counts/s ({TOP_MARGIN:g} x the "
            f"fastest stroke rate, {fastest:.0f})"
        )
    notes.append(
        f"rates: motion floor {floor0:g} -> {floor:.1f} counts/s (held hand's rate noise "
        f"{noise:.1f} counts/s at {NOISE_PERCENTILE:g} %, despiked, at least {quantum:.1f} for "
        f"a one-count step; slowest manipulation {slowest} {speeds[slowest]:.0f} counts/s)"
    )
    if noise > speeds[slowest] / SPEED_TO_FOOT:
        notes.append(
            f"rates: the floor stays above the held hand's noise, less than "
            f"{SPEED_TO_FOOT:g} times below "
            f"{slowest}'s speed: perform {slowest} faster to make it easier to recognise"
        )
    return _RateFit(noise, speeds, floor0, floor, slope)
