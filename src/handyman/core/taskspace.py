"""Task-space vocabulary shared by both ends of the link: modes, DoFs, task positions.

TaskMan commands the robot hand in task space (thesis 2.1): how many fingers hold the
object (the *mode*), and where the held object is relative to where it was grasped (the
*task position*: three rotations, three translations, and the pistol-grip trigger). This
module holds only these values; the master, the slave and the link codec give them
behaviour.

Units are physical: rotations in degrees, translations and the trigger travel in
millimetres. Two-finger mode has no Z-rotation (thesis 2.1), pistol-grip mode has only the
trigger.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from enum import Enum
from typing import ClassVar

__all__ = ["MODE_DOFS", "Dof", "Mode", "TaskPosition"]


class Mode(Enum):
    """How the robot holds the object: two, three or five fingers, or the pistol grip."""

    TWO = "2"
    THREE = "3"
    FIVE = "5"
    PISTOL = "pistol"


class Dof(Enum):
    """A task degree of freedom; the value is its name on the wire, in logs and in CSV."""

    XR = "XR"
    XT = "XT"
    YR = "YR"
    YT = "YT"
    ZR = "ZR"
    ZT = "ZT"
    PG = "PG"

    # Members are singletons compared by identity; the default Enum hash is a Python-level
    # call, and DoFs key every per-frame lookup.
    __hash__ = object.__hash__

    @property
    def rotational(self) -> bool:
        """True for the three rotations."""
        return self.value.endswith("R")

    @property
    def unit(self) -> str:
        """``"deg"`` for rotations, ``"mm"`` for translations and the trigger."""
        return "deg" if self.rotational else "mm"


# The DoFs each mode can drive. Two fingers cannot roll an object about Z (thesis 2.1);
# the pistol grip's only manipulation is the trigger.
MODE_DOFS: dict[Mode, tuple[Dof, ...]] = {
    Mode.TWO: (Dof.XR, Dof.XT, Dof.YR, Dof.YT, Dof.ZT),
    Mode.THREE: (Dof.XR, Dof.XT, Dof.YR, Dof.YT, Dof.ZR, Dof.ZT),
    Mode.FIVE: (Dof.XR, Dof.XT, Dof.YR, Dof.YT, Dof.ZR, Dof.ZT),
    Mode.PISTOL: (Dof.PG,),
}


@dataclass(frozen=True)
class TaskPosition:
    """The held object's displacement from its grasp pose, per DoF (deg or mm).

    Field names are the DoF names so that :meth:`as_dict` is exactly the ``task`` object
    of the JSON-lines logs.
    """

    XR: float = 0.0
    XT: float = 0.0
    YR: float = 0.0
    YT: float = 0.0
    ZR: float = 0.0
    ZT: float = 0.0
    PG: float = 0.0

    ZERO: ClassVar[TaskPosition]

    def __getitem__(self, dof: Dof) -> float:
        value: float = getattr(self, dof.value)
        return value

    def with_value(self, dof: Dof, value: float) -> TaskPosition:
        """A copy with ``dof`` set to ``value``."""
        return replace(self, **{dof.value: float(value)})

    def as_dict(self) -> dict[str, float]:
        """``{"XR": …, …, "PG": …}`` in DoF order."""
        return asdict(self)

    def moved(self) -> tuple[Dof, ...]:
        """The DoFs whose value is not zero."""
        return tuple(d for d in Dof if self[d] != 0.0)


TaskPosition.ZERO = TaskPosition()
