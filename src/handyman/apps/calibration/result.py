"""What :func:`~handyman.apps.calibration.calibrate` returns: the fit, per joint and per set,
and the recall before and after.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from ...core.gestures import DEFAULT_THRESHOLD, GestureLibrary
from .scoring import _weighted

__all__ = ["Calibration", "JointFit", "SetChange"]


@dataclass(frozen=True)
class JointFit:
    """Step 1 for one angle joint: ``user = gain · base + offset``.

    Attributes:
        joint: the joint (an :data:`~handyman.core.features.ANGLE_INPUTS` name).
        gain: fitted gain (1 when fewer than two labels were recorded).
        offset: fitted offset, counts.
        labels: the labels whose recordings fixed the line.
        level: how far the joint's sets went: 2 fitted and covering, 1 gain and offset
            only, 0 the base sets (in between: a blend, after a back-off).
    """

    joint: str
    gain: float
    offset: float
    labels: tuple[str, ...]
    level: float


@dataclass(frozen=True)
class SetChange:
    """One set that calibration moved.

    Attributes:
        input: the input variable's name.
        label: the set's label.
        before: the base library's parameters.
        after: the user library's parameters.
    """

    input: str
    label: str
    before: tuple[float, ...]
    after: tuple[float, ...]


@dataclass(frozen=True, eq=False)
class Calibration:
    """What :func:`calibrate` returns.

    Attributes:
        library: the user library (the base library itself when ``kept_base``).
        base: the base library.
        recall_before: gesture -> recall of the base library on its recorded frames
            (mean over the master states it is admissible in); None without counted frames.
        recall_after: the same for ``library``.
        frames: gesture -> counted frames (a manipulation's only while it moves).
        joints: joint -> its :class:`JointFit`.
        noise: the held hand's rate noise, counts/s (:func:`held_rate_noise`, at least
            :func:`quantum_rate`); None when no held posture was recorded.
        speeds: manipulation -> its stroke speed, counts/s (90th percentile of its tested
            joints' slowest rate).
        rate_floor: (base, fitted) motion floor, counts/s: the smallest rate-set foot;
            frames of a manipulation count while its tested joints move faster than the
            lower one.
        rate_slope: ``k`` of the rate map ``|v| -> floor + (|v| - base floor) · k``.
        rates_fitted: True when ``library`` has the fitted rate sets (which may equal the
            base's), False when the fitted ones did worse and the base's were kept.
        changes: the sets that moved.
        notes: what was adjusted, backed off or kept, one line each.
        kept_base: True when the fitted postures were no better and the base was kept.
        overlap: (base, fitted) largest overlap of two gestures sharing a state.
        threshold: the uniqueness threshold the user library keeps.
    """

    library: GestureLibrary
    base: GestureLibrary
    recall_before: Mapping[str, float | None] = field(hash=False)
    recall_after: Mapping[str, float | None] = field(hash=False)
    frames: Mapping[str, int] = field(hash=False)
    joints: Mapping[str, JointFit] = field(hash=False)
    noise: float | None
    speeds: Mapping[str, float] = field(hash=False)
    rate_floor: tuple[float, float]
    rate_slope: float
    rates_fitted: bool
    changes: tuple[SetChange, ...]
    notes: tuple[str, ...]
    kept_base: bool
    overlap: tuple[float, float]
    threshold: float = DEFAULT_THRESHOLD

    def __post_init__(self) -> None:
        for name in ("recall_before", "recall_after", "frames", "joints", "speeds"):
            object.__setattr__(self, name, MappingProxyType(dict(getattr(self, name))))

    @property
    def accuracy_before(self) -> float:
        """Frame-weighted recall of the base library over every recorded gesture."""
        return _weighted(self.recall_before, self.frames)

    @property
    def accuracy_after(self) -> float:
        """Frame-weighted recall of the user library over every recorded gesture."""
        return _weighted(self.recall_after, self.frames)

    def table(self) -> str:
        """The summary as plain text: per-gesture recall, then what changed."""

        def pct(x: float | None) -> str:
            return "   -" if x is None else f"{100 * x:5.1f}"

        rows = [f"{'gesture':<14}{'frames':>7}{'default %':>11}{'calibrated %':>14}"]
        for name in self.frames:
            rows.append(
                f"{name:<14}{self.frames[name]:>7}{pct(self.recall_before[name]):>11}"
                f"{pct(self.recall_after[name]):>14}"
            )
        rows.append(
            f"{'all':<14}{sum(self.frames.values()):>7}{pct(self.accuracy_before):>11}"
            f"{pct(self.accuracy_after):>14}"
        )
        rows.append("")
        rows.append(f"{'joint':<8}{'gain':>7}{'offset':>9}  {'from':<10}{'level':>6}")
        for j in self.joints.values():
            rows.append(
                f"{j.joint:<8}{j.gain:>7.3f}{j.offset:>+9.1f}  {'/'.join(j.labels) or '-':<10}"
                f"{j.level:>6.2f}"
            )
        noise = "-" if self.noise is None else f"{self.noise:.1f}"
        rows.append(
            f"rates: motion floor {self.rate_floor[0]:g} -> {self.rate_floor[1]:.1f} counts/s "
            f"(held hand's noise {noise}, slope {self.rate_slope:.3f}"
            f"{'' if self.rates_fitted else ', base rate sets kept'})"
        )
        rows.append(
            f"uniqueness: largest shared overlap {self.overlap[0]:.3f} -> {self.overlap[1]:.3f}"
            f" (threshold {self.threshold:g})"
        )
        rows.extend(f"note: {n}" for n in self.notes)
        return "\n".join(rows)
