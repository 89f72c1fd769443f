""":func:`calibrate`: fit a base library to one person's recorded gestures, joint by joint
and the rate sets, backing off joints until the uniqueness proof holds, and keep each
part only where it recognises the recorded frames no worse (the method:
:mod:`handyman.apps.calibration`).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from ...core.features import ANGLE_INPUTS, FEATURE_NAMES, RATE_INPUTS
from ...core.fuzzy.system import MembershipFunction, Variable
from ...core.gestures import DEFAULT_THRESHOLD, GestureLibrary, check_uniqueness, set_overlap
from .postures import _blend, _fit_joint, _JointPlan
from .rates import _rate_fit, _RateFit
from .result import Calibration, JointFit, SetChange
from .scoring import _weighted, recall

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = ["calibrate"]

_LEVELS = (2.0, 1.75, 1.5, 1.25, 1.0, 0.75, 0.5, 0.25, 0.0)  # base=0, step 1=1, step 2=2


def _build(
    base: GestureLibrary,
    joints: Mapping[str, _JointPlan],
    levels: Mapping[str, float],
    rates: _RateFit | None,
    description: str,
) -> GestureLibrary:
    """The library with the joints' sets at ``levels`` and the rate sets through
    ``rates`` (None: the base library's)."""
    inputs = []
    neutral = dict(base.neutral)
    for var in base.inputs:
        jp = joints.get(var.name)
        if jp is not None:
            level = levels[var.name]
            mfs = tuple(
                MembershipFunction(mf.name, mf.type, _blend(b, s1, s2, level))
                for mf, b, s1, s2 in zip(var.mfs, jp.base, jp.step1, jp.step2, strict=True)
            )
            # Don't-care joints' comfortable value, in this glove's counts (prototypes).
            b = base.neutral[var.name]
            mapped = b + min(level, 1.0) * (jp.gain * b + jp.offset - b)
            neutral[var.name] = min(max(mapped, var.range[0]), var.range[1])
            inputs.append(Variable(var.name, var.range, mfs))
        elif var.name in RATE_INPUTS and rates is not None:
            inputs.append(Variable(var.name, var.range, rates.apply(var)))
        else:
            inputs.append(var)
    return GestureLibrary(
        name=base.name,
        inputs=tuple(inputs),
        output=base.output,
        gestures=base.gestures,
        neutral=neutral,
        description=description,
        source="<calibrated>",
    )


def _joint_overlap(lib: GestureLibrary, a: str, b: str, joint: str) -> float:
    """Largest overlap of gestures ``a`` and ``b``'s accepted sets on ``joint`` (1 when
    either does not care)."""
    la, lb = lib.gestures[a].posture.get(joint), lib.gestures[b].posture.get(joint)
    if not la or not lb:
        return 1.0
    sets = {mf.name: mf for mf in lib.inputs[ANGLE_INPUTS.index(joint)].mfs}
    return max(set_overlap(sets[x], sets[y]) for x, y in itertools.product(la, lb))


def _separating_joints(base: GestureLibrary, a: str, b: str, threshold: float) -> list[str]:
    """Angle joints on which the base library keeps gestures ``a`` and ``b`` apart."""
    return [j for j in ANGLE_INPUTS if _joint_overlap(base, a, b, j) <= threshold]


def calibrate(
    base: GestureLibrary,
    samples: Mapping[str, ArrayLike],
    *,
    threshold: float = DEFAULT_THRESHOLD,
    who: str = "",
    rate_hz: float = 90.0,
) -> Calibration:
    """Fit ``base`` to one person's recorded gestures (the method:
    :mod:`handyman.apps.calibration`).

    Args:
        base: the library to start from.
        samples: gesture name -> (n, 22) feature frames (:func:`handyman.core.features.
            compute_features` order, from despiked counts: :func:`samples_from_recording`)
            recorded while the person held or performed it; any subset of the library's
            gestures.
        threshold: the uniqueness threshold the user library must keep.
        who: words for the user library's description (e.g. the glove URL).
        rate_hz: the frames' rate, Hz (for :func:`quantum_rate`).

    Returns:
        The frozen :class:`Calibration`.

    Raises:
        ValueError: no samples, an unknown gesture, or frames of the wrong shape.
    """
    if not samples:
        raise ValueError("calibration needs the frames of at least one gesture")
    frames: dict[str, NDArray[np.float64]] = {}
    for name, F in samples.items():
        if name not in base.gestures:
            raise ValueError(f"unknown gesture {name!r} (library: {', '.join(base.names)})")
        X = np.asarray(F, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != len(FEATURE_NAMES) or len(X) == 0:
            raise ValueError(
                f"{name}: features must have shape (n, {len(FEATURE_NAMES)}), n > 0; got {X.shape}"
            )
        if not np.isfinite(X).all():
            raise ValueError(f"{name}: features must be finite")
        frames[name] = X
    notes: list[str] = []
    joints = {
        v.name: _fit_joint(v, base, frames, notes) for v in base.inputs if v.name in ANGLE_INPUTS
    }
    rates = _rate_fit(base, frames, rate_hz, notes)
    description = f"{base.description} -- calibrated" + (f" for {who}" if who else "")
    levels = dict.fromkeys(joints, _LEVELS[0])
    backed: dict[str, list[str]] = {}
    # Pairs the base library itself lets overlap are not calibration's to fix.
    base_report = check_uniqueness(base, threshold)
    known = {(a, b) for a, b, _ in base_report.violations}
    if known:
        notes.append(
            "the base library fails its own uniqueness check for "
            + ", ".join(f"{a}/{b}" for a, b in sorted(known))
        )
    while True:
        lib = _build(base, joints, levels, rates, description)
        report = check_uniqueness(lib, threshold)
        violations = [(a, b) for a, b, _ in report.violations if (a, b) not in known]
        moved = False
        for a, b in violations:
            # Any one separating joint back under the threshold parts the pair: take
            # the one that is closest to it.
            room = [j for j in _separating_joints(base, a, b, threshold) if levels[j] > 0]
            if room:
                j = min(room, key=lambda j: _joint_overlap(lib, a, b, j))
                levels[j] = _LEVELS[_LEVELS.index(levels[j]) + 1]
                backed.setdefault(j, []).append(f"{a}/{b}")
                moved = True
        if not moved:
            # With the shipped library only an empty list gets here: a pair's separating
            # joints at level 0 hold the base sets, whose overlap is under the threshold.
            # A base whose rules tell a pair apart on no single joint can leave some.
            break
    for j, pairs in backed.items():
        notes.append(
            f"{j}: backed off to level {levels[j]:g} of 2 to keep "
            f"{', '.join(dict.fromkeys(pairs))} apart"
        )
    # Every library is scored on the same frames: a manipulation's while its tested
    # joints move faster than the lower floor (strictly: a set's foot fires 0), so a
    # floor is credited with the strokes it gains and charged with those it loses.
    moving = float(np.nextafter(min(rates.floor, rates.floor0), np.inf))
    same_rates = rates.floor == rates.floor0 and rates.slope == 1.0
    postures = lib if same_rates else _build(base, joints, levels, None, description)
    before, counted = recall(base, frames, threshold=moving)
    after, _ = recall(lib, frames, threshold=moving)
    fitted = after if same_rates else recall(postures, frames, threshold=moving)[0]
    score = {k: _weighted(r, counted) for k, r in (("base", before), ("p", fitted), ("r", after))}
    kept, fitted_rates = True, False
    if violations:
        notes.append(
            "could not keep "
            + ", ".join(f"{a}/{b}" for a, b in violations)
            + " apart by backing off one joint: base kept"
        )
    elif max(score["p"], score["r"]) < score["base"]:
        notes.append(
            f"the fitted library recognised the recorded frames worse ({score['base']:.3f} "
            f"with the base library, {max(score['p'], score['r']):.3f} fitted): base kept"
        )
    else:
        kept = False
        fitted_rates = same_rates or score["r"] >= score["p"]
        if not fitted_rates:
            notes.append(
                f"the fitted rate sets recognised the recorded frames worse ({score['r']:.3f}, "
                f"{score['p']:.3f} with the base rate sets): base rate sets kept"
            )
            lib, after = postures, fitted
    if kept:
        lib, after, report = base, before, base_report
    changes = tuple(
        SetChange(vb.name, mb.name, mb.params, mu.params)
        for vb, vu in zip(base.inputs, lib.inputs, strict=True)
        for mb, mu in zip(vb.mfs, vu.mfs, strict=True)
        if mb.params != mu.params and (vb.name in ANGLE_INPUTS or vb.name == RATE_INPUTS[0])
    )
    fits = {
        j: JointFit(j, jp.gain, jp.offset, jp.labels, 0.0 if kept else levels[j])
        for j, jp in joints.items()
    }
    return Calibration(
        library=lib,
        base=base,
        recall_before=before,
        recall_after=after,
        frames=counted,
        joints=fits,
        noise=rates.noise,
        speeds=rates.speeds,
        rate_floor=(rates.floor0, rates.floor if fitted_rates else rates.floor0),
        rate_slope=rates.slope if fitted_rates else 1.0,
        rates_fitted=fitted_rates,
        changes=changes,
        notes=tuple(notes),
        kept_base=kept,
        overlap=(base_report.max_shared(), report.max_shared()),
        threshold=threshold,
    )
