"""Glove-layer timings: virtual operator, features, byte parser, driver on the emulator.

Run: ``python benchmarks/bench_glove.py``. Prints one line per figure;
docs/glove.md quotes them. Each figure is the median of REPEATS runs.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import numpy as np

from handyman.core.features import FeatureExtractor, compute_features
from handyman.edges.glove.emulator import GloveEmulator
from handyman.edges.glove.protocol import FrameLayout, FrameParser, encode_frame
from handyman.sim.operator import simulate
from handyman.sim.scenarios import resolve_scenario

REPEATS = 5


def median_time(fn: Callable[[], object]) -> float:
    times = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    session = resolve_scenario("session")
    rec = simulate(session)
    n = len(rec)
    t = median_time(lambda: simulate(session, subject=5, seed=1))
    print(f"simulate session: {n} frames ({rec.t[-1]:.1f} s of glove time) in {t * 1e3:.1f} ms")

    t = median_time(lambda: compute_features(rec.raw))
    print(f"compute_features: {n} frames in {t * 1e3:.2f} ms ({t / n * 1e6:.2f} µs/frame)")

    def stream() -> None:
        fx = FeatureExtractor()
        for row in rec.raw:
            fx.push(row)

    t = median_time(stream)
    print(f"FeatureExtractor.push: {t / n * 1e6:.1f} µs/frame")

    layout = FrameLayout(22, "stream")
    data = b"".join(encode_frame(layout, row.tobytes()) for row in np.clip(rec.raw, 1, 254))

    def parse_whole() -> None:
        FrameParser(layout).feed(data)

    def parse_frames() -> None:
        p = FrameParser(layout)
        for i in range(0, len(data), layout.size):
            p.feed(data[i : i + layout.size])

    t = median_time(parse_whole)
    print(f"FrameParser.feed, one chunk: {t / n * 1e6:.2f} µs/frame")
    t = median_time(parse_frames)
    print(f"FrameParser.feed, a frame per call: {t / n * 1e6:.2f} µs/frame")

    try:
        from handyman.edges.glove.serial import SerialGlove
    except ImportError:  # pragma: no cover
        return
    polls = 500
    frames = list(rec.frames())[:polls]
    with GloveEmulator(frames) as emu, SerialGlove("bench", emu.port, mode="poll", rate=1e5) as g:
        start = time.perf_counter()
        for _ in range(polls - 1):
            next(g)
        t = time.perf_counter() - start
    print(f"poll round trip on a pty (G → reply → GloveFrame): {t / (polls - 1) * 1e6:.0f} µs")


if __name__ == "__main__":
    main()
