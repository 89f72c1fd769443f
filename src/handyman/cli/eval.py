"""``handyman eval``: the thesis's chapter 4 experiments, fuzzy against the command algorithm.

``handyman eval [--out DIR] [--subjects held-out|design|all|LIST | --subject K]
[--trials N] [--modes 2 3 5] [--seed S] [--fit F] [--library USER.toml]
[--sweep quick|full|off] [--everyday SCENARIO] [--everyday-minutes M]
[--ninapro FILE.mat ...] [--no-sessions] [--hand-sessions N] [--force] [--dwell S] [--arm S]
[--stuck-timeout S] [--mismatch S] [--clutch none|button]``

The guard options set the master's guard in every run (``docs/state-machines.md``, "Guard").

Subjects: the held-out set by default (``HELD_OUT_SUBJECTS``: nothing is tuned on
them); while it is empty the design subjects stand in, and stderr, ``results.json`` and
the report say so. ``LIST`` is comma-separated subject numbers (``0,1,5``).

``--library`` evaluates a user library (``handyman calibrate``) in place of the shipped
one; the virtual operator still performs the shipped gestures, as a person would, so
``handyman eval --library me.toml --subject 4 --fit 2`` measures what calibrating
simulated subject 4's ill-fitting glove bought.

Runs :func:`handyman.apps.experiments.run_experiments` and writes the report folder
(``index.html``, PNG figures, ``results.json``). The folder is checked before the run (an
existing, non-empty one is reused only with ``--force``). A user library calibrated on a
simulated subject (``sim://...?subject=K``) that the run does not evaluate gives a
warning. Progress goes to standard error, one line per recording (rewritten in place on a
terminal).
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path
from typing import Any
from urllib.parse import parse_qs, urlsplit

from ..errors import HandymanWarning
from ..sim.operator import N_SUBJECTS
from ._engine import engine_backend
from ._output import add_force, check_folder
from ._types import (
    SEED,
    add_guard_options,
    add_hand_option,
    add_virtual_operator_options,
    guard_config,
    integer,
    number,
)

__all__ = ["DEFAULT_OUT", "MAX_TRIALS", "calibrated_subject", "register", "warn_subject"]

DEFAULT_OUT = "handyman-eval"
MAX_TRIALS = 100  # trials per subject and scenario: 100 already takes hours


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
    add_force(p, "the files of an existing report folder")
    who = p.add_mutually_exclusive_group()
    who.add_argument(
        "--subjects",
        type=_subjects,
        default=None,
        metavar="SET",
        help="simulated subjects: held-out (default), design, all, or numbers like 0,1,5 "
        f"(0..{N_SUBJECTS - 1})",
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
        type=integer(1, MAX_TRIALS),
        default=2,
        metavar="N",
        help=f"trials per subject and scenario, 1..{MAX_TRIALS} (default 2)",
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
        "--seed",
        type=SEED,
        default=7,
        metavar="S",
        help="base seed, >= 0; trial k uses seed + k (default 7)",
    )
    p.add_argument(
        "--ninapro",
        nargs="+",
        default=[],
        metavar="FILE.mat",
        help="NinaPro recordings to replay for false activations",
    )
    p.add_argument(
        "--sweep",
        choices=("quick", "full", "off"),
        default="quick",
        help="speed sweep: recall on moving frames against mean stroke speed per type "
        "(quick: 5 speeds, 30 counts, one finger mode; full: 9 speeds x 3 amplitudes, every "
        "mode; default quick)",
    )
    p.add_argument(
        "--everyday",
        default="everyday",
        metavar="SCENARIO",
        help="everyday-movement scenario for false onsets (built-in name or .toml path; "
        "default everyday, skipped with a reason when it does not exist)",
    )
    p.add_argument(
        "--everyday-minutes",
        type=number(0.0),
        default=20.0,
        metavar="M",
        help="minutes of everyday movement, over the subjects in turn (default 20; 0: off)",
    )
    p.add_argument(
        "--no-sessions",
        action="store_true",
        help="skip the mixed sessions (recognition confusion matrix)",
    )
    p.add_argument(
        "--hand-sessions",
        type=integer(0),
        default=0,
        metavar="N",
        help="also replay the mixed sessions of the first N subjects (3-finger mode, fuzzy) "
        "on the simulated hand: the object's unintended motion and the stroke-to-object "
        "latency (about 50 000 simulation ticks each; default 0: skip; needs the sim extra)",
    )
    add_hand_option(p, "with --hand-sessions: ")
    add_guard_options(p)
    p.set_defaults(func=_run, parser=p)


def _subjects(text: str) -> Any:
    from ..apps.experiments import select_subjects

    try:
        return select_subjects(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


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


def calibrated_subject(description: str) -> int | None:
    """The simulated subject a user library was calibrated on, from its description
    (``handyman calibrate`` writes ``... -- calibrated for sim://...?subject=K``), or
    None (a real glove, or not calibrated)."""
    _, sep, who = description.rpartition(" -- calibrated for ")
    if not sep or not who.startswith("sim://"):
        return None
    subject = parse_qs(urlsplit(who).query).get("subject", ["0"])[0]
    return int(subject) if subject.isdigit() else None


def warn_subject(path: str, description: str, subjects: tuple[int, ...]) -> None:
    """Warn when the user library at ``path`` (its ``description``) was calibrated on a
    simulated subject other than the ``subjects`` about to be run."""
    k = calibrated_subject(description)
    if k is not None and subjects != (k,):
        run = ", ".join(map(str, subjects))
        warnings.warn(
            f"{path} was calibrated for simulated subject {k}; this run uses "
            f"subject{'s' if len(subjects) > 1 else ''} {run} (use --subject {k})",
            HandymanWarning,
            stacklevel=2,
        )


def _run(args: argparse.Namespace) -> int:
    from ..apps.experiments import EvalConfig, check_targets, compare_with_thesis, run_experiments
    from ..apps.report import new_figure, provenance, write_eval_report

    check_folder(args.out, force=args.force)
    for path in args.ninapro:
        if path == "-":
            args.parser.error("--ninapro -: a NinaPro .mat file is binary; give its path")
        if not Path(path).is_file():
            raise FileNotFoundError(2, "no such file", path)
    new_figure(1, 1)  # fail now, not after the run, when matplotlib is missing
    if args.hand is not None and not args.hand_sessions:
        args.parser.error("--hand goes with --hand-sessions N")
    from ..edges.hands import load_hand

    hand = load_hand(args.hand)  # a bad hand file is an error now, not after the run
    library = operator = None
    if args.library:
        from ..apps.calibration import load_user_library
        from ..edges.library import load_library

        # Scored against the shipped gestures: a library that does not fit them is a
        # file:line error now, not a KeyError after the run.
        operator = load_library()
        library = load_user_library(args.library, operator)
    from ..apps.experiments import SubjectSet, select_subjects

    chosen: SubjectSet = (
        select_subjects(str(args.subject))
        if args.subject is not None
        else args.subjects or select_subjects("held-out")
    )
    if chosen.note:
        print(f"handyman: eval: {chosen.note}", file=sys.stderr)
    if library is not None:
        warn_subject(args.library, library.description, chosen.subjects)
    config = EvalConfig(
        subjects=chosen.subjects,
        subject_set=chosen.name,
        subject_note=chosen.note,
        sweep=args.sweep,
        everyday=args.everyday or None,
        everyday_minutes=args.everyday_minutes,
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
        config,
        progress=_Progress(),
        library=library,
        operator_library=operator,
        backend=engine_backend(),
    )
    results = {"provenance": provenance(), "config": config.as_dict(), **experiment.results}
    results["claims"] = compare_with_thesis(results)
    results["targets"] = check_targets(results)
    skipped = results.get("everyday", {}).get("skipped")
    if skipped and skipped != "not asked for":
        print(f"handyman: eval: everyday movement skipped: {skipped}", file=sys.stderr)
    motion = _hand_motion(args, config, library, operator, hand)
    if motion is not None:
        results["object_motion"] = motion
    experiment.results = results
    index = write_eval_report(Path(args.out), experiment)
    print(f"handyman: eval: report written to {index}", file=sys.stderr)
    print(index)
    return 0


def _hand_motion(
    args: argparse.Namespace, config: Any, library: Any, operator: Any, hand: Any
) -> Any:
    """``results["object_motion"]``: a few sessions replayed on the simulated hand, or None
    (asked for none, no sessions, or no MuJoCo: said on standard error)."""
    import importlib.util

    if not args.hand_sessions or args.no_sessions:
        return None
    if importlib.util.find_spec("mujoco") is None:
        print(
            "handyman: eval: object motion on the simulated hand skipped: it needs the sim "
            "extra (MuJoCo)",
            file=sys.stderr,
        )
        return None
    from ..apps.experiments.hand_replay import eval_hand_motion
    from ..edges.library import load_library

    subjects = config.subjects[: args.hand_sessions]
    print(
        f"handyman: eval: replaying {len(subjects)} session(s) on the simulated hand {hand.name}",
        file=sys.stderr,
    )
    lib = library if library is not None else load_library()
    return eval_hand_motion(
        subjects,
        seed=config.seed,
        library=lib,
        operator=operator,
        guard=config.guard,
        fit=config.fit,
        hand=hand,
    )
