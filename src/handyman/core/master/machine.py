"""The operator-side (master) TaskMan state machine: recognized gestures → task states.

The master runs once per glove frame (90 Hz). It takes the gesture the recognizer reported
for the frame, or None, and moves along :data:`TRANSITIONS`, a literal table
``(state, gesture) → state`` that ``docs/state-machines.md`` shows as a table and a
diagram (a test keeps the two equal). It is pure: no I/O, no clock; events in, state and
outputs out.

Rules (thesis 2.1):

* ``standby`` starts and restarts everything and doubles as the five-finger formation,
  so ``grasp5`` and the pre-programmed ``grasp_pistol`` are entered from it.
* A formation (``formation2``, ``formation3``) narrows what may follow to its own grasp.
* A manipulation gesture in a grasp or manipulation state selects the manipulation type
  (a field of the state, not a state name); the grasp gesture in a manipulation state is a
  pause that keeps the type. Two-finger mode has no ``ZR``.
* From grasp or manipulation, the mode's formation releases the object (for five fingers
  and the pistol grip that formation is ``standby``).

Invariants: a gesture not admissible in the current state changes nothing and is counted
per ``(state, gesture)``; a frame without a gesture changes nothing; the manipulation type
is set exactly in the manipulation states.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from ..vocabulary import GESTURES, MANIPULATION_GESTURES, MODE_DOFS, Dof, MasterState, Mode

__all__ = [
    "GESTURES",
    "MANIPULATION_GESTURES",
    "TRANSITIONS",
    "MasterMachine",
    "MasterState",
    "MasterStatus",
    "MasterStep",
    "transition",
]

S = MasterState

# (state, gesture) → next state. A key that is absent means: not admissible in that state.
TRANSITIONS: Mapping[tuple[MasterState, str], MasterState] = MappingProxyType(
    {
        (S.STANDBY, "standby"): S.STANDBY,
        (S.STANDBY, "formation2"): S.FORMATION2,
        (S.STANDBY, "formation3"): S.FORMATION3,
        (S.STANDBY, "grasp5"): S.GRASP5,
        (S.STANDBY, "grasp_pistol"): S.GRASP_PISTOL,
        (S.FORMATION2, "standby"): S.STANDBY,
        (S.FORMATION2, "formation2"): S.FORMATION2,
        (S.FORMATION2, "formation3"): S.FORMATION3,
        (S.FORMATION2, "grasp2"): S.GRASP2,
        (S.FORMATION3, "standby"): S.STANDBY,
        (S.FORMATION3, "formation2"): S.FORMATION2,
        (S.FORMATION3, "formation3"): S.FORMATION3,
        (S.FORMATION3, "grasp3"): S.GRASP3,
        (S.GRASP2, "standby"): S.STANDBY,
        (S.GRASP2, "formation2"): S.FORMATION2,
        (S.GRASP2, "grasp2"): S.GRASP2,
        (S.GRASP2, "XR"): S.MANIPULATION2,
        (S.GRASP2, "XT"): S.MANIPULATION2,
        (S.GRASP2, "YR"): S.MANIPULATION2,
        (S.GRASP2, "YT"): S.MANIPULATION2,
        (S.GRASP2, "ZT"): S.MANIPULATION2,
        (S.GRASP3, "standby"): S.STANDBY,
        (S.GRASP3, "formation3"): S.FORMATION3,
        (S.GRASP3, "grasp3"): S.GRASP3,
        (S.GRASP3, "XR"): S.MANIPULATION3,
        (S.GRASP3, "XT"): S.MANIPULATION3,
        (S.GRASP3, "YR"): S.MANIPULATION3,
        (S.GRASP3, "YT"): S.MANIPULATION3,
        (S.GRASP3, "ZR"): S.MANIPULATION3,
        (S.GRASP3, "ZT"): S.MANIPULATION3,
        (S.GRASP5, "standby"): S.STANDBY,
        (S.GRASP5, "grasp5"): S.GRASP5,
        (S.GRASP5, "XR"): S.MANIPULATION5,
        (S.GRASP5, "XT"): S.MANIPULATION5,
        (S.GRASP5, "YR"): S.MANIPULATION5,
        (S.GRASP5, "YT"): S.MANIPULATION5,
        (S.GRASP5, "ZR"): S.MANIPULATION5,
        (S.GRASP5, "ZT"): S.MANIPULATION5,
        (S.GRASP_PISTOL, "standby"): S.STANDBY,
        (S.GRASP_PISTOL, "grasp_pistol"): S.GRASP_PISTOL,
        (S.GRASP_PISTOL, "PG"): S.MANIPULATION_PISTOL,
        (S.MANIPULATION2, "standby"): S.STANDBY,
        (S.MANIPULATION2, "formation2"): S.FORMATION2,
        (S.MANIPULATION2, "grasp2"): S.MANIPULATION2,
        (S.MANIPULATION2, "XR"): S.MANIPULATION2,
        (S.MANIPULATION2, "XT"): S.MANIPULATION2,
        (S.MANIPULATION2, "YR"): S.MANIPULATION2,
        (S.MANIPULATION2, "YT"): S.MANIPULATION2,
        (S.MANIPULATION2, "ZT"): S.MANIPULATION2,
        (S.MANIPULATION3, "standby"): S.STANDBY,
        (S.MANIPULATION3, "formation3"): S.FORMATION3,
        (S.MANIPULATION3, "grasp3"): S.MANIPULATION3,
        (S.MANIPULATION3, "XR"): S.MANIPULATION3,
        (S.MANIPULATION3, "XT"): S.MANIPULATION3,
        (S.MANIPULATION3, "YR"): S.MANIPULATION3,
        (S.MANIPULATION3, "YT"): S.MANIPULATION3,
        (S.MANIPULATION3, "ZR"): S.MANIPULATION3,
        (S.MANIPULATION3, "ZT"): S.MANIPULATION3,
        (S.MANIPULATION5, "standby"): S.STANDBY,
        (S.MANIPULATION5, "grasp5"): S.MANIPULATION5,
        (S.MANIPULATION5, "XR"): S.MANIPULATION5,
        (S.MANIPULATION5, "XT"): S.MANIPULATION5,
        (S.MANIPULATION5, "YR"): S.MANIPULATION5,
        (S.MANIPULATION5, "YT"): S.MANIPULATION5,
        (S.MANIPULATION5, "ZR"): S.MANIPULATION5,
        (S.MANIPULATION5, "ZT"): S.MANIPULATION5,
        (S.MANIPULATION_PISTOL, "standby"): S.STANDBY,
        (S.MANIPULATION_PISTOL, "grasp_pistol"): S.MANIPULATION_PISTOL,
        (S.MANIPULATION_PISTOL, "PG"): S.MANIPULATION_PISTOL,
    }
)


@dataclass(frozen=True)
class MasterStatus:
    """The master's whole task state.

    Attributes:
        state: the task state.
        manipulation: the manipulation type; set exactly when ``state`` is a manipulation
            state, and then a DoF of that state's mode.
    """

    state: MasterState = MasterState.STANDBY
    manipulation: Dof | None = None

    def __post_init__(self) -> None:
        manipulating = self.state.kind == "manipulation"
        if manipulating != (self.manipulation is not None):
            raise ValueError(
                f"state {self.state.value} "
                + ("needs a manipulation type" if manipulating else "has no manipulation type")
            )
        mode = self.state.mode
        if (
            self.manipulation is not None
            and mode is not None
            and self.manipulation not in MODE_DOFS[mode]
        ):
            raise ValueError(f"{self.manipulation.value} is not a DoF of mode {mode.value}")

    @property
    def mode(self) -> Mode | None:
        """The state's finger mode (None in standby)."""
        return self.state.mode

    @property
    def kind(self) -> str:
        """The state's kind: standby, formation, grasp or manipulation."""
        return self.state.kind


