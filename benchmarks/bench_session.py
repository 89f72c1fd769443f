"""Session recording: per-frame cost on the master, file size, export time.

Run: ``python benchmarks/bench_session.py``.

* **Overhead per frame**: :meth:`handyman.edges.loops.runner.MasterLoop.process` (the path
  ``handyman master`` runs) with and without ``--record``'s hook
  (:class:`handyman.edges.session.RecordingLoop`: stage stamps, the features copied, one
  queue put; the JSON/CDR encoding and the MCAP writing happen on the recorder's thread).
  Paced at 90 Hz as from a live glove (the first ``PACED_FRAMES`` frames of
  ``sim://session?mode=3``), passes alternating off/on; and unpaced over the whole session
  (the recorder's thread then competes for the interpreter with the loop). The sender is
  a null sender: the link's own cost is in ``bench_link.py``.
* **File size** per minute of glove time, master side (the ``unpaced`` recording).
* **Export time** of that file to HDF5 and (when pyarrow imports) LeRobot, extrapolated
  linearly to one hour of session.
* **The slave's side** (needs MuJoCo): the per-tick time of the simulated hand's 1 kHz
  tick with and without ``--record``'s hooks (a datagram's receive and target every 11th
  tick, as at 90 Hz; the held object's motion sample at 250 Hz; the joint targets, the
  object pose and the batch of motion samples at 30 Hz), passes alternating, and the
  hooks' own cost per call. ``--demo`` also runs ``handyman demo --speed 1`` with and
  without ``--record`` one after the other (``nice``), with the load average before and
  after each, and prints the datagrams the slave received of those sent (minutes).
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from handyman.apps.session.export import export_sessions
from handyman.core.master.pipeline import MasterPipeline
from handyman.core.recognizers import make_recognizer
from handyman.edges.glove import open_glove
from handyman.edges.library import load_library
from handyman.edges.loops.runner import MasterLoop
from handyman.edges.session import MasterRecording, read_session

SESSION = "sim://session?mode=3"
PACED_FRAMES = 900  # 10 s at 90 Hz
PASSES = 2  # per variant, paced


class _Null:
    def send(self, data: bytes) -> None:
        """Drop the datagram."""


def _loop(lib, rate, sensors, path: Path | None):
    pipeline = MasterPipeline.for_library(
        lib, make_recognizer("fuzzy", lib), rate=rate, sensors=sensors
    )
    if path is None:
        return MasterLoop.around(pipeline, _Null()), None
    rec = MasterRecording(
        path,
        library=lib,
        info={
            "engine": "fuzzy",
            "debounce": 0,
            "rate": rate,
            "sensors": sensors,
            "speed": 1.0,
            "glove": SESSION,
        },
    )
    return rec.wrap(MasterLoop.around(pipeline, rec.tap(_Null()))), rec


def _run(frames, loop, paced: bool) -> np.ndarray:
    lat = np.empty(len(frames))
    start = time.perf_counter()
    for i, f in enumerate(frames):
        if paced:
            wait = start + i / 90.0 - time.perf_counter()
            if wait > 0:
                time.sleep(wait)
        t0 = time.perf_counter()
        loop.process(f)
        lat[i] = time.perf_counter() - t0
    return lat * 1e6  # µs


def _stats(lat: np.ndarray) -> str:
    return (
        f"p50 {np.percentile(lat, 50):7.1f}  p99 {np.percentile(lat, 99):7.1f}  "
        f"max {lat.max():8.1f}"
    )


def master_side() -> None:
    """The master's overhead per frame, the file size and the export time."""
    lib = load_library()
    with open_glove(SESSION, paced=False) as src:
        frames = list(src)
        rate, sensors = src.rate, src.sensors
    tmp = Path(tempfile.mkdtemp())
    print(f"{SESSION}: {len(frames)} frames, {frames[-1].t:.1f} s at {rate:g} Hz")
    print("paced at 90 Hz, µs per frame (MasterLoop.process):")
    for k in range(PASSES):
        for on in (False, True):
            loop, rec = _loop(lib, rate, sensors, tmp / f"paced{k}.mcap" if on else None)
            lat = _run(frames[:PACED_FRAMES], loop, paced=True)
            drain = time.perf_counter()
            if rec is not None:
                rec.close()
            drain = time.perf_counter() - drain
            extra = f"  (recorder drained in {drain * 1e3:.1f} ms)" if on else ""
            print(f"  pass {k} {'record' if on else 'plain '}: {_stats(lat)}{extra}")
    print("unpaced, whole session, µs per frame:")
    for on in (False, True):
        path = tmp / "unpaced.mcap" if on else None
        loop, rec = _loop(lib, rate, sensors, path)
        t0 = time.perf_counter()
        lat = _run(frames, loop, paced=False)
        loop_s = time.perf_counter() - t0
        if rec is not None:
            rec.close()
        total = time.perf_counter() - t0
        behind = "" if rec is None else f", max backlog {rec.recorder.max_backlog}"
        print(
            f"  {'record' if on else 'plain '}: {_stats(lat)}; loop {loop_s:.2f} s, "
            f"with the recorder drained {total:.2f} s{behind}"
        )
    path = tmp / "unpaced.mcap"
    minutes = frames[-1].t / 60.0
    size = path.stat().st_size
    print(
        f"file size: {size / 1e6:.2f} MB for {minutes:.2f} min: {size / 1e6 / minutes:.2f} MB/min"
    )
    t0 = time.perf_counter()
    session = read_session(path)
    read_s = time.perf_counter() - t0
    print(f"read: {read_s:.2f} s")
    for fmt in ("hdf5", "lerobot"):
        t0 = time.perf_counter()
        try:
            export_sessions([read_session(path)], fmt, tmp / f"export-{fmt}")
        except Exception as exc:  # pyarrow may not import with this NumPy
            print(f"export {fmt}: not run ({exc})")
            continue
        s = time.perf_counter() - t0
        per_hour = s / (frames[-1].t / 3600.0)
        print(
            f"export {fmt} (read included): {s:.2f} s for {frames[-1].t:.1f} s of session: "
            f"{per_hour / 60:.1f} min per session-hour (linear extrapolation)"
        )
    del session


