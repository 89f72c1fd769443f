"""A scripted session for the live view: grasp, every DoF of the mode in turn, release.

``python -m handyman.cli.viewer`` plays it on the simulated hand in real time
(``docs/hand.md``).
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

from ..core.slave import SlaveState, TaskTarget
from ..core.vocabulary import MODE_DOFS, Dof, Mode, TaskPosition

if TYPE_CHECKING:
    from ..edges.loops.slave import Robot

__all__ = ["play", "tour"]


def tour(mode: Mode) -> list[tuple[TaskTarget, float]]:
    """(target, seconds held) in order: standby, grasp, each DoF of ``mode`` out (20 deg or
    8 mm) and back, release, standby."""

    def target(state: SlaveState, dof: Dof | None = None, value: float = 0.0) -> TaskTarget:
        task = TaskPosition.ZERO if dof is None else TaskPosition.ZERO.with_value(dof, value)
        held = state in (SlaveState.GRASP, SlaveState.MANIPULATION)
        return TaskTarget(
            state, None if state is SlaveState.STANDBY else mode, dof, held, task, False, False
        )

    script: list[tuple[TaskTarget, float]] = [
        (target(SlaveState.STANDBY), 1.0),
        (target(SlaveState.GRASP), 2.0),
    ]
    for dof in MODE_DOFS[mode]:
        top = 20.0 if dof.rotational else 8.0
        script += [
            (target(SlaveState.MANIPULATION, dof, top), 1.5),
            (target(SlaveState.MANIPULATION, dof, 0.0), 1.0),
        ]
    script += [(target(SlaveState.RELEASE), 1.5), (target(SlaveState.STANDBY), 1.0)]
    return script


def play(robot: Robot, script: list[tuple[TaskTarget, float]], loops: int = 1) -> None:
    """Give ``robot`` each target of ``script`` at 90 Hz for its seconds, ``loops`` times,
    in real time."""
    start = time.monotonic()
    for _ in range(loops):
        for tgt, seconds in script:
            until = time.monotonic() + seconds
            while time.monotonic() < until:
                robot.update(tgt, time.monotonic() - start)
                time.sleep(1 / 90)
