"""The live page's cost on the simulated hand's 1 kHz tick, and the page's update rate.

Run: ``MUJOCO_GL=egl python benchmarks/bench_live_view.py [--rounds N]``. Drives the
simulated hand through a mode-3 session (grasp, then every DoF out to level 4, 8 deg or
4 mm, and back) at real time, one tick a millisecond as the slave does, from a real slave
machine fed the master's words at 90 frames/s, in three ways that take turns session by
session (so a change of the shared machine's load falls on all alike):

* ``no view``: the simulation alone;
* ``page open``: :class:`~handyman.edges.mujoco.viewer.BrowserView` (sampler at 20 Hz,
  pictures at 4 Hz) with a separate process polling ``state.json`` as the page does
  (a request every 50 ms, or when the last answer is in if that is later) and
  ``frame.png`` at 4 Hz (``benchmarks/poller.py``);
* ``no pictures``: the same page without the hand's picture (``fps=0``), which tells
  the snapshot and JSON's share from the offscreen rendering's.

Prints per way the time of ``SimRobot.step`` (controller, command, ``mj_step``, the
view's observer) and the tick's lateness (how long after its millisecond it started:
the time the loop waited for another thread), p50 / p99 / max in µs, the ratio of the
page's medians and p99s to those without, and the achieved rates of the page's polls
and of the sampler; then what one ``state.json`` answer costs the serving process's CPU.
``docs/hand.md`` ("The live page") quotes a run.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import poller as page_poller
from handyman.core.link.codec import StateWord, ValueWord, encode
from handyman.core.master.machine import MasterState, MasterStatus
from handyman.core.slave import SlaveMachine
from handyman.core.vocabulary import Dof

os.environ.setdefault("MUJOCO_GL", "egl")

PEER = ("127.0.0.1", 40000)
FRAME = 1 / 90  # s: one glove frame, one datagram


def words() -> list[int]:
    """The master's bytes, one a frame: grasp3 for 1.5 s, then per DoF out to level 4
    (8 deg or 4 mm) and back, each value six times as the master sends it."""
    grasp = StateWord(MasterStatus(MasterState.GRASP3))
    out = [encode(grasp)] * 135
    for dof in (Dof.XR, Dof.XT, Dof.YR, Dof.YT, Dof.ZR, Dof.ZT):
        state = StateWord(MasterStatus(MasterState.MANIPULATION3, dof))
        out += [encode(state)] * 2
        for level in (*range(1, 5), *range(3, -1, -1)):
            out += [encode(ValueWord(dof, level))] * 6 + [encode(state)]
    return out


def session(view: bool | float) -> tuple[list[float], list[float], float, float, float]:
    """Step times, tick latenesses (s), and the achieved poll, picture and sample rates."""
    from handyman.edges.mujoco.sim import SimRobot
    from handyman.edges.mujoco.viewer import BrowserView

    steps: list[float] = []
    late: list[float] = []
    script = words()
    with SimRobot() as robot:
        start = time.monotonic()
        machine = SlaveMachine(start=start)
        page = poller = None
        seconds = len(script) * FRAME
        if view:
            fps = 4.0 if view is True else float(view)
            page = BrowserView(robot, port=0, fps=fps)
            opened = time.monotonic()
            page.watch(machine, start=start)
            while fps and not page.drawn:  # the renderer's start-up is not a tick's cost
                time.sleep(0.01)
            poller = page_poller.start(page.url, seconds)
        start = time.monotonic()
        sent, ready = 0, start  # ready: when the loop could take its next tick
        for tick in range(round(seconds * 1000)):
            due = start + tick * 1e-3
            now = time.monotonic()
            if now < due:
                time.sleep(due - now)
                now = time.monotonic()
            # Behind (a slow machine): no sleep; only waiting for another thread counts.
            late.append(max(0.0, now - max(due, ready)))
            while sent < len(script) and sent * FRAME <= tick * 1e-3:
                machine.receive(bytes((script[sent],)), PEER, now)
                sent += 1
            robot.controller.set_target(machine.tick(now), robot.time)
            t0 = time.perf_counter()
            robot.step()
            steps.append(time.perf_counter() - t0)
            ready = time.monotonic()
        polls = pictures = samples = 0.0
        if page is not None and poller is not None:
            polls, pictures = page_poller.rates(poller)
            samples = page.server.sampled / (time.monotonic() - opened)
            page.close()
    return steps, late, polls, pictures, samples


def request_cost(n: int = 200) -> float:
    """µs of this process's CPU per ``state.json`` answer: ``n`` requests over a raw
    socket (HTTP/1.0, a connection each, as the poller makes them), the client's small
    share included; the slave's interpreter pays the rest."""
    import socket

    from handyman.edges.mujoco.sim import SimRobot
    from handyman.edges.mujoco.viewer import BrowserView

    with SimRobot() as robot:
        page = BrowserView(robot, port=0, fps=0.0)
        page.watch(SlaveMachine(start=time.monotonic()), start=time.monotonic())

        def get() -> None:
            since = page.server.sampled - 1
            with socket.create_connection(("127.0.0.1", page.server.port)) as sock:
                sock.sendall(f"GET /state.json?since={since} HTTP/1.0\r\n\r\n".encode())
                while sock.recv(65536):
                    pass

        for _ in range(10):
            get()
        began = time.process_time()
        for _ in range(n):
            get()
        cost = (time.process_time() - began) / n
        page.close()
    return cost * 1e6


