"""Engine benchmark: handyman (numpy, numba batch, numba single frame) against peers.

Run from the repository root::

    python benchmarks/bench_engine.py                   # print the markdown table
    python benchmarks/bench_engine.py --write-docs      # and refresh docs/performance.md

Every engine evaluates the same seeded gesture-like system (benchmarks/gesture_system.py)
on the same frames. handyman's figures are medians over ``--repeats`` runs; peers are
slow, so they run once with a time cap (the frames they reach are reported). max |Δ| is
taken over frames where handyman fires a rule (peers disagree on the no-fire value).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
import warnings
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import peers  # noqa: E402
from gesture_system import build_gesture_fis, make_frames  # noqa: E402
from handyman.core.fuzzy import Engine  # noqa: E402

DOCS = HERE.parent / "docs" / "performance.md"
# The batch threads the numba engine is given (the core starts none): one per usable CPU.
WORKERS = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
POOL = ThreadPoolExecutor(WORKERS, thread_name_prefix="bench-fis")
BEGIN = "<!-- bench_engine:begin -->"
END = "<!-- bench_engine:end -->"


@dataclass
class Row:
    engine: str
    build: str = "–"
    single: str = "–"
    batch: str = "–"
    delta: str = "–"
    no_fire: str = "–"
    note: str = ""


def fmt_rate(x: float) -> str:
    return f"{x:,.0f}"


def fmt_delta(ours: np.ndarray, theirs: np.ndarray, fired: np.ndarray) -> str:
    ok = fired[: len(theirs)] & np.isfinite(theirs)
    if not ok.any():
        return "n/a"
    return f"{np.max(np.abs(theirs[ok] - ours[: len(theirs)][ok])):.2g} (n={int(ok.sum())})"


def timed_frames(fn, X: np.ndarray, cap: float) -> tuple[np.ndarray, np.ndarray]:  # type: ignore[no-untyped-def]
    """Call ``fn`` on one frame at a time until ``cap`` seconds; (outputs, seconds each)."""
    ys, ts = [], []
    start = time.perf_counter()
    for x in X:
        t0 = time.perf_counter()
        ys.append(fn(x[None, :])[0])
        ts.append(time.perf_counter() - t0)
        if time.perf_counter() - start > cap:
            break
    return np.array(ys), np.array(ts)


def single_str(ts: np.ndarray) -> str:
    return f"{np.median(ts) * 1e6:,.0f} / {np.percentile(ts, 99) * 1e6:,.0f}"


# ---------------------------------------------------------------------- handyman
COLD = """
import time, numpy as np
from gesture_system import build_gesture_fis
from handyman.core.fuzzy import Engine
eng = Engine(build_gesture_fis(), backend="numba")
t0 = time.perf_counter()
eng.evaluate(np.full((1, 22), 100.0), on_no_rule="ignore", on_out_of_range="ignore")
print(time.perf_counter() - t0)
"""


def cold_compile_seconds() -> float:
    """First evaluation in a fresh process with an empty numba cache (a full compile)."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        proc = subprocess.run(
            [sys.executable, "-c", COLD], cwd=HERE, env=env, capture_output=True, text=True,
            check=True,
        )  # fmt: skip
    return float(proc.stdout.strip().splitlines()[-1])


