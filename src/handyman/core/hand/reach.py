"""The controller's range of motion on a hand, per mode and DoF, with no simulation.

:func:`range_of_motion` drives a :class:`~handyman.core.hand.controller.HandController`
alone (the object where the presenter holds it, attached when the grasp closes): it grasps
in each mode, then commands each of the mode's DoFs to ``+top`` and ``-top`` in turn and
reads how far the controller took the object before a joint limit or a collision rule
stopped it. ``handyman hand check`` prints it; ``scripts/range_of_motion.py`` measures the
same in MuJoCo.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import HandFileError
from ..slave import SlaveState, TaskTarget
from ..vocabulary import MODE_DOFS, Dof, Mode, TaskPosition
from .controller import ControllerConfig, HandController, Phase
from .pose import Pose
from .spec import HandSpec

__all__ = ["Reach", "range_of_motion"]

#: How long (s) a grasp may take to close before it counts as unreachable.
GRASP_TIMEOUT = 4.0


@dataclass(frozen=True)
class Reach:
    """How far one DoF went each way (deg or mm) and what stopped it.

    Attributes:
        low, high: the reached displacement towards ``-top`` and ``+top``.
        stopped: ``reach``, ``collision`` or ``""`` (the command was reached) per side.
    """

    low: float
    high: float
    stopped: tuple[str, str]


class _Runner:
    """Steps a controller alone at its tick, the objects held still."""

    def __init__(self, ctl: HandController, objects: dict[str, Pose]) -> None:
        self.ctl, self.objects, self.t = ctl, objects, 0.0

    def __call__(self, target: TaskTarget, seconds: float) -> TaskPosition:
        """Give ``target`` and run ``seconds``; the achieved displacement at the end."""
        self.ctl.set_target(target, self.t)
        task = TaskPosition.ZERO
        for _ in range(round(seconds / self.ctl.config.dt)):
            task = self.ctl.step(self.t, self.objects).task
            self.t += self.ctl.config.dt
        return task


def _target(state: SlaveState, mode: Mode, dof: Dof | None, value: float) -> TaskTarget:
    task = TaskPosition.ZERO if dof is None else TaskPosition(**{dof.value: value})
    return TaskTarget(state, mode, dof, True, task, False, False)


def range_of_motion(
    hand: HandSpec,
    *,
    config: ControllerConfig | None = None,
    top: tuple[float, float] = (30.0, 15.0),
    modes: tuple[Mode, ...] = tuple(Mode),
) -> dict[Mode, dict[Dof, Reach]]:
    """The reached range of each mode's DoFs (``top``: the command, deg and mm).

    Raises:
        HandFileError: a mode's grasp never closes (its contact points are out of reach or
            break a collision rule at the presenter's home); names the grasp.
    """
    ctl_config = config or ControllerConfig.for_hand(hand)
    home = Pose(hand.object_home.copy(), np.eye(3))
    out: dict[Mode, dict[Dof, Reach]] = {}
    for mode in modes:
        ctl = HandController(ctl_config, hand=hand)
        run = _Runner(ctl, {name: home for name in hand.objects})

        run(_target(SlaveState.GRASP, mode, None, 0.0), 0.0)
        while ctl.phase is not Phase.HOLD and run.t < GRASP_TIMEOUT:
            run(_target(SlaveState.GRASP, mode, None, 0.0), 0.1)
        if ctl.phase is not Phase.HOLD:
            raise HandFileError(
                f"grasp.{mode.value}: the controller cannot close it at the presenter's home "
                f"(phase {ctl.phase.value} after {GRASP_TIMEOUT:g} s): a contact is out of "
                "reach or breaks a collision rule",
                source=hand.source,
            )
        rows: dict[Dof, Reach] = {}
        for dof in MODE_DOFS[mode]:
            amount = top[0] if dof.rotational else top[1]
            speed = ctl_config.angular_speed if dof.rotational else ctl_config.linear_speed
            if dof is Dof.PG:
                amount = min(amount, hand.objects[hand.grasps[mode].object].trigger_travel * 1e3)
            seconds = amount / speed + 0.1
            got, why = [], []
            for sign in (-1.0, 1.0) if dof is not Dof.PG else (0.0, 1.0):
                task = run(_target(SlaveState.MANIPULATION, mode, dof, sign * amount), seconds)
                got.append(float(task[dof]))
                why.append(ctl.blocked.get(dof, ""))
                run(_target(SlaveState.MANIPULATION, mode, dof, 0.0), seconds)
            rows[dof] = Reach(got[0], got[1], (why[0], why[1]))
        out[mode] = rows
    return out