@dataclass(frozen=True)
class MasterStep:
    """What one event did.

    Attributes:
        previous: the status before the event.
        status: the status after it.
        gesture: the gesture of the frame, or None.
        admissible: False when the gesture was not admissible in ``previous`` (nothing
            changed); True otherwise, including frames without a gesture.
        performing: the DoF whose manipulation gesture was performed on this frame (the
            displacement processor tracks it), else None.
    """

    previous: MasterStatus
    status: MasterStatus
    gesture: str | None
    admissible: bool
    performing: Dof | None

    @property
    def changed(self) -> bool:
        """True when the state or the manipulation type changed."""
        return self.status != self.previous


def transition(status: MasterStatus, gesture: str | None) -> MasterStep:
    """Apply one frame's gesture to ``status``.

    Args:
        status: the current status.
        gesture: a name from :data:`GESTURES`, or None for a frame without a gesture.

    Raises:
        ValueError: ``gesture`` is not a gesture name.
    """
    if gesture is None:
        return MasterStep(status, status, None, True, None)
    if gesture not in GESTURES:
        raise ValueError(f"unknown gesture {gesture!r}; expected one of {', '.join(GESTURES)}")
    target = TRANSITIONS.get((status.state, gesture))
    if target is None:
        return MasterStep(status, status, gesture, False, None)
    dof = MANIPULATION_GESTURES.get(gesture)
    # A manipulation gesture selects the type; the grasp gesture (a pause) keeps it.
    kept = dof if dof is not None else status.manipulation
    if target is status.state and (target.kind != "manipulation" or kept is status.manipulation):
        return MasterStep(status, status, gesture, True, dof)
    new = MasterStatus(target) if target.kind != "manipulation" else MasterStatus(target, kept)
    return MasterStep(status, new, gesture, True, dof)


class MasterMachine:
    """The master state machine with its counters; call :meth:`step` once per frame.

    Attributes:
        status: the current :class:`MasterStatus`.
        frames: events processed.
        no_gesture: events without a gesture.
    """

    def __init__(self) -> None:
        self.status = MasterStatus()
        self.frames = 0
        self.no_gesture = 0
        self._inadmissible: Counter[tuple[MasterState, str]] = Counter()

    @property
    def inadmissible(self) -> dict[tuple[MasterState, str], int]:
        """Gestures ignored because they were not admissible, per ``(state, gesture)``."""
        return dict(self._inadmissible)

    @property
    def inadmissible_total(self) -> int:
        """All ignored gestures."""
        return sum(self._inadmissible.values())

    def step(self, gesture: str | None) -> MasterStep:
        """Process one frame's gesture (or None) and return what it did."""
        result = transition(self.status, gesture)
        self.frames += 1
        if gesture is None:
            self.no_gesture += 1
        elif not result.admissible:
            self._inadmissible[(self.status.state, gesture)] += 1
        self.status = result.status
        return result
