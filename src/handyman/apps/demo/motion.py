"""The object's motion in a demo run (pure): the slave's object-pose log on glove time, its
tracking of the command, the unintended motion per manipulation and the latency from a
stroke to the object (:mod:`handyman.apps.evaluation.object_motion` does the sums).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.hand.default import DEFAULT_HAND_NAME
from ...core.vocabulary import DOFS
from ..evaluation.object_motion import (
    MOTION_THRESHOLD,
    ONSET_COUNTS,
    STAGES,
    PoseSeries,
    glove_time,
    latency_summary,
    pose_series,
    stroke_latencies,
    tracking,
    unintended_motion,
)

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from .run import DemoRun

__all__ = ["LATENCY_GOAL_MS", "object_motion", "pose_on_glove_time"]

#: The end-to-end latency the project aims at (p95, ms; ``docs/demo.md``).
LATENCY_GOAL_MS = 100.0


def pose_on_glove_time(run: DemoRun) -> tuple[PoseSeries, NDArray[np.float64]] | None:
    """The pose records and when each was written, on glove time ``(m,)`` (when the state
    it shows existed on the slave: a simulation behind the clock computes a simulated
    instant later than it was due); None without a pose log (no hand) or its start."""
    series = pose_series(run.pose_events, "pose.jsonl")
    if not len(series) or series.start is None:
        return None
    n = len(run.trace)
    return series, glove_time(series.start + series.wall, run.send_wall[:n], run.trace.t)


def object_motion(run: DemoRun) -> dict[str, Any] | None:
    """The report's ``object_motion`` numbers (None without a pose log).

    ``tracking`` and ``unintended`` come from the pose records alone; ``latency`` needs
    the operator's strokes (:attr:`DemoRun.truth`) and is None without them.
    """
    found = pose_on_glove_time(run)
    if found is None:
        return None
    series, _ = found
    header = next((e for e in run.pose_events if e.get("event") == "pose_log"), {})
    behind = series.wall - series.t  # (m,) how far the simulation ran behind the clock
    out: dict[str, Any] = {
        "hand": run.config.hand or DEFAULT_HAND_NAME,
        "fingers": header.get("fingers", []),
        "records": len(series),
        "rate": header.get("rate"),
        "sim_behind_s": {"p50": float(np.median(behind)), "max": float(behind.max())},
        "tracking": tracking(series),
        "unintended": unintended_motion(series),
        "latency": None,
    }
    if run.truth is None:
        return out
    tr = run.trace
    n = len(tr)
    strokes = stroke_latencies(
        frame_t=tr.t,
        labels=tr.labels,
        gestures=tr.gestures,
        engaged=tr.engaged,
        sent=tr.sent,
        sent_bytes=tr.bytes[:n],
        counts={d: tr.joint_counts(d) for d in DOFS},
        stroke=run.truth.stroke[:n],
        send_wall=run.send_wall[:n],
        series=series,
    )
    out["latency"] = {
        "goal_p95_ms": LATENCY_GOAL_MS,
        "onset_counts": ONSET_COUNTS,
        "motion_threshold": MOTION_THRESHOLD,
        "speed": run.config.speed,
        "stages": list(STAGES),
        "by_type": latency_summary(strokes),
        "strokes": [
            {
                "dof": s.dof,
                "onset_t": s.onset_t,
                "total_ms": None if s.total is None else s.total * 1e3,
                "stages_ms": {k: v * 1e3 for k, v in s.stages.items()},
            }
            for s in strokes
        ],
    }
    return out