def pct(times: list[float]) -> tuple[float, float, float]:
    us = np.array(times) * 1e6
    p50, p99 = np.percentile(us, [50, 99])
    return float(p50), float(p99), float(us.max())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3, help="sessions per way (default 3)")
    rounds = parser.parse_args().rounds
    session(False)  # warm up: imports, first model load
    ways: dict[str, bool | float] = {"no view": False, "page open": True, "no pictures": 0.0}
    steps: dict[str, list[float]] = {w: [] for w in ways}
    late: dict[str, list[float]] = {w: [] for w in ways}
    rates: list[tuple[float, float, float]] = []
    for _ in range(rounds):
        for way, view in ways.items():
            s, lt, polls, pictures, samples = session(view)
            steps[way] += s
            late[way] += lt
            if view is True:
                rates.append((polls, pictures, samples))
    rows = {w: (pct(steps[w]), pct(late[w])) for w in ways}
    print(f"{'':10s} {'step p50':>9s} {'p99':>7s} {'max':>7s}   {'late p50':>9s} {'p99':>7s} "
          f"{'max':>7s}   (µs; {len(steps['no view'])} ticks a way)")  # fmt: skip
    for way, ((a, b, c), (d, e, f)) in rows.items():
        print(f"{way:10s} {a:9.0f} {b:7.0f} {c:7.0f}   {d:9.0f} {e:7.0f} {f:7.0f}")
    (a0, b0, _), (d0, e0, _) = rows["no view"]
    for way in ("page open", "no pictures"):
        (a1, b1, _), (d1, e1, _) = rows[way]
        print(
            f"{'ratio':6s}{way[:4]:>4s} {a1 / a0:9.2f} {b1 / b0:7.2f} {'':7s}   "
            f"{d1 / max(d0, 1):9.2f} {e1 / max(e0, 1):7.2f}"
        )
    polls, pictures, samples = (float(np.median([r[i] for r in rates])) for i in range(3))
    print(
        f"page: state.json answered {polls:.1f} times a second, frame.png {pictures:.1f}, "
        f"sampler {samples:.1f} snapshots a second (medians of {len(rates)} sessions)"
    )
    print(f"state.json: {request_cost():.0f} µs of the serving process's CPU an answer")


if __name__ == "__main__":
    main()
