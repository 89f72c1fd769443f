"""Per-user calibration, measured: default against calibrated library on fresh sessions.

For each simulated subject with a poorly fitted glove (``fit``, handyman.sim.operator),
by default the held-out subjects (``HELD_OUT_SUBJECTS``) or, while there are none, the
design subjects (``DESIGN_SUBJECTS``; ``--subjects`` picks others):

1. the virtual operator performs the built-in ``calibration`` scenario (seed
   ``--cal-seed``); the first ``--seconds`` of every gesture are taken, as
   ``handyman calibrate --glove "sim://calibration?subject=K&fit=F" --yes`` takes them, and
   :func:`handyman.apps.calibration.calibrate` fits the user library (timed);
2. on FRESH recordings of the same subject (seeds ``--seed`` + trial, never the
   calibration seed) both libraries run through the master's per-frame path
   (:func:`handyman.apps.experiments.trace_master`), with the metrics ``handyman eval`` uses:
   recognition accuracy over the mixed ``session`` scenario in modes 2, 3 and 5
   (:func:`handyman.apps.experiments.session_counted`, :func:`handyman.apps.evaluation.confusion`)
   and, for every single-manipulation scenario, drift in the unintended DoFs and reach of
   the intended one (:func:`handyman.apps.experiments.manipulation_metrics`) and the recall of
   the manipulation on the frames where the operator's joint moves (ground truth, whatever
   either library's motion floor).

``--spikes N`` adds N one-sample glove spikes per second (a random sensor jumps 15-45
counts for one frame, as a real glove's read-out glitches do) to every recording, the
calibration session and the fresh ones; ``--stroke-speed`` sets the operator's mean stroke
speed (counts/s) in all of them: a slower person.

A third library, the calibrated postures with the base library's rate sets, shows what
the rate fit adds on its own (the "base rate sets" column).

The operator always performs the base library's postures (a person does not change with
the recogniser's library), and frames are counted with the base library's motion
threshold, so both libraries are scored on the same frames.

Run: ``python scripts/calibration_study.py`` (``--help`` for the options; ``--json FILE``
keeps every number).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
import zlib
from typing import Any

import numpy as np

from handyman.apps import evaluation as ev
from handyman.apps.calibration import calibrate, plan, samples_from_recording
from handyman.apps.experiments import (
    EvalConfig,
    eval_cells,
    manipulation_metrics,
    session_counted,
    trace_master,
)
from handyman.core.features import ANGLE_INPUTS
from handyman.core.gestures import GestureLibrary
from handyman.core.recognizers.fuzzy import FuzzyRecognizer
from handyman.core.sensors import RAW_MAX, RAW_MIN
from handyman.edges.glove.recording import Recording
from handyman.edges.library import load_library
from handyman.sim.operator import DESIGN_SUBJECTS, HELD_OUT_SUBJECTS, simulate_with_truth
from handyman.sim.scenarios import resolve_scenario

# handyman eval's grid (manipulation, simulator mode).
CELLS = [(m, sim_mode) for m, _, sim_mode in eval_cells(EvalConfig())]
SPIKE_COUNTS = (15.0, 45.0)  # height of a one-sample glove spike, counts


def add_spikes(rec: Recording, per_second: float, seed: int) -> Recording:
    """``rec`` with one-sample spikes: ``per_second`` on average over the whole glove, each
    a random sensor jumping up or down by 15-45 counts for one frame."""
    if per_second <= 0:
        return rec
    rng = np.random.default_rng([seed, 0x5B1CE])
    raw = rec.raw.astype(np.int64)  # (n, k)
    n, k = raw.shape
    hit = rng.random((n, k)) < per_second / rec.rate / k
    jump = rng.uniform(*SPIKE_COUNTS, (n, k)) * rng.choice([-1.0, 1.0], (n, k))
    raw[hit] += np.rint(jump[hit]).astype(np.int64)
    return dataclasses.replace(rec, raw=np.clip(raw, RAW_MIN, RAW_MAX).astype(np.uint8))


def _simulate(name: str, args: argparse.Namespace, **kw: Any) -> tuple[Recording, Any]:
    rec, truth = simulate_with_truth(
        resolve_scenario(name), fit=args.fit, stroke_speed=args.stroke_speed, **kw
    )
    seed = zlib.crc32(f"{name}/{kw['subject']}/{kw['seed']}/{kw.get('mode', 3)}".encode())
    return add_spikes(rec, args.spikes, seed), truth


def _session_accuracy(
    base: GestureLibrary,
    libs: dict[str, GestureLibrary],
    subject: int,
    args: argparse.Namespace,
    seeds: list[int],
) -> dict[str, float]:
    labels: list[str] = []
    counted: list[bool] = []
    got: dict[str, list[str | None]] = {k: [] for k in libs}
    recs = {k: FuzzyRecognizer(lib) for k, lib in libs.items()}
    for seed in seeds:
        for mode in (2, 3, 5):
            rec, _ = _simulate("session", args, subject=subject, seed=seed, mode=mode, library=base)
            for k, r in recs.items():
                trace = trace_master(rec, r, libs[k])
                got[k].extend(trace.gestures)
                if k == "default":
                    labels.extend(trace.labels.tolist())
                    counted.extend(session_counted(trace, base).tolist())
    return {k: ev.confusion(labels, got[k], base.names, counted=counted).accuracy for k in libs}


def _manipulations(
    base: GestureLibrary,
    libs: dict[str, GestureLibrary],
    subject: int,
    args: argparse.Namespace,
    seeds: list[int],
) -> dict[str, dict[str, float]]:
    recs = {k: FuzzyRecognizer(lib) for k, lib in libs.items()}
    keys = ("drift", "drift_trials", "reach", "unintended", "hits", "moving")
    out: dict[str, dict[str, list[float]]] = {k: {key: [] for key in keys} for k in libs}
    for manipulation, sim_mode in CELLS:
        for seed in seeds:
            rec, truth = _simulate(
                manipulation, args, subject=subject, seed=seed, mode=sim_mode, library=base
            )
            moving = truth.moving & (rec.labels == manipulation)  # (n,)
            for k, r in recs.items():
                trace = trace_master(rec, r, libs[k])
                m = manipulation_metrics(trace, manipulation, base)
                travel = m.drift.total_sum
                out[k]["drift"].append(travel)
                out[k]["drift_trials"].append(float(travel > 0))
                out[k]["reach"].append(m.range.reach)
                out[k]["unintended"].append(m.unintended_recognition)
                hit = np.array([g == manipulation for g in trace.gestures]) & moving
                out[k]["hits"].append(float(hit.sum()))
                out[k]["moving"].append(float(moving.sum()))
    return {
        k: {
            "drift_travel": float(np.mean(v["drift"])),
            "drift_trials": float(np.sum(v["drift_trials"])),
            "trials": float(len(v["drift"])),
            "reach": float(np.mean(v["reach"])),
            "unintended": float(np.mean(v["unintended"])),
            "moving_recall": float(np.sum(v["hits"]) / max(np.sum(v["moving"]), 1.0)),
        }
        for k, v in out.items()
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    default = list(HELD_OUT_SUBJECTS or DESIGN_SUBJECTS)
    which = "held-out" if HELD_OUT_SUBJECTS else "design"
    p.add_argument(
        "--subjects",
        type=int,
        nargs="+",
        default=default,
        help=f"subjects (default: the {which} subjects, {default[0]}..{default[-1]})",
    )
    p.add_argument("--fit", type=float, default=3.0, help="glove misfit factor (default 3)")
    p.add_argument("--seconds", type=float, default=3.0, help="seconds per gesture (default 3)")
    p.add_argument("--cal-seed", type=int, default=1, help="calibration session seed")
    p.add_argument("--seed", type=int, default=7, help="fresh sessions: seed, seed+1, ...")
    p.add_argument("--trials", type=int, default=2, help="fresh sessions per scenario")
    p.add_argument("--spikes", type=float, default=0.0, help="glove spikes per second (0)")
    p.add_argument("--stroke-speed", type=float, default=None, help="mean stroke speed, counts/s")
    p.add_argument("--json", metavar="FILE", help="write every number here")
    args = p.parse_args(argv)
    seeds = [args.seed + k for k in range(args.trials)]
    if args.cal_seed in seeds:
        p.error("--cal-seed must differ from the fresh sessions' seeds")
    base = load_library()
    names = plan(base)
    rows: list[dict[str, Any]] = []
    for subject in args.subjects:
        rec, _ = _simulate("calibration", args, subject=subject, seed=args.cal_seed)
        t0 = time.perf_counter()
        cal = calibrate(
            base,
            samples_from_recording(rec, names, seconds=args.seconds),
            who=f"subject {subject}",
            rate_hz=rec.rate,
        )
        seconds = time.perf_counter() - t0
        libs = {"default": base, "calibrated": cal.library}
        # The calibrated postures with the base rate sets: what the rate fit adds.
        angles = len(ANGLE_INPUTS)
        libs["postures"] = dataclasses.replace(
            cal.library, inputs=cal.library.inputs[:angles] + base.inputs[angles:]
        )
        kept = "base" if cal.kept_base else "all" if cal.rates_fitted else "postures"
        acc = _session_accuracy(base, libs, subject, args, seeds)
        man = _manipulations(base, libs, subject, args, seeds)
        row = {
            "subject": subject,
            "calibration_s": seconds,
            "calibration_accuracy": [cal.accuracy_before, cal.accuracy_after],
            "kept": kept,
            "rate_floor": list(cal.rate_floor),
            "noise": cal.noise,
            "accuracy": acc,
            "manipulation": man,
        }
        rows.append(row)
        print(
            f"subject {subject}: calibrated in {seconds:.2f} s (kept {kept}, floor "
            f"{cal.rate_floor[0]:g} -> {cal.rate_floor[1]:.1f}, noise {cal.noise:.1f}); "
            f"session accuracy {acc['default']:.3f} -> {acc['calibrated']:.3f}; moving "
            f"recall {man['default']['moving_recall']:.3f} -> "
            f"{man['calibrated']['moving_recall']:.3f}",
            file=sys.stderr,
            flush=True,
        )
    print(_table(rows, args))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump({"args": vars(args), "subjects": rows}, f, indent=1)
    return 0


def _table(rows: list[dict[str, Any]], args: argparse.Namespace) -> str:
    head = (
        "| subject | kept | floor | accuracy default | calibrated | moving recall default "
        "| calibrated | base rate sets | drift trials default | calibrated | reach default "
        "| calibrated |"
    )
    out = [head, "|" + "---|" * 12]

    def line(label: str, r: dict[str, Any]) -> str:
        d, c = r["manipulation"]["default"], r["manipulation"]["calibrated"]
        p = r["manipulation"]["postures"]
        n = int(d["trials"])
        return (
            f"| {label} | {r['kept']} | {r['rate_floor'][1]:.1f} | "
            f"{r['accuracy']['default']:.3f} | {r['accuracy']['calibrated']:.3f} | "
            f"{d['moving_recall']:.3f} | {c['moving_recall']:.3f} | {p['moving_recall']:.3f} | "
            f"{d['drift_trials']:.0f}/{n} | {c['drift_trials']:.0f}/{n} | "
            f"{d['reach']:.2f} | {c['reach']:.2f} |"
        )

    for r in rows:
        out.append(line(str(r["subject"]), r))
    keys = ("drift_travel", "drift_trials", "trials", "reach", "unintended", "moving_recall")
    mean: dict[str, Any] = {
        "kept": "",
        "rate_floor": [0.0, float(np.mean([r["rate_floor"][1] for r in rows]))],
        "accuracy": {
            k: float(np.mean([r["accuracy"][k] for r in rows]))
            for k in ("default", "calibrated", "postures")
        },
        "manipulation": {
            k: {
                key: float(
                    (np.sum if key in ("drift_trials", "trials") else np.mean)(
                        [r["manipulation"][k][key] for r in rows]
                    )
                )
                for key in keys
            }
            for k in ("default", "calibrated", "postures")
        },
    }
    out.append(line("mean", mean))
    out.append("")
    speed = "" if args.stroke_speed is None else f", stroke speed {args.stroke_speed:g} counts/s"
    out.append(
        f"fit {args.fit:g}, {args.seconds:g} s per gesture, calibration seed {args.cal_seed}, "
        f"fresh seeds {args.seed}..{args.seed + args.trials - 1}, {args.spikes:g} spikes/s"
        f"{speed}; subjects {' '.join(map(str, args.subjects))}"
    )
    return "\n".join(out)


if __name__ == "__main__":
    sys.exit(main())
