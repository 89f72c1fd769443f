"""Hand controller timings against the 1 ms tick.

Run: ``MUJOCO_GL=egl python benchmarks/bench_controller.py``. Prints one
line per figure (p50 / p99 / max per tick, µs); ``docs/performance.md`` ("Hand
controller") quotes them.

* the controller's ``step`` alone (numpy, no MuJoCo) while holding still, while a DoF
  moves, while a DoF is held at the edge of the reach, and while closing;
* one tick of the whole simulated hand (controller, command, ``mj_step``) over a session,
  on every shipped hand, wall clock and the thread's CPU time (``--sim`` runs only this);
* ``mj_step`` alone with the rod grasped;
* a snapshot: the first one (the GL context starts) and the next ones, 480×360, and what
  the stepping thread pays for one (the state copy handed to the render thread); the CPU
  of one (Mesa's threads included) in the full look and in the quick look the live page
  and the videos draw (``--render`` runs only this);
* for the choice of IK: one warm-started solve of this package's per-finger IK against one
  mink differential-IK solve (fingertip frame tasks, posture, the DIP equality, joint
  limits, daqp) for the same three moving fingertips.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable

import numpy as np

from handyman.core.hand.controller import HandController
from handyman.core.hand.model import GRASPS, OBJECT_HOME, STANDBY_Q
from handyman.core.hand.pose import Pose
from handyman.core.slave import SlaveState, TaskTarget
from handyman.core.vocabulary import Dof, Mode, TaskPosition

os.environ.setdefault("MUJOCO_GL", "egl")

HOME = Pose(OBJECT_HOME.copy(), np.eye(3))
OBJECTS = {"rod": HOME, "pistol": HOME}
TICKS = 2000


def target(state: SlaveState, mode: Mode, dof: Dof | None = None, value: float = 0.0) -> TaskTarget:
    task = TaskPosition.ZERO if dof is None else TaskPosition.ZERO.with_value(dof, value)
    held = state in (SlaveState.GRASP, SlaveState.MANIPULATION)
    return TaskTarget(state, mode, dof, held, task, False, False)


def stats(times: list[float]) -> str:
    us = np.array(times) * 1e6
    p50, p99 = np.percentile(us, [50, 99])
    return f"p50 {p50:6.0f} µs  p99 {p99:6.0f} µs  max {us.max():6.0f} µs"


class Clock:
    def __init__(self, ctl: HandController) -> None:
        self.ctl, self.t = ctl, 0.0

    def run(self, tgt: TaskTarget, ticks: int, record: bool = False) -> list[float]:
        times = []
        for i in range(ticks):
            if i % 11 == 0:
                self.ctl.set_target(tgt, self.t)
            start = time.perf_counter()
            self.ctl.step(self.t, OBJECTS)
            if record:
                times.append(time.perf_counter() - start)
            self.t += 0.001
        return times


def bench_controller(mode: Mode) -> None:
    ctl = HandController()
    clock = Clock(ctl)
    close = []
    clock.run(target(SlaveState.GRASP, mode), 1)
    while ctl.phase.value != "hold":  # approach and close
        close += clock.run(target(SlaveState.GRASP, mode), 1, record=True)
    idle = clock.run(target(SlaveState.MANIPULATION, mode, Dof.XT), TICKS, record=True)
    moving: list[float] = []
    for dof in (Dof.XT, Dof.YR, Dof.ZT):
        for value in (6.0, 0.0):  # 6 mm / 6° at 40 mm/s, 60°/s: every tick moves
            moving += clock.run(target(SlaveState.MANIPULATION, mode, dof, value), 100, True)
    clock.run(target(SlaveState.MANIPULATION, mode, Dof.XT, -15.0), 1500)  # reach the edge
    edge = clock.run(target(SlaveState.MANIPULATION, mode, Dof.XT, -15.0), TICKS, True)
    print(f"controller, mode {mode.value}, holding still:    {stats(idle)}")
    print(f"controller, mode {mode.value}, a DoF moving:     {stats(moving)}")
    print(f"controller, mode {mode.value}, at the reach edge: {stats(edge)}")
    print(f"controller, mode {mode.value}, approach + close: {stats(close)}")


def bench_sim(name: str) -> None:
    from handyman.edges.hands import load_hand
    from handyman.edges.mujoco.sim import SimRobot

    with SimRobot(hand=load_hand(name)) as robot:
        import mujoco

        times: list[float] = []
        cpu: list[float] = []
        t = 0.0

        def session(tgt: TaskTarget, seconds: float) -> None:
            nonlocal t
            robot.controller.set_target(tgt, robot.time)
            for i in range(round(seconds * 1000)):
                if i % 11 == 0:
                    robot.controller.set_target(tgt, robot.time)
                start, start_cpu = time.perf_counter(), time.thread_time()
                robot.step()
                times.append(time.perf_counter() - start)
                cpu.append(time.thread_time() - start_cpu)
            t += seconds

        session(target(SlaveState.GRASP, Mode.THREE), 1.2)
        for dof in (Dof.XR, Dof.XT, Dof.YR, Dof.YT, Dof.ZR, Dof.ZT):
            session(target(SlaveState.MANIPULATION, Mode.THREE, dof, 8.0), 0.4)
            session(target(SlaveState.MANIPULATION, Mode.THREE, dof, 0.0), 0.4)
        print(
            f"simulated {name} tick (controller + mj_step), mode 3 session: wall {stats(times)}; "
            f"cpu {stats(cpu)}"
        )
        bare = []
        for _ in range(TICKS):
            start = time.perf_counter()
            mujoco.mj_step(robot.model, robot.data)
            bare.append(time.perf_counter() - start)
        print(f"mj_step alone, rod grasped ({robot.data.ncon} contacts): {stats(bare)}")


def time_calls(fn: Callable[[int], object], n: int) -> list[float]:
    times = []
    for i in range(n):
        start = time.perf_counter()
        fn(i)
        times.append(time.perf_counter() - start)
    return times


def bench_ik() -> None:
    """One warm-started IK solve per tick for three moving fingertips: ours vs mink."""
    ctl = HandController()
    grasp = GRASPS["3"]
    mask = np.zeros(5, dtype=bool)
    mask[list(grasp.fingers)] = True
    base = HOME.apply(grasp.tips)  # (3, 3)
    # ±4 mm at 2 Hz along z: up to 50 mm/s, within reach all the way
    path = [base + np.array([0.0, 0.0, 0.004 * np.sin(2 * np.pi * i / 500)]) for i in range(TICKS)]
    q = ctl.pregrasp[Mode.THREE].copy()
    open_tips = ctl.kin.fingertips(STANDBY_Q)
    tgt0 = open_tips.copy()
    tgt0[mask] = path[0]
    q = ctl.kin.solve(tgt0, q, iterations=100, mask=mask).q
    state = {"q": q}

    errors: list[float] = []

    def ours(i: int) -> None:
        tgt = open_tips.copy()
        tgt[mask] = path[i]
        sol = ctl.kin.solve(tgt, state["q"], iterations=6, mask=mask)
        state["q"] = sol.q
        errors.append(float(sol.error[mask].max()))

    times = time_calls(ours, TICKS)
    print(
        f"IK solve, this package (3 fingertips, warm start): {stats(times)}; "
        f"tracking error max {max(errors) * 1e6:.2f} µm"
    )
    try:
        import mink
        import mujoco
    except ImportError:
        print("IK solve, mink: not installed")
        return
    from handyman.core.hand.model import FINGERS, JOINT_NAMES, hand_path

    model = mujoco.MjModel.from_xml_path(str(hand_path()))
    config = mink.Configuration(model)
    qpos = np.zeros(model.nq)
    for name, value in zip(JOINT_NAMES, state["q"].ravel(), strict=True):
        qpos[model.joint(name).qposadr[0]] = value
    for f, finger in enumerate(FINGERS):
        qpos[model.joint(f"{finger}_dip").qposadr[0]] = state["q"][f, 2]
    config.update(qpos)
    frames = [
        mink.FrameTask(f"{FINGERS[f]}_tip", "site", position_cost=1.0, orientation_cost=0.0)
        for f in grasp.fingers
    ]
    posture = mink.PostureTask(model, cost=1e-3)
    posture.set_target(qpos)
    coupling = mink.EqualityConstraintTask(model, cost=1.0)
    tasks = [*frames, posture, coupling]
    limits = [mink.ConfigurationLimit(model)]

    sites = [f"{FINGERS[f]}_tip" for f in grasp.fingers]
    errors.clear()

    def theirs(i: int) -> None:
        for task, point in zip(frames, path[i], strict=True):
            task.set_target(mink.SE3.from_translation(point))
        vel = mink.solve_ik(config, tasks, 0.001, "daqp", damping=1e-3, limits=limits)
        config.integrate_inplace(vel, 0.001)

    def theirs_checked(i: int) -> None:
        theirs(i)
        got = [config.get_transform_frame_to_world(s, "site").translation() for s in sites]
        errors.append(float(np.max(np.linalg.norm(np.array(got) - path[i], axis=1))))

    times = time_calls(theirs, TICKS)
    for i in range(TICKS):  # the same run again, untimed, for the tracking error
        theirs_checked(i)
    print(
        f"IK solve, mink 1.3 + daqp (same tasks, one QP per tick): {stats(times)}; "
        f"tracking error max {max(errors[10:]) * 1e6:.2f} µm"
    )


def bench_render() -> None:
    from handyman.edges.mujoco.render import RenderWorker, Snapshotter
    from handyman.edges.mujoco.sim import SimRobot

    with SimRobot() as robot:
        start = time.perf_counter()
        snap = Snapshotter(robot.model, 480, 360)
        snap.render(robot.data, "front")
        first = time.perf_counter() - start
        frames = time_calls(lambda i: snap.png(robot.data, "front"), 20)
        snap.close()
        # CPU a picture, the renderer's own threads (Mesa's) included, in both looks.
        cpu = {}
        for quick in (False, True):
            with Snapshotter(robot.model, 480, 360, quick=quick) as look:
                look.png(robot.data, "front")
                began = time.process_time()
                for _ in range(20):
                    look.png(robot.data, "front")
                cpu[quick] = (time.process_time() - began) / 20
        worker = RenderWorker(robot.model, 480, 360)
        worker.submit(robot.data).result()  # started
        handoff = []
        for _ in range(20):
            start = time.perf_counter()
            done = worker.submit(robot.data)
            handoff.append(time.perf_counter() - start)
            done.result()
        worker.close()
    print(
        f"snapshot 480x360 ({os.environ['MUJOCO_GL']}): first {first * 1e3:.0f} ms; "
        f"then {stats(frames)} per PNG; stepping thread pays {stats(handoff)}; CPU a "
        f"PNG {cpu[False] * 1e3:.0f} ms, quick look (the live page's) {cpu[True] * 1e3:.0f} ms "
        f"(ratio {cpu[True] / cpu[False]:.2f})"
    )


def main(argv: list[str]) -> None:
    from handyman.edges.hands import shipped_hands

    if argv == ["--render"]:
        bench_render()
        return
    if argv != ["--sim"]:
        for mode in (Mode.THREE, Mode.FIVE):
            bench_controller(mode)
        bench_ik()
    for name in shipped_hands():
        bench_sim(name)
    if argv != ["--sim"]:
        bench_render()


if __name__ == "__main__":
    main(sys.argv[1:])
