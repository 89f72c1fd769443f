"""``--record SESSION.mcap`` for ``master`` and ``slave`` (``docs/sessions.md``)."""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING, Any

from ._output import check_output

if TYPE_CHECKING:
    from ..core.gestures import GestureLibrary
    from ..edges.session import MasterRecording, SlaveRecording

__all__ = ["add_record", "check_record", "master_recording", "slave_recording"]


def add_record(p: Any, side: str) -> None:
    """Add ``--record FILE.mcap``."""
    p.add_argument(
        "--record",
        metavar="SESSION.mcap",
        help=f"record the {side}'s streams into one MCAP session file (`handyman session "
        "info FILE`); an existing file needs --force",
    )


def check_record(args: argparse.Namespace) -> None:
    """Refuse ``-`` and an existing file without ``--force``, before anything starts."""
    if args.record is not None:
        check_output(args.record, force=args.force, option="--record", stdout="MCAP is binary")


def _notice(side: str) -> Any:
    def notice(text: str) -> None:
        print(f"handyman: {side}: recorder: {text}", file=sys.stderr)

    return notice


def master_recording(
    args: argparse.Namespace, library: GestureLibrary, *, rate: float, sensors: int
) -> MasterRecording:
    """The master's recording of this run."""
    from ..edges.session import MasterRecording
    from ._types import guard_config

    info = {
        "engine": args.engine,
        "debounce": args.debounce,
        "glove": args.glove,
        "rate": rate,
        "sensors": sensors,
        "speed": args.speed,
        "auth": bool(args.auth),
        "guard": guard_config(args).as_dict(),
        "argv": sys.argv[1:],
    }
    return MasterRecording(args.record, library=library, info=info, notice=_notice("master"))


def slave_recording(args: argparse.Namespace) -> SlaveRecording:
    """The slave's recording of this run."""
    from ..edges.session import SlaveRecording

    info = {"robot": args.robot, "auth": bool(args.auth), "argv": sys.argv[1:]}
    return SlaveRecording(args.record, info=info, notice=_notice("slave"))
