"""``handyman master``: the operator side: glove → recognizer → TaskMan master → one byte/frame.

``handyman master --glove URL --slave udp://HOST:PORT [--engine fuzzy|command]
[--library FILE] [--debounce K] [--log FILE.jsonl] [--bind HOST:PORT] [--speed X]
[--tail FRAMES] [--auth KEYFILE|env:NAME [--insecure-key-ok]] [--force] [--dwell S] [--arm S]
[--stuck-timeout S] [--mismatch S] [--clutch none|button] [--status-every SECONDS]
[--view none|browser [--view-port PORT]]``

Reads the glove, recognizes a gesture on every frame, runs the master state machine and
the displacement processor, and sends exactly one byte per frame to the slave over UDP
(``docs/protocol.md``). Stored sources (``replay://``, ``ninapro://``, ``sim://``) are
played at ``--speed`` times their real rate (default 1, real time; the URL's ``speed=``
when ``--speed`` is not given; 0 as fast as frames are read); a live glove runs at its own
rate and is never slowed. The master
exits when the source ends, after ``--tail`` frames without a gesture that let the slave
catch up on anything lost at the very end; Ctrl-C or SIGTERM stop it at once. Either way
the log's last line is the ``final`` event. A live glove (``serial://``) is watched: when
it disconnects, freezes, saturates or its line turns corrupt the master sends nothing (the
slave holds), says why, reopens the port with backoff, and once the glove is healthy
again waits for the operator's standby before anything moves. With ``--auth`` every
datagram is sealed with the shared key (:mod:`handyman.edges.net.auth`); the slave must be
given the same key; a key file others may read is refused unless ``--insecure-key-ok``.
When the slave's host answers "port unreachable" (nothing listens there; a loopback or LAN
host does), the master says so once on stderr and logs a ``no_listener`` event; the link
is one-way, so a slave that is silent for any other reason cannot be told from a working
one. ``--log`` is checked before anything starts (an existing file needs ``--force``). The
guard options (``docs/state-machines.md``, "Guard") set what the
master needs before it acts on a gesture: nothing is commanded until standby has been held
(``--arm``), a state change needs its gesture held (``--dwell``), a state in which nothing
is recognised ends (``--stuck-timeout``), a glove that does not match the library is
reported once (``--mismatch``), and ``--clutch button`` makes the wrist button a dead-man
switch. Every ``--status-every`` seconds (default 2; 0: never) the master shows its state,
the last gesture recognised, the task position, the frames and datagrams sent and the
glove time on standard error: a live display on a terminal, one line otherwise
(:mod:`handyman.edges.loops.status`). ``--view browser`` serves the master's live page
(:mod:`handyman.edges.live`: its state, the recognised gesture, the task position as sent
and the glove time, exactly) on 127.0.0.1 and prints ``handyman: master: live view at
URL``.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import threading
from collections.abc import Callable
from typing import Any

from ..core.master.session import LinkConfig
from ._engine import engine_backend
from ._output import add_force, check_output
from ._record import add_record, check_record, master_recording
from ._types import (
    add_guard_options,
    add_recognizer_options,
    add_speed_option,
    add_status_option,
    add_view_port_option,
    glove_speed,
    guard_config,
    integer,
    udp_address,
)

__all__ = ["DEFAULT_SLAVE", "register"]

#: Where the master sends and the slave listens unless told otherwise.
DEFAULT_SLAVE = "udp://127.0.0.1:50090"
MAX_TAIL = 9000  # --tail frames: 100 s at 90 Hz, far beyond any resync bound
#: The master's live page port when --view-port is not given (the slave's is 8765).
DEFAULT_VIEW_PORT = 8766


def register(subparsers: Any) -> None:
    """Add the ``master`` verb to the top-level parser."""
    p = subparsers.add_parser(
        "master",
        help="run the operator side: glove → gestures → one byte per frame to the slave",
        description="Recognize the operator's gestures from a glove source, run the TaskMan "
        "master state machine and the displacement processor, and send one byte per glove "
        "frame to the slave over UDP. Exits when the source ends.",
    )
    p.add_argument(
        "--glove",
        required=True,
        metavar="URL",
        help="glove source: serial://…, replay://FILE.csv, ninapro://FILE.mat, "
        "sim://SCENARIO (see `handyman glove info`)",
    )
    p.add_argument(
        "--slave",
        type=udp_address("--slave"),
        default=DEFAULT_SLAVE,
        metavar="udp://HOST:PORT",
        help=f"where the slave listens (default {DEFAULT_SLAVE})",
    )
    add_recognizer_options(p)
    p.add_argument(
        "--log",
        metavar="FILE.jsonl",
        help="JSON-lines log of what was sent (state changes, stats, final); - for stdout",
    )
    add_force(p, "the --log file (and the --record file)")
    add_record(p, "master")
    p.add_argument(
        "--bind",
        type=udp_address("--bind"),
        metavar="HOST:PORT",
        help="send from this local address (a fixed port to match the slave's --peer)",
    )
    p.add_argument(
        "--auth",
        metavar="KEYFILE|env:NAME",
        help="authenticated mode: seal every datagram with the shared key in KEYFILE (hex or "
        "raw, >= 16 bytes; `handyman link keygen`) or in the variable NAME "
        "(env:HANDYMAN_LINK_KEY); the slave needs the same --auth",
    )
    add_insecure_key_ok(p)
    add_speed_option(p)
    p.add_argument(
        "--tail",
        type=integer(0, MAX_TAIL),
        default=LinkConfig().resync_frames,
        metavar="FRAMES",
        help="frames without a gesture sent after the source ends so the slave is "
        f"surely in step, 0..{MAX_TAIL} (default {LinkConfig().resync_frames}: the resync "
        "bound)",
    )
    add_guard_options(p)
    add_status_option(p)
    p.add_argument(
        "--view",
        choices=("none", "browser"),
        default="none",
        help="browser: the live page of the master (state, recognised gesture, task, glove "
        "time) on http://127.0.0.1, URL printed on stderr; default none",
    )
    add_view_port_option(p, DEFAULT_VIEW_PORT)
    p.set_defaults(func=_run, parser=p)


def _open_view(
    args: argparse.Namespace,
    stack: contextlib.ExitStack,
    loop: Any,
    observe: Callable[[float, Any], None] | None,
) -> Callable[[float, Any], None]:
    """Serve the master's live page (closed by ``stack``); the frame observer that feeds
    it, after ``observe``."""
    import time

    from ..edges.live import LiveServer
    from ..edges.live.sides import MasterSide

    side = MasterSide(loop, start=time.monotonic())
    port = DEFAULT_VIEW_PORT if args.view_port is None else args.view_port
    server = LiveServer("master", side, port=port, fallback=args.view_port is None)
    stack.callback(server.close)
    if server.port != port and port != 0:
        print(
            f"handyman: master: port {port} is taken; the live view uses {server.port}",
            file=sys.stderr,
        )
    print(f"handyman: master: live view at {server.url}", file=sys.stderr, flush=True)
    if observe is None:
        return side.observe
    first = observe

    def both(t: float, out: Any) -> None:
        first(t, out)
        side.observe(t, out)

    return both


def check_auth(args: argparse.Namespace) -> None:
    """``--auth -`` is refused (exit 2): a key is a secret, not something to pipe in."""
    if args.auth == "-":
        args.parser.error(
            "--auth -: a key is not read from standard input; give its file or env:NAME"
        )


def add_insecure_key_ok(p: Any) -> None:
    """``--insecure-key-ok``: accept a key file that group or others may read."""
    p.add_argument(
        "--insecure-key-ok",
        action="store_true",
        help="accept an --auth key file that group or others can read or write "
        "(refused by default, as ssh refuses such a private key)",
    )


def _run(args: argparse.Namespace) -> int:
    from ..core.master.pipeline import MasterPipeline
    from ..core.recognizers import make_recognizer
    from ..edges.glove import open_glove
    from ..edges.glove.health import GuardedGlove
    from ..edges.glove.serial import SerialGlove
    from ..edges.library import load_library
    from ..edges.loops.priority import heap_frozen
    from ..edges.loops.runner import (
        JsonLog,
        MasterLoop,
        handle_signals,
        run_master,
    )
    from ..edges.loops.status import MasterWatch, StatusBoard
    from ..edges.net.auth import SealedSender, Sealer, load_key, sequence_now
    from ..edges.net.udp import UdpSender, format_address

    destination, bind = args.slave, args.bind
    if args.view_port is not None and args.view != "browser":
        args.parser.error("--view-port goes with --view browser")
    check_auth(args)
    speed = glove_speed(args.parser, args.glove, args.speed)
    if args.log is not None:
        check_output(args.log, force=args.force, option="--log")
    check_record(args)
    key = load_key(args.auth, insecure_ok=args.insecure_key_ok) if args.auth else None
    lib = load_library(args.library)
    recognizer = make_recognizer(args.engine, lib, debounce=args.debounce, backend=engine_backend())
    stop = threading.Event()

    def notice(text: str) -> None:
        print(f"handyman: master: {text}", file=sys.stderr)

    with open_glove(args.glove, paced=False) as src:
        pipeline = MasterPipeline.for_library(
            lib, recognizer, rate=src.rate, sensors=src.sensors, guard=guard_config(args)
        )
        # A live glove runs under the health monitor and is reopened when it disconnects
        # (the guard closes the reopened source; closing src twice is harmless).
        frames = (
            GuardedGlove(src, lambda: open_glove(args.glove, paced=False), stop=stop, notice=notice)
            if isinstance(src, SerialGlove)
            else src
        )
        log = JsonLog(args.log)
        watch: MasterWatch | None = None
        rec = (
            None
            if args.record is None
            else master_recording(args, lib, rate=src.rate, sensors=src.sensors)
        )
        try:
            with (
                contextlib.ExitStack() as stack,
                frames,
                UdpSender(destination, bind) as udp,
                handle_signals(stop),
                heap_frozen(),  # the recogniser's engines stay out of full GC passes
            ):
                wire = udp if rec is None else rec.tap(udp)
                sender = wire if key is None else SealedSender(wire, Sealer(key, sequence_now()))
                loop = MasterLoop.around(pipeline, sender)
                if rec is not None:
                    loop = rec.wrap(loop)
                every = args.status_every
                watch = MasterWatch(StatusBoard("master"), loop, every) if every > 0 else None
                observe: Callable[[float, Any], None] | None = (
                    None if watch is None else watch.observe
                )
                if args.view == "browser":
                    observe = _open_view(args, stack, loop, observe)
                summary = run_master(
                    frames,
                    loop,
                    log=log,
                    stop=stop,
                    speed=speed,
                    pace_frames=not isinstance(src, SerialGlove),  # the device paces them
                    rate=src.rate,
                    tail=args.tail,
                    notice=notice,
                    observe=observe,
                )
        finally:
            if watch is not None:
                watch.close()
            log.close()
            if rec is not None:
                rec.close()
    s = summary.status
    print(
        f"handyman: master: {summary.frames} frames, {summary.sent} "
        f"{'sealed ' if key is not None else ''}datagrams to "
        f"{format_address(destination)}, {summary.inadmissible} gestures not admissible, "
        f"final state {s.state.value}"
        + (f" {s.manipulation.value}" if s.manipulation else "")
        + (" (interrupted)" if summary.interrupted else "")
        + (f", {summary.glove_faults} glove faults" if summary.glove_faults else "")
        + (", glove does not match the library" if summary.glove_mismatch else "")
        + (f", {summary.stuck_timeouts} stuck states ended" if summary.stuck_timeouts else ""),
        file=sys.stderr,
    )
    if summary.refused:
        print(
            f"handyman: master: warning: {summary.refused} datagrams refused: nothing was "
            f"listening at {format_address(destination)} then",
            file=sys.stderr,
        )
    if summary.send_errors > summary.refused:
        print(
            f"handyman: master: {summary.send_errors} sends failed; last: {loop.last_error}",
            file=sys.stderr,
        )
    return 130 if summary.interrupted else 0
