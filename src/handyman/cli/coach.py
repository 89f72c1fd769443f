"""``handyman coach``: a live display of how close the hand is to a target gesture.

``handyman coach --glove URL --gesture NAME [--library FILE] [--mode 2|3|5]
[--state STATE|any] [--rate HZ] [--duration S] [--hold S] [--speed X]``

``handyman coach --glove URL --scenario NAME [--step-time S] ...`` follows a scenario
(the ``sim://`` scenarios): each step's gesture is the target until it has been
recognised for ``--hold`` seconds or ``--step-time`` runs out; at the end a summary per
gesture. ``handyman coach --list`` describes every gesture in words.

Features are computed on every glove frame; the display (:func:`handyman.apps.coach.render`)
is refreshed ``--rate`` times per second of glove time: redrawn in place on a terminal,
one block per refresh otherwise (a pipe or a file). A stored source (``sim://``,
``replay://``) plays at ``--speed`` times its real rate (default 1: real time, so the
coaching reads as it would with a glove; 0 as fast as frames are read).
``docs/coach.md`` explains it.
"""

from __future__ import annotations

import shutil
import sys
from typing import TYPE_CHECKING, Any, TextIO
from urllib.parse import parse_qs, urlsplit

from ..core.recognizers import FuzzyRecognizer
from ..core.vocabulary import MASTER_STATES
from ..edges.library import load_library
from ._engine import engine_backend
from ._types import add_speed_option, glove_speed, number, scenario_option

if TYPE_CHECKING:
    import argparse

    from ..apps.coach import Practice, Task
    from ..core.gestures import GestureLibrary

__all__ = ["register", "sim_mode"]

DEFAULT_RATE = 5.0  # display refreshes per second: readable, not flickering
DEFAULT_HOLD = 0.5  # s the target must be recognised to count as achieved
DEFAULT_STEP_TIME = 15.0  # s a scenario step waits before it moves on


def register(subparsers: Any) -> None:
    """Add the ``coach`` verb to the top-level parser."""
    p = subparsers.add_parser(
        "coach",
        help="live feedback while learning a gesture: which joints to move, which way",
        description="Show, live, how close the glove's current hand is to a target gesture: "
        "per joint the membership of the label it needs and which way to move, the rates a "
        "manipulation needs, the rules that fire and the gestures that fire instead. With "
        "--scenario, follow a scenario step by step and print a summary per gesture.",
    )
    p.add_argument(
        "--glove",
        metavar="URL",
        help="glove source: serial:///dev/ttyUSB0, replay://FILE.csv, sim://SCENARIO?subject=K",
    )
    what = p.add_mutually_exclusive_group()
    what.add_argument(
        "--gesture", metavar="NAME", help="the target gesture (or @formation, @grasp)"
    )
    what.add_argument(
        "--scenario", metavar="NAME", help="follow a scenario: a built-in name or a .toml file"
    )
    what.add_argument(
        "--list", action="store_true", help="describe every gesture in words and exit"
    )
    p.add_argument("--library", metavar="FILE", help="gesture library TOML (default: shipped)")
    p.add_argument(
        "--mode",
        type=int,
        choices=(2, 3, 5),
        help="finger mode: resolves @formation/@grasp and the state a manipulation is "
        "practised in, grasp2/3/5 (default: a sim:// URL's mode=, else 3)",
    )
    p.add_argument(
        "--state",
        choices=(*MASTER_STATES, "any"),
        metavar="STATE",
        help="recognise in this master state (default: where the gesture is performed; "
        "any: every gesture competes)",
    )
    p.add_argument(
        "--rate",
        type=number(0.0, 90.0, lo_open=True),
        default=DEFAULT_RATE,
        metavar="HZ",
        help=f"display refreshes per second (default {DEFAULT_RATE:g})",
    )
    p.add_argument(
        "--duration",
        type=number(0.0, lo_open=True),
        metavar="S",
        help="stop after S seconds of glove time (default: until the source ends or Ctrl-C)",
    )
    p.add_argument(
        "--hold",
        type=number(0.0, lo_open=True),
        default=DEFAULT_HOLD,
        metavar="S",
        help=f"seconds the target must be recognised to be achieved (default {DEFAULT_HOLD:g}; "
        "a manipulation's in total, a static gesture's without a break)",
    )
    p.add_argument(
        "--step-time",
        type=number(0.0, lo_open=True),
        default=DEFAULT_STEP_TIME,
        metavar="S",
        help=f"with --scenario: seconds before a step moves on unachieved "
        f"(default {DEFAULT_STEP_TIME:g})",
    )
    add_speed_option(p)
    p.set_defaults(func=_run, parser=p)


