"""``handyman demo``: the whole system end to end on one machine, and a report of what it did.

1. The **slave** starts as its own process, the real ``handyman slave`` command, listening
   on ``udp://127.0.0.1:0`` (a free port, read from its first line on standard error) and
   driving the MuJoCo hand (``--robot sim``), writing its JSON-lines log and key-moment
   snapshots.
2. The **master** runs here, through the real master path
   (:func:`handyman.edges.loops.runner.run_master`: glove source, feature extractor, recogniser,
   TaskMan master, displacement processor, one-byte link schedule, UDP socket, JSON-lines
   log), fed by the virtual operator (``sim://session`` by default) at ``speed`` times
   real time.
3. When the master's source has ended (and its tail of no-gesture frames is sent), the
   slave's log is read until it shows the master's final state (bounded), then the slave
   is stopped with SIGTERM and writes its final line.
4. Both logs are read back; the same recording is also run offline through the other
   recogniser, so the report can put fuzzy and the command algorithm side by side on the
   same frames; :mod:`handyman.apps.report` writes the folder.

Timing: the slave's clock (and the simulated hand, which follows it) is wall-clock time,
so with ``speed = 2`` the operator's 49 s session plays in about 25 s and the hand moves
twice as fast as the operator's glove did. Per-frame latencies are measured here around
the master's per-frame path, on the wall clock.

The slave's events carry seconds since the slave started; they are put on the master's
frames by wall clock (both processes read the same monotonic clock; the slave's start is
taken when its "listening" line arrives, a few milliseconds after it).

The package: :mod:`.run` does all of the above; :mod:`.analysis` is pure and turns a
:class:`DemoRun` into the report's numbers (:func:`demo_results`).
"""

from __future__ import annotations

from .analysis import (
    MISSED_GAP_S,
    MISSED_SHOWN,
    STATE_ORDER,
    demo_results,
    expected_slave,
    missed_frames,
    slave_per_frame,
    slave_state_name,
    snapshot_label,
)
from .run import DEFAULT_SPEED, DemoConfig, DemoRun, default_robot, read_log, run_demo

__all__ = [
    "DEFAULT_SPEED",
    "MISSED_GAP_S",
    "MISSED_SHOWN",
    "STATE_ORDER",
    "DemoConfig",
    "DemoRun",
    "default_robot",
    "demo_results",
    "expected_slave",
    "missed_frames",
    "read_log",
    "run_demo",
    "slave_per_frame",
    "slave_state_name",
    "snapshot_label",
]
