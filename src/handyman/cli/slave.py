"""``handyman slave``: the robot side: one byte per frame from the master → task targets.

``handyman slave [--listen udp://HOST:PORT] [--peer HOST[:PORT]] [--robot none|sim]
[--hand NAME|PATH] [--snapshots DIR] [--view none|auto|native|browser] [--log FILE.jsonl]
[--idle-exit SECONDS] [--watchdog SECONDS] [--view-port PORT] [--force]
[--allow-remote] [--auth KEYFILE|env:NAME [--auth-state FILE] [--insecure-key-ok]]``

Listens for the master's datagrams, runs the slave state machine (``docs/protocol.md``,
``docs/state-machines.md``) and hands every target to the robot: ``none`` (log only) or
``sim``, the MuJoCo hand (:class:`handyman.edges.mujoco.sim.SimRobot`, the ``sim`` extra), which
``--snapshots DIR`` has write a PNG at the end of every task state. It listens on
127.0.0.1 unless ``--allow-remote`` permits another address. Its first line on standard
error, written once the robot is ready, is ``handyman: slave: listening on
udp://HOST:PORT`` (with the real port when 0 was asked for). It runs until SIGINT or
SIGTERM, or until ``--idle-exit`` seconds pass without a valid byte from the master, and
writes the log's ``final`` line either way.

Pairing: with ``--peer`` only that host (and port, if given) is accepted; without it the
slave pairs with the first sender of a valid state word, and re-pairs only after the link
was lost (watchdog), so a restarted master is picked up and strangers are counted.

Authenticated mode (``--auth``, the master's key): only datagrams whose tag is right and
whose sequence number is fresh reach the state machine; the others are counted by reason
(``auth`` in the log's ``stats``) and can neither move the robot nor keep a lost link
alive. Without ``--auth-state`` the slave accepts only master sessions started at most
``START_GRACE`` seconds before it, so after a slave restart the master must be restarted
too; with it, the slave saves its replay high-water mark to FILE every second
(:class:`handyman.edges.net.auth.ReplayState`) and a restarted slave rejoins the running
master within a second while still refusing every datagram its previous run accepted.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import threading
import time
from typing import Any

from ._output import add_force, check_folder, check_output
from ._types import integer, number, require_loopback, udp_address
from .master import DEFAULT_SLAVE, add_insecure_key_ok, check_auth

#: The browser view's port when --view-port is not given (a free one if it is taken).
DEFAULT_VIEW_PORT = 8765

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add the ``slave`` verb to the top-level parser."""
    p = subparsers.add_parser(
        "slave",
        help="run the robot side: receive the master's bytes, drive the hand",
        description="Receive the master's one-byte commands over UDP, run the TaskMan slave "
        "state machine and drive the robot. Runs until Ctrl-C/SIGTERM or --idle-exit.",
    )
    p.add_argument(
        "--listen",
        type=udp_address("--listen"),
        default=DEFAULT_SLAVE,
        metavar="udp://HOST:PORT",
        help=f"where to listen (default {DEFAULT_SLAVE}; port 0 picks a free one)",
    )
    p.add_argument(
        "--peer",
        type=udp_address("--peer", port_required=False),
        metavar="HOST[:PORT]",
        help="accept datagrams only from this master (default: pair with the first "
        "sender of a valid state word)",
    )
    p.add_argument(
        "--robot",
        choices=("none", "sim"),
        default="none",
        help="what to drive: none (log only, default) or sim (the MuJoCo hand; needs the "
        "sim extra)",
    )
    p.add_argument(
        "--hand",
        metavar="NAME|PATH",
        help="with --robot sim: the hand, a shipped one's name (hand15, the default, or "
        "allegro16) or a folder with a hand.toml (docs/hand-file.md)",
    )
    p.add_argument(
        "--snapshots",
        metavar="DIR",
        help="with --robot sim: write a PNG of the hand at the end of every task state",
    )
    p.add_argument(
        "--view",
        choices=("none", "auto", "native", "browser"),
        default="none",
        help="with --robot sim: a live view for a person: native (MuJoCo's window, needs a "
        "display), browser (a page on http://127.0.0.1, URL printed on stderr), auto (native "
        "where a display exists, else browser); default none",
    )
    p.add_argument(
        "--view-port",
        type=integer(0, 65535),
        default=None,
        metavar="PORT",
        help=f"with --view browser: the page's port on 127.0.0.1 (default {DEFAULT_VIEW_PORT}, "
        "or a free one, printed, when it is taken; 0: any free one)",
    )
    p.add_argument(
        "--log",
        metavar="FILE.jsonl",
        help="JSON-lines log: state changes, stats once a second, final; - for stdout",
    )
    add_force(p, "the --log file (and reuse a --snapshots folder that is not empty)")
    p.add_argument(
        "--idle-exit",
        type=number(0.0, lo_open=True, what="a number of seconds"),
        metavar="SECONDS",
        help="exit after SECONDS without a valid byte from the master",
    )
    p.add_argument(
        "--watchdog",
        type=number(0.0, lo_open=True, what="a number of seconds"),
        default=0.1,
        metavar="SECONDS",
        help="hold the pose and report link loss after SECONDS without a valid byte (default 0.1)",
    )
    p.add_argument(
        "--allow-remote",
        action="store_true",
        help="permit listening on a non-loopback address",
    )
    p.add_argument(
        "--auth",
        metavar="KEYFILE|env:NAME",
        help="authenticated mode: accept only datagrams sealed with the shared key in KEYFILE "
        "or in the variable NAME (env:HANDYMAN_LINK_KEY), as the master's --auth",
    )
    add_insecure_key_ok(p)
    p.add_argument(
        "--auth-state",
        metavar="FILE",
        help="with --auth: keep the replay high-water mark in FILE, so that a restarted "
        "slave rejoins the running master within 1 s and still refuses replays "
        "(without it, a restarted slave accepts only master sessions begun after it)",
    )
    p.set_defaults(func=_run, parser=p)


