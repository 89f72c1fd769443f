"""``handyman eval``: the thesis's chapter 4 experiments, fuzzy against the command algorithm.

``handyman eval [--out DIR] [--subjects N | --subject K] [--trials N] [--modes 2 3 5]
[--seed S] [--fit F] [--library USER.toml] [--ninapro FILE.mat ...] [--no-sessions]
[--dwell S] [--arm S] [--stuck-timeout S] [--mismatch S] [--clutch none|button]``

The guard options set the master's guard in every run (``docs/state-machines.md``, "Guard").

``--library`` evaluates a user library (``handyman calibrate``) in place of the shipped
one; the virtual operator still performs the shipped gestures, as a person would, so
``handyman eval --library me.toml --subject 4 --fit 2`` measures what calibrating
simulated subject 4's ill-fitting glove bought.

Runs :func:`handyman.experiments.run_experiments` and writes the report folder
(``index.html``, PNG figures, ``results.json``). Progress goes to standard error, one line
per recording (rewritten in place on a terminal).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from ..glove.operator import N_SUBJECTS
from ._types import add_guard_options, add_virtual_operator_options, guard_config, integer

__all__ = ["DEFAULT_OUT", "register"]

DEFAULT_OUT = "handyman-eval"


def register(subparsers: Any) -> None:
    """Add the ``eval`` verb to the top-level parser."""
    p = subparsers.add_parser(
        "eval",
        help="run the thesis's experiments (drift, jitter, range, repeatability, recognition, "
        "link) for both recognisers and write a report",
        description="Repeat the thesis's chapter 4 experiments over simulated subjects and "
        "trials, for the fuzzy recogniser and the command algorithm on the same frames, and "
        "write index.html, PNG figures and results.json.",
    )
    p.add_argument(
        "--out",
        default=DEFAULT_OUT,
        metavar="DIR",
        help=f"report folder (default ./{DEFAULT_OUT}/)",
    )
    who = p.add_mutually_exclusive_group()
    who.add_argument(
        "--subjects",
        type=integer(1, N_SUBJECTS),
        default=4,
        metavar="N",
        help="simulated subjects 0..N-1 (1..12, default 4)",
    )
    who.add_argument(
        "--subject",
        type=integer(0, N_SUBJECTS - 1),
        default=None,
        metavar="K",
        help="only simulated subject K (for a user library calibrated on that subject)",
    )
    add_virtual_operator_options(p)
    p.add_argument(
        "--trials",
        type=integer(1),
        default=2,
        metavar="N",
        help="trials per subject and scenario (default 2)",
    )
    p.add_argument(
        "--modes",
        type=int,
        nargs="+",
        choices=(2, 3, 5),
        default=[2, 3, 5],
        metavar="MODE",
        help="finger modes for the six-DoF types (default 2 3 5)",
    )
    p.add_argument(
        "--seed", type=int, default=7, help="base seed; trial k uses seed + k (default 7)"
    )
    p.add_argument(
        "--ninapro",
        nargs="+",
        default=[],
        metavar="FILE.mat",
        help="NinaPro recordings to replay for false activations",
    )
    p.add_argument(
        "--no-sessions",
        action="store_true",
        help="skip the mixed sessions (recognition confusion matrix)",
    )
    add_guard_options(p)
    p.set_defaults(func=_run)


class _Progress:
    """One line per step on stderr; rewritten in place on a terminal."""

    def __init__(self) -> None:
        self.tty = sys.stderr.isatty()
        self.start = time.monotonic()

    def __call__(self, done: int, total: int, what: str) -> None:
        line = f"handyman: eval: [{done}/{total}] {what} ({time.monotonic() - self.start:.0f} s)"
        if self.tty:
            print("\r\033[K" + line, end="" if done < total else "\n", file=sys.stderr, flush=True)
        else:
            print(line, file=sys.stderr, flush=True)


def _run(args: argparse.Namespace) -> int:
    from ..experiments import EvalConfig, compare_with_thesis, run_experiments
    from ..report import new_figure, provenance, write_eval_report

    for path in args.ninapro:
        if not Path(path).is_file():
            raise FileNotFoundError(2, "no such file", path)
    new_figure(1, 1)  # fail now, not after the run, when matplotlib is missing
    library = operator = None
    if args.library:
        from ..calibration import load_user_library
        from ..gestures import load_library

        # Scored against the shipped gestures: a library that does not fit them is a
        # file:line error now, not a KeyError after the run.
        operator = load_library()
        library = load_user_library(args.library, operator)
    config = EvalConfig(
        subjects=(args.subject,) if args.subject is not None else tuple(range(args.subjects)),
        trials=args.trials,
        modes=tuple(dict.fromkeys(args.modes)),
        seed=args.seed,
        ninapro=tuple(args.ninapro),
        sessions=not args.no_sessions,
        fit=args.fit,
        library=args.library,
        guard=guard_config(args),
    )
    experiment = run_experiments(
        config, progress=_Progress(), library=library, operator_library=operator
    )
    results = {"provenance": provenance(), "config": config.as_dict(), **experiment.results}
    results["claims"] = compare_with_thesis(results)
    experiment.results = results
    index = write_eval_report(Path(args.out), experiment)
    print(f"handyman: eval: report written to {index}", file=sys.stderr)
    print(index)
    return 0