def bench_ours(fis, X: np.ndarray, repeats: int, rows: list[Row]) -> dict:  # type: ignore[no-untyped-def]
    quiet = {"on_no_rule": "ignore"}
    t0 = time.perf_counter()
    numpy_eng = Engine(fis, backend="numpy")
    build_numpy = time.perf_counter() - t0
    ref = numpy_eng.evaluate(X, **quiet)[:, 0]
    strengths = numpy_eng.rule_strengths(X)
    fired = strengths.max(axis=1) > 0  # every rule has a consequent

    runs, p50s, p99s = [], [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        numpy_eng.evaluate(X, **quiet)
        runs.append(X.shape[0] / (time.perf_counter() - t0))
        ts = np.empty(X.shape[0])
        for k, x in enumerate(X):
            t1 = time.perf_counter_ns()
            numpy_eng.evaluate_one(x, **quiet)
            ts[k] = time.perf_counter_ns() - t1
        p50s.append(np.median(ts) / 1e3)
        p99s.append(np.percentile(ts, 99) / 1e3)
    rows.append(
        Row(
            "handyman numpy path (101 points)",
            f"{build_numpy * 1e3:.0f} ms",
            f"{np.median(p50s):.0f} / {np.median(p99s):.0f}",
            fmt_rate(float(np.median(runs))),
            "0 (reference)",
            "520 (mid-range) + warning",
        )
    )
    result = {
        "fired": fired,
        "ref": ref,
        "numpy_rate": float(np.median(runs)),
        "rules_per_frame": float((strengths > 0).sum(axis=1).mean()),
    }
    try:
        t0 = time.perf_counter()
        fast = Engine(fis, backend="numba", pool_map=POOL.map)
        fast.evaluate(X[:1], **quiet)  # loads the cached kernel (or compiles it once)
        warm = time.perf_counter() - t0
    except Exception as exc:  # numba missing: report and go on
        rows.append(Row("handyman numba kernel", note=f"unavailable: {exc}"))
        return result
    y_fast = fast.evaluate(X, **quiet)[:, 0]
    delta = float(np.max(np.abs(y_fast - ref)))
    big = np.ascontiguousarray(np.tile(X, (100, 1)))
    small_runs, big_runs, p50s, p99s = [], [], [], []
    for _ in range(repeats):
        n_calls, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < 0.5:
            fast.evaluate(X, **quiet)
            n_calls += 1
        small_runs.append(n_calls * X.shape[0] / (time.perf_counter() - t0))
        t0 = time.perf_counter()
        fast.evaluate(big, **quiet)
        big_runs.append(big.shape[0] / (time.perf_counter() - t0))
        ts = np.empty(X.shape[0])
        for k, x in enumerate(X):
            t1 = time.perf_counter_ns()
            fast.evaluate_one(x, **quiet)
            ts[k] = time.perf_counter_ns() - t1
        p50s.append(np.median(ts) / 1e3)
        p99s.append(np.percentile(ts, 99) / 1e3)
    # CPU time of the serial kernel (calls of 500 frames stay on the calling thread):
    # unlike wall-clock rates it hardly depends on what else runs on the machine.
    cpu_ns = []
    for _ in range(repeats):
        t0 = time.thread_time_ns()
        for lo in range(0, X.shape[0], 500):
            fast.evaluate(X[lo : lo + 500], **quiet)
        cpu_ns.append((time.thread_time_ns() - t0) / X.shape[0])
    cold = cold_compile_seconds()
    rows.append(
        Row(
            "handyman numba kernel (101 points)",
            f"first call {warm:.2f} s (cached kernel), {cold:.1f} s (cold compile)",
            f"{np.median(p50s):.1f} / {np.median(p99s):.1f}",
            f"{fmt_rate(float(np.median(small_runs)))} (2,000-frame calls); "
            f"{fmt_rate(float(np.median(big_runs)))} (200,000-frame call); "
            f"one thread: {np.median(cpu_ns):.0f} ns CPU per frame",
            f"{delta:.2g} vs numpy path",
            "520 (mid-range) + warning",
        )
    )
    result.update(
        cpu_ns=float(np.median(cpu_ns)),
        small_rate=float(np.median(small_runs)),
        big_rate=float(np.median(big_runs)),
        p50=float(np.median(p50s)),
        p99=float(np.median(p99s)),
        runs_small=small_runs,
        runs_big=big_runs,
        runs_p50=p50s,
        runs_p99=p99s,
        warm=warm,
    )
    return result


# ---------------------------------------------------------------------- peers
def bench_simpful(fis, X, fired, ref, cap, rows):  # type: ignore[no-untyped-def]
    try:
        t0 = time.perf_counter()
        fn = peers.simpful_engine(fis, subdivisions=101)
        build = time.perf_counter() - t0
    except ImportError as exc:
        rows.append(Row("simpful", note=f"not installed: {exc}"))
        return
    ys, ts = timed_frames(fn, X, cap)
    rows.append(
        Row(
            "simpful (`subdivisions=101`)",
            f"{build:.2f} s",
            single_str(ts),
            "no vectorised API",
            fmt_delta(ref, ys, fired),
            "0 + printed warning",
            f"{len(ys)} frames in the {cap:.0f} s cap",
        )
    )


def bench_pyfuzzylite(fis, X, fired, ref, cap, rows):  # type: ignore[no-untyped-def]
    for resolution in (101, None):
        label = f"Centroid {resolution}" if resolution else "Centroid default (1000)"
        try:
            t0 = time.perf_counter()
            batch, single = peers.pyfuzzylite_engine(fis, resolution)
            build = time.perf_counter() - t0
        except ImportError as exc:
            rows.append(Row("pyfuzzylite", note=f"not installed: {exc}"))
            return
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # its NaN arithmetic on no-fire frames
            t0 = time.perf_counter()
            yb = batch(X)
            rate = X.shape[0] / (time.perf_counter() - t0)
            ys, ts = timed_frames(single, X, cap)
        rows.append(
            Row(
                f"pyfuzzylite {metadata.version('pyfuzzylite')} ({label})",
                f"{build:.2f} s",
                single_str(ts),
                fmt_rate(rate) + " (vectorised)",
                fmt_delta(ref, yb, fired),
                "NaN",
                f"single frame: {len(ys)} frames in the {cap:.0f} s cap",
            )
        )


def bench_fuzzylite_cli(fis, X, fired, ref, repeats, rows):  # type: ignore[no-untyped-def]
    if peers.fuzzylite_cli() is None:
        rows.append(Row("fuzzylite 6.0 CLI", note="not on PATH"))
        return
    for resolution in (None, 101, 1000):
        y, report = peers.fuzzylite_run(fis, X, resolution, repeats)
        lines = [ln.split("\t") for ln in report.strip().splitlines()]
        stats = dict(zip(lines[0], lines[1], strict=False))
        per_eval_ns = float(stats["mean(t)"]) / float(stats["evaluations"])
        label = f"Centroid {resolution}" if resolution else "Centroid 100 (its .fis import)"
        rows.append(
            Row(
                f"fuzzylite 6.0 CLI `benchmark` ({label})",
                "–",
                f"{per_eval_ns / 1e3:,.0f} (mean)",
                f"{fmt_rate(1e9 / per_eval_ns)} (per-frame loop)",
                fmt_delta(ref, y, fired),
                "NaN",
                f"{stats['evaluations']} frames x {stats['runs']} runs; "
                "FLL from handyman's .fis writer",
            )
        )


def skfuzzy_child(n_frames: int, cap: float) -> None:
    """Runs in a subprocess (the build may exceed the parent's timeout)."""
    fis = build_gesture_fis()
    X = make_frames()
    ref_engine = Engine(fis, backend="numpy")
    fired = ref_engine.rule_strengths(X).max(axis=1) > 0
    idx = np.flatnonzero(fired)[:n_frames]
    t0 = time.perf_counter()
    sim = peers.skfuzzy_build(fis)
    build = time.perf_counter() - t0
    ys, ts = [], []
    start = time.perf_counter()
    for k in idx:
        t1 = time.perf_counter()
        ys.append(float(peers.skfuzzy_evaluate(sim, fis, X[k : k + 1])[0]))
        ts.append(time.perf_counter() - t1)
        if time.perf_counter() - start > cap:
            break
    ref = ref_engine.evaluate(X[idx[: len(ys)]])[:, 0]
    print(
        json.dumps({"build": build, "ts": ts, "delta": float(np.max(np.abs(np.array(ys) - ref)))})
    )


def bench_skfuzzy(timeout, n_frames, cap, rows):  # type: ignore[no-untyped-def]
    try:
        version = metadata.version("scikit-fuzzy")
    except metadata.PackageNotFoundError:
        rows.append(Row("scikit-fuzzy", note="not installed"))
        return
    cmd = [sys.executable, __file__, "--skfuzzy-child", str(n_frames), str(cap)]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=True)
    except subprocess.TimeoutExpired:
        rows.append(Row(f"scikit-fuzzy {version}", f"> {timeout:.0f} s (gave up)"))
        return
    res = json.loads(proc.stdout.strip().splitlines()[-1])
    ts = np.array(res["ts"])
    rows.append(
        Row(
            f"scikit-fuzzy {version} (input grid 0.5, output grid 0.1)",
            f"{res['build']:.0f} s",
            single_str(ts),
            "–",
            f"{res['delta']:.2g} (n={len(ts)})",
            "output key missing",
            f"{len(ts)} firing frames (cap {cap:.0f} s); exact centroid of its own grid",
        )
    )