def _run(args: argparse.Namespace) -> int:
    from ..core.slave import SlaveConfig, SlaveMachine
    from ..edges.loops.runner import JsonLog, Robot, handle_signals, run_slave
    from ..edges.net.auth import Opener, ReplayState, load_key, session_floor
    from ..edges.net.udp import UdpReceiver, format_address

    if args.snapshots and args.robot != "sim":
        args.parser.error("--snapshots needs --robot sim")
    if args.view != "none" and args.robot != "sim":
        args.parser.error("--view needs --robot sim")
    if args.hand is not None and args.robot != "sim":
        args.parser.error("--hand needs --robot sim")
    if args.view_port is not None and args.view not in ("browser", "auto"):
        args.parser.error("--view-port goes with --view browser (or auto)")
    if args.auth_state and not args.auth:
        args.parser.error("--auth-state needs --auth")
    check_auth(args)
    if args.auth_state == "-":
        args.parser.error("--auth-state -: the replay state is a file that is read and rewritten")
    listen = args.listen
    if not args.allow_remote:
        require_loopback(args.parser, "--listen", listen)
    if args.log is not None:
        check_output(args.log, force=args.force, option="--log")
    if args.snapshots:
        check_folder(args.snapshots, force=args.force, option="--snapshots")
    if args.auth_state:  # rewritten every second: its folder must take files
        check_output(args.auth_state, force=True, option="--auth-state")
    config = SlaveConfig(watchdog=args.watchdog, peer=args.peer)
    key = load_key(args.auth, insecure_ok=args.insecure_key_ok) if args.auth else None
    replay_state = ReplayState(args.auth_state) if args.auth_state else None
    if replay_state is not None:
        replay_state.load()  # a broken state file is reported before anything starts
    stop = threading.Event()
    with contextlib.ExitStack() as stack:
        robot: Robot | None = None
        if args.robot == "sim":
            from ..edges.hands import load_hand
            from ..edges.mujoco.sim import SimRobot

            hand = load_hand(args.hand)  # a bad hand file is one line, before anything runs
            sim = stack.enter_context(SimRobot(hand=hand, snapshot_dir=args.snapshots))
            robot = sim
            if args.view != "none":
                from ..edges.mujoco.viewer import BrowserView, open_view

                port = DEFAULT_VIEW_PORT if args.view_port is None else args.view_port
                view = open_view(sim, args.view, port=port, fallback=args.view_port is None)
                stack.callback(view.close)
                if isinstance(view, BrowserView):
                    if view.port != port and port != 0:
                        print(
                            f"handyman: slave: port {port} is taken; the live view uses "
                            f"{view.port}",
                            file=sys.stderr,
                        )
                    print(f"handyman: slave: live view at {view.url}", file=sys.stderr, flush=True)
        receiver = stack.enter_context(UdpReceiver(listen, allow_remote=args.allow_remote))
        print(
            f"handyman: slave: listening on {format_address(receiver.address)}",
            file=sys.stderr,
            flush=True,
        )
        start = time.monotonic()
        machine = SlaveMachine(config, start=start)
        opener: Opener | None = None
        if key is not None:
            opener = (
                Opener(key, floor=session_floor())
                if replay_state is None
                else replay_state.opener(key, session_floor())
            )
        log = JsonLog(args.log)
        try:
            with handle_signals(stop):
                summary = run_slave(
                    receiver,
                    machine,
                    log=log,
                    stop=stop,
                    start=start,
                    idle_exit=args.idle_exit,
                    robot=robot,
                    opener=opener,
                    notice=lambda text: print(f"handyman: slave: {text}", file=sys.stderr),
                )
        finally:
            log.close()
    s, t = summary.stats, summary.target
    a = summary.auth
    print(
        f"handyman: slave: {'idle, exiting' if summary.reason == 'idle' else 'stopped'}: "
        f"{s.received} datagrams, {s.invalid} invalid, {s.unknown_peer} from unknown peers, "
        + (
            ""
            if a is None
            else f"{a.rejected} rejected ({a.forged} forged, {a.replayed} replayed, "
            f"{a.stale} stale, {a.malformed} malformed), "
        )
        + f"final state {t.state.value}"
        + (f" {t.manipulation.value}" if t.manipulation else ""),
        file=sys.stderr,
    )
    return 0
