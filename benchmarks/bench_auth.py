"""Authenticated link figures: bandwidth against the plain link, and seal/open cost.

Run: ``python benchmarks/bench_auth.py``.

* **Bandwidth**: the virtual operator's whole session (``sim://session?mode=3``) through
  the master twice, plain and sealed (:class:`handyman.edges.net.auth.SealedSender`), counting
  the datagrams and bytes handed to the transport, per second of glove time; on the wire
  adds 28 B of IPv4 and UDP headers per datagram.
* **Cost**: the time per call of :meth:`Sealer.seal` and :meth:`Opener.open` (accepting a
  fresh datagram, and rejecting forged, replayed and malformed ones), and of the plain
  link's :func:`handyman.core.link.codec.decode` for comparison, in µs: calls timed in batches
  of ``BATCH``, ``BATCHES`` batches; p50 and p99 over the batches' per-call means.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable

import numpy as np

from handyman.core.features import FeatureExtractor
from handyman.core.frame import GloveFrame
from handyman.core.link.codec import decode
from handyman.core.master.session import MasterSession, sensor_index_from_library
from handyman.core.recognizers.fuzzy import FuzzyRecognizer
from handyman.edges.glove import open_glove
from handyman.edges.library import load_library
from handyman.edges.loops.runner import MasterLoop, recognize_with
from handyman.edges.net.auth import DATAGRAM_SIZE, Opener, SealedSender, Sealer, sequence_now

SESSION = "sim://session?mode=3"
IPV4_UDP_HEADERS = 28
THESIS_RATE = 8000  # bit/s, thesis 2.1
S_BAND = 256_000  # bit/s, the shared S-band link of the thesis's introduction
BATCH = 1000
BATCHES = 200
KEY = os.urandom(32)


class Counter:
    """A sender that counts what it is given."""

    def __init__(self) -> None:
        self.datagrams = 0
        self.bytes = 0

    def send(self, data: bytes) -> None:
        self.datagrams += 1
        self.bytes += len(data)


def bandwidth() -> list[str]:
    with open_glove(SESSION, paced=False) as src:
        frames: list[GloveFrame] = list(src)
        rate, sensors = src.rate, src.sensors
    lib = load_library()
    index = sensor_index_from_library(lib, sensors)
    live = recognize_with(FuzzyRecognizer(lib), FeatureExtractor(rate, sensors=sensors))
    probe = MasterSession(index)
    gestures = {}
    for frame in frames:  # recognise once; both runs replay the same gestures
        gestures[frame.t] = live(frame, probe.status)
        probe.step(gestures[frame.t], frame.values)
    duration = len(frames) / rate
    rows = []
    for name, wrap in (
        ("plain (one byte)", lambda c: c),
        ("authenticated", lambda c: SealedSender(c, Sealer(KEY, sequence_now()))),
    ):
        counter = Counter()
        loop = MasterLoop(lambda f, s: gestures[f.t], MasterSession(index), wrap(counter))
        for frame in frames:
            loop.process(frame)
        per_s = counter.datagrams / duration
        payload = 8 * counter.bytes / duration
        wire = 8 * (counter.bytes + IPV4_UDP_HEADERS * counter.datagrams) / duration
        rows.append(
            f"| {name} | {counter.bytes / counter.datagrams:g} | {per_s:.1f} | {payload:,.0f} "
            f"| {wire:,.0f} | {100 * wire / S_BAND:.1f} % | {wire / THESIS_RATE:.2f} |"
        )
    return [
        f"Bandwidth over `{SESSION}` ({len(frames)} frames, {duration:.1f} s of glove time), "
        "master only, bytes handed to the transport:",
        "",
        "| mode | B/datagram | datagrams/s | payload bit/s | IPv4+UDP bit/s "
        "| of 256 kbit/s S-band | wire / thesis 8 kbit/s |",
        "|---|---|---|---|---|---|---|",
        *rows,
    ]


def per_call(fn: Callable[[int], object]) -> tuple[float, float]:
    """p50 and p99 (µs) over batches of the per-call mean of ``fn(i)``."""
    means = []
    i = 0
    for _ in range(BATCHES):
        t = time.perf_counter_ns()
        for _ in range(BATCH):
            fn(i)
            i += 1
        means.append((time.perf_counter_ns() - t) / BATCH / 1000)
    return float(np.percentile(means, 50)), float(np.percentile(means, 99))


def cost() -> list[str]:
    n = BATCH * BATCHES
    sealer = Sealer(KEY, 1)
    fresh = [sealer.seal(i % 256) for i in range(n)]
    forged = [d[:-1] + bytes((d[-1] ^ 1,)) for d in fresh]
    plain = [bytes((0xE4,))] * n
    replay = Opener(KEY)
    replay.open(fresh[0])
    accept = Opener(KEY)
    reject = Opener(KEY)
    cases: list[tuple[str, Callable[[int], object]]] = [
        ("seal (master)", lambda i: sealer.seal(i & 0xFF)),
        ("open, accepted", lambda i: accept.open(fresh[i])),
        ("open, forged (rejected)", lambda i: reject.open(forged[i])),
        ("open, replayed (rejected)", lambda i: replay.open(fresh[0])),
        ("open, malformed (rejected)", lambda i: reject.open(plain[i])),
        ("plain `decode` (for comparison)", lambda i: decode(plain[i][0])),
    ]
    rows = []
    for name, fn in cases:
        p50, p99 = per_call(fn)
        rows.append(f"| {name} | {p50:.2f} | {p99:.2f} | {1 / p50:,.2f} M/s |")
    assert accept.stats.accepted == n and reject.stats.forged == n
    return [
        f"Cost per datagram, {BATCHES} batches of {BATCH} calls, µs per call "
        f"({DATAGRAM_SIZE}-byte datagrams, 32-byte key):",
        "",
        "| operation | p50 | p99 | rate at p50 |",
        "|---|---|---|---|",
        *rows,
    ]


def main() -> None:
    load = os.getloadavg()[0]
    print(
        f"Measured by `python benchmarks/bench_auth.py` (1-minute load average {load:.2f} "
        "when the run started).\n"
    )
    print("\n".join(bandwidth()) + "\n", flush=True)
    print("\n".join(cost()))


if __name__ == "__main__":
    main()
