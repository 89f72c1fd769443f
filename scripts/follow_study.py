"""Entry offset and stroke following through the guarded master, per manipulation type.

Run: ``python scripts/follow_study.py [--subjects 0 3 6] [--seed 7] [--engine fuzzy]
[--speed COUNTS_PER_S]``.

The virtual operator performs each single-manipulation scenario (``sim://XR`` ...
``sim://PG``; six-DoF types in mode 3, XR also in mode 2, XT in mode 5, PG in its own mode)
with ground truth (:func:`handyman.sim.operator.simulate_with_truth`); the master runs
with its default guard (:func:`handyman.apps.experiments.trace_master`).

* **Entry offset**: the largest command (as sent) of the intended DoF while the master is
  in manipulation before the first stroke begins, in link quantizer steps
  (:data:`handyman.core.link.codec.STEP`).
* **Follow**: per stroke half (out, back), the command's change (before quantisation,
  12 frames after the half ends) over gain × the measured joint's change during the half,
  both clipped to the DoF's limits from where the command started.

Which subjects are design subjects: :data:`handyman.sim.operator.DESIGN_SUBJECTS`.
"""

from __future__ import annotations

import argparse

import numpy as np

from handyman.apps import evaluation as ev
from handyman.apps.experiments import trace_master
from handyman.core.link.codec import STEP
from handyman.core.master.displacement import DEFAULT_DOF_SETTINGS
from handyman.core.recognizers import make_recognizer
from handyman.core.sensors import sensor_index
from handyman.core.vocabulary import Dof
from handyman.edges.library import load_library
from handyman.sim.operator import simulate_with_truth
from handyman.sim.scenarios import resolve_scenario

CELLS = (("XR", 3), ("XT", 3), ("YR", 3), ("YT", 3), ("ZR", 3), ("ZT", 3), ("XR", 2), ("XT", 5))
CELLS += (("PG", 5),)
SETTLE = 12  # frames after a stroke half for the command to arrive (estimator lag, pause)


def follow(trace, rec, truth, manipulation, lib):
    """(ratios per stroke half, entry offset in steps)."""
    dof = Dof(manipulation)
    s = DEFAULT_DOF_SETTINGS[dof]
    k = ev.DOFS.index(manipulation)
    motion = lib.gestures[manipulation].motion
    counts = rec.raw[:, sensor_index(motion.measured_on, rec.sensors)].astype(float)
    task = trace.task[:, k]
    ratios, first = [], None
    for stroke in np.unique(truth.stroke[truth.stroke >= 0]):
        for phase in (2, 3):  # out, back
            idx = np.flatnonzero((truth.stroke == stroke) & (truth.phase == phase))
            if not len(idx):
                continue
            a, b = idx[0], idx[-1] + 1
            first = a if first is None else first
            start = task[a - 1]
            want = np.clip(start + s.gain * (counts[b - 1] - counts[a - 1]), s.lower, s.upper)
            got = task[min(b + SETTLE, len(task) - 1)] - start
            if abs(want - start) > 1e-9:
                ratios.append(got / (want - start))
    manipulating = np.array([x.startswith("manipulation") for x in trace.states])
    before = manipulating & (np.arange(len(trace)) < (first if first is not None else 0))
    offset = float(np.abs(trace.sent[before, k]).max()) if before.any() else 0.0
    return np.array(ratios), offset / STEP[dof]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--subjects", type=int, nargs="+", default=[0, 3, 6])
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--engine", default="fuzzy")
    ap.add_argument("--speed", type=float, default=None, help="mean stroke speed, counts/s")
    args = ap.parse_args()
    lib = load_library()
    recognizer = make_recognizer(args.engine, lib)
    print(f"engine {args.engine}, subjects {args.subjects}, seed {args.seed}, speed {args.speed}")
    print("| type | mode | entry offset max (steps) | follow min | follow median | not entered |")
    print("|---|---|---|---|---|---|")
    for manipulation, mode in CELLS:
        ratios, offsets, missed = [], [], 0
        for subject in args.subjects:
            rec, truth = simulate_with_truth(
                resolve_scenario(manipulation),
                subject=subject,
                seed=args.seed,
                mode=mode,
                stroke_speed=args.speed,
            )
            trace = trace_master(rec, recognizer, lib)
            if manipulation not in trace.manipulation:
                missed += 1
                continue
            r, offset = follow(trace, rec, truth, manipulation, lib)
            ratios.extend(r.tolist())
            offsets.append(offset)
        lo = f"{min(ratios):.2f}" if ratios else "-"
        mid = f"{np.median(ratios):.2f}" if ratios else "-"
        worst = f"{max(offsets):.2f}" if offsets else "-"
        mode_name = "pistol" if manipulation == "PG" else str(mode)
        print(f"| {manipulation} | {mode_name} | {worst} | {lo} | {mid} | {missed} |", flush=True)


if __name__ == "__main__":
    main()
