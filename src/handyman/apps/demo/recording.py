"""``handyman demo --record SESSION.mcap``: both sides recorded, merged into one file.

The slave subprocess records its side (``--record``), the master its own in this process;
after the run the two are merged onto the master's time base with the slave's clock offset
estimated (:func:`handyman.edges.session.merge_sessions`) and the side files removed.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ...core.gestures import GestureLibrary
    from ...edges.session import MasterRecording
    from .run import DemoConfig

__all__ = [
    "master_recording",
    "merge_recording",
    "session_summary",
    "side_files",
    "slave_record_args",
]


def side_files(record: Path) -> tuple[Path, Path]:
    """The master's and the slave's files next to ``record`` while the demo runs."""
    return record.with_name(record.name + ".master"), record.with_name(record.name + ".slave")


def slave_record_args(config: DemoConfig) -> list[str]:
    """The slave's ``--record`` arguments (none without ``config.record``)."""
    if config.record is None:
        return []
    return ["--record", str(side_files(config.record)[1])]


def master_recording(
    config: DemoConfig, library: GestureLibrary, *, rate: float, sensors: int
) -> MasterRecording | None:
    """The master's recording (None without ``config.record``)."""
    if config.record is None:
        return None
    from ...edges.session import MasterRecording

    info = {
        "engine": config.engine,
        "debounce": 0,
        "glove": config.url,
        "rate": rate,
        "sensors": sensors,
        "speed": config.speed,
        "auth": config.auth,
        "guard": config.guard.as_dict(),
        "demo": config.as_dict(),
    }
    return MasterRecording(side_files(config.record)[0], library=library, info=info)


def merge_recording(config: DemoConfig) -> dict[str, Any] | None:
    """Merge the two side files into ``config.record``; its metadata (None without it)."""
    if config.record is None:
        return None
    from ...edges.session import merge_sessions

    master, slave = side_files(config.record)
    info = merge_sessions(master, slave, config.record)
    master.unlink()
    slave.unlink()
    return info


def session_summary(config: DemoConfig) -> dict[str, Any] | None:
    """``handyman session info``'s summary of the merged file (None without one): the
    report shows its per-stage latency."""
    if config.record is None:
        return None
    from ...edges.session import read_session
    from ..session.summary import summarise

    return summarise(read_session(config.record))
