"""The master's commanded stream replayed on the simulated hand, in-process and on glove
time: the object's motion without a link or a second process (``handyman eval``'s
``object_motion``).

Every frame's byte goes through the slave's state machine at the frame's time and its
target to a :class:`~handyman.edges.mujoco.sim.SimRobot`, which simulates up to that time
before the next frame: no socket, no scheduling, no simulation behind the clock. The
object-pose records (:func:`~handyman.edges.mujoco.pose_log.pose_line`) are kept in
memory and read by :mod:`handyman.apps.evaluation.object_motion`.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.hand.default import DEFAULT_HAND_NAME
from ...core.slave import SlaveConfig, SlaveMachine
from ...core.vocabulary import DOFS
from ...edges.mujoco.pose_log import LATENCY_RATE
from ..evaluation.object_motion import (
    PoseSeries,
    StrokeLatency,
    latency_summary,
    pose_series,
    stroke_latencies,
    tracking,
    unintended_motion,
)

if TYPE_CHECKING:
    from ...core.gestures import GestureLibrary
    from ...core.hand.spec import HandSpec
    from ...core.master.guard import GuardConfig
    from ...core.master.session import LinkConfig
    from ...sim.operator import Truth
    from .trace import Trace

__all__ = ["eval_hand_motion", "hand_motion", "merge_unintended", "replay_on_hand"]

_SOURCE = ("127.0.0.1", 50091)  # the one master the replayed slave pairs with


def replay_on_hand(
    trace: Trace, *, rate: float = LATENCY_RATE, hand: HandSpec | None = None
) -> PoseSeries:
    """Replay ``trace``'s bytes on the simulated ``hand`` (default: the default hand); its
    pose records on glove time (``t`` and ``wall`` are both the glove time, ``start`` 0).

    Raises:
        HandymanError: MuJoCo is not installed.
    """
    from ...edges.mujoco.pose_log import pose_line
    from ...edges.mujoco.sim import SimRobot

    machine = SlaveMachine(SlaveConfig(), start=0.0)
    lines: list[str] = []
    # No step budget: every update simulates all the way to the frame's time. The hand
    # runs to each datagram's arrival on the target before it, so a new target acts from
    # its arrival on (update alone would apply it from the previous frame's instant).
    with SimRobot(hand=hand, step_budget=None) as robot:
        robot.add_observer(lambda r: lines.append(pose_line(r, r.caller_time)), 1.0 / rate)
        for t, byte in zip(trace.t.tolist(), trace.bytes.tolist(), strict=True):
            robot.run_until(t)
            robot.update(machine.receive(bytes((byte,)), _SOURCE, t), t)
    header = {"event": "pose_log", "start": 0.0, "rate": rate}
    return pose_series([header, *(json.loads(line) for line in lines)], "replay")


def hand_motion(
    trace: Trace, truth: Truth, *, hand: HandSpec | None = None
) -> tuple[dict[str, Any], list[StrokeLatency]]:
    """The object's motion of one replayed session on ``hand``: ``tracking``,
    ``unintended`` and the stroke-to-object ``latency`` without a link (its ``link`` stage
    is the slave's own rule for values, on the records' grid), and the strokes one by
    one."""
    series = replay_on_hand(trace, hand=hand)
    strokes = stroke_latencies(
        frame_t=trace.t,
        labels=trace.labels,
        gestures=trace.gestures,
        engaged=trace.engaged,
        sent=trace.sent,
        sent_bytes=trace.bytes,
        counts={d: trace.joint_counts(d) for d in DOFS},
        stroke=truth.stroke,
        send_wall=trace.t,
        series=series,
    )
    out = {
        "records": len(series),
        "tracking": tracking(series),
        "unintended": unintended_motion(series),
        "latency": latency_summary(strokes),
    }
    return out, strokes


def eval_hand_motion(
    subjects: Sequence[int],
    *,
    seed: int,
    library: GestureLibrary,
    operator: GestureLibrary | None = None,
    guard: GuardConfig | None = None,
    fit: float = 1.0,
    mode: int = 3,
    engine: str = "fuzzy",
    hand: HandSpec | None = None,
    speed: float = 1.0,
    link: LinkConfig | None = None,
) -> dict[str, Any]:
    """``handyman eval``'s ``object_motion``: the mixed session of each subject (``mode``,
    ``seed``) through the master with ``engine`` and replayed on the simulated ``hand``
    (default: the default hand); per
    session :func:`hand_motion`, and over them the unintended motion
    (:func:`merge_unintended`) and the latency of every stroke.

    ``speed`` scales every subject's own mean stroke speed (1: as built in); ``link`` is
    the master's link schedule (default :class:`~handyman.core.master.session.LinkConfig`;
    ``LinkConfig(value_repeats=1)`` is the schedule before each new value was held for
    three frames).
    """
    from ...core.recognizers import make_recognizer
    from ...sim.operator import get_subject, simulate_with_truth
    from ...sim.scenarios import resolve_scenario
    from .trace import trace_master

    scenario = resolve_scenario("session")
    recognizer = make_recognizer(engine, library)
    sessions: list[dict[str, Any]] = []
    strokes: list[StrokeLatency] = []
    for subject in subjects:
        own = get_subject(subject, fit=fit).stroke_speed
        rec, truth = simulate_with_truth(
            scenario, subject=subject, seed=seed, mode=mode, fit=fit, library=operator,
            stroke_speed=None if speed == 1.0 else speed * own,
        )  # fmt: skip
        trace = trace_master(rec, recognizer, library, guard=guard, link=link)
        motion, got = hand_motion(trace, truth, hand=hand)
        sessions.append(
            {"subject": subject, "mode": str(mode), "seed": seed, "speed": speed, **motion}
        )
        strokes += got
    return {
        "engine": engine,
        "hand": DEFAULT_HAND_NAME if hand is None else hand.name,
        "subjects": list(subjects),
        "unintended": merge_unintended(sessions),
        "latency": latency_summary(strokes),
        "sessions": sessions,
    }


def merge_unintended(sessions: list[dict[str, Any]]) -> dict[str, Any]:
    """Per manipulation type over sessions (:func:`hand_motion`'s ``unintended``): the
    largest unintended rotation (deg) and translation (mm), and the median of each."""
    out: dict[str, Any] = {}
    for dof in DOFS:
        got = [s["unintended"][dof] for s in sessions if dof in s["unintended"]]
        if not got:
            continue
        rot = [g["rotation_deg"] for g in got]
        trans = [g["translation_mm"] for g in got]
        out[dof] = {
            "sessions": len(got),
            "rotation_deg_max": max(rot),
            "rotation_deg_median": float(np.median(rot)),
            "translation_mm_max": max(trans),
            "translation_mm_median": float(np.median(trans)),
            "commanded_median": float(np.median([g["commanded"] for g in got])),
            "unit": got[0]["unit"],
        }
    return out
