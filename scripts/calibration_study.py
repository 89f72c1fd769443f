"""Per-user calibration, measured: default against calibrated library on fresh sessions.

For each simulated subject with a poorly fitted glove (``fit``, handyman.glove.operator):

1. the virtual operator performs the built-in ``calibration`` scenario (seed
   ``--cal-seed``); the first ``--seconds`` of every gesture are taken, as
   ``handyman calibrate --glove "sim://calibration?subject=K&fit=F" --yes`` takes them, and
   :func:`handyman.calibration.calibrate` fits the user library (timed);
2. on FRESH recordings of the same subject (seeds ``--seed`` + trial, never the
   calibration seed) both libraries run through the master's per-frame path
   (:func:`handyman.experiments.trace_master`), with the metrics ``handyman eval`` uses:
   recognition accuracy over the mixed ``session`` scenario in modes 2, 3 and 5
   (:func:`handyman.experiments.session_counted`, :func:`handyman.evaluation.confusion`)
   and, for every single-manipulation scenario, drift in the unintended DoFs and reach of
   the intended one (:func:`handyman.experiments.manipulation_metrics`).

The operator always performs the base library's postures (a person does not change with
the recogniser's library), and frames are counted with the base library's motion
threshold, so both libraries are scored on the same frames.

Run: ``python scripts/calibration_study.py`` (``--help`` for the options; ``--json FILE``
keeps every number).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

import numpy as np

from handyman import evaluation as ev
from handyman.calibration import calibrate, plan, samples_from_recording
from handyman.experiments import (
    EvalConfig,
    eval_cells,
    manipulation_metrics,
    session_counted,
    trace_master,
)
from handyman.gestures import GestureLibrary, load_library
from handyman.glove.operator import simulate
from handyman.glove.scenarios import resolve_scenario
from handyman.recognizer import FuzzyRecognizer

# handyman eval's grid (manipulation, simulator mode).
CELLS = [(m, sim_mode) for m, _, sim_mode in eval_cells(EvalConfig())]


def _session_accuracy(
    base: GestureLibrary,
    libs: dict[str, GestureLibrary],
    subject: int,
    fit: float,
    seeds: list[int],
) -> dict[str, float]:
    scenario = resolve_scenario("session")
    labels: list[str] = []
    counted: list[bool] = []
    got: dict[str, list[str | None]] = {k: [] for k in libs}
    recs = {k: FuzzyRecognizer(lib) for k, lib in libs.items()}
    for seed in seeds:
        for mode in (2, 3, 5):
            rec = simulate(scenario, subject=subject, seed=seed, mode=mode, library=base, fit=fit)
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
    fit: float,
    seeds: list[int],
) -> dict[str, dict[str, float]]:
    recs = {k: FuzzyRecognizer(lib) for k, lib in libs.items()}
    out: dict[str, dict[str, list[float]]] = {
        k: {"drift": [], "drift_trials": [], "reach": [], "unintended": []} for k in libs
    }
    for manipulation, sim_mode in CELLS:
        scenario = resolve_scenario(manipulation)
        for seed in seeds:
            rec = simulate(
                scenario, subject=subject, seed=seed, mode=sim_mode, library=base, fit=fit
            )
            for k, r in recs.items():
                m = manipulation_metrics(trace_master(rec, r, libs[k]), manipulation, base)
                travel = sum(m["drift"]["total"].values())
                out[k]["drift"].append(travel)
                out[k]["drift_trials"].append(float(travel > 0))
                out[k]["reach"].append(m["range"]["reach"])
                out[k]["unintended"].append(m["unintended_recognition"])
    return {
        k: {
            "drift_travel": float(np.mean(v["drift"])),
            "drift_trials": float(np.sum(v["drift_trials"])),
            "trials": float(len(v["drift"])),
            "reach": float(np.mean(v["reach"])),
            "unintended": float(np.mean(v["unintended"])),
        }
        for k, v in out.items()
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--subjects", type=int, nargs="+", default=list(range(1, 12)))
    p.add_argument("--fit", type=float, default=2.0, help="glove misfit factor (default 2)")
    p.add_argument("--seconds", type=float, default=3.0, help="seconds per gesture (default 3)")
    p.add_argument("--cal-seed", type=int, default=1, help="calibration session seed")
    p.add_argument("--seed", type=int, default=7, help="fresh sessions: seed, seed+1, ...")
    p.add_argument("--trials", type=int, default=2, help="fresh sessions per scenario")
    p.add_argument("--json", metavar="FILE", help="write every number here")
    args = p.parse_args(argv)
    seeds = [args.seed + k for k in range(args.trials)]
    if args.cal_seed in seeds:
        p.error("--cal-seed must differ from the fresh sessions' seeds")
    base = load_library()
    names = plan(base)
    rows: list[dict[str, Any]] = []
    for subject in args.subjects:
        rec = simulate(
            resolve_scenario("calibration"), subject=subject, seed=args.cal_seed, fit=args.fit
        )
        t0 = time.perf_counter()
        cal = calibrate(
            base, samples_from_recording(rec, names, seconds=args.seconds), who=f"subject {subject}"
        )
        seconds = time.perf_counter() - t0
        libs = {"default": base, "calibrated": cal.library}
        acc = _session_accuracy(base, libs, subject, args.fit, seeds)
        man = _manipulations(base, libs, subject, args.fit, seeds)
        row = {
            "subject": subject,
            "calibration_s": seconds,
            "calibration_accuracy": [cal.accuracy_before, cal.accuracy_after],
            "kept_base": cal.kept_base,
            "accuracy": acc,
            "manipulation": man,
        }
        rows.append(row)
        print(
            f"subject {subject}: calibrated in {seconds:.2f} s; session accuracy "
            f"{acc['default']:.3f} -> {acc['calibrated']:.3f}; drift travel "
            f"{man['default']['drift_travel']:.2f} -> {man['calibrated']['drift_travel']:.2f}",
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
        "| subject | calibration s | accuracy default | calibrated | drift travel default "
        "| calibrated | drift trials default | calibrated | reach default | calibrated |"
    )
    out = [head, "|" + "---|" * 10]

    def line(label: str, r: dict[str, Any]) -> str:
        d, c = r["manipulation"]["default"], r["manipulation"]["calibrated"]
        n = int(d["trials"])
        return (
            f"| {label} | {r['calibration_s']:.2f} | {r['accuracy']['default']:.3f} | "
            f"{r['accuracy']['calibrated']:.3f} | {d['drift_travel']:.2f} | "
            f"{c['drift_travel']:.2f} | {d['drift_trials']:.0f}/{n} | "
            f"{c['drift_trials']:.0f}/{n} | {d['reach']:.2f} | {c['reach']:.2f} |"
        )

    for r in rows:
        out.append(line(str(r["subject"]), r))
    mean: dict[str, Any] = {
        "calibration_s": float(np.mean([r["calibration_s"] for r in rows])),
        "accuracy": {
            k: float(np.mean([r["accuracy"][k] for r in rows])) for k in ("default", "calibrated")
        },
        "manipulation": {
            k: {
                key: float(
                    (np.sum if key in ("drift_trials", "trials") else np.mean)(
                        [r["manipulation"][k][key] for r in rows]
                    )
                )
                for key in ("drift_travel", "drift_trials", "trials", "reach", "unintended")
            }
            for k in ("default", "calibrated")
        },
    }
    out.append(line("mean", mean))
    out.append("")
    out.append(
        f"fit {args.fit:g}, {args.seconds:g} s per gesture, calibration seed {args.cal_seed}, "
        f"fresh seeds {args.seed}..{args.seed + args.trials - 1}"
    )
    return "\n".join(out)


if __name__ == "__main__":
    sys.exit(main())
