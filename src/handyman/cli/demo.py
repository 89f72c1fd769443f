"""``handyman demo``: the main job, end to end on one machine, with a report.

``handyman demo [--out DIR] [--scenario NAME] [--engine fuzzy|command] [--subject K]
[--seed N] [--mode 2|3|5] [--speed X] [--robot sim|none] [--fit F] [--library USER.toml]
[--auth] [--force] [--dwell S] [--arm S] [--stuck-timeout S] [--mismatch S]
[--clutch none|button]``

Starts the real ``handyman slave`` as a separate process (UDP on 127.0.0.1, the MuJoCo
hand), runs the real master path here on the virtual operator's session, then writes
``DIR/index.html``, PNG figures and ``results.json`` (:mod:`handyman.apps.demo`,
``docs/demo.md``). Progress goes to standard error, one line at a time; the last line on
standard output is the report's path. The report folder is checked before anything starts;
an existing, non-empty one is reused only with ``--force``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from ..sim.operator import N_SUBJECTS
from ._engine import engine_backend
from ._output import add_force, check_folder, check_output
from ._types import (
    SEED,
    add_guard_options,
    add_hand_option,
    add_virtual_operator_options,
    guard_config,
    integer,
    number,
    scenario_option,
)

__all__ = ["DEFAULT_OUT", "register"]

DEFAULT_OUT = "handyman-demo"


def register(subparsers: Any) -> None:
    """Add the ``demo`` verb to the top-level parser."""
    from ..apps.demo import DEFAULT_SPEED

    p = subparsers.add_parser(
        "demo",
        help="run the whole system on one machine (virtual operator → master → UDP → slave → "
        "simulated hand) and write a report",
        description="The virtual operator performs a session; the master recognises it and "
        "sends one byte per frame over UDP on 127.0.0.1 to a slave process driving the "
        "simulated hand. Writes index.html, PNG figures, an MP4 animation of the hand "
        "and results.json.",
    )
    p.add_argument(
        "--out",
        default=DEFAULT_OUT,
        metavar="DIR",
        help=f"report folder (default ./{DEFAULT_OUT}/)",
    )
    add_force(p, "the files of an existing report folder")
    p.add_argument(
        "--scenario",
        default="session",
        metavar="NAME",
        help="virtual operator scenario: a built-in name (session, XR, XT, YR, YT, "
        "ZR, ZT, PG) or a .toml file (default session)",
    )
    p.add_argument(
        "--engine",
        choices=("fuzzy", "command"),
        default="fuzzy",
        help="the master's recogniser (default fuzzy)",
    )
    p.add_argument(
        "--subject",
        type=integer(0, N_SUBJECTS - 1),
        default=0,
        metavar="K",
        help="simulated subject 0..11 (default 0, the calibrated one)",
    )
    p.add_argument(
        "--seed", type=SEED, default=0, metavar="S", help="the session's seed, >= 0 (default 0)"
    )
    p.add_argument(
        "--mode",
        type=int,
        choices=(2, 3, 5),
        default=3,
        help="finger mode (default 3, the thesis's)",
    )
    p.add_argument(
        "--speed",
        type=number(0.0, 10.0, lo_open=True),
        default=DEFAULT_SPEED,
        metavar="X",
        help=f"play the glove at X times real time (default {DEFAULT_SPEED:g}); the "
        "slave and the hand follow on the wall clock",
    )
    p.add_argument(
        "--robot",
        choices=("sim", "none"),
        default=None,
        help="what the slave drives (default sim when MuJoCo is installed, else none)",
    )
    add_hand_option(p)
    add_virtual_operator_options(p)
    p.add_argument(
        "--auth",
        action="store_true",
        help="authenticated link mode, with a fresh key for this run",
    )
    add_guard_options(p)
    p.add_argument(
        "--record",
        metavar="SESSION.mcap",
        help="also record both sides into one MCAP session file (`handyman session info`); "
        "an existing file needs --force",
    )
    p.set_defaults(func=_run, parser=p)


def _run(args: argparse.Namespace) -> int:
    from ..apps.demo import DemoConfig, default_robot, demo_results, run_demo
    from ..apps.report import new_figure, provenance, write_demo_report

    start = time.monotonic()

    def progress(message: str) -> None:
        print(
            f"handyman: demo: [{time.monotonic() - start:5.1f} s] {message}",
            file=sys.stderr,
            flush=True,
        )

    scenario_option(args.parser, "--scenario", args.scenario)  # a wrong name fails now
    if args.library:
        from ..apps.calibration import load_user_library
        from ..edges.library import load_library
        from .eval import warn_subject

        user = load_user_library(args.library, load_library())
        warn_subject(args.library, user.description, (args.subject,))
    check_folder(args.out, force=args.force)  # and so does an output that cannot be written
    if args.record is not None:
        check_output(args.record, force=args.force, option="--record", stdout="MCAP is binary")
    if args.hand is not None:
        from ..edges.hands import load_hand

        load_hand(args.hand)  # and a bad hand file
    new_figure(1, 1)  # and a missing matplotlib
    robot = args.robot
    if robot is None:
        robot = default_robot()
        if robot == "none":
            progress(
                "MuJoCo is not installed (pip install 'handyman[sim]'): the slave runs "
                "with --robot none, without the simulated hand"
            )
    config = DemoConfig(
        out=Path(args.out),
        scenario=args.scenario,
        engine=args.engine,
        subject=args.subject,
        seed=args.seed,
        mode=args.mode,
        speed=args.speed,
        robot=robot,
        hand=args.hand,
        fit=args.fit,
        library=args.library,
        auth=args.auth,
        guard=guard_config(args),
        record=None if args.record is None else Path(args.record),
    )
    run = run_demo(config, progress, backend=engine_backend())
    progress("writing the report")
    results = {"provenance": provenance(), **demo_results(run)}
    index = write_demo_report(config.out, run, results)
    progress(f"done; report: {index}")
    print(index)
    return 0
