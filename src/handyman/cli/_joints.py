"""``handyman slave``'s ``--joints-out URL`` and ``--joints-rate HZ``: the controller's joint
targets for a real hand's driver (``docs/joints-out.md``)."""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ._types import number

if TYPE_CHECKING:
    from ..edges.joints import JointsURL
    from ..edges.loops.slave import Robot
    from ..edges.mujoco.sim import SimRobot

__all__ = ["add_joints_options", "check_joints_options", "open_joints_stream"]


def _joints_url(text: str) -> JointsURL:
    from ..edges.joints import parse_joints_url
    from ..errors import LinkError

    try:
        return parse_joints_url(text)
    except LinkError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--joints-out ")) from None


def add_joints_options(parser: Any) -> None:
    """Add ``--joints-out`` and ``--joints-rate``."""
    from ..edges.joints import DEFAULT_RATE

    parser.add_argument(
        "--joints-out",
        type=_joints_url,
        metavar="URL",
        help="with --robot sim: stream the controller's joint targets (JSON, docs/joints-out.md) "
        "to udp://HOST:PORT (udp://:PORT is 127.0.0.1), file:PATH, or - (stdout)",
    )
    parser.add_argument(
        "--joints-rate",
        type=number(0.0, lo_open=True, what="a rate in Hz"),
        metavar="HZ",
        help=f"records per second of --joints-out (default {DEFAULT_RATE:g}; at most the "
        "controller's tick rate, 1000)",
    )


def check_joints_options(args: argparse.Namespace, check_file: Callable[[str], None]) -> None:
    """Refuse (exit 2) what cannot work, before anything starts; ``check_file(path)``
    checks a ``file:`` destination as the verb checks its other outputs."""
    from ..core.hand.controller import ControllerConfig
    from ..edges.joints import DEFAULT_RATE, SinkKind

    url = args.joints_out
    if url is None:
        if args.joints_rate is not None:
            args.parser.error("--joints-rate goes with --joints-out")
        return
    if args.joints_rate is None:
        args.joints_rate = DEFAULT_RATE
    if args.robot != "sim":
        args.parser.error("--joints-out needs --robot sim (the joint targets are its controller's)")
    top = 1.0 / ControllerConfig().dt
    if args.joints_rate > top:
        args.parser.error(
            f"--joints-rate {args.joints_rate:g}: above the controller's tick rate ({top:g} Hz)"
        )
    if url.kind is SinkKind.STDOUT and args.log == "-":
        args.parser.error("--joints-out - and --log -: both would write to standard output")
    if url.kind is SinkKind.FILE:
        if args.log not in (None, "-") and Path(args.log).resolve() == Path(url.path).resolve():
            args.parser.error(f"--joints-out file:{url.path} is also the --log file")
        check_file(url.path)


def open_joints_stream(
    args: argparse.Namespace, stack: contextlib.ExitStack, sim: SimRobot
) -> Robot:
    """The robot the slave drives: ``sim``, or ``sim`` streaming its joint targets to
    ``--joints-out`` (closed by ``stack``, which then reports the stream's counts)."""
    if args.joints_out is None:
        return sim
    from ..edges.joints import JointsStream, open_joints_sink

    stream = JointsStream(sim, open_joints_sink(args.joints_out), args.joints_rate)

    def report() -> None:
        s = stream.stats
        print(
            f"handyman: slave: joint targets to {args.joints_out}: {s.sent} records, "
            f"{s.limited} held back by the rate limit, {s.dropped} dropped, "
            f"{s.unreachable} refused (nothing listening)"
            + (f", {s.failed} failed ({s.problem})" if s.failed else ""),
            file=sys.stderr,
        )

    stack.callback(report)
    stack.enter_context(stream)
    return stream
