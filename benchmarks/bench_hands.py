"""The controller's tick on every shipped hand, per mode, against the 1 ms tick.

Run: ``python benchmarks/bench_hands.py`` (no MuJoCo needed). For each shipped hand and
mode, the controller's ``step`` alone (numpy) over one session: the approach and close,
holding still, each of the mode's DoFs moving to +6 mm / +6° and back, and a DoF held at
the edge of the reach; prints p50 / p99 / max per tick over all of it (µs), wall clock
and the thread's CPU time (the work itself, without the time other processes took the
core). ``docs/hand.md`` ("Every hand") quotes the figures.

``python benchmarks/bench_hands.py --against OTHER_SRC`` runs each session on another
source tree too (e.g. an older release's ``src``, from ``git archive``), in turns with this
one, and prints the two side by side.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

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


def session(name: str, mode: Mode) -> tuple[list[float], list[float]]:
    hand = load_hand(name)
    ctl = HandController(hand=hand)
    home = Pose(hand.object_home.copy(), np.eye(3))
    objects = {n: home for n in hand.objects}
    t, times, cpu = 0.0, [], []

    def run(tgt: TaskTarget, ticks: int) -> None:
        nonlocal t
        for i in range(ticks):
            if i % 11 == 0:  # a new target every 11 ms, as at 90 Hz
                ctl.set_target(tgt, t)
            start, start_cpu = time.perf_counter(), time.thread_time()
            ctl.step(t, objects)
            times.append(time.perf_counter() - start)
            cpu.append(time.thread_time() - start_cpu)
            t += 0.001

    while ctl.phase is not Phase.HOLD and t < 4.0:
        run(target(mode), 11)
    run(target(mode, MODE_DOFS[mode][0]), 1000)  # holding still
    for dof in MODE_DOFS[mode]:
        for value in (6.0, 0.0):
            run(target(mode, dof, value), 300)
    edge = Dof.PG if mode is Mode.PISTOL else Dof.XT
    run(target(mode, edge, -15.0 if edge is Dof.XT else 15.0), 1500)  # at the edge
    return times, cpu


def stats(seconds: list[float]) -> str:
    us = np.array(seconds) * 1e6
    p50, p99 = np.percentile(us, [50, 99])
    return f"{p50:5.0f} {p99:6.0f} {us.max():6.0f}"


def run_elsewhere(src: str, name: str, mode: Mode) -> tuple[list[float], list[float]]:
    """One session in a child process whose ``handyman`` is the one under ``src``."""
    env = {**os.environ, "PYTHONPATH": src}
    out = subprocess.run(
        [sys.executable, __file__, "--one", name, mode.value],
        env=env, check=True, capture_output=True, text=True,
    )  # fmt: skip
    times, cpu = json.loads(out.stdout)
    return times, cpu


def main(argv: list[str]) -> None:
    if argv[:1] == ["--one"]:
        print(json.dumps(session(argv[1], Mode(argv[2]))))
        return
    against = argv[1] if argv[:1] == ["--against"] else None
    head = "p50   p99    max"
    if against is None:
        print(f"{'':<17} {'ticks':>5}  wall µs: {head}    cpu µs: {head}")
    else:
        print(f"{'':<17} {'ticks':>5}  wall µs: {head} (other | this)    cpu µs: same")
    here = str(Path(__file__).resolve().parents[1] / "src")
    for name in shipped_hands():
        for mode in Mode:
            label = f"{name:<10} {mode.value:<6}"
            if against is None:
                times, cpu = session(name, mode)
                print(f"{label} {len(times):5d}  wall {stats(times)}    cpu {stats(cpu)}")
                continue
            old, new = run_elsewhere(against, name, mode), run_elsewhere(here, name, mode)
            print(
                f"{label} {len(new[0]):5d}  wall {stats(old[0])} | {stats(new[0])}    "
                f"cpu {stats(old[1])} | {stats(new[1])}"
            )


if __name__ == "__main__":
    main(sys.argv[1:])
