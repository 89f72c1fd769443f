"""The slave's tick with and without the periodic status display (``--status-every``).

Run: ``python benchmarks/bench_status.py [--seconds S]``. A master session's bytes
(``sim://XT?mode=3``, computed first) reach :func:`handyman.edges.loops.slave.run_slave` at
the glove's 90 Hz from an in-process receiver, and the slave drives the simulated hand
(:class:`handyman.edges.mujoco.sim.SimRobot`), as ``handyman slave --robot sim`` does. Per
condition it prints, in µs, p50 / p99 / max of

* the 1 ms control tick (``SimRobot.step``: controller, command, ``mj_step``), in wall
  time and in the stepping thread's CPU time, and
* one pass of the slave loop's work (from a datagram or poll timeout to the robot's
  update returning: machine, robot),

with the status off (first and last, for the spread between runs), as plain lines and as
the live display (rich, as on a terminal) every 2 s (the default) and every 0.1 s. The
status goes to ``os.devnull``. First, what one display costs the status thread (while it
holds the interpreter lock the slave's thread waits): a snapshot and its plain line, and a
snapshot and a redraw of the live display. ``docs/performance.md`` ("Status display") quotes
the figures.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import threading
import time

import numpy as np

from handyman.core.link.transport import Address
from handyman.core.master.pipeline import MasterPipeline
from handyman.core.recognizers import make_recognizer
from handyman.core.slave import SlaveConfig, SlaveMachine, TaskTarget
from handyman.edges.glove import open_glove
from handyman.edges.library import load_library
from handyman.edges.loops.slave import run_slave
from handyman.edges.loops.status import SlaveWatch, StatusBoard

os.environ.setdefault("MUJOCO_GL", "egl")
RATE = 90.0
MASTER: Address = ("127.0.0.1", 50999)


def session_bytes() -> list[int]:
    """One byte per frame of the master over the virtual operator's XT scenario."""
    lib = load_library(None)
    with open_glove("sim://XT?mode=3", paced=False) as src:
        pipeline = MasterPipeline.for_library(
            lib, make_recognizer("fuzzy", lib), rate=src.rate, sensors=src.sensors
        )
        return [pipeline.process(frame).byte for frame in src]


class PacedReceiver:
    """The session's bytes, each released at its frame time (90 Hz) from the first
    ``receive``; ``None`` on a poll timeout. Records when each ``receive`` returned."""

    def __init__(self, data: list[int], stop: threading.Event) -> None:
        self.data, self.stop = data, stop
        self.i = 0
        self.origin: float | None = None
        self.returned = 0.0

    def receive(self, timeout: float) -> tuple[bytes, Address] | None:
        now = time.perf_counter()
        if self.origin is None:
            self.origin = now
        if self.i >= len(self.data):
            self.stop.set()
            self.returned = time.perf_counter()
            return None
        due = self.origin + self.i / RATE
        if due - now > timeout:
            time.sleep(timeout)
            self.returned = time.perf_counter()
            return None
        if due > now:
            time.sleep(due - now)
        self.i += 1
        self.returned = time.perf_counter()
        return bytes((self.data[self.i - 1],)), MASTER

    def close(self) -> None:
        pass


class TimedRobot:
    """The simulated hand, timing each 1 ms step and each pass of the slave loop."""

    def __init__(self, sim, receiver: PacedReceiver) -> None:  # type: ignore[no-untyped-def]
        self.sim, self.receiver = sim, receiver
        self.ticks: list[float] = []
        self.cpu: list[float] = []  # the stepping thread's CPU time per tick
        self.passes: list[float] = []
        step = sim.step

        def timed():  # type: ignore[no-untyped-def]
            start, cpu = time.perf_counter(), time.thread_time()
            out = step()
            self.ticks.append(time.perf_counter() - start)
            self.cpu.append(time.thread_time() - cpu)
            return out

        sim.step = timed

    def update(self, target: TaskTarget, t: float) -> None:
        self.sim.update(target, t)
        self.passes.append(time.perf_counter() - self.receiver.returned)


def stats(times: list[float]) -> str:
    us = np.array(times) * 1e6
    p50, p99 = np.percentile(us, [50, 99])
    return f"p50 {p50:5.0f}  p99 {p99:5.0f}  max {us.max():6.0f}"


def run(data: list[int], status: str) -> TimedRobot:
    from handyman.edges.mujoco.sim import SimRobot

    stop = threading.Event()
    receiver = PacedReceiver(data, stop)
    with SimRobot() as sim, open(os.devnull, "w") as devnull, contextlib.ExitStack() as stack:
        robot = TimedRobot(sim, receiver)
        start = time.monotonic()
        machine = SlaveMachine(SlaveConfig(), start=start)
        if status != "off":
            kind, every = status.split("@")
            board = StatusBoard("slave", devnull, live=kind == "live")
            stack.enter_context(SlaveWatch(board, machine, float(every), start=start))
        run_slave(receiver, machine, stop=stop, start=start, robot=robot)
    return robot


def cost() -> None:
    """What the status thread holds the interpreter for, per display: a snapshot of the
    machine and its line, or its live display's redraw."""
    machine = SlaveMachine(SlaveConfig(), start=time.monotonic())
    with open(os.devnull, "w") as devnull:
        for kind in ("plain", "live"):
            board = StatusBoard("slave", devnull, live=kind == "live")
            watch = SlaveWatch(board, machine, 1.0, start=time.monotonic())
            times = []
            for _ in range(300):
                start = time.perf_counter()
                board.show(watch.snapshot())
                times.append(time.perf_counter() - start)
            board.close()
            print(f"one {kind} display (snapshot + show): {stats(times[50:])}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="seconds per condition")
    args = parser.parse_args()
    cost()
    data = session_bytes()[: round(args.seconds * RATE)]
    print(f"{len(data)} datagrams ({len(data) / RATE:.1f} s at {RATE:g} Hz) per condition; µs")
    for status in ("off", "plain@2", "live@2", "plain@0.1", "live@0.1", "off"):
        robot = run(data, status)
        print(
            f"status {status:9s} 1 ms tick: {stats(robot.ticks)} (CPU {stats(robot.cpu)}; "
            f"{len(robot.ticks)} ticks) | loop pass: {stats(robot.passes)}"
        )


if __name__ == "__main__":
    main()