# -- the slave's side ------------------------------------------------------------------

SLAVE_ROUNDS = 2  # passes per variant, alternating
_RECEIVED = re.compile(r"slave: stopped: (\d+) datagrams")
_SENT = re.compile(r"master: done, \d+ frames, (\d+) datagrams")


def _target(state, dof=None, value: float = 0.0):
    from handyman.core.slave import SlaveState, TaskTarget
    from handyman.core.vocabulary import Mode, TaskPosition

    task = TaskPosition.ZERO if dof is None else TaskPosition.ZERO.with_value(dof, value)
    held = state in (SlaveState.GRASP, SlaveState.MANIPULATION)
    return TaskTarget(state, Mode.THREE, dof, held, task, False, False)


def _slave_plan() -> list:
    """One target per 1 ms tick: standby 0.5 s, grasp 1.5 s, XT out 8 mm and back (2 s)."""
    from handyman.core.slave import SlaveState
    from handyman.core.vocabulary import Dof

    plan = [_target(SlaveState.STANDBY)] * 500 + [_target(SlaveState.GRASP)] * 1500
    for k in range(40):
        plan += [_target(SlaveState.MANIPULATION, Dof.XT, 8.0 * min(k, 40 - k) / 20)] * 50
    return plan


class _Waiting:
    """A receiver with a datagram waiting whenever asked."""

    address = ("127.0.0.1", 1)

    def receive(self, timeout: float):
        return b"\xe0", ("127.0.0.1", 50000)

    def close(self) -> None:
        """Nothing to close."""


