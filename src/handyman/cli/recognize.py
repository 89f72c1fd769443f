"""``handyman recognize``: glove frames → one recognised gesture per frame, as CSV.

``handyman recognize SOURCE --out FRAMES.csv [--engine fuzzy|command] [--library FILE]
[--debounce K] [--dwell S] [--arm S] [--stuck-timeout S] [--mismatch S]
[--clutch none|button]``

``SOURCE`` is a glove URL (``sim://XT?subject=3``, ``replay://rec.csv``,
``serial:///dev/ttyUSB0``, ...) or the path of a recording. The CSV has one row per frame
and the leading columns ``t,output,gesture,state,XR,XT,YR,YT,ZR,ZT,PG``: the recogniser's
crisp output and gesture, then the master as it would run on the operator side: its state
after the frame (the recogniser considers only the gestures admissible in the state before
it) and the task position from the displacement processor, in degrees and millimetres,
before quantisation for the link. The master runs with its guard (``docs/state-machines.md``,
"Guard"; the same options as ``handyman master``): the state column shows what the master
would command. Extra columns follow: ``ambiguous`` (0/1),
``candidate`` (the gesture before debouncing), ``held`` (1: the guard held the recognised
gesture back on this frame, while arming, dwelling or waiting for the posture to be held,
so the state did not follow it) and, when the source's first frame carries one, ``label``
(ground truth).

With ``--explain missed|all [--explain-out FILE.jsonl] [--target NAME]`` the gesture
coach's explanation (:class:`handyman.apps.coach.GestureAdvice`) of frames is written as JSON
lines, one object per explained frame: ``missed`` (the default) explains the frames whose
expected gesture was not recognised, ``all`` every frame with an expected gesture. The
expected gesture is the frame's label (a manipulation's only while its tested joints
move), or ``--target`` on every frame. ``docs/coach.md`` describes the fields.

Rows are written as frames arrive; Ctrl-C stops a live glove and keeps the rows so far.
The outputs are checked before the source is opened (an existing file needs ``--force``)
and written under temporary names, renamed at the end: a failed run leaves nothing.
``SOURCE`` ``-`` reads a recording from standard input.
"""

from __future__ import annotations

import contextlib
import csv
import itertools
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from ..core.gestures import DOFS
from ..edges.library import load_library
from ._engine import engine_backend
from ._output import STDIO, AtomicPath, add_force, check_output
from ._types import add_guard_options, add_recognizer_options, guard_config

if TYPE_CHECKING:
    import argparse

    from ..core.frame import GloveFrame
    from ..core.gestures import GestureLibrary
    from ..core.recognizers.fuzzy import Recognition, Recognizer

__all__ = ["COLUMNS", "explain_path", "register", "source_url"]

#: The leading columns of the output CSV, in order.
COLUMNS = ("t", "output", "gesture", "state", *DOFS)
PROGRESS_EVERY = 9000  # frames between progress lines on stderr (100 s at 90 Hz)


def register(subparsers: Any) -> None:
    """Add the ``recognize`` verb to the top-level parser."""
    p = subparsers.add_parser(
        "recognize",
        help="recognise gestures frame by frame and write them as CSV",
        description="Read glove frames from RECORDING_OR_URL, recognise a gesture on every "
        "frame and write FRAMES.csv with the columns t,output,gesture,state,XR,XT,YR,YT,ZR,ZT,PG "
        "(then ambiguous, candidate and, if the source has ground truth, label). "
        "state is the master state machine's state after the frame (only gestures "
        "admissible in the current state are recognised); XR..PG is the master's task "
        "position (deg, mm) from the displacement processor.",
    )
    p.add_argument(
        "source",
        metavar="RECORDING_OR_URL",
        help="a glove URL (sim://SCENARIO?subject=K, replay://FILE.csv, serial://...) "
        "or a recording's path (- for stdin)",
    )
    p.add_argument("--out", required=True, metavar="FRAMES.csv", help="output CSV, or - for stdout")
    add_force(p, "the outputs")
    add_recognizer_options(p)
    p.add_argument(
        "--explain",
        nargs="?",
        const="missed",
        choices=("missed", "all"),
        help="write the coach's explanation of frames as JSON lines: missed (the default) "
        "for frames whose expected gesture was not recognised, all for every frame with "
        "one (fuzzy engine only)",
    )
    p.add_argument(
        "--explain-out",
        metavar="FILE.jsonl",
        help="where the explanations go (default: FRAMES.explain.jsonl next to --out)",
    )
    p.add_argument(
        "--target",
        metavar="NAME",
        help="with --explain: the expected gesture on every frame (default: the frame's label)",
    )
    add_guard_options(p)
    p.set_defaults(func=_run, parser=p)


def source_url(source: str) -> str:
    """A URL for ``source``: URLs pass through, a path (``-``: stdin) becomes
    ``replay://PATH``."""
    return source if "://" in source else f"replay://{source}"


def explain_path(out: str, explain_out: str | None) -> str | None:
    """Where ``--explain`` writes: ``explain_out``, else FRAMES.explain.jsonl beside a
    CSV file (None when the CSV goes to stdout and no path is given)."""
    if explain_out is not None:
        return explain_out
    if out == "-":
        return None
    return str(Path(out).with_suffix(".explain.jsonl"))


