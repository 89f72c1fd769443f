"""The controller's tick on every shipped hand, per mode, against the 1 ms tick.

Run: ``python benchmarks/bench_hands.py`` (no MuJoCo needed). For each shipped hand and
mode, the controller's ``step`` alone (numpy) over one session: the approach and close,
holding still, each of the mode's DoFs moving to +6 mm / +6° and back, and a DoF held at
the edge of the reach; prints p50 / p99 / max per tick over all of it (µs).
``docs/hand.md`` ("Every hand") quotes the figures.
"""

from __future__ import annotations

import time

import numpy as np

from handyman.core.hand.controller import HandController, Phase
from handyman.core.hand.pose import Pose
from handyman.core.slave import SlaveState, TaskTarget
from handyman.core.vocabulary import MODE_DOFS, Dof, Mode, TaskPosition
from handyman.edges.hands import load_hand, shipped_hands


def target(mode: Mode, dof: Dof | None = None, value: float = 0.0) -> TaskTarget:
    state = SlaveState.GRASP if dof is None else SlaveState.MANIPULATION
    task = TaskPosition.ZERO if dof is None else TaskPosition.ZERO.with_value(dof, value)
    return TaskTarget(state, mode, dof, True, task, False, False)


def session(name: str, mode: Mode) -> list[float]:
    hand = load_hand(name)
    ctl = HandController(hand=hand)
    home = Pose(hand.object_home.copy(), np.eye(3))
    objects = {n: home for n in hand.objects}
    t, times = 0.0, []

    def run(tgt: TaskTarget, ticks: int) -> None:
        nonlocal t
        for i in range(ticks):
            if i % 11 == 0:  # a new target every 11 ms, as at 90 Hz
                ctl.set_target(tgt, t)
            start = time.perf_counter()
            ctl.step(t, objects)
            times.append(time.perf_counter() - start)
            t += 0.001

    while ctl.phase is not Phase.HOLD and t < 4.0:
        run(target(mode), 11)
    run(target(mode, MODE_DOFS[mode][0]), 1000)  # holding still
    for dof in MODE_DOFS[mode]:
        for value in (6.0, 0.0):
            run(target(mode, dof, value), 300)
    edge = Dof.PG if mode is Mode.PISTOL else Dof.XT
    run(target(mode, edge, -15.0 if edge is Dof.XT else 15.0), 1500)  # at the edge
    return times


def main() -> None:
    for name in shipped_hands():
        for mode in Mode:
            us = np.array(session(name, mode)) * 1e6
            p50, p99 = np.percentile(us, [50, 99])
            print(
                f"{name:<10} mode {mode.value:<6} {us.size:5d} ticks: p50 {p50:5.0f} µs  "
                f"p99 {p99:5.0f} µs  max {us.max():6.0f} µs"
            )


if __name__ == "__main__":
    main()
