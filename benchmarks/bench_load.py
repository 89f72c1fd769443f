"""Load: master and slave at full speed over real UDP on 127.0.0.1, for a long session.

The master runs in this process (recognizer, state machine, displacement, one datagram
per frame) over the virtual operator's session recorded once and replayed at speed 0 in a
loop until ``--frames`` frames; the slave is a ``handyman slave`` process. Both
processes' resident memory is sampled from ``/proc/PID/status`` while they run. At the end
the slave's ``final`` log line says how many datagrams it received; the master's count
says how many it sent.

    python benchmarks/bench_load.py [--frames 1000000]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from handyman.core.features import FeatureExtractor
from handyman.core.frame import GloveFrame
from handyman.core.master.session import MasterSession, sensor_index_from_library
from handyman.core.recognizers import make_recognizer
from handyman.edges.glove import open_glove
from handyman.edges.glove.recording import write_recording
from handyman.edges.library import load_library
from handyman.edges.loops.runner import MasterLoop, recognize_with, run_master
from handyman.edges.net.udp import UdpReceiver, UdpSender, format_address, parse_address
from handyman.sim.operator import simulate
from handyman.sim.scenarios import resolve_scenario


def rss_kib(pid: int | str = "self") -> int:
    """Resident set size of a process, KiB (Linux)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise RuntimeError(f"no VmRSS for {pid}")


@dataclass
class Samples:
    """(seconds, KiB) samples of one process."""

    points: list[tuple[float, int]]

    def summary(self) -> dict[str, float]:
        """Start, peak, end (MiB), growth over the second half (KiB) and the least-squares
        slope over the second half (KiB/s): after start-up, memory must stay flat."""
        t = [p[0] for p in self.points]
        r = [p[1] for p in self.points]
        half = len(t) // 2
        xs, ys = t[half:], r[half:]
        mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
        den = sum((x - mx) ** 2 for x in xs)
        slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys, strict=True)) / den if den else 0.0
        return {
            "start_mib": r[0] / 1024,
            "peak_mib": max(r) / 1024,
            "end_mib": r[-1] / 1024,
            "second_half_growth_kib": r[-1] - r[half],
            "slope_kib_per_s": slope,
        }


def buffer_capacity(sent: int = 20_000) -> dict[str, int]:
    """How many one-byte datagrams an unread socket on 127.0.0.1 holds: with the kernel's
    default receive buffer, and as a :class:`UdpReceiver` (which asks for a larger one)."""
    out = {}
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    plain = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    plain.bind(("127.0.0.1", 0))
    plain.setblocking(False)
    with UdpReceiver(("127.0.0.1", 0)) as rx:
        for address in (plain.getsockname(), rx.address):
            for _ in range(sent):
                tx.sendto(b"\xe0", address)
        held = 0
        with contextlib.suppress(BlockingIOError):
            while True:
                plain.recv(64)
                held += 1
        out["default"] = held
        held = 0
        while rx.receive(0) is not None:
            held += 1
        out["UdpReceiver"] = held
    plain.close()
    tx.close()
    return out


def looped(url: str, frames: int) -> Iterator[GloveFrame]:
    """``frames`` frames of the recording at ``url``, replayed back to back, times shifted."""
    offset = 0.0
    n = 0
    while True:
        with open_glove(url, paced=False) as src:
            last = 0.0
            for f in src:
                if n == frames:
                    return
                last = f.t
                yield GloveFrame(offset + f.t, f.values)
                n += 1
        offset += last + 1.0 / 90


def run(frames: int, workdir: Path, sample_every: float = 0.5) -> dict[str, object]:
    """Run the load test; return the figures."""
    lib = load_library()
    rec = simulate(resolve_scenario("session"), subject=0, seed=0, mode=3, rate=90.0)
    path = workdir / "session.csv"
    write_recording(path, rec)
    url = f"replay://{path}?speed=0"
    # Built before the slave starts: its --idle-exit clock runs from then, and on a busy
    # machine the build takes longer than the idle limit.
    recognizer = make_recognizer("fuzzy", lib)
    slave_log = workdir / "slave.jsonl"
    command = [sys.executable, "-m", "handyman", "slave", "--listen", "udp://127.0.0.1:0"]
    command += ["--log", str(slave_log), "--idle-exit", "2"]
    slave = subprocess.Popen(
        command,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert slave.stderr is not None
        line = slave.stderr.readline()
        address = parse_address(line.rsplit(" ", 1)[1].strip())
        session = MasterSession(sensor_index_from_library(lib, rec.sensors))
        recognize = recognize_with(recognizer, FeatureExtractor(rec.rate, sensors=rec.sensors))
        master_rss, slave_rss = Samples([]), Samples([])
        done = threading.Event()
        t0 = time.monotonic()

        def sample() -> None:
            while not done.is_set():
                now = time.monotonic() - t0
                master_rss.points.append((now, rss_kib()))
                slave_rss.points.append((now, rss_kib(slave.pid)))
                done.wait(sample_every)

        sampler = threading.Thread(target=sample, daemon=True)
        with UdpSender(address) as sender:
            loop = MasterLoop(recognize, session, sender)
            sampler.start()
            summary = run_master(looped(url, frames), loop, speed=0, tail=0)
            elapsed = time.monotonic() - t0
        time.sleep(0.5)
        done.set()
        sampler.join()
        slave.wait(60)
    finally:
        if slave.poll() is None:
            slave.kill()
            slave.wait(60)
        if slave.stderr is not None:
            slave.stderr.close()
    final = json.loads(slave_log.read_text().splitlines()[-1])
    return {
        "socket_holds_datagrams": buffer_capacity(),
        "frames": summary.frames,
        "sent": summary.sent,
        "send_errors": summary.send_errors,
        "received": final["stats"]["received"],
        "invalid": final["stats"]["invalid"],
        "seconds": elapsed,
        "frames_per_s": summary.frames / elapsed,
        "slave_final_state": final["state"],
        "master": master_rss.summary(),
        "slave": slave_rss.summary(),
        "samples": len(master_rss.points),
        "slave_address": format_address(address),
    }


def main() -> None:
    """Run and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=1_000_000, help="frames (default 1 000 000)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        r = run(args.frames, Path(tmp))
    print(json.dumps(r, indent=2))
    lost = int(r["sent"]) - int(r["received"])  # type: ignore[call-overload]
    print(
        f"{r['frames']} frames in {r['seconds']:.1f} s ({r['frames_per_s']:.0f} frames/s); "
        f"sent {r['sent']}, slave received {r['received']} (lost {lost})",
        file=sys.stderr,
    )


if __name__ == "__main__":
    main()
