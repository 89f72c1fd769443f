"""Link figures: frame-to-socket latency, bandwidth, and the observed worst resync.

Run: ``python benchmarks/bench_link.py [--write docs/performance.md]``.

* **Latency**: from a glove frame entering the master to its byte leaving the socket:
  :meth:`handyman.edges.loops.runner.MasterLoop.process`, the code path ``handyman master`` runs
  (features, recognizer, guard with its posture matcher, state machine, displacement,
  quantizer, schedule, codec,
  ``sendto`` to a UDP socket on 127.0.0.1 that another process drains). Over the virtual
  operator's whole session (``sim://session``), unpaced and paced at 90 Hz.
* **Bandwidth**: datagrams and bytes the master actually sent over that session, per second
  of glove time; on the wire adds the IPv4 (20 B) and UDP (8 B) headers per datagram.
* **Resync**: frames until a disturbed slave is in step again, over every phase of the
  schedule, against the documented bound.

``--write FILE`` replaces (or appends) the ``## Link`` section of FILE and leaves the rest.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from handyman.core.features import FeatureExtractor
from handyman.core.frame import GloveFrame
from handyman.core.gestures import GestureLibrary
from handyman.core.master.session import LinkConfig, MasterSession, sensor_index_from_library
from handyman.core.recognizers.fuzzy import Recognizer
from handyman.core.slave import SlaveMachine, SlaveState
from handyman.core.vocabulary import MODE_DOFS, Dof, Mode
from handyman.edges.glove import open_glove
from handyman.edges.library import load_library
from handyman.edges.loops.runner import MasterLoop, Recognize, recognize_with
from handyman.edges.net.udp import UdpSender

SESSION = "sim://session?mode=3"
RUNS = 3  # unpaced passes over the session
PACED_SECONDS = 5.0
IPV4_UDP_HEADERS = 28  # bytes per datagram: IPv4 20 (no options) + UDP 8
THESIS_RATE = 8000  # bit/s, thesis 2.1
TARGET_P99_US = 200.0


def _recognizer(engine: str, lib: GestureLibrary) -> Recognizer:
    if engine == "command":
        from handyman.core.recognizers.command import CommandRecognizer

        return CommandRecognizer(lib)
    from handyman.core.recognizers.fuzzy import FuzzyRecognizer

    return FuzzyRecognizer(lib)


# The receiving end runs in its own process, as the slave would: a draining thread in this
# process would compete with the measured loop for the interpreter lock.
_DRAIN = """
import socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.bind(("127.0.0.1", 0))
print(s.getsockname()[1], flush=True)
s.settimeout(30)
try:
    while s.recv(64) != b"\\xff":
        pass
except TimeoutError:
    pass
"""


class Sink:
    """A UDP socket on 127.0.0.1 in a separate process that drains whatever arrives."""

    def __init__(self) -> None:
        self._proc = subprocess.Popen(
            [sys.executable, "-c", _DRAIN], stdout=subprocess.PIPE, text=True
        )
        assert self._proc.stdout is not None
        self.address = ("127.0.0.1", int(self._proc.stdout.readline()))

    def close(self) -> None:
        # Unpaced runs overflow the drain's socket buffer, so one stop byte may be dropped.
        with UdpSender(self.address) as tx:
            deadline = time.monotonic() + 30
            while self._proc.poll() is None and time.monotonic() < deadline:
                tx.send(b"\xff")  # an invalid link byte: the drain's stop signal
                time.sleep(0.01)
        self._proc.wait(30)
        assert self._proc.stdout is not None
        self._proc.stdout.close()


def precomputed(frames: list[GloveFrame], rate: float, sensors: int) -> Recognize:
    """The fuzzy recognizer's gestures for ``frames``, looked up instead of computed."""
    lib = load_library()
    live = recognize_with(_recognizer("fuzzy", lib), FeatureExtractor(rate, sensors=sensors))
    session = MasterSession.for_library(lib, sensors=sensors, rate=rate)
    gestures = {}
    for frame in frames:
        gestures[frame.t] = live(frame, session.status)
        session.step(gestures[frame.t], frame.values, frame.button)
    return lambda frame, status: gestures[frame.t]


def latencies(
    engine: str,
    frames: list[GloveFrame],
    rate: float,
    sensors: int,
    pace: float | None,
    recognize: Recognize | None = None,
    cpu: bool = False,
) -> tuple[np.ndarray, MasterLoop]:
    """Per-frame latency in µs of MasterLoop.process over ``frames`` (``cpu``: the
    thread's CPU time instead, which leaves out time the scheduler gave to other
    processes)."""
    lib = load_library()
    sink = Sink()
    sender = UdpSender(sink.address)
    loop = MasterLoop(
        recognize
        or recognize_with(_recognizer(engine, lib), FeatureExtractor(rate, sensors=sensors)),
        MasterSession.for_library(lib, sensors=sensors, rate=rate),  # the guard on, as shipped
        sender,
    )
    out = np.empty(len(frames))
    clock = time.thread_time_ns if cpu else time.perf_counter_ns
    origin = time.perf_counter()
    for i, frame in enumerate(frames):
        if pace is not None:
            delay = origin + i * pace - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
        t0 = clock()
        loop.process(frame)
        out[i] = (clock() - t0) / 1e3
    sender.close()
    sink.close()
    return out, loop


