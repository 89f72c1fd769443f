"""Session files the session tests share: the slave's side on the simulated hand."""

from __future__ import annotations

import os
from pathlib import Path

from handyman.core.slave import SlaveState, TaskTarget
from handyman.core.vocabulary import Dof, Mode, TaskPosition
from handyman.edges.session import SlaveRecording


def record_sim_slave(path: Path) -> Path:
    """The slave's side of a short session on the simulated hand, recorded into ``path``
    with the hooks ``slave --record`` attaches: standby, grasp, then XT out 8 mm in ten
    steps (about 4 s of simulated time)."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    from handyman.edges.mujoco.sim import SimRobot

    def target(state: SlaveState, value: float = 0.0) -> TaskTarget:
        manipulation = Dof.XT if state is SlaveState.MANIPULATION else None
        task = TaskPosition.ZERO.with_value(Dof.XT, value)
        held = state in (SlaveState.GRASP, SlaveState.MANIPULATION)
        return TaskTarget(state, Mode.THREE, manipulation, held, task, False, False)

    class _Quiet:
        def receive(self, timeout: float):
            return None

    with SimRobot(step_budget=None) as sim, SlaveRecording(path, info={}) as rec:
        _, robot = rec.wrap(_Quiet(), sim)
        t = 0.0
        plan = [(target(SlaveState.STANDBY), 0.3), (target(SlaveState.GRASP), 1.5)]
        plan += [(target(SlaveState.MANIPULATION, 8.0 * k / 10), 0.05) for k in range(1, 11)]
        plan += [(target(SlaveState.MANIPULATION, 8.0), 1.0)]
        for tgt, seconds in plan:
            for _ in range(round(seconds * 100)):  # the slave's passes, 10 ms apart
                t += 0.01
                robot.update(tgt, t)
    return path