# ---------------------------------------------------------------------- report
def machine() -> list[str]:
    try:
        cpu = next(
            ln.split(":", 1)[1].strip()
            for ln in subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines()
            if ln.startswith("Model name")
        )
    except (OSError, StopIteration):
        cpu = platform.processor() or "unknown"
    versions = []
    for pkg in ("numpy", "numba", "llvmlite", "simpful", "pyfuzzylite", "scikit-fuzzy"):
        try:
            versions.append(f"{pkg} {metadata.version(pkg)}")
        except metadata.PackageNotFoundError:
            versions.append(f"{pkg} (absent)")
    return [
        f"- CPU: {cpu}, {os.cpu_count()} logical cores; handyman batch threads: {WORKERS}",
        f"- Python {platform.python_version()} on {platform.system()} {platform.release()}",
        f"- {', '.join(versions)}",
    ]


def table(rows: list[Row]) -> list[str]:
    out = [
        "| engine (configuration) | build | single frame p50 / p99 (µs) | batch frames/s "
        "| max \\|Δ\\| vs handyman | no rule fired | notes |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        out.append(
            f"| {r.engine} | {r.build} | {r.single} | {r.batch} | {r.delta} | {r.no_fire} "
            f"| {r.note} |"
        )
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=7, help="runs per handyman figure (median)")
    ap.add_argument("--frames", type=int, default=2000)
    ap.add_argument("--cap", type=float, default=20.0, help="seconds per single-frame peer")
    ap.add_argument("--skfuzzy-timeout", type=float, default=600.0)
    ap.add_argument("--skfuzzy-frames", type=int, default=10)
    ap.add_argument("--no-skfuzzy", action="store_true", help="skip scikit-fuzzy (slow build)")
    ap.add_argument("--write-docs", action="store_true", help=f"refresh {DOCS.name}")
    ap.add_argument("--skfuzzy-child", nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.skfuzzy_child:
        skfuzzy_child(int(args.skfuzzy_child[0]), float(args.skfuzzy_child[1]))
        return 0

    fis = build_gesture_fis()
    X = make_frames(args.frames)
    rows: list[Row] = []
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    load_before = os.getloadavg()
    ours = bench_ours(fis, X, args.repeats, rows)
    fired, ref = ours["fired"], ours["ref"]
    print(f"system: 22 inputs, {len(fis.rules)} rules; {int(fired.sum())} of {len(X)} frames fire",
          file=sys.stderr)  # fmt: skip
    bench_simpful(fis, X, fired, ref, args.cap, rows)
    bench_pyfuzzylite(fis, X, fired, ref, args.cap / 2, rows)
    bench_fuzzylite_cli(fis, X, fired, ref, args.repeats, rows)
    if not args.no_skfuzzy:
        bench_skfuzzy(args.skfuzzy_timeout, args.skfuzzy_frames, args.cap, rows)

    cmd = "python benchmarks/bench_engine.py " + " ".join(a for a in sys.argv[1:])
    lines = [
        f"Measured {started} with `{cmd.strip()}` "
        f"({len(X)} frames, {int(fired.sum())} fire, {ours['rules_per_frame']:.1f} of "
        f"{len(fis.rules)} rules fire per frame on average; handyman figures are medians "
        f"of {args.repeats} runs).",
        "",
        *machine(),
        "- load average (1, 5, 15 min) before / after the run: "
        f"{' '.join(f'{v:.2f}' for v in load_before)} / "
        f"{' '.join(f'{v:.2f}' for v in os.getloadavg())} (other jobs share the 2 cores)",
        "",
        *table(rows),
    ]
    if "small_rate" in ours:
        lines += [
            "",
            "handyman numba runs (frames/s, 2,000-frame calls): "
            + ", ".join(fmt_rate(v) for v in ours["runs_small"]),
            "handyman numba runs (frames/s, 200,000-frame call): "
            + ", ".join(fmt_rate(v) for v in ours["runs_big"]),
            "handyman single-frame runs p50 / p99 (µs): "
            + ", ".join(
                f"{a:.1f}/{b:.1f}" for a, b in zip(ours["runs_p50"], ours["runs_p99"], strict=True)
            ),
        ]
    text = "\n".join(lines)
    print(text)
    if args.write_docs:
        doc = DOCS.read_text()
        if BEGIN not in doc or END not in doc:
            raise SystemExit(f"{DOCS} lacks the {BEGIN} / {END} markers")
        head, rest = doc.split(BEGIN, 1)
        _, tail = rest.split(END, 1)
        DOCS.write_text(f"{head}{BEGIN}\n{text}\n{END}{tail}")
        print(f"wrote {DOCS}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
