"""The displacement processor: master state + raw glove counts → task position (thesis 3.3).

Per DoF the displacement follows the raw count of the joint the gesture library assigns to
the manipulation type (``motion.measured_on``), scaled by the DoF's gain: the thesis's
equation (3.1), ``kgain · (DoFCurrent − DoFPrevious)``, made *clutched* (a deviation,
``docs/thesis-notes.md``, "TaskMan"):

* **Clutched accumulation.** The DoF moves only on frames the caller says it is
  *performed* (the guard's clutch is engaged: the manipulation is recognised, and the
  wrist button held when it must be). Each such frame adds the joint's count change since
  the previous engaged frame; a frame that is not performed adds nothing and disengages,
  so the joint's motion during transitions, dropouts and pauses is never counted. On the
  frame the clutch engages the caller may give the raw frame the stroke started on
  (``since``: the guard's lookback over the rate estimator's delay), whose count is then
  the starting point.
* **Segments.** A *segment* is the run of a manipulation type, from the frame it is first
  performed until another type is performed or the master leaves manipulation. Within it
  the clutched count ``c`` (the sum of the counted changes) starts at 0, and::

      value += gain · (shrink(c, dead_band) − shrink(c_previous, dead_band)),
      value  = clip(value, lower, upper)

* **Zero adjustment.** ``shrink`` is a dead band around the segment's start that stays
  continuous at its edge (``sign(d) · max(|d| − dead_band, 0)``): glove jitter at the
  start of a segment moves nothing, and motion beyond the band starts from zero instead of
  jumping as Appendix B's code does.
* **Saturation without wind-up.** The clip applies to the value frame by frame, so a
  stroke that drives a DoF into its limit comes back out of it as soon as the joint turns.
* **Offsets hold** (Appendix C). Only the DoF being performed changes; the others keep
  their values, and a new segment starts from the DoF's held value.
* **Return to zero.** Outside the manipulation states (grasp, formation, standby) the task
  position is zero: the hand goes back to its grasp or standby pose.

Pure and numpy-only: counts in, :class:`~handyman.core.vocabulary.TaskPosition` out.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np

from ..vocabulary import Dof, TaskPosition
from .machine import MasterStatus

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = [
    "DEFAULT_DOF_SETTINGS",
    "DisplacementConfig",
    "DisplacementProcessor",
    "DofSettings",
    "shrink",
]


@dataclass(frozen=True)
class DofSettings:
    """How one DoF turns joint counts into a displacement.

    Attributes:
        gain: task units (deg for rotations, mm for translations and the trigger) per raw
            glove count; positive means the DoF grows as the measured joint's count rises
            (finger flexion, thumb extension). Must be finite and non-zero.
        dead_band: raw counts of joint motion, from the segment's baseline, that move
            nothing (zero adjustment); ``>= 0``.
        lower: saturation minimum, task units; ``<= 0``.
        upper: saturation maximum, task units; ``>= 0``.
    """

    gain: float
    dead_band: float
    lower: float
    upper: float

    def __post_init__(self) -> None:
        if not math.isfinite(self.gain) or self.gain == 0.0:
            raise ValueError(f"gain must be finite and non-zero, got {self.gain}")
        if not (math.isfinite(self.dead_band) and self.dead_band >= 0.0):
            raise ValueError(f"dead_band must be finite and >= 0, got {self.dead_band}")
        if not (math.isfinite(self.lower) and math.isfinite(self.upper)):
            raise ValueError(f"limits must be finite, got [{self.lower}, {self.upper}]")
        if not self.lower <= 0.0 <= self.upper:
            raise ValueError(f"limits must contain 0, got [{self.lower}, {self.upper}]")


# Defaults: about 30 counts of joint travel (the width of a Table 3.2 "5" set) cover the
# link's range (docs/protocol.md): ±30 deg, ±15 mm, trigger 0..15 mm. The clutch already
# keeps a still joint from moving anything (it engages only on recognised motion); the
# dead band of one count swallows the one-count quantisation step the engaging frame's
# lookback may pick up.
DEFAULT_DOF_SETTINGS: Mapping[Dof, DofSettings] = MappingProxyType(
    {
        Dof.XR: DofSettings(gain=1.0, dead_band=1.0, lower=-30.0, upper=30.0),
        Dof.XT: DofSettings(gain=0.5, dead_band=1.0, lower=-15.0, upper=15.0),
        Dof.YR: DofSettings(gain=1.0, dead_band=1.0, lower=-30.0, upper=30.0),
        Dof.YT: DofSettings(gain=0.5, dead_band=1.0, lower=-15.0, upper=15.0),
        Dof.ZR: DofSettings(gain=1.0, dead_band=1.0, lower=-30.0, upper=30.0),
        Dof.ZT: DofSettings(gain=0.5, dead_band=1.0, lower=-15.0, upper=15.0),
        Dof.PG: DofSettings(gain=0.5, dead_band=1.0, lower=0.0, upper=15.0),
    }
)


@dataclass(frozen=True)
class DisplacementConfig:
    """Per-DoF gains, dead bands and saturation (see :class:`DofSettings` for units).

    Attributes:
        dofs: settings for every :class:`~handyman.core.vocabulary.Dof`; missing DoFs take
            :data:`DEFAULT_DOF_SETTINGS`.
    """

    dofs: Mapping[Dof, DofSettings] = field(default_factory=lambda: DEFAULT_DOF_SETTINGS)

    def __post_init__(self) -> None:
        merged = {**DEFAULT_DOF_SETTINGS, **self.dofs}
        object.__setattr__(self, "dofs", MappingProxyType(merged))

    def __getitem__(self, dof: Dof) -> DofSettings:
        return self.dofs[dof]


# TaskPosition's field names, and each DoF's: a new position is built from them every
# frame a DoF moves (dataclasses.replace costs several times more).
_FIELDS: tuple[str, ...] = tuple(d.value for d in Dof)
_FIELD_OF: Mapping[Dof, str] = MappingProxyType({d: d.value for d in Dof})


def shrink(delta: float, dead_band: float) -> float:
    """The continuous dead band: 0 inside ``±dead_band``, ``delta ∓ dead_band`` outside."""
    if delta > dead_band:
        return delta - dead_band
    if delta < -dead_band:
        return delta + dead_band
    return 0.0


class _Segment:
    """The open segment: one manipulation type's clutched count (mutable, per frame)."""

    __slots__ = ("clutched", "dof", "engaged", "last", "moved")

    def __init__(self, dof: Dof) -> None:
        self.dof = dof
        self.clutched = 0  # counts of joint motion counted so far in the segment
        self.moved = 0.0  # gain · shrink(clutched): what the segment has added (task units)
        self.last = 0  # the joint's count on the last engaged frame
        self.engaged = False  # whether the previous frame was performed