def _run(args: argparse.Namespace) -> int:
    from ..core.recognizers import make_recognizer
    from ..edges.glove import open_glove

    explain_to: str | None = None
    if args.explain is None and (args.explain_out is not None or args.target is not None):
        args.parser.error("--explain-out and --target go with --explain")
    if args.explain is not None:
        if args.engine != "fuzzy":
            args.parser.error("--explain explains the fuzzy recogniser: use --engine fuzzy")
        explain_to = explain_path(args.out, args.explain_out)
        if explain_to is None:
            args.parser.error("with --out - (stdout), give --explain-out FILE.jsonl")
        if explain_to == "-" and args.out == "-":
            args.parser.error("--out and --explain-out cannot both be stdout")
        if explain_to == args.out:
            args.parser.error("--out and --explain-out are the same file")
    check_output(args.out, force=args.force)
    if explain_to is not None:
        check_output(explain_to, force=args.force, option="--explain-out")
    lib = load_library(args.library)
    explainer = None
    if args.explain is not None:
        from ..apps.coach import check_gesture

        if args.target is not None:
            check_gesture(lib, args.target)
        explainer = _Explainer(lib, args.explain, args.target)
    recognizer = make_recognizer(
        args.engine, lib, debounce=args.debounce, prepare=False, backend=engine_backend()
    )
    url = source_url(args.source)
    with contextlib.ExitStack() as stack:
        src = stack.enter_context(open_glove(url, paced=False))
        out = sys.stdout if args.out == STDIO else _open(stack, args.out)
        if explainer is not None and explain_to is not None:
            explainer.out = sys.stdout if explain_to == STDIO else _open(stack, explain_to)
        n, hits = _write(src, recognizer, lib, out, explainer, guard_config(args))
    print(
        f"handyman: recognize: {n} frames, {hits} with a gesture ({args.engine} engine)"
        + (f"; {explainer.written} explained in {explain_to}" if explainer is not None else ""),
        file=sys.stderr,
    )
    return 0


def _open(stack: contextlib.ExitStack, path: str) -> TextIO:
    """``path`` opened under a temporary name, renamed when the run ends (also on Ctrl-C,
    which keeps the rows so far), removed when it fails."""
    temp = stack.enter_context(AtomicPath(path, keep_on=(KeyboardInterrupt,)))
    return stack.enter_context(open(temp.temp, "w", encoding="utf-8", newline=""))


class _Explainer:
    """Writes the coach's advice for the frames ``--explain`` selects, one JSON line each."""

    def __init__(self, lib: GestureLibrary, which: str, target: str | None) -> None:
        from ..apps.coach import Coach
        from ..apps.evaluation.expected import motion_threshold

        self.coach = Coach(lib)
        self.lib = lib
        self.which = which
        self.target = target
        self.threshold = motion_threshold(lib)
        self.out: TextIO | None = None
        self.written = 0

    def frame(self, n: int, fr: GloveFrame, x: Any, state: str, res: Recognition) -> None:
        """Consider frame ``n`` (features ``x``, recognised in ``state`` as ``res``)."""
        from ..apps.coach import expected_gesture

        target = self.target or expected_gesture(self.lib, fr.label, x, self.threshold)
        if target is None or (self.which == "missed" and res.gesture == target):
            return
        advice = self.coach.advise(target, x, state, res)
        line = {"frame": n, "t": fr.t, "label": fr.label, "gesture": res.gesture}
        line.update(advice.as_dict())
        assert self.out is not None
        self.out.write(json.dumps(line, allow_nan=False) + "\n")
        self.written += 1


def _write(
    src: Any,
    recognizer: Recognizer,
    lib: GestureLibrary,
    out: TextIO,
    explainer: _Explainer | None = None,
    guard: Any = None,
) -> tuple[int, int]:
    from ..core.master.pipeline import FrameRecognizer, MasterPipeline
    from ..edges.loops.runner import guard_event

    pipeline = MasterPipeline.for_library(
        lib, recognizer, rate=src.rate, sensors=src.sensors, guard=guard
    )
    recognized = pipeline.recognize
    assert isinstance(recognized, FrameRecognizer)  # for_library always builds one
    session = pipeline.session
    assert session.guard is not None  # for_library always builds one
    writer = csv.writer(out, lineterminator="\n")
    frames = iter(src)
    first = next(frames, None)
    has_label = first is not None and first.label is not None
    writer.writerow([*COLUMNS, "ambiguous", "candidate", "held", *(["label"] if has_label else [])])
    n = hits = 0
    # Rows go out as frames arrive, so Ctrl-C on a live glove keeps every row so far.
    for fr in itertools.chain([first] if first is not None else [], frames):
        step = pipeline.process(fr)
        res: Recognition = recognized.result
        if explainer is not None:
            state = recognized.state.value if recognized.state is not None else "standby"
            explainer.frame(n, fr, recognized.features, state, res)
        for event in step.events:
            line = guard_event(fr.t, step, event, session.guard.config)
            if "message" in line:
                print(f"handyman: recognize: {line['message']}", file=sys.stderr)
        task = session.processor.task
        row = [
            repr(fr.t),
            repr(float(res.output)),
            res.gesture or "none",
            session.status.state.value,
            *(repr(float(getattr(task, d))) for d in DOFS),
            "1" if res.ambiguous else "0",
            res.candidate or "none",
            "1" if step.deferred else "0",
        ]
        if has_label:
            row.append(fr.label or "none")
        writer.writerow(row)
        hits += res.gesture is not None
        n += 1
        if n % PROGRESS_EVERY == 0:
            print(f"handyman: recognize: {n} frames", file=sys.stderr)
    return n, hits
