"""``handyman record``: record a glove source to a CSV recording.

``record --glove URL --seconds N --out FILE.csv [--force]`` writes frames as they arrive
(so an interruption or an unplugged glove keeps what was recorded), with a progress line
on stderr: rewritten in place on a terminal, one line per second of glove time otherwise.
N counts glove time: frames with ``t - t_first < N`` are kept. The file is checked before
the glove is opened, written under a temporary name and renamed when the recording ends
(a failed write, such as a full disk, leaves nothing); ``--out -`` writes to stdout.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from datetime import UTC, datetime

from ..errors import GloveError
from ._output import STDIO, AtomicPath, add_force, check_output
from ._types import number
from .glove import LiveLine

__all__ = ["register"]


def _record(args: argparse.Namespace) -> int:
    from ..edges.glove import open_glove
    from ..edges.glove.recording import RecordingWriter

    check_output(args.out, force=args.force)
    err = sys.stderr
    progress = LiveLine(err, 0.1 if err.isatty() else 1.0)
    where = "<stdout>" if args.out == STDIO else args.out
    with open_glove(args.glove) as source, contextlib.ExitStack() as stack:
        writer: RecordingWriter | None = None
        t_first = 0.0
        elapsed = 0.0
        status = "done"
        try:
            for frame in source:
                if writer is None:
                    t_first = frame.t
                    temp = None
                    if args.out != STDIO:
                        # A glove fault keeps the frames so far; a failed write keeps nothing.
                        temp = stack.enter_context(AtomicPath(args.out, keep_on=(GloveError,)))
                    writer = RecordingWriter(
                        where if temp is None else temp.temp,
                        source.sensors,
                        button=frame.button is not None,
                        label=frame.label is not None,
                        meta={
                            "source": args.glove,
                            "rate": f"{source.rate:g}",
                            "recorded": datetime.now(UTC).isoformat(timespec="seconds"),
                        },
                        stream=sys.stdout if temp is None else None,
                    )
                    stack.callback(writer.close)
                elapsed = frame.t - t_first
                if elapsed >= args.seconds:
                    break
                writer.write(frame)
                progress.show(
                    f"recording {elapsed:6.1f} / {args.seconds:g} s, {writer.count} frames",
                    elapsed,
                )
            else:
                status = f"source ended after {elapsed:.2f} s"
        except KeyboardInterrupt:
            status = "interrupted"
        except GloveError:
            progress.done()
            if writer is not None:
                print(f"handyman: kept {writer.count} frames in {where}", file=err)
            raise
        progress.done()
        if writer is None:
            print(f"handyman: {args.glove} gave no frames; nothing written", file=err)
            return 1
    print(f"wrote {where}: {writer.count} frames, {status} ({source.stats})", file=err)
    return 130 if status == "interrupted" else 0


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``record``."""
    parser = subparsers.add_parser(
        "record",
        help="record a glove source to a CSV file",
        description="Record --glove URL for --seconds of glove time into --out FILE.csv "
        "(format: docs/recording-format.md).",
    )
    parser.add_argument("--glove", required=True, metavar="URL", help="glove source URL")
    parser.add_argument(
        "--seconds",
        required=True,
        type=number(0.0, lo_open=True, what="a number of seconds"),
        metavar="N",
        help="seconds to record",
    )
    parser.add_argument(
        "--out", required=True, metavar="FILE.csv", help="recording to write, or - for stdout"
    )
    add_force(parser)
    parser.set_defaults(func=_record)
