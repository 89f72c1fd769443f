"""The simulated hand's 1 ms tick with and without ``--joints-out``.

Run: ``MUJOCO_GL=egl python benchmarks/bench_joints_out.py [--repeats N]``. Prints a
Markdown table; ``docs/performance.md`` ("Joint-target stream") quotes it.

Each run is one mode-3 session of the simulated hand (the grasp, then every DoF of the
mode moved and brought back, 6 s of simulated time), every ``SimRobot.step`` timed, with
the stream's observer inside it, on the wall clock and as this thread's CPU time (which
leaves out the time the thread waits for a core on a loaded machine). The configurations
take turns run by run, so that the shared machine's load falls on all of them alike; the
table gives the median over the runs of each run's p50 / p99 and the largest tick seen.
The UDP destination is a socket of this process, drained between ticks outside the timed
part.
"""

from __future__ import annotations

import argparse
import os
import socket
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from handyman.core.slave import SlaveState, TaskTarget
from handyman.core.vocabulary import Dof, Mode, TaskPosition
from handyman.edges.joints import BURST, JointsStream, LineJointsSink, UdpJointsSink
from handyman.edges.mujoco.sim import SimRobot

os.environ.setdefault("MUJOCO_GL", "egl")


def target(state: SlaveState, dof: Dof | None = None, value: float = 0.0) -> TaskTarget:
    task = TaskPosition.ZERO if dof is None else TaskPosition.ZERO.with_value(dof, value)
    return TaskTarget(state, Mode.THREE, dof, True, task, False, False)


def session() -> list[tuple[TaskTarget, float]]:
    """(target, seconds) of a mode-3 session."""
    steps = [(target(SlaveState.GRASP), 1.2)]
    for dof in (Dof.XR, Dof.XT, Dof.YR, Dof.YT, Dof.ZR, Dof.ZT):
        steps += [(target(SlaveState.MANIPULATION, dof, 8.0), 0.4)]
        steps += [(target(SlaveState.MANIPULATION, dof, 0.0), 0.4)]
    return steps


#: Per run, per tick: whether the tick sent a record (filled by :func:`run`).
SENDING: list[np.ndarray] = []


def run(
    make: Callable[[SimRobot], JointsStream] | None, between: Callable[[], None]
) -> list[float]:
    """Per-tick seconds of one session, with the stream ``make(sim)`` (None: none);
    ``between`` runs after every tick, untimed."""
    with SimRobot() as sim:
        stream = make(sim) if make is not None else None
        times: list[float] = []
        cpus: list[float] = []
        sending: list[bool] = []
        for tgt, seconds in session():
            for i in range(round(seconds * 1000)):
                if i % 11 == 0:  # a new target at the link's 90 Hz
                    sim.controller.set_target(tgt, sim.time)
                sent = stream.stats.sent if stream is not None else 0
                cpu, start = time.thread_time(), time.perf_counter()
                sim.step()
                times.append(time.perf_counter() - start)
                cpus.append(time.thread_time() - cpu)
                sending.append(stream is not None and stream.stats.sent > sent)
                between()
        if stream is not None:
            stream.close()
        SENDING.append(np.array(sending))
        return times, cpus


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    drain = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    drain.bind(("127.0.0.1", 0))
    drain.setblocking(False)
    folder = Path(tempfile.mkdtemp(prefix="bench-joints-"))

    def empty() -> None:
        while True:
            try:
                drain.recv(65536)
            except BlockingIOError:
                return

    def to_udp(rate: float) -> Callable[[SimRobot], JointsStream]:
        return lambda sim: JointsStream(sim, UdpJointsSink(drain.getsockname()), rate)

    def to_file(sim: SimRobot) -> JointsStream:
        out = (folder / "joints.jsonl").open("w")
        return JointsStream(sim, LineJointsSink(out, own=True, name="bench"), 100.0)

    configs: dict[str, tuple[Callable[[SimRobot], JointsStream] | None, Callable[[], None]]] = {
        "without --joints-out": (None, empty),
        "--joints-out udp://127.0.0.1:PORT (100 Hz)": (to_udp(100.0), empty),
        "--joints-out udp://127.0.0.1:PORT --joints-rate 1000": (to_udp(1000.0), empty),
        "--joints-out file:PATH (100 Hz)": (to_file, empty),
    }
    wall: dict[str, list[np.ndarray]] = {name: [] for name in configs}
    cpu: dict[str, list[np.ndarray]] = {name: [] for name in configs}
    load = os.getloadavg()
    run(None, empty)  # warm-up: imports, caches
    for _ in range(args.repeats):
        for name, (make, between) in configs.items():
            w, c = run(make, between)
            wall[name].append(np.array(w) * 1e6)
            cpu[name].append(np.array(c) * 1e6)
    print(
        f"{args.repeats} runs per configuration, {len(wall['without --joints-out'][0])} "
        f"ticks per run; load average before / after: {load[0]:.2f} / {os.getloadavg()[0]:.2f}"
    )
    print()
    print("| configuration | wall p50 | wall p99 | wall max | CPU p50 | CPU p99 |  (µs)")
    print("|---|---|---|---|---|---|")

    def med(runs: list[np.ndarray], q: float) -> float:
        return statistics.median(float(np.percentile(r, q)) for r in runs)

    for name in configs:
        w, c = wall[name], cpu[name]
        top = max(float(r.max()) for r in w)
        print(
            f"| {name} | {med(w, 50):.0f} | {med(w, 99):.0f} | {top:,.0f} | "
            f"{med(c, 50):.0f} | {med(c, 99):.0f} |"
        )
    print()
    name = "--joints-out udp://127.0.0.1:PORT (100 Hz)"
    runs = [i for i, n in enumerate(list(configs) * args.repeats) if n == name]
    split = [(cpu[name][k], SENDING[1 + i]) for k, i in enumerate(runs)]  # [0]: warm-up
    for label, pick in (("ticks that send", True), ("ticks that do not", False)):
        p50 = statistics.median(float(np.percentile(c[s == pick], 50)) for c, s in split)
        p99 = statistics.median(float(np.percentile(c[s == pick], 99)) for c, s in split)
        n = sum(int((s == pick).sum()) for _, s in split)
        print(f"{name}, {label} ({n} ticks): CPU p50 {p50:.0f} µs, p99 {p99:.0f} µs")
    print()
    with SimRobot() as sim:  # what one sending tick adds, measured alone
        for name, make in (("UDP", to_udp(100.0)), ("file", to_file)):
            stream = make(sim)
            sim.step()
            cost = []
            for _ in range(2000):
                start = time.perf_counter()
                stream._observe(sim)  # the observer's call: build, encode, send
                cost.append(time.perf_counter() - start)
                stream._tokens = float(BURST)  # keep the limiter out of it
                empty()
            stream.close()
            us = np.array(cost) * 1e6
            print(
                f"one record to {name} (build + encode + send), 2000 calls: "
                f"p50 {np.percentile(us, 50):.1f} µs, p99 {np.percentile(us, 99):.1f} µs"
            )


if __name__ == "__main__":
    main()
