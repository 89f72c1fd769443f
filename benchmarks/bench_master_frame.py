"""The master's per-frame time with the loaded heap in and out of the garbage collector.

Run: ``python benchmarks/bench_master_frame.py [--rounds N] [--plays P] [--url URL]``.
Each round is a fresh process, as a ``handyman master`` run is: it builds the fuzzy
recogniser (which loads about a hundred thousand long-lived objects: modules, the
engines), then plays the virtual operator's session (default ``sim://XT?mode=3``) ``P``
times through a :class:`~handyman.core.master.pipeline.MasterPipeline`, as fast as it
goes, timing each frame's ``process`` and keeping every frame and result (as the demo
keeps them for its offline pass and a recorder's queue holds them). Rounds alternate
between

* ``collector sees all``: Python's default. The first full (generation 2) pass after
  start-up comes within seconds of glove time and walks every loaded object.
* ``heap frozen``: inside :func:`handyman.edges.loops.priority.heap_frozen`, as the master,
  slave and demo loops run.

Printed per condition: frames, p50 / p99 / max per frame (ms), frames over 10 ms, and
full passes seen (``gc.callbacks``); first, one ``gc.collect()`` of the loaded heap each
way. ``docs/performance.md`` ("Garbage collection") quotes the figures.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import json
import subprocess
import sys
import time

import numpy as np

from handyman.edges.loops.priority import heap_frozen

FROZEN, DEFAULT = "heap frozen", "collector sees all"


def _built():
    from handyman.core.recognizers import make_recognizer
    from handyman.edges.library import load_library

    lib = load_library(None)
    return lib, make_recognizer("fuzzy", lib)


def one_round(url: str, plays: int, frozen: bool) -> dict:
    """Per-frame milliseconds and full passes over ``plays`` plays of ``url``."""
    from handyman.core.master.pipeline import MasterPipeline
    from handyman.edges.glove import open_glove

    lib, recognizer = _built()
    full: list[float] = []

    def seen(phase: str, info: dict) -> None:
        if phase == "start" and info["generation"] == 2:
            full.append(1)

    gc.callbacks.append(seen)
    times, kept = [], []
    with heap_frozen() if frozen else contextlib.nullcontext():
        for _ in range(plays):
            with open_glove(url, paced=False) as src:
                pipe = MasterPipeline.for_library(
                    lib, recognizer, rate=src.rate, sensors=src.sensors
                )
                for frame in src:
                    a = time.perf_counter()
                    result = pipe.process(frame)
                    times.append((time.perf_counter() - a) * 1e3)
                    kept.append((frame, result))
    return {"ms": times, "full": len(full)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=6, help="rounds, alternating (default 6)")
    ap.add_argument(
        "--plays", type=int, default=2, help="plays of the source per round (default 2)"
    )
    ap.add_argument(
        "--url", default="sim://XT?mode=3", help="glove source (default sim://XT?mode=3)"
    )
    ap.add_argument("--one", choices=("frozen", "default"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one_round(args.url, args.plays, args.one == "frozen")))
        return
    _built()
    print(f"loaded heap: {len(gc.get_objects()):,} objects the collector tracks")
    for name in (DEFAULT, FROZEN):
        gc.collect()
        with heap_frozen() if name == FROZEN else contextlib.nullcontext():
            a = time.perf_counter()
            gc.collect()
            print(f"one gc.collect(), {name}: {(time.perf_counter() - a) * 1e3:.1f} ms")
    got: dict[str, list[dict]] = {DEFAULT: [], FROZEN: []}
    for r in range(args.rounds):
        name = (DEFAULT, FROZEN)[r % 2]
        out = subprocess.run(
            [sys.executable, __file__, "--one", "frozen" if name == FROZEN else "default",
             "--url", args.url, "--plays", str(args.plays)],
            capture_output=True, text=True, check=True,
        )  # fmt: skip
        got[name].append(json.loads(out.stdout))
    print(
        f"{args.rounds} rounds (fresh processes) of {args.plays} plays of {args.url}, alternating"
    )
    for name, rounds in got.items():
        ms = np.concatenate([r["ms"] for r in rounds])  # (frames,)
        worst = ", ".join(f"{max(r['ms']):.1f}" for r in rounds)
        print(
            f"{name:>18}: {ms.size} frames, p50 {np.median(ms):.3f} / p99 "
            f"{np.percentile(ms, 99):.3f} ms, max per round {worst} ms, "
            f"{int((ms > 10).sum())} over 10 ms, {sum(r['full'] for r in rounds)} full passes"
        )


if __name__ == "__main__":
    main()
