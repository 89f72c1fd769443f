"""``handyman calibrate``: a guided session that fits the gesture library to one person.

``handyman calibrate --glove URL --out USER.toml [--library BASE] [--mode 2|3|5|all]
[--seconds S] [--countdown S] [--yes] [--speed X] [--save-recording FILE.csv] [--force]``

For every gesture of the plan (:func:`handyman.apps.calibration.plan`: standby, formations,
grasps, manipulations) it prompts on standard error, waits for Enter (not with ``--yes``),
counts down while the hand moves into the posture, and records ``--seconds`` of frames
while a live line shows what the base library recognises now and how strongly the target
gesture fires. For a manipulation it asks for the motion back and forth. Then it fits
(:func:`handyman.apps.calibration.calibrate`), writes ``USER.toml`` and ``USER.fis`` next to it,
and prints the summary table on standard output.

Nothing of a session is lost: before the glove is opened every output is checked (its
folder exists and is writable, it is not a folder, an existing file is refused unless
``--force``), and every frame read is written as it arrives to the session's recording,
``--save-recording`` or, by default, ``USER.recording.csv`` next to ``USER.toml``.
``handyman calibrate --from-recording USER.recording.csv --out USER.toml`` fits again
from it (its ``--mode`` and ``--seconds`` by default), giving the same library.

A source whose frames carry labels (``sim://``, a labelled recording) is followed by its
labels instead of the clock: the countdown lasts until the frames show the prompted
gesture, and the recording stops early if the gesture ends first. The virtual operator's
``calibration`` scenario holds every gesture in the order prompted, so
``handyman calibrate --glove "sim://calibration?subject=3&fit=2" --out u.toml --yes``
runs unattended, in real time: a stored source plays at ``--speed`` times its real rate
(default 1; 0 as fast as frames are read). The session's recording keeps every frame read
(the prompted gesture as the label while recording, ``transition`` otherwise);
``--glove replay://FILE.csv --speed 0`` also calibrates again from it.

The session is :class:`handyman.apps.calibration_session.CalibrationSession`; this module
parses the arguments, checks the outputs and reports.

``handyman calibrate --check USER.toml [--library BASE]`` checks that a user library still
fits its base library and passes the uniqueness check.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..apps.calibration_session import (
    DEFAULT_MODE,
    DEFAULT_SECONDS,
    RECORDING_SUFFIX,
    CalibrationSession,
    NoAnswer,
    SessionSettings,
    library_header,
    recording_path,
    session_settings,
)
from ..errors import HandymanError, LibraryError
from ._engine import engine_backend
from ._output import check_output
from ._types import add_speed_option, glove_speed, number
from .glove import LiveLine

if TYPE_CHECKING:
    from ..core.gestures import GestureLibrary
    from ..edges.glove.recording import Recording

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add the ``calibrate`` verb to the top-level parser."""
    p = subparsers.add_parser(
        "calibrate",
        help="guided session: fit the gesture library's sets to one person and glove",
        description="Prompt for every gesture, record a few seconds of each, fit the "
        "membership functions (joint ranges and rate sets) to this person while keeping "
        "the uniqueness check passing, and write a user library (TOML, and its .fis) that "
        "recognize and master take with --library. Or, with --check, check a user library "
        "against its base library.",
    )
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--glove", metavar="URL", help="glove source (serial://, sim://, replay://)")
    what.add_argument(
        "--from-recording",
        metavar="FILE.csv",
        help="fit again from a session's recording (USER.recording.csv), without a glove",
    )
    what.add_argument(
        "--check", metavar="USER.toml", help="check a user library against --library and exit"
    )
    p.add_argument(
        "--out", metavar="USER.toml", help="user library to write (with --glove, --from-recording)"
    )
    p.add_argument(
        "--force", action="store_true", help="overwrite existing outputs (refused otherwise)"
    )
    p.add_argument("--library", metavar="FILE", help="base gesture library TOML (default: shipped)")
    p.add_argument(
        "--mode",
        choices=("2", "3", "5", "all"),
        default=None,
        help="finger mode whose gestures to calibrate (default all; with --from-recording, "
        "the recording's)",
    )
    p.add_argument(
        "--seconds",
        type=number(1.0, 60.0, what="a number of seconds"),
        default=None,
        metavar="S",
        help="seconds recorded per gesture (default 3; with --from-recording, the recording's)",
    )
    p.add_argument(
        "--countdown",
        type=number(0.0, 30.0, what="a number of seconds"),
        default=3.0,
        metavar="S",
        help="seconds to move into each posture before recording (default 3; a labelled "
        "source is followed by its labels instead)",
    )
    p.add_argument("--yes", action="store_true", help="do not wait for Enter: run unattended")
    add_speed_option(p)
    p.add_argument(
        "--save-recording",
        metavar="FILE.csv",
        help=f"the session's recording (default: USER{RECORDING_SUFFIX} next to --out)",
    )
    p.set_defaults(func=_run, parser=p)


def _run(args: argparse.Namespace) -> int:
    from ..edges.library import load_library

    if args.check is not None:
        return _check(args.check, load_library(args.library))
    what = "--glove" if args.glove is not None else "--from-recording"
    if args.out is None:
        args.parser.error(f"{what} needs --out USER.toml")
    if args.out == "-":
        args.parser.error("--out - is not supported: the user library is written to a file")
    if args.out.endswith(".fis"):
        args.parser.error("--out is the library's TOML; its .fis is written next to it")
    out = Path(args.out)
    outputs = [out, out.with_suffix(".fis")]
    if args.glove is not None:
        if args.save_recording is None:
            args.save_recording = str(recording_path(out))
        outputs.append(Path(args.save_recording))
    elif args.save_recording is not None:
        args.parser.error("--save-recording is for a session with --glove")
    elif args.speed is not None:
        args.parser.error("--speed is for a session with --glove")
    else:
        outputs.append(Path(args.from_recording))  # an input: must not be overwritten
    seen = [os.path.abspath(p) for p in outputs]
    for k, p in enumerate(seen):
        if p in seen[:k]:
            args.parser.error(
                f"{outputs[k]} is given twice (the outputs are --out, its .fis and the recording)"
            )
    base = load_library(args.library)
    for path in outputs[:2] if args.glove is None else outputs:
        check_output(str(path), force=args.force, stdout="calibrate writes files of its own")
    if args.glove is None:
        return _refit(args, base)
    return _calibrate(args, base)


def _check(path: str, base: GestureLibrary) -> int:
    from ..apps.calibration import load_user_library
    from ..core.gestures import check_uniqueness

    user = load_user_library(path, base)
    report = check_uniqueness(user)
    if not report.ok:
        pairs = ", ".join(f"{a}/{b} {v:.3f}" for a, b, v in report.violations)
        raise LibraryError(
            f"gestures sharing a state overlap above {report.threshold:g}: {pairs}", source=path
        )
    print(
        f"{path}: fits {base.source} ({len(user.names)} gestures); largest shared overlap "
        f"{report.max_shared():.3f} <= {report.threshold:g}"
    )
    return 0


def _calibrate(args: argparse.Namespace, base: GestureLibrary) -> int:
    from ..apps.calibration import plan
    from ..core.recognizers.fuzzy import FuzzyRecognizer
    from ..edges.glove import open_glove
    from ..edges.glove.recording import Recording

    args.mode = args.mode or DEFAULT_MODE
    args.seconds = args.seconds or DEFAULT_SECONDS
    names = plan(base, None if args.mode == "all" else int(args.mode))
    err = sys.stderr
    print(
        f"handyman: calibrate: {len(names)} gestures ({', '.join(names)}), {args.seconds:g} s "
        f"each; every frame is kept in {args.save_recording}",
        file=err,
    )
    recognizer = FuzzyRecognizer(base, prepare=False, backend=engine_backend())
    settings = SessionSettings(
        args.glove, args.mode, args.seconds, args.countdown, args.save_recording
    )
    speed = glove_speed(args.parser, args.glove, args.speed)
    with open_glove(args.glove, speed=speed) as source:
        line = LiveLine(err, 0.1 if err.isatty() else 1.0)
        ready = None if args.yes else _enter
        session = CalibrationSession(
            source, base, recognizer, settings, line=line, err=err, ready=ready
        )
        try:
            session.run(names)
        except NoAnswer:
            print(
                "handyman: error: no answer on standard input; use --yes to run unattended",
                file=err,
            )
            return 1
        finally:
            session.close()
            if session.writer is not None:
                print(
                    f"handyman: calibrate: {session.writer.count} frames kept in "
                    f"{args.save_recording}",
                    file=err,
                )
        rate = source.rate
    recording = Recording.from_frames(session.frames, rate=rate, meta={"source": args.glove})
    return _fit_and_write(args, base, recording, names, args.glove)


def _refit(args: argparse.Namespace, base: GestureLibrary) -> int:
    """``--from-recording``: the fit of a session, from its recording."""
    from ..apps.calibration import plan
    from ..edges.glove.recording import read_recording

    recording = read_recording(args.from_recording)
    args.mode, args.seconds = session_settings(
        recording, args.from_recording, args.mode, args.seconds
    )
    names = plan(base, None if args.mode == "all" else int(args.mode))
    print(
        f"handyman: calibrate: {len(names)} gestures ({', '.join(names)}), {args.seconds:g} s "
        f"each, from {args.from_recording}",
        file=sys.stderr,
    )
    who = recording.meta.get("source") or args.from_recording
    return _fit_and_write(args, base, recording, names, who)


def _fit_and_write(
    args: argparse.Namespace,
    base: GestureLibrary,
    recording: Recording,
    names: tuple[str, ...],
    who: str,
) -> int:
    from ..apps.calibration import calibrate, samples_from_recording, save_library

    err = sys.stderr
    samples = samples_from_recording(recording, names, seconds=args.seconds)
    t0 = time.perf_counter()
    result = calibrate(base, samples, who=who, rate_hz=recording.rate)
    fitted = time.perf_counter() - t0
    header = library_header(base, result, names, args.seconds, who)
    try:
        fis_path = save_library(result.library, args.out, header=header)
    except OSError as exc:
        kept = args.save_recording or args.from_recording
        raise HandymanError(
            f"{exc.filename or args.out}: {exc.strerror or exc}; the session is kept in {kept}: "
            f"handyman calibrate --from-recording {kept} --out USER.toml"
        ) from None
    print(result.table())
    print(f"handyman: calibrate: fitted in {fitted:.2f} s", file=err)
    print(f"handyman: calibrate: wrote {args.out} and {fis_path}", file=err)
    return 0


def _enter() -> bool:
    """Wait for Enter on standard input; False when it is closed."""
    print("  press Enter when ready", file=sys.stderr, flush=True)
    return sys.stdin.readline() != ""
