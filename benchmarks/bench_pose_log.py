"""The object-pose log's cost on the simulated hand's 1 kHz tick.

Run: ``MUJOCO_GL=egl python benchmarks/bench_pose_log.py``. Prints, per way of logging
(none, 30 Hz, 250 Hz as the demo asks, every tick), the per-tick time of
``SimRobot.step`` (controller, command, ``mj_step`` and the observers) over the same
mode-3 session as ``bench_controller.py`` (grasp, then every DoF out 8 and back), p50 /
p99 / max in µs, and the cost of one record alone; ``docs/performance.md`` ("Object-pose
log") quotes them. The ways take turns, session by session, so a change of the shared
machine's load falls on all of them alike.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import numpy as np

from handyman.core.slave import SlaveState, TaskTarget
from handyman.core.vocabulary import Dof, Mode, TaskPosition

os.environ.setdefault("MUJOCO_GL", "egl")

ROUNDS = 3
WAYS: dict[str, float | bool | None] = {
    "no pose log": False,
    "pose log, 30 Hz (the default)": 30.0,
    "pose log, 250 Hz (the demo's)": 250.0,
    "pose log, every tick": None,
}


def target(state: SlaveState, dof: Dof | None = None, value: float = 0.0) -> TaskTarget:
    task = TaskPosition.ZERO if dof is None else TaskPosition.ZERO.with_value(dof, value)
    held = state in (SlaveState.GRASP, SlaveState.MANIPULATION)
    return TaskTarget(state, Mode.THREE, dof, held, task, False, False)


def stats(times: list[float]) -> str:
    us = np.array(times) * 1e6
    p50, p99 = np.percentile(us, [50, 99])
    return f"p50 {p50:6.0f} µs  p99 {p99:6.0f} µs  max {us.max():6.0f} µs  ({us.size} ticks)"


def session(rate: float | bool | None, folder: Path) -> tuple[list[float], list[float]]:
    """Per-tick times of one session, and the times of the ticks that wrote a record."""
    from handyman.edges.mujoco.pose_log import PoseLog
    from handyman.edges.mujoco.sim import SimRobot

    times: list[float] = []
    with SimRobot() as robot:
        log = None
        if rate is not False:
            log = PoseLog(folder / "pose.jsonl", rate=rate if isinstance(rate, float) else None)
            log.attach(robot)

        def run(tgt: TaskTarget, seconds: float) -> None:
            for i in range(round(seconds * 1000)):
                if i % 11 == 0:  # a 90 Hz target, as the slave gives it; no step here
                    robot.update(tgt, robot.caller_time)
                start = time.perf_counter()
                robot.step()
                times.append(time.perf_counter() - start)

        run(target(SlaveState.GRASP), 1.2)
        for dof in (Dof.XR, Dof.XT, Dof.YR, Dof.YT, Dof.ZR, Dof.ZT):
            run(target(SlaveState.MANIPULATION, dof, 8.0), 0.4)
            run(target(SlaveState.MANIPULATION, dof, 0.0), 0.4)
        one: list[float] = []
        if log is not None:
            from handyman.edges.mujoco.pose_log import pose_line

            for _ in range(500):
                start = time.perf_counter()
                pose_line(robot, 0.0)
                one.append(time.perf_counter() - start)
            log.close()
    return times, one


def main() -> None:
    results: dict[str, list[float]] = {w: [] for w in WAYS}
    record: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        session(False, Path(tmp))  # warm up: imports, first model load
        for _ in range(ROUNDS):
            for way, rate in WAYS.items():
                times, one = session(rate, Path(tmp))
                results[way] += times
                record += one
    for way, times in results.items():
        print(f"{way:32s} {stats(times)}")
    print(f"{'one record (pose_line) alone':32s} {stats(record)}")


if __name__ == "__main__":
    main()