def _run(args: argparse.Namespace) -> int:
    from ..apps.coach import describe_gesture

    lib = load_library(args.library)
    if args.list:
        for name in lib.names:
            print("\n".join(describe_gesture(lib, name)))
        return 0
    if args.glove is None or (args.gesture is None and args.scenario is None):
        args.parser.error("give --glove URL and --gesture NAME or --scenario NAME (or --list)")
    args.speed = glove_speed(args.parser, args.glove, args.speed)
    if args.mode is None:
        args.mode = sim_mode(args.glove)
    tasks = _tasks(args, lib)
    return _coach(args, lib, tasks, sys.stdout)


def sim_mode(url: str, default: int = 3) -> int:
    """The finger mode a ``sim://`` URL's operator performs in (its ``mode=``), else
    ``default``: the coach then resolves ``@formation``/``@grasp`` as the operator does."""
    if not url.startswith("sim://"):
        return default
    mode = parse_qs(urlsplit(url).query).get("mode", [])
    return int(mode[0]) if mode and mode[0] in ("2", "3", "5") else default


def _tasks(args: argparse.Namespace, lib: GestureLibrary) -> list[Task]:
    from ..apps.coach import Task, check_gesture, practice_state
    from ..errors import ScenarioError
    from ..sim.scenarios import resolve_gesture

    def state_for(name: str) -> str | None:
        if args.state is not None:
            return None if args.state == "any" else str(args.state)
        return practice_state(lib, name, args.mode)

    if args.gesture is not None:
        name = check_gesture(lib, resolve_gesture(args.gesture, args.mode))
        return [Task(name, state_for(name))]
    scenario = scenario_option(args.parser, "--scenario", args.scenario)
    tasks = []
    for step in scenario.steps:
        if args.mode not in step.modes or step.activity is not None:
            continue  # an activity (everyday movement) is nothing to practise
        name = resolve_gesture(step.gesture, args.mode)
        if name not in lib.gestures:
            raise ScenarioError(
                f"unknown gesture {name!r} (gestures: {', '.join(lib.names)})",
                source=scenario.source,
                line=step.line,
                column="gesture",
            )
        tasks.append(Task(name, state_for(name), args.step_time))
    if not tasks:
        raise ScenarioError(
            f"no step is performed in {args.mode}-finger mode", source=scenario.source
        )
    return tasks


def _coach(args: argparse.Namespace, lib: GestureLibrary, tasks: list[Task], out: TextIO) -> int:
    from ..apps.coach import Coach, Practice, render, summary_lines
    from ..core.features import FeatureExtractor
    from ..edges.glove import open_glove

    coach = Coach(lib, FuzzyRecognizer(lib, prepare=False, backend=engine_backend()))
    scenario = args.scenario is not None
    tty = out.isatty()
    drawn = 0  # lines of the last block, to redraw it in place
    with open_glove(args.glove, speed=args.speed) as src:
        practice = Practice(coach, tasks, rate=src.rate, hold=args.hold, advance=scenario)
        extractor = FeatureExtractor(src.rate, sensors=src.sensors)
        period = 1.0 / args.rate
        t0: float | None = None
        next_draw = 0.0
        try:
            for frame in src:
                x = extractor.push(frame.values)
                if t0 is None:
                    t0 = next_draw = frame.t
                if args.duration is not None and frame.t - t0 >= args.duration:
                    break
                practice.push(frame.t, x)
                if practice.done:
                    break
                if frame.t >= next_draw:
                    next_draw += period * max(1, int((frame.t - next_draw) / period) + 1)
                    block = (
                        _header(practice, scenario)
                        + "\n"
                        + render(practice.advise(x), t=frame.t - t0)
                    )
                    if tty:
                        # Lines wider than the terminal would wrap and break the redraw.
                        cols = shutil.get_terminal_size().columns
                        block = "\n".join(line[: cols - 1] for line in block.split("\n"))
                        if drawn:
                            out.write(f"\x1b[{drawn}F\x1b[J")  # up to the block's start, clear
                    out.write(block + "\n" + ("" if tty else "\n"))
                    out.flush()
                    drawn = block.count("\n") + 1
        except KeyboardInterrupt:
            out.write("\n")  # stopping a live glove: the summary still follows
    results = practice.finish()
    out.write("summary:\n")
    out.write("\n".join(summary_lines(results, len(tasks) if scenario else None)) + "\n")
    return 0


def _header(practice: Practice, scenario: bool) -> str:
    task = practice.task
    lines = [] if scenario else [f"practising {task.gesture}"]
    if scenario:
        limit = f" of {task.time_limit:g}" if task.time_limit is not None else ""
        lines.append(
            f"step {practice.index + 1}/{len(practice.tasks)}: {task.gesture} "
            f"({practice.elapsed:.1f} s{limit} s)"
        )
    after = practice.achieved_after
    if after is not None:
        lines.append(f"achieved after {after:.2f} s")
    return "\n".join(lines)
