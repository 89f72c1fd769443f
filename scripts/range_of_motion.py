"""Measure each task DoF's reachable range per mode in the MuJoCo simulation.

For every mode and each of its DoFs, grasp the object, command the link's extreme value
(±30° for rotations, ±15 mm for translations, 15 mm for the trigger), let the controller
go as far as the hand can, and read from the simulation how far the object (or the
trigger) actually went, and the largest motion in any other DoF on the way there.

Run: ``MUJOCO_GL=egl python scripts/range_of_motion.py [--hand NAME|PATH]`` (about 30 s);
it prints the Markdown table of ``docs/range-of-motion.md``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from handyman.core.hand.pose import DOFS, task_vector
from handyman.core.hand.spec import HandSpec
from handyman.core.link.codec import LEVELS, STEP
from handyman.core.slave import SlaveState, TaskTarget
from handyman.core.vocabulary import MODE_DOFS, Dof, Mode, TaskPosition
from handyman.edges.hands import load_hand
from handyman.edges.mujoco.sim import SimRobot

RATE = 90.0  # Hz, the slave's target rate
GRASP_S = 1.5  # s to approach, close and settle
MOVE_S = 1.2  # s to reach the extreme (the speed limits need at most 0.5 s)
BACK_S = 0.8  # s to come back to the grasp pose


def link_range(dof: Dof) -> tuple[float, float]:
    """The extreme values the one-byte link can command for ``dof``."""
    lo, hi = LEVELS[dof]
    return lo * STEP[dof], hi * STEP[dof]


class Run:
    def __init__(self, robot: SimRobot, mode: Mode) -> None:
        self.robot, self.mode, self.t = robot, mode, robot.time

    def go(
        self, state: SlaveState, seconds: float, dof: Dof | None = None, value: float = 0.0
    ) -> None:
        task = TaskPosition.ZERO if dof is None else TaskPosition.ZERO.with_value(dof, value)
        held = state in (SlaveState.GRASP, SlaveState.MANIPULATION)
        mode = None if state is SlaveState.STANDBY else self.mode
        target = TaskTarget(state, mode, dof, held, task, False, False)
        for _ in range(round(seconds * RATE)):
            self.t += 1.0 / RATE
            self.robot.update(target, self.t)


def measure(mode: Mode, hand: HandSpec) -> list[tuple[Dof, float, float, float, list[str]]]:
    """(DoF, reached minimum, reached maximum, largest other-DoF motion, what stopped each
    side) per DoF."""
    rows = []
    # No step budget: every update simulates all the way to its time, whatever the load.
    with SimRobot(hand=hand, step_budget=None) as robot:
        run = Run(robot, mode)
        run.go(SlaveState.GRASP, GRASP_S)
        name = robot.controller.object_name
        frame = robot.controller.grasp_frame
        assert name is not None and frame is not None, "the grasp did not close"
        ref = robot.object_pose(name)
        trigger0 = robot.trigger()
        for dof in MODE_DOFS[mode]:
            reached, drift, why = [], 0.0, []
            for extreme in link_range(dof):
                if extreme == 0.0:
                    reached.append(0.0)
                    why.append("—")
                    continue
                run.go(SlaveState.MANIPULATION, MOVE_S, dof, extreme)
                why.append(robot.controller.blocked.get(dof, "link range"))
                moved = task_vector(
                    frame.inverse() @ ref.inverse() @ robot.object_pose(name) @ frame
                )
                if dof is Dof.PG:
                    moved[DOFS.index(Dof.PG)] = (robot.trigger() - trigger0) * 1e3
                i = DOFS.index(dof)
                reached.append(float(moved[i]))
                drift = max(drift, float(np.max(np.abs(np.delete(moved, i)))))
                run.go(SlaveState.MANIPULATION, BACK_S, dof, 0.0)
            rows.append((dof, min(reached), max(reached), drift, why))
        assert robot.warnings() == {}, robot.warnings()
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--modes", nargs="*", choices=[m.value for m in Mode], default=[m.value for m in Mode]
    )
    parser.add_argument("--hand", help="a shipped hand's name or a hand folder (hand15)")
    args = parser.parse_args()
    hand = load_hand(args.hand)
    start = time.perf_counter()
    print(
        "| mode | DoF | link range | reached | share | stopped by (− side, + side) "
        "| largest other-DoF motion |"
    )
    print("|---|---|---|---|---|---|---|")
    for value in args.modes:
        mode = Mode(value)
        for dof, lo, hi, drift, why in measure(mode, hand):
            a, b = link_range(dof)
            share = (hi - lo) / (b - a)
            unit = dof.unit
            print(
                f"| {mode.value} | {dof.value} | {a:+.0f} … {b:+.0f} {unit} | "
                f"{lo:+.1f} … {hi:+.1f} {unit} | {share:.0%} | {why[0]}, {why[1]} | {drift:.2f} |"
            )
    print(f"\n({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