class DisplacementProcessor:
    """Tracks the task position frame by frame.

    Args:
        sensor_index: for each DoF, the 0-based position in the glove frame of the joint
            its displacement is measured on (from the gesture library's ``measured_on``).
            DoFs without an entry cannot be performed.
        config: gains, dead bands and saturation.
    """

    def __init__(
        self, sensor_index: Mapping[Dof, int], config: DisplacementConfig | None = None
    ) -> None:
        for dof, index in sensor_index.items():
            if not isinstance(index, int) or index < 0:
                raise ValueError(f"{dof.value}: sensor index must be an int >= 0, got {index!r}")
        self.sensor_index: Mapping[Dof, int] = MappingProxyType(dict(sensor_index))
        self.config = config or DisplacementConfig()
        self.task = TaskPosition.ZERO
        self._segment: _Segment | None = None

    def reset(self) -> None:
        """Back to zero with no segment open."""
        self.task = TaskPosition.ZERO
        self._segment = None

    def step(
        self,
        status: MasterStatus,
        performing: Dof | None,
        raw: ArrayLike,
        since: ArrayLike | None = None,
    ) -> TaskPosition:
        """Process one frame.

        Args:
            status: the master's status after this frame's event.
            performing: the DoF whose command follows its joint on this frame (the clutch
                is engaged), or None.
            raw: the frame's raw counts, shape (n_sensors,).
            since: when the clutch engages on this frame, the raw counts (n_sensors,) of
                the frame the stroke started on; None: this frame. Ignored while engaged.

        Returns:
            The task position after the frame.

        Raises:
            ValueError: ``raw`` is not one frame, or ``performing`` has no sensor.
        """
        if status.kind != "manipulation":
            self.reset()
            return self.task
        seg = self._segment
        if performing is None:
            if seg is not None:
                seg.engaged = False
            return self.task
        counts = np.asarray(raw)
        if counts.ndim != 1:
            raise ValueError(f"raw must be one frame of shape (n_sensors,), got {counts.shape}")
        index = self.sensor_index.get(performing)
        if index is None:
            raise ValueError(f"no sensor is assigned to {performing.value}")
        if index >= counts.shape[0]:
            raise ValueError(
                f"{performing.value} is measured on sensor {index}, "
                f"but the frame has {counts.shape[0]} sensors"
            )
        count = int(counts[index])
        if seg is None or seg.dof is not performing:
            seg = self._segment = _Segment(performing)
        if seg.engaged:
            start = seg.last
        else:
            start = count if since is None else int(np.asarray(since)[index])
        seg.clutched += count - start
        seg.last = count
        seg.engaged = True
        settings = self.config[performing]
        moved = settings.gain * shrink(seg.clutched, settings.dead_band)
        field_name = _FIELD_OF[performing]
        previous = getattr(self.task, field_name)
        value = min(max(previous + moved - seg.moved, settings.lower), settings.upper)
        seg.moved = moved
        if value != previous:
            values = {name: getattr(self.task, name) for name in _FIELDS}
            values[field_name] = float(value)  # what TaskPosition.with_value does
            self.task = TaskPosition(**values)
        return self.task