def _slave_pass(folder: Path | None) -> tuple[np.ndarray, np.ndarray | None]:
    """µs per tick of the slave's work, with ``--record``'s hooks when ``folder`` is
    given; and then µs per call of the hooks alone, ``(n, 3)``: a datagram (its receive
    and target records), a motion sample, a 30 Hz observation."""
    from handyman.edges.mujoco.sim import SimRobot
    from handyman.edges.session import SlaveRecording
    from handyman.edges.session.slave import RecordingRobot

    with SimRobot(step_budget=None) as sim:
        rec = None if folder is None else SlaveRecording(folder / "slave.mcap", info={})
        rx, robot = (_Waiting(), sim) if rec is None else rec.wrap(_Waiting(), sim)
        plan = _slave_plan()
        ticks = np.empty(len(plan))
        t = 0.0
        for k, target in enumerate(plan):
            t += 0.001
            t0 = time.perf_counter()
            if k % 11 == 0:
                rx.receive(0.0)
            robot.update(target, t)
            ticks[k] = time.perf_counter() - t0
        if rec is None:
            return ticks * 1e6, None
        bare = RecordingRobot(None, rec, rx)  # the target's recording alone
        calls = np.empty((300, 3))
        for i in range(len(calls)):  # the rod held: the plan ends in XT
            t0 = time.perf_counter()
            rx.receive(0.0)
            bare.update(plan[-1], t)
            t1 = time.perf_counter()
            rec._sample(sim)
            t2 = time.perf_counter()
            rec._observe(sim)
            calls[i] = (t1 - t0, t2 - t1, time.perf_counter() - t2)
        rec.close()
        return ticks * 1e6, calls * 1e6


def slave_side() -> None:
    """The slave's tick with and without the recording hooks, and the hooks' cost."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    tmp = Path(tempfile.mkdtemp())
    print(f"slave, µs per 1 ms tick of the simulated hand (load average {_load()}):")
    hooks = []
    for k in range(SLAVE_ROUNDS):
        for on in (False, True):
            ticks, calls = _slave_pass(tmp if on else None)
            print(
                f"  pass {k} {'record' if on else 'plain '}: {_stats(ticks)}  "
                f"mean {ticks.mean():6.1f}"
            )
            if calls is not None:
                hooks.append(calls)
    calls = np.concatenate(hooks)
    per_tick = calls[:, 0] / 11 + calls[:, 1] / 4 + calls[:, 2] / 33
    for name, col in (("datagram", 0), ("motion sample", 1), ("30 Hz observation", 2)):
        print(f"  hook, {name:17}: {_stats(calls[:, col])}")
    print(
        f"  the hooks per tick (a datagram per 11 ticks, a sample per 4, an observation "
        f"per 33): mean {per_tick.mean():.1f} µs, p99 {np.percentile(per_tick, 99):.1f} µs"
    )


def _load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def demo_runs() -> None:
    """``handyman demo --speed 1`` without and with ``--record``, one after the other."""
    tmp = Path(tempfile.mkdtemp())
    for on in (False, True):
        cmd = [sys.executable, "-m", "handyman", "demo", "--speed", "1", "--force"]
        cmd += ["--out", str(tmp / f"demo-{on}")]
        if on:
            cmd += ["--record", str(tmp / "demo.mcap")]
        before = _load()
        out = subprocess.run(["nice", *cmd], capture_output=True, text=True, check=False)
        text = out.stdout + out.stderr
        received, sent = _RECEIVED.search(text), _SENT.search(text)
        got = "?" if received is None else received.group(1)
        of = "?" if sent is None else sent.group(1)
        print(
            f"demo {'--record' if on else 'plain   '}: slave received {got} of {of} "
            f"datagrams; load average before {before}, after {_load()}"
        )
    print(f"  the session file: {tmp / 'demo.mcap'} (handyman session info FILE)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--side", choices=("both", "master", "slave", "none"), default="both")
    parser.add_argument("--demo", action="store_true", help="also the two demo runs")
    args = parser.parse_args()
    if args.side in ("both", "master"):
        master_side()
    if args.side in ("both", "slave"):
        slave_side()
    if args.demo:
        demo_runs()


if __name__ == "__main__":
    main()