def summary(passes: list[np.ndarray]) -> tuple[float, float, float, float]:
    """Median pass's p50 and p99, best pass's p99, worst frame, in µs."""
    p50 = [float(np.percentile(us, 50)) for us in passes]
    p99 = [float(np.percentile(us, 99)) for us in passes]
    worst = max(float(us.max()) for us in passes)
    return float(np.median(p50)), float(np.median(p99)), min(p99), worst


def worst_resync() -> dict[str, int]:
    """Frames a disturbed slave needs to be in step, worst over the schedule's phases."""
    index = sensor_index_from_library(load_library())
    raw = np.full(22, 120, dtype=np.uint8)
    master_addr = ("127.0.0.1", 40001)

    def manipulating_master() -> MasterSession:
        # Three-finger grasp, XR moved (then held), XT moving: one active and one held DoF.
        m, r = MasterSession(index), raw.copy()
        for g in ("standby", "formation3", "grasp3"):
            m.step(g, r)
        for dof, sign in ((Dof.XR, 1), (Dof.XT, -1)):
            for k in range(12):
                r[index[dof]] = 120 + sign * 2 * k
                m.step(dof.value, r)
        return m

    def feed(slave: SlaveMachine, m: MasterSession, gestures: list[str | None], t: float) -> float:
        for g in gestures:
            t += 1 / 90
            slave.receive(bytes((m.step(g, raw).byte,)), master_addr, t)
        return t

    def fresh() -> tuple[SlaveMachine, float]:
        return SlaveMachine(start=0.0), 0.0

    def other_mode() -> tuple[SlaveMachine, float]:
        slave = SlaveMachine(start=0.0)
        return slave, feed(
            slave, MasterSession(index), ["formation2", "grasp2", "grasp2", "YT", "YT", "YT"], 0.0
        )

    def link_lost() -> tuple[SlaveMachine, float]:
        slave = SlaveMachine(start=0.0)
        return slave, feed(slave, manipulating_master(), [None] * 30, 0.0) + 1.0

    histories: dict[str, Callable[[], tuple[SlaveMachine, float]]] = {
        "fresh": fresh,
        "other mode": other_mode,
        "link lost": link_lost,
    }
    k = LinkConfig().state_period
    cycle = (len(MODE_DOFS[Mode.THREE]) - 1) * k  # the refresh round-robin's period
    result = {}
    for name, make in histories.items():
        worst = 0
        for phase in range(cycle + k):
            m = manipulating_master()
            for _ in range(phase):
                m.step(None, raw)  # unheard
            slave, t = make()
            last_wrong = 0
            for n in range(1, 3 * cycle):
                out = m.step(None, raw)
                t += 1 / 90
                got = slave.receive(bytes((out.byte,)), master_addr, t)
                want = (SlaveState.MANIPULATION, Mode.THREE, Dof.XT, out.task, False)
                if (got.state, got.mode, got.manipulation, got.task, got.holding) != want:
                    last_wrong = n
            worst = max(worst, last_wrong + 1)
        result[name] = worst
    return result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", metavar="FILE", help="update FILE's '## Link' section")
    ap.add_argument(
        "--unpaced",
        action="store_true",
        help="only the unpaced latency of each path, printed (no resync, nothing written)",
    )
    ap.add_argument(
        "--cpu",
        action="store_true",
        help="with --unpaced: per-frame CPU time of the thread (leaves out preemption by "
        "other processes on a shared machine) instead of wall-clock time",
    )
    args = ap.parse_args()

    with open_glove(SESSION, paced=False) as src:
        frames = list(src)
        rate, sensors = src.rate, src.sensors
    duration = len(frames) / rate
    load = os.getloadavg()[0]
    paced_n = int(PACED_SECONDS * rate)
    lines = [
        "## Link",
        "",
        "Measured by `python benchmarks/bench_link.py` on the 2-core machine "
        f"shared with other work (1-minute load average {load:.2f} when the run started).",
        "",
        f"Latency from a glove frame entering the master to its byte leaving the socket "
        f"(`MasterLoop.process`: features, recognizer, guard, state machine, displacement, codec, "
        f"`sendto` to another process on 127.0.0.1), over the virtual operator's `{SESSION}` "
        f"({len(frames)} frames, {duration:.1f} s), in µs. *Unpaced*: frames back to back, "
        f"{RUNS} passes over the session. *Paced*: one frame every 1/{rate:g} s as from a live "
        f"glove, the first {paced_n} frames, {RUNS} passes. Target: p99 ≤ "
        f"{TARGET_P99_US:.0f} µs (the frame budget at 90 Hz is 11 111 µs).",
        "",
        "| path | timing | p50 (median pass) | p99 (median pass) | p99 (best pass) | max |",
        "|---|---|---|---|---|---|",
    ]
    sent_loop = None
    known = precomputed(frames, rate, sensors)
    figures: dict[tuple[str, str], tuple[float, float, float, float]] = {}
    paced_name = f"paced at {rate:g} Hz"
    for name, engine, recognize in (
        ("fuzzy engine", "fuzzy", None),
        ("command algorithm", "command", None),
        ("link only (gestures precomputed)", "", known),
    ):
        runs = [
            latencies(engine, frames, rate, sensors, None, recognize, cpu=args.cpu)
            for _ in range(RUNS)
        ]
        sent_loop = sent_loop or runs[0][1]
        if args.unpaced:
            f = summary([r[0] for r in runs])
            print(
                f"{name}, unpaced{' (CPU time)' if args.cpu else ''}: p50 {f[0]:.0f} µs, "
                f"p99 {f[1]:.0f} µs (median pass), best p99 {f[2]:.0f} µs, max {f[3]:.0f} µs",
                flush=True,
            )
            continue
        paced = [
            latencies(engine, frames[:paced_n], rate, sensors, 1.0 / rate, recognize)[0]
            for _ in range(RUNS)
        ]
        for timing, passes in (("unpaced", [r[0] for r in runs]), (paced_name, paced)):
            f = figures[(name, timing)] = summary(passes)
            lines.append(
                f"| {name} | {timing} | {f[0]:.0f} | {f[1]:.0f} | {f[2]:.0f} | {f[3]:.0f} |"
            )
        print("\n".join(lines[-2:]), flush=True)
    if args.unpaced:
        return
    verdict = ", ".join(
        f"{name} {timing} {f[1]:.0f} µs ({'met' if f[1] <= TARGET_P99_US else 'missed'})"
        for (name, timing), f in figures.items()
    )
    link = "link only (gestures precomputed)"
    ratio = figures[(link, paced_name)][0] / figures[(link, "unpaced")][0]
    lines += [
        "",
        f"Against the {TARGET_P99_US:.0f} µs p99 target (median pass): {verdict}. Paced runs "
        f"are slower for every path; the link-only path's paced median is {ratio:.0f} times "
        "its unpaced one: on this machine, code that runs right after the process slept (as "
        "it does between glove frames) runs that much slower than the same code back to back.",
    ]

    assert sent_loop is not None
    datagrams = sent_loop.sent
    payload = datagrams  # one byte each
    per_s = datagrams / duration
    ours_payload = 8 * payload / duration
    ours_wire = 8 * (payload + IPV4_UDP_HEADERS * datagrams) / duration

    def row(name: str, payload_bytes: float) -> str:
        p = 8 * payload_bytes * per_s
        w = 8 * (payload_bytes + IPV4_UDP_HEADERS) * per_s
        return f"| {name} | {payload_bytes:g} | {p:,.0f} | {w:,.0f} | {w / THESIS_RATE:.2f} |"

    lines += [
        "",
        f"Bandwidth over the same session: the master sent {datagrams} datagrams of one byte "
        f"in {duration:.1f} s of glove time ({per_s:.1f} datagrams/s). On the wire adds "
        f"{IPV4_UDP_HEADERS} B of IPv4 and UDP headers per datagram (no Ethernet framing). "
        "The other rows send the same datagram rate with a different payload.",
        "",
        "| stream | payload B/frame | payload bit/s | IPv4+UDP bit/s | wire / thesis 8 kbit/s |",
        "|---|---|---|---|---|",
        f"| one-byte link (measured) | 1 | {ours_payload:,.0f} | {ours_wire:,.0f} | "
        f"{ours_wire / THESIS_RATE:.2f} |",
        row("22 raw sensors, 8-bit", 22),
        row("22 joint angles, float32 (joint-space mapping)", 88),
    ]
    print("\n".join(lines[-6:]), flush=True)

    resync = worst_resync()
    bound = LinkConfig().resync_frames
    lines += [
        "",
        f"Resync: frames until a disturbed slave is in step again (state, type, task, not "
        f"holding), worst over every phase of the schedule, in three-finger manipulation; "
        f"documented bound {bound} frames ({bound / rate * 1e3:.0f} ms at {rate:g} Hz).",
        "",
        "| slave before | worst frames | ms at 90 Hz |",
        "|---|---|---|",
        *[f"| {k} | {v} | {v / rate * 1e3:.0f} |" for k, v in resync.items()],
        "",
    ]
    text = "\n".join(lines)
    print("\n".join(lines[-len(resync) - 4 :]))
    if args.write:
        path = Path(args.write)
        old = path.read_text() if path.exists() else ""
        if "\n## Link\n" in "\n" + old:
            head, _, rest = ("\n" + old).partition("\n## Link\n")
            tail = rest.split("\n## ", 1)
            new = head[1:] + "\n" + text + ("\n## " + tail[1] if len(tail) > 1 else "")
        else:
            new = old.rstrip("\n") + ("\n\n" if old else "") + text
        path.write_text(new)
        print(f"wrote the Link section of {path}")


if __name__ == "__main__":
    main()
