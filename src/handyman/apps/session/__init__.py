"""Using session files (``handyman session``): :mod:`.summary` (info), :mod:`.check`,
:mod:`.replay`, :mod:`.export` (LeRobot v2 and HDF5 datasets)."""

from __future__ import annotations

from .check import Finding, check_session
from .export import Episode, episode, export_sessions
from .replay import ReplayResult, replay_session
from .summary import stage_latencies, summarise

__all__ = [
    "Episode",
    "Finding",
    "ReplayResult",
    "check_session",
    "episode",
    "export_sessions",
    "replay_session",
    "stage_latencies",
    "summarise",
]
