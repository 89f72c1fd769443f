"""``handyman slave``: the robot side: one byte per frame from the master → task targets.

``handyman slave [--listen udp://HOST:PORT] [--peer HOST[:PORT]] [--robot none|sim]
[--hand NAME|PATH] [--snapshots DIR] [--poses FILE.npz [--poses-rate HZ]]
[--view none|auto|native|browser] [--log FILE.jsonl] [--pose-log FILE.jsonl
[--pose-rate HZ|tick]] [--idle-exit SECONDS] [--watchdog SECONDS] [--view-port PORT]
[--view-fps HZ] [--priority auto|realtime|normal] [--force]
[--allow-remote] [--auth KEYFILE|env:NAME [--auth-state FILE] [--insecure-key-ok]]
[--joints-out URL [--joints-rate HZ]] [--status-every SECONDS]``

Listens for the master's datagrams, runs the slave state machine (``docs/protocol.md``,
``docs/state-machines.md``) and hands every target to the robot: ``none`` (log only) or
``sim``, the MuJoCo hand (:class:`handyman.edges.mujoco.sim.SimRobot`, the ``sim`` extra), which
``--snapshots DIR`` has write a PNG at the end of every task state, ``--poses FILE.npz``
keep the scene's poses for pictures drawn afterwards (:mod:`handyman.edges.mujoco.poses`),
``--pose-log FILE`` log the object's pose against the command
(:mod:`handyman.edges.mujoco.pose_log`) at ``--pose-rate`` records a second of simulated
time (default 30; ``tick``: every 1 ms tick), and ``--joints-out`` stream its controller's
joint targets to a real hand's driver (``docs/joints-out.md``). It
listens on 127.0.0.1 unless ``--allow-remote`` permits another address. Its first line on
standard error, written once the robot is ready, is ``handyman: slave: listening on
udp://HOST:PORT`` (with the real port when 0 was asked for). It runs until SIGINT or
SIGTERM, or until ``--idle-exit`` seconds pass without a valid byte from the master, and
writes the log's ``final`` line either way (with ``--robot sim`` its ``stats`` and the
periodic ``stats`` events carry the hand's ``tick`` times). Every ``--status-every``
seconds (default 2; 0: never) it shows its state, the commanded task position, the link's health
(datagrams, invalid and rejected ones, the last valid one's age) and, with ``--robot sim``,
the simulated hand's tick time (p99 and max since start) on standard error
(:mod:`handyman.edges.loops.status`, read from a thread of its own off the loop).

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
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from ..edges.loops.priority import PRIORITIES
from ..errors import HandymanError
from ._joints import add_joints_options, check_joints_options, open_joints_stream
from ._output import add_force, check_folder, check_output
from ._record import add_record, check_record, slave_recording
from ._types import (
    add_hand_option,
    add_status_option,
    add_view_port_option,
    number,
    require_loopback,
    udp_address,
)
from .master import DEFAULT_SLAVE, add_insecure_key_ok, check_auth

if TYPE_CHECKING:
    from ..edges.mujoco.sim import SimRobot

#: The browser view's port when --view-port is not given (a free one if it is taken).
DEFAULT_VIEW_PORT = 8765
#: --pose-rate's default, records per second (the pose log's own default).
DEFAULT_POSE_RATE = 30.0
_TICK_RATE = 1000.0  # the simulation's tick rate: no faster record rate exists


def _pose_rate(text: str) -> float | None:
    """``--pose-rate``: ``tick`` (None: every tick) or records per second in (0, 1000]."""
    if text == "tick":
        return None
    return number(0.0, _TICK_RATE, lo_open=True, what="a rate in Hz or tick")(text)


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
    add_hand_option(p, "with --robot sim: ")
    p.add_argument(
        "--snapshots",
        metavar="DIR",
        help="with --robot sim: write a PNG of the hand at the end of every task state",
    )
    p.add_argument(
        "--poses",
        metavar="FILE.npz",
        help="with --robot sim: keep the scene's poses (--poses-rate per second of the "
        "simulation) and write them to FILE.npz when stopping (pictures drawn afterwards, "
        "as the demo's animation)",
    )
    p.add_argument(
        "--poses-rate",
        type=number(0.0, lo_open=True, what="a number of poses per second"),
        default=10.0,
        metavar="HZ",
        help="with --poses: poses per second (default 10)",
    )
    p.add_argument(
        "--view",
        choices=("none", "auto", "native", "browser"),
        default="none",
        help="with --robot sim: a live view for a person: native (MuJoCo's window, needs a "
        "display), browser (a page on http://127.0.0.1, URL printed on stderr), auto (native "
        "where a display exists, else browser); default none",
    )
    add_view_port_option(p, DEFAULT_VIEW_PORT)
    p.add_argument(
        "--view-fps",
        type=number(0.0, 30.0),
        default=None,
        metavar="HZ",
        help="with --view browser: pictures of the hand a second (default 4; 0: the state "
        "only). Drawing them takes CPU the 1 kHz loop shares on a small machine",
    )
    p.add_argument(
        "--priority",
        choices=PRIORITIES,
        default="auto",
        help="the scheduling of the loop that steps the robot: SCHED_FIFO, so that other "
        "work on its cores (a browser showing the live page) cannot preempt a tick. auto "
        "(default): asked for, and where the system refuses, one line and normal priority; "
        "realtime: required (refused: an error before anything starts); normal: not asked",
    )
    p.add_argument(
        "--log",
        metavar="FILE.jsonl",
        help="JSON-lines log: state changes, stats once a second, final; - for stdout",
    )
    p.add_argument(
        "--pose-log",
        metavar="FILE.jsonl",
        help="with --robot sim: JSON-lines log of the commanded task position, the "
        "controller's target, the held object's pose and the fingertips (docs/protocol.md)",
    )
    p.add_argument(
        "--pose-rate",
        type=_pose_rate,
        default=DEFAULT_POSE_RATE,
        metavar="HZ|tick",
        help=f"with --pose-log: records per second of simulated time (default "
        f"{DEFAULT_POSE_RATE:g}; tick: every 1 ms tick)",
    )
    add_force(
        p,
        "the --log, --poses, --pose-log and --record files (and reuse a --snapshots folder "
        "that is not empty)",
    )
    add_record(p, "slave")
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
    add_joints_options(p)
    add_status_option(p)
    p.set_defaults(func=_run, parser=p)


def _tick_figures(sim: SimRobot) -> Callable[[], dict[str, Any]]:
    """The simulated hand's figures for the log: ``tick`` (count, p50, p99, max in µs)."""
    ticks = sim.stats.ticks
    return lambda: {"tick": ticks.summary().as_json()}


