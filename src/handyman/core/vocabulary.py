"""The vocabulary both ends of the link share: the only place these names are written.

TaskMan commands the robot hand in task space (thesis 2.1): how many fingers hold the
object (the *mode*), and where the held object is relative to where it was grasped (the
*task position*: three rotations, three translations, and the pistol-grip trigger). The
operator reaches it through gestures (standby, formations, grasps, manipulations) that
move the master through its states; the slave has states of its own. This module holds
these names and values only; the master, the slave, the link codec and the gesture
library give them behaviour, and every other module imports them from here.

Units are physical: rotations in degrees, translations and the trigger travel in
millimetres. Two-finger mode has no Z-rotation (thesis 2.1), pistol-grip mode has only the
trigger.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from enum import Enum
from types import MappingProxyType
from typing import ClassVar

__all__ = [
    "DOFS",
    "GESTURES",
    "KINDS",
    "MANIPULATION_GESTURES",
    "MASTER_STATES",
    "MODE_DOFS",
    "SIX_DOF",
    "Dof",
    "MasterState",
    "Mode",
    "SlaveState",
    "TaskPosition",
]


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
        # Not dataclasses.asdict: it deep-copies every value, several times the cost, on
        # paths that run many times a second (logs, the live page).
        return {d.value: getattr(self, d.value) for d in Dof}

    def moved(self) -> tuple[Dof, ...]:
        """The DoFs whose value is not zero."""
        return tuple(d for d in Dof if self[d] != 0.0)


TaskPosition.ZERO = TaskPosition()


#: DoF names in Table 3.3 order, then PG: the columns of every per-DoF array and table.
DOFS: tuple[str, ...] = tuple(d.value for d in Dof)
#: The six object DoFs (every DoF but the pistol-grip trigger).
SIX_DOF: tuple[str, ...] = DOFS[:6]

#: Gesture kinds: what a gesture asks the master for.
KINDS: tuple[str, ...] = ("standby", "formation", "grasp", "manipulation")

#: Every gesture of the library, by name (docs/gestures.md). A manipulation gesture is
#: named by the DoF it drives.
GESTURES: tuple[str, ...] = (
    "standby",
    "formation2",
    "formation3",
    "grasp2",
    "grasp3",
    "grasp5",
    "grasp_pistol",
    *DOFS,
)

#: Manipulation gestures and the task DoF each one drives.
MANIPULATION_GESTURES: Mapping[str, Dof] = MappingProxyType({d.value: d for d in Dof})


class MasterState(Enum):
    """The master's task states; the value is the state's name in logs and the library.

    ``standby`` is also the five-finger formation.
    """

    STANDBY = "standby"
    FORMATION2 = "formation2"
    FORMATION3 = "formation3"
    GRASP2 = "grasp2"
    GRASP3 = "grasp3"
    GRASP5 = "grasp5"
    GRASP_PISTOL = "grasp_pistol"
    MANIPULATION2 = "manipulation2"
    MANIPULATION3 = "manipulation3"
    MANIPULATION5 = "manipulation5"
    MANIPULATION_PISTOL = "manipulation_pistol"

    __hash__ = object.__hash__  # identity, like Dof's: the table is looked up every frame

    @property
    def kind(self) -> str:
        """``"standby"``, ``"formation"``, ``"grasp"`` or ``"manipulation"``."""
        return _KIND_MODE[self][0]

    @property
    def mode(self) -> Mode | None:
        """The finger mode the state belongs to; None for standby (no mode chosen yet)."""
        return _KIND_MODE[self][1]

    @property
    def abbrev(self) -> str:
        """A short name for tables: ``S``, ``F2``, ``G5``, ``GP``, ``M3``, ``MP``."""
        kind, mode = _KIND_MODE[self]
        if mode is None:
            return "S"
        return kind[0].upper() + ("P" if mode is Mode.PISTOL else mode.value)


_KIND_MODE: Mapping[MasterState, tuple[str, Mode | None]] = MappingProxyType(
    {
        MasterState.STANDBY: ("standby", None),
        MasterState.FORMATION2: ("formation", Mode.TWO),
        MasterState.FORMATION3: ("formation", Mode.THREE),
        MasterState.GRASP2: ("grasp", Mode.TWO),
        MasterState.GRASP3: ("grasp", Mode.THREE),
        MasterState.GRASP5: ("grasp", Mode.FIVE),
        MasterState.GRASP_PISTOL: ("grasp", Mode.PISTOL),
        MasterState.MANIPULATION2: ("manipulation", Mode.TWO),
        MasterState.MANIPULATION3: ("manipulation", Mode.THREE),
        MasterState.MANIPULATION5: ("manipulation", Mode.FIVE),
        MasterState.MANIPULATION_PISTOL: ("manipulation", Mode.PISTOL),
    }
)

#: Master state names, in :class:`MasterState` order (a gesture's ``admissible`` names
#: some of these).
MASTER_STATES: tuple[str, ...] = tuple(s.value for s in MasterState)


class SlaveState(Enum):
    """The slave's task states; the value is the name in logs."""

    STANDBY = "standby"
    GRASP = "grasp"
    MANIPULATION = "manipulation"
    RELEASE = "release"
