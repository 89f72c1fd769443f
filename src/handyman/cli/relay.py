"""``handyman link relay``: a UDP relay that injects link faults between master and slave.

``handyman link relay [--listen udp://HOST:PORT] [--to udp://HOST:PORT] [--loss P]
[--burst-enter P --burst-length N] [--outage FIRST:COUNT ...] [--duplicate P]
[--reorder P [--reorder-depth N]] [--corrupt P] [--delay S] [--jitter S]
[--first N] [--stop N] [--seed N] [--idle-exit SECONDS] [--allow-remote]``

Run it between the two ends (``handyman master --slave`` pointing at the relay's
``--listen``, the relay's ``--to`` at the slave) to watch a real session through loss,
bursts, duplication, reordering, bit flips and delay jitter
(:class:`handyman.core.link.faults.FaultModel`, seeded: the same options do the same to the
same stream). Datagrams are opaque, so the authenticated mode passes through too. The
first line on standard error is ``handyman: relay: listening on udp://HOST:PORT``; on
SIGINT, SIGTERM or ``--idle-exit`` it prints what the faults did and exits.
"""

from __future__ import annotations

import argparse
import sys
import threading
from typing import Any

from ._types import integer, number, require_loopback, udp_address
from .master import DEFAULT_SLAVE

__all__ = ["register"]

DEFAULT_LISTEN = "udp://127.0.0.1:50091"


def _outage(text: str) -> tuple[int, int]:
    first, sep, count = text.partition(":")
    try:
        a, n = int(first), int(count)
    except ValueError:
        a = n = -1
    if not sep or a < 0 or n < 1:
        raise argparse.ArgumentTypeError(f"expected FIRST:COUNT (datagrams), got {text!r}")
    return a, n


def register(subparsers: Any) -> None:
    """Add the ``relay`` tool to ``handyman link``'s subparsers."""
    p = subparsers.add_parser(
        "relay",
        help="relay the link over UDP with seeded faults (loss, bursts, flips, jitter)",
        description="Forward datagrams from --listen to --to, losing, duplicating, "
        "reordering, corrupting and delaying them as told (seeded).",
    )
    p.add_argument(
        "--listen",
        type=udp_address("--listen"),
        default=DEFAULT_LISTEN,
        metavar="udp://HOST:PORT",
        help=f"where the master sends to (default {DEFAULT_LISTEN}; port 0 picks one)",
    )
    p.add_argument(
        "--to",
        type=udp_address("--to"),
        default=DEFAULT_SLAVE,
        metavar="udp://HOST:PORT",
        help=f"the slave (default {DEFAULT_SLAVE})",
    )
    prob = number(0.0, 1.0, what="a probability")
    seconds = number(0.0, what="seconds")
    p.add_argument("--loss", type=prob, default=0.0, metavar="P", help="random loss")
    p.add_argument(
        "--burst-enter",
        type=prob,
        default=0.0,
        metavar="P",
        help="Gilbert–Elliott: P(burst starts)",
    )
    p.add_argument(
        "--burst-length",
        type=number(1.0, what="datagrams"),
        default=1.0,
        metavar="N",
        help="mean burst length in datagrams (default 1)",
    )
    p.add_argument(
        "--outage",
        type=_outage,
        action="append",
        default=[],
        metavar="FIRST:COUNT",
        help="lose datagrams FIRST..FIRST+COUNT-1 (repeatable; 90 datagrams = 1 s)",
    )
    p.add_argument("--duplicate", type=prob, default=0.0, metavar="P", help="duplication")
    p.add_argument("--reorder", type=prob, default=0.0, metavar="P", help="reordering")
    p.add_argument(
        "--reorder-depth",
        type=integer(1, 1000),
        default=1,
        metavar="N",
        help="a held datagram is overtaken by up to N others, 1..1000 (default 1)",
    )
    p.add_argument("--corrupt", type=prob, default=0.0, metavar="P", help="one bit flipped")
    p.add_argument("--delay", type=seconds, default=0.0, metavar="S", help="fixed delay")
    p.add_argument("--jitter", type=seconds, default=0.0, metavar="S", help="extra delay 0..S")
    p.add_argument(
        "--first", type=integer(0), default=0, metavar="N", help="faults from datagram N"
    )
    p.add_argument(
        "--stop", type=integer(0), default=None, metavar="N", help="no faults from datagram N on"
    )
    p.add_argument("--seed", type=integer(0), default=0, metavar="N", help="seed (default 0)")
    p.add_argument(
        "--idle-exit",
        type=number(0.0, lo_open=True, what="seconds"),
        default=None,
        metavar="SECONDS",
        help="exit after this long without a datagram",
    )
    p.add_argument(
        "--allow-remote", action="store_true", help="permit a non-loopback --listen address"
    )
    p.set_defaults(func=_run, parser=p)


def _run(args: argparse.Namespace) -> int:
    from ..core.link.faults import FaultModel
    from ..edges.loops.runner import handle_signals
    from ..edges.net.relay import UdpRelay
    from ..edges.net.udp import format_address

    if args.stop is not None and args.stop < args.first:
        args.parser.error(f"--stop {args.stop} is before --first {args.first}")
    if not args.allow_remote:
        require_loopback(args.parser, "--listen", args.listen)
    model = FaultModel(
        loss=args.loss,
        burst_enter=args.burst_enter,
        burst_exit=1.0 / args.burst_length,
        outages=tuple(args.outage),
        duplicate=args.duplicate,
        reorder=args.reorder,
        reorder_depth=args.reorder_depth,
        corrupt=args.corrupt,
        delay=args.delay,
        jitter=args.jitter,
        first=args.first,
        stop=args.stop,
        seed=args.seed,
    )
    listen, destination = args.listen, args.to
    stop = threading.Event()
    with UdpRelay(listen, destination, model, allow_remote=args.allow_remote) as relay:
        print(
            f"handyman: relay: listening on {format_address(relay.address)}, "
            f"forwarding to {format_address(destination)}",
            file=sys.stderr,
            flush=True,
        )
        with handle_signals(stop):
            reason = relay.run(stop, idle_exit=args.idle_exit)
        s = relay.stats
    print(
        f"handyman: relay: {'idle, exiting' if reason == 'idle' else 'stopped'}: "
        f"{s.seen} datagrams in, {relay.forwarded} out; lost {s.lost}, corrupted "
        f"{s.corrupted}, duplicated {s.duplicated}, reordered {s.reordered}",
        file=sys.stderr,
    )
    return 0