def _run(args: argparse.Namespace) -> int:
    from ..core.link.transport import Receiver
    from ..core.slave import SlaveConfig, SlaveMachine
    from ..edges.loops.priority import heap_frozen, loop_priority, real_time_refused
    from ..edges.loops.runner import JsonLog, Robot, handle_signals, run_slave
    from ..edges.net.auth import Opener, ReplayState, load_key, session_floor
    from ..edges.net.udp import UdpReceiver, format_address

    if args.snapshots and args.robot != "sim":
        args.parser.error("--snapshots needs --robot sim")
    if args.poses and args.robot != "sim":
        args.parser.error("--poses needs --robot sim")
    if args.view != "none" and args.robot != "sim":
        args.parser.error("--view needs --robot sim")
    if args.pose_log and args.robot != "sim":
        args.parser.error("--pose-log needs --robot sim")
    if args.hand is not None and args.robot != "sim":
        args.parser.error("--hand needs --robot sim")
    if args.view_port is not None and args.view not in ("browser", "auto"):
        args.parser.error("--view-port goes with --view browser (or auto)")
    if args.view_fps is not None and args.view not in ("browser", "auto"):
        args.parser.error("--view-fps goes with --view browser (or auto)")
    if args.auth_state and not args.auth:
        args.parser.error("--auth-state needs --auth")
    check_auth(args)
    if args.priority == "realtime" and (refused := real_time_refused()) is not None:
        raise HandymanError(f"--priority realtime: {refused}")
    if args.auth_state == "-":
        args.parser.error("--auth-state -: the replay state is a file that is read and rewritten")
    listen = args.listen
    if not args.allow_remote:
        require_loopback(args.parser, "--listen", listen)
    if args.log is not None:
        check_output(args.log, force=args.force, option="--log")
    if args.poses:
        check_output(args.poses, force=args.force, option="--poses")
    if args.pose_log is not None:
        if args.pose_log == "-" or args.pose_log == args.log:
            args.parser.error("--pose-log: a file of its own (not - or the --log file)")
        check_output(args.pose_log, force=args.force, option="--pose-log")
    check_record(args)
    if args.snapshots:
        check_folder(args.snapshots, force=args.force, option="--snapshots")
    check_joints_options(
        args, lambda path: check_output(path, force=args.force, option="--joints-out")
    )
    if args.auth_state:  # rewritten every second: its folder must take files
        check_output(args.auth_state, force=True, option="--auth-state")
    config = SlaveConfig(watchdog=args.watchdog, peer=args.peer)
    key = load_key(args.auth, insecure_ok=args.insecure_key_ok) if args.auth else None
    replay_state = ReplayState(args.auth_state) if args.auth_state else None
    if replay_state is not None:
        replay_state.load()  # a broken state file is reported before anything starts
    stop = threading.Event()
    poses = None
    with contextlib.ExitStack() as stack:
        robot: Robot | None = None
        sim = None
        live = None  # the browser view, shown the slave machine once it exists
        if args.robot == "sim":
            from ..edges.hands import load_hand
            from ..edges.mujoco.sim import SimRobot

            hand = load_hand(args.hand)  # a bad hand file is one line, before anything runs
            sim = stack.enter_context(SimRobot(hand=hand, snapshot_dir=args.snapshots))
            robot = open_joints_stream(args, stack, sim)
            if args.view != "none":
                from ..edges.mujoco.viewer import BrowserView, open_view

                port = DEFAULT_VIEW_PORT if args.view_port is None else args.view_port
                pictures = {} if args.view_fps is None else {"fps": args.view_fps}
                view = open_view(
                    sim, args.view, port=port, fallback=args.view_port is None, **pictures
                )
                stack.callback(view.close)
                if isinstance(view, BrowserView):
                    live = view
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
        if args.poses and sim is not None:
            from ..edges.mujoco.poses import PoseRecorder

            poses = PoseRecorder(sim, args.poses_rate, start)
        machine = SlaveMachine(config, start=start)
        if args.pose_log is not None and sim is not None:
            from ..edges.mujoco.pose_log import PoseLog

            pose_log = PoseLog(
                args.pose_log,
                rate=args.pose_rate,
                start=start,
                fingers=sim.controller.hand.finger_names,
            )
            stack.callback(pose_log.close)
            pose_log.attach(sim)
        opener: Opener | None = None
        if key is not None:
            opener = (
                Opener(key, floor=session_floor())
                if replay_state is None
                else replay_state.opener(key, session_floor())
            )
        if live is not None:
            live.watch(machine, start=start, opener=opener)
        log = JsonLog(args.log)
        if args.status_every > 0:
            from ..edges.loops.status import SlaveWatch, StatusBoard

            board = StatusBoard("slave")
            watch = SlaveWatch(
                board,
                machine,
                args.status_every,
                start=start,
                opener=opener,
                ticks=None if sim is None else sim.stats.ticks,
            )
            stack.enter_context(watch)
        rec = None if args.record is None else stack.enter_context(slave_recording(args))
        rx: Receiver = receiver
        if rec is not None:
            rx, robot = rec.wrap(receiver, robot)
        # What is loaded by now (MuJoCo, numpy, the model) is kept out of the garbage
        # collector's full passes, which otherwise walk it all now and then mid-tick.
        stack.enter_context(heap_frozen())
        stack.enter_context(
            loop_priority(
                args.priority, lambda text: print(f"handyman: slave: {text}", file=sys.stderr)
            )
        )
        try:
            with handle_signals(stop):
                summary = run_slave(
                    rx,
                    machine,
                    log=log,
                    stop=stop,
                    start=start,
                    idle_exit=args.idle_exit,
                    robot=robot,
                    opener=opener,
                    notice=lambda text: print(f"handyman: slave: {text}", file=sys.stderr),
                    figures=None if sim is None else _tick_figures(sim),
                )
        finally:
            log.close()
            if poses is not None:
                poses.save(args.poses)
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
