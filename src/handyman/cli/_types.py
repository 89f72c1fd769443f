"""Argument types and option groups shared by the CLI verbs.

Each type factory returns a function for ``argparse``'s ``type=``; a bad value becomes an
``ArgumentTypeError`` whose message says what was expected, so argparse prints it as a
usage error (exit 2) naming the option.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import Any

from ..core.hand.default import DEFAULT_HAND_NAME

__all__ = [
    "SEED",
    "add_guard_options",
    "add_hand_option",
    "add_recognizer_options",
    "add_speed_option",
    "add_status_option",
    "add_view_port_option",
    "add_virtual_operator_options",
    "glove_speed",
    "guard_config",
    "integer",
    "number",
    "require_loopback",
    "scenario_option",
    "udp_address",
]


def integer(lo: int | None = None, hi: int | None = None) -> Callable[[str], int]:
    """An integer in ``lo..hi`` (either bound may be None: unbounded on that side)."""

    def parse(text: str) -> int:
        try:
            k = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if (lo is not None and k < lo) or (hi is not None and k > hi):
            if hi is None:
                want = f">= {lo}"
            elif lo is None:
                want = f"<= {hi}"
            else:
                want = f"in {lo}..{hi}"
            raise argparse.ArgumentTypeError(f"must be {want}, got {k}")
        return k

    return parse


def number(
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    what: str = "a finite number",
) -> Callable[[str], float]:
    """A finite float ``>= lo`` (``> lo`` with ``lo_open``) and ``<= hi``; ``what`` names it."""

    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
        below = lo is not None and (x <= lo if lo_open else x < lo)
        if not math.isfinite(x) or below or (hi is not None and x > hi):
            bounds = []
            if lo is not None:
                bounds.append(f"{'>' if lo_open else '>='} {lo:g}")
            if hi is not None:
                bounds.append(f"<= {hi:g}")
            raise argparse.ArgumentTypeError(
                f"must be {what}{' ' + ' and '.join(bounds) if bounds else ''}, got {text}"
            )
        return x

    return parse


def add_virtual_operator_options(parser: Any) -> None:
    """``--fit`` and ``--library`` for the verbs that run the virtual operator against a
    (possibly calibrated) recogniser (``demo``, ``eval``): the operator performs the
    shipped gestures with a glove that fits as badly as ``--fit`` says, and the master
    recognises with ``--library``."""
    from ..sim.operator import MAX_FIT

    parser.add_argument(
        "--fit",
        type=number(0.0, MAX_FIT),
        default=1.0,
        metavar="F",
        help=f"glove misfit of the simulated subjects, 0..{MAX_FIT:g} (default 1, as built in)",
    )
    parser.add_argument(
        "--library",
        metavar="USER.toml",
        help="recognise with this gesture library (e.g. from handyman calibrate); the "
        "virtual operator still performs the shipped gestures",
    )


def add_speed_option(parser: Any) -> None:
    """``--speed X``: the pace of a stored glove source (replay://, ninapro://, sim://) for
    a command a person watches; :func:`glove_speed` resolves it against the URL."""
    parser.add_argument(
        "--speed",
        type=number(0.0),
        default=None,
        metavar="X",
        help="play a stored glove source (replay://, ninapro://, sim://) at X times its real "
        "rate: 1 real time (default), 2 twice as fast, 0 as fast as frames are read; a "
        "serial glove runs at the device's rate",
    )


#: Seconds between status displays of ``master`` and ``slave`` unless told otherwise.
DEFAULT_STATUS_EVERY = 2.0


def add_status_option(parser: Any) -> None:
    """``--status-every SECONDS``: a periodic status on standard error (0: none)."""
    parser.add_argument(
        "--status-every",
        type=number(0.0, what="a number of seconds"),
        default=DEFAULT_STATUS_EVERY,
        metavar="SECONDS",
        help="show the status on standard error every SECONDS: a live display on a terminal "
        f"(with rich, the ui extra), else one line each time (default {DEFAULT_STATUS_EVERY:g}; "
        "0: none)",
    )


def glove_speed(parser: argparse.ArgumentParser, url: str, given: float | None) -> float:
    """The pace of the glove at ``url``: ``--speed`` (``given``), else the URL's ``speed=``,
    else 1 (real time). Both given and different is a usage error (exit 2)."""
    from urllib.parse import parse_qs, urlsplit

    in_url = parse_qs(urlsplit(url).query).get("speed", [])
    try:
        url_speed = float(in_url[0]) if len(in_url) == 1 else None
    except ValueError:
        url_speed = None  # open_glove names the bad value
    if given is None:
        return 1.0 if url_speed is None or url_speed < 0 else url_speed
    if url_speed is not None and url_speed != given:
        parser.error(f"--speed {given:g} and the URL's speed={in_url[0]} disagree: give one")
    return given


def add_recognizer_options(parser: Any) -> None:
    """``--engine``, ``--library`` and ``--debounce``: which recogniser, as every verb that
    recognises gestures offers it (``recognize``, ``master``)."""
    parser.add_argument(
        "--engine",
        choices=("fuzzy", "command"),
        default="fuzzy",
        help="fuzzy: the gesture library's FIS (default); command: the original command "
        "algorithm (thesis eq. 1), the baseline",
    )
    parser.add_argument("--library", metavar="FILE", help="gesture library TOML (default: shipped)")
    parser.add_argument(
        "--debounce",
        type=integer(0),
        default=0,
        metavar="K",
        help="report a gesture only after it held K consecutive frames (default 0: off)",
    )


#: A seed: numpy's generators take 0..2^63-1 (a negative one is an argument mistake).
SEED = integer(0, 2**63 - 1)


def scenario_option(parser: argparse.ArgumentParser, option: str, text: str) -> Any:
    """The virtual-operator scenario ``text`` (a built-in name or a ``.toml`` file).

    A name that is no built-in scenario, or a file that is not ``.toml``, is an argument
    mistake (``parser.error``, exit 2); a malformed ``.toml`` file is bad input
    (:class:`~handyman.errors.ScenarioError`, exit 1).
    """
    from ..errors import SourceURLError
    from ..sim.scenarios import builtin_scenarios, resolve_scenario

    suffix = text.rpartition(".")[2] if "." in text.rpartition("/")[2] else ""
    if suffix and suffix != "toml":
        parser.error(f"{option} {text}: scenario files are .toml, not .{suffix}")
    try:
        return resolve_scenario(text)
    except SourceURLError:
        names = ", ".join(builtin_scenarios())
        parser.error(f"{option} {text!r}: no such scenario (built-in: {names}; or a .toml file)")


def udp_address(what: str, *, port_required: bool = True) -> Callable[[str], tuple[str, int]]:
    """``udp://HOST:PORT`` (or ``HOST:PORT``) → ``(ipv4, port)``; a malformed address or an
    unknown host is an argument mistake naming the option ``what`` (exit 2)."""

    def parse(text: str) -> tuple[str, int]:
        from ..edges.net.udp import parse_address
        from ..errors import LinkError

        try:
            return parse_address(text, what=what, port_required=port_required)
        except LinkError as exc:
            raise argparse.ArgumentTypeError(str(exc).removeprefix(f"{what} ")) from None

    return parse


def require_loopback(parser: argparse.ArgumentParser, option: str, address: Any) -> None:
    """Refuse (exit 2) a non-loopback ``address`` for ``option`` without ``--allow-remote``."""
    import ipaddress

    from ..edges.net.udp import format_address

    if not ipaddress.ip_address(address[0]).is_loopback:
        parser.error(
            f"{option} {format_address(address)}: not a loopback address (pass "
            "--allow-remote to listen on a network interface)"
        )


def add_guard_options(parser: Any) -> None:
    """The master guard's options (``docs/state-machines.md``, "Guard"), as every verb that
    runs the master offers them (``master``, ``recognize``, ``demo``, ``eval``)."""
    from ..core.master.guard import (
        MAX_ARM,
        MAX_DWELL,
        MAX_MISMATCH,
        MAX_STUCK_TIMEOUT,
        Clutch,
        GuardConfig,
    )

    d = GuardConfig()
    group = parser.add_argument_group(
        "guard", "what the master needs before it acts on a gesture (0 turns a timer off)"
    )
    group.add_argument(
        "--dwell",
        type=number(0.0, MAX_DWELL, what="a duration in s"),
        default=d.dwell,
        metavar="S",
        help="a formation, grasp, release or a manipulation's posture must be held S "
        f"seconds before the master commits to it (default {d.dwell:g}, max {MAX_DWELL:g})",
    )
    group.add_argument(
        "--arm",
        type=number(0.0, MAX_ARM, what="a duration in s"),
        default=d.arm,
        metavar="S",
        help="after start and every reset nothing is commanded until standby is held S "
        f"seconds (default {d.arm:g}, max {MAX_ARM:g})",
    )
    group.add_argument(
        "--stuck-timeout",
        type=number(0.0, MAX_STUCK_TIMEOUT, what="a duration in s"),
        default=d.stuck_timeout,
        metavar="S",
        help="a grasp or manipulation in which nothing is recognised for S seconds returns "
        f"to standby, disarmed (default {d.stuck_timeout:g}, max {MAX_STUCK_TIMEOUT:g})",
    )
    group.add_argument(
        "--mismatch",
        type=number(0.0, MAX_MISMATCH, what="a duration in s"),
        default=d.mismatch,
        metavar="S",
        help="say once that the glove does not match the library when no standby is "
        f"recognised in the first S seconds (default {d.mismatch:g}, max {MAX_MISMATCH:g})",
    )
    group.add_argument(
        "--clutch",
        choices=[c.value for c in Clutch],
        default=d.clutch.value,
        help="button: the glove's wrist button is a dead-man switch; no manipulation "
        "command changes unless it is held (default none)",
    )


def guard_config(args: argparse.Namespace) -> Any:
    """The :class:`~handyman.core.master.guard.GuardConfig` of the options :func:`add_guard_options`
    added."""
    from ..core.master.guard import Clutch, GuardConfig

    return GuardConfig(
        dwell=args.dwell,
        arm=args.arm,
        stuck_timeout=args.stuck_timeout,
        mismatch=args.mismatch,
        clutch=Clutch(args.clutch),
    )


def add_hand_option(p: argparse.ArgumentParser, when: str = "") -> None:
    """``--hand NAME|PATH``: the simulated hand (``when``: the condition it goes with, as
    ``"with --robot sim: "``)."""
    p.add_argument(
        "--hand",
        metavar="NAME|PATH",
        help=f"{when}the simulated hand: a shipped one's name ({DEFAULT_HAND_NAME}, the default; "
        "handyman hand list) or a folder with a hand.toml (docs/hand-file.md)",
    )


def add_view_port_option(p: argparse.ArgumentParser, default: int) -> None:
    """``--view-port PORT``: the live page's port (``default`` when not given, or a free
    one, printed, when that is taken)."""
    p.add_argument(
        "--view-port",
        type=integer(0, 65535),
        default=None,
        metavar="PORT",
        help=f"with --view browser: the page's port on 127.0.0.1 (default {default}, "
        "or a free one, printed, when it is taken; 0: any free one)",
    )
