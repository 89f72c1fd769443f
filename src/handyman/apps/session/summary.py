"""``handyman session info``: channels, rates, durations, gaps and per-stage latency."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...edges.session import CHANNELS, Message, Session
from ..evaluation.object_motion import MOTION_THRESHOLD

__all__ = [
    "ChannelSummary",
    "absent_channels",
    "channel_summary",
    "match_received",
    "moved_times",
    "stage_latencies",
    "summarise",
]

#: A gap: an interval longer than this many times the channel's median interval.
GAP_FACTOR = 3.0

#: Why a documented channel can be missing from a file.
_ABSENT = {
    "/slave/joint_targets": "the robot reported no joint targets (--robot none, or no slave)",
    "/slave/object_pose": "the robot reported no object pose (--robot none, nothing grasped, "
    "or no slave)",
    "/slave/motion": "no object was held in the simulation (--robot none, nothing grasped, "
    "or no slave)",
    "/slave/scene": "no simulated scene (--robot none, or no slave)",
    "/recorder/status": "the recorders never fell behind",
}


@dataclass(frozen=True)
class ChannelSummary:
    """One channel's counts and timing.

    Attributes:
        topic: the channel.
        count: messages.
        duration: seconds from the first to the last.
        rate: messages per second over ``duration`` (0 with fewer than two).
        median_interval, max_interval: seconds between consecutive messages.
        gaps: intervals longer than :data:`GAP_FACTOR` median intervals.
    """

    topic: str
    count: int
    duration: float
    rate: float
    median_interval: float
    max_interval: float
    gaps: int

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form (ms for intervals)."""
        return {
            "topic": self.topic,
            "count": self.count,
            "duration_s": round(self.duration, 3),
            "rate_hz": round(self.rate, 2),
            "median_interval_ms": round(self.median_interval * 1e3, 3),
            "max_interval_ms": round(self.max_interval * 1e3, 3),
            "gaps": self.gaps,
        }


def channel_summary(topic: str, messages: list[Message]) -> ChannelSummary:
    """The summary of ``messages`` (file order)."""
    t = np.array([m.log_time for m in messages], dtype=np.int64)  # (n,) ns
    if len(t) < 2:
        return ChannelSummary(topic, len(t), 0.0, 0.0, 0.0, 0.0, 0)
    d = np.diff(np.sort(t)) / 1e9  # (n-1,) s
    median = float(np.median(d))
    duration = float((t.max() - t.min()) / 1e9)
    gaps = int(np.sum(d > GAP_FACTOR * median)) if median > 0 else 0
    rate = (len(t) - 1) / duration if duration > 0 else 0.0
    return ChannelSummary(topic, len(t), duration, rate, median, float(d.max()), gaps)


def absent_channels(session: Session) -> dict[str, str]:
    """Documented channels missing from the file, with the reason."""
    sides = set(session.info.get("sides", []))
    out = {}
    for ch in CHANNELS:
        if ch.topic in session.channels:
            continue
        if ch.side not in sides:
            out[ch.topic] = f"no {ch.side} side in this file"
        else:
            out[ch.topic] = _ABSENT.get(ch.topic, "nothing was recorded on it")
    return out


def match_received(session: Session) -> list[tuple[Message, Message]]:
    """(sent, received) pairs: by sequence number for sealed datagrams; for plain ones,
    the latest datagram with the same bytes sent no later than it was received (one byte
    per frame repeats, so this is the lower bound of the link delay)."""
    sent = session.messages("/link/sent")
    received = session.messages("/link/received")
    if not sent or not received:
        return []
    by_seq = {m.data["sequence"]: m for m in sent if m.data["sequence"] is not None}
    if by_seq:
        return [(by_seq[r.data["sequence"]], r) for r in received if r.data["sequence"] in by_seq]
    pairs = []
    last: dict[str, Message] = {}
    i = 0
    ordered = sorted(sent, key=lambda m: m.log_time)
    for r in sorted(received, key=lambda m: m.log_time):
        while i < len(ordered) and ordered[i].log_time <= r.log_time:
            last[ordered[i].data["data"]] = ordered[i]
            i += 1
        s = last.get(r.data["data"])
        if s is not None:
            pairs.append((s, r))
    return pairs


def _percentiles(x: Sequence[float]) -> dict[str, float] | None:
    if not x:
        return None
    a = np.array(x) / 1e6  # ms
    return {
        "n": len(x),
        "p50_ms": round(float(np.percentile(a, 50)), 3),
        "p95_ms": round(float(np.percentile(a, 95)), 3),
        "p99_ms": round(float(np.percentile(a, 99)), 3),
        "max_ms": round(float(a.max()), 3),
    }


def _command_runs(states: list[Message]) -> list[tuple[int, int, str, float]]:
    """(start ns, end ns, DoF, sign) of each run of the slave's task target changing in
    its manipulation's DoF in one direction; a run ends where the next one begins or the
    manipulation ends."""
    runs: list[tuple[int, int, str, float]] = []
    last: dict[str, float] | None = None
    current: tuple[int, str, float] | None = None  # (start, dof, sign)
    for m in states:
        dof, task = m.data["manipulation"], m.data["task"]
        step = 0.0 if dof is None or last is None else float(np.sign(task[dof] - last[dof]))
        last = task
        if current is not None and (dof != current[1] or (step and step != current[2])):
            runs.append((current[0], m.log_time, current[1], current[2]))
            current = None
        if step and current is None:
            current = (m.log_time, dof, step)
    if current is not None:
        runs.append((current[0], np.iinfo(np.int64).max, current[1], current[2]))
    return runs


def moved_times(session: Session) -> list[tuple[int, int]]:
    """(commanded ns, moved ns) of each command that moved the held object: the first
    change of the slave's target in its manipulation's DoF in one direction, and the first
    ``/slave/motion`` sample after it whose displacement in that DoF is
    :data:`~handyman.apps.evaluation.object_motion.MOTION_THRESHOLD` past where it was
    then, in that direction, before the next such run begins (the definition of
    object latency of :func:`~handyman.apps.evaluation.object_motion.stroke_latencies`)."""
    samples = session.messages("/slave/motion")
    if not samples:
        return []
    t = np.array([m.log_time for m in samples], dtype=np.int64)  # (m,) ns
    states = sorted(session.messages("/slave/state"), key=lambda m: m.log_time)
    out = []
    for start, end, dof, sign in _command_runs(states):
        a = int(np.searchsorted(t, start, side="left"))
        b = int(np.searchsorted(t, end, side="left"))
        if a >= b:
            continue
        # The displacement where the command found it: the last sample before it.
        base = samples[a - 1] if a > 0 else samples[a]
        moved = np.array([m.data["displacement"][dof] for m in samples[a:b]])  # (b - a,)
        hit = np.flatnonzero((moved - base.data["displacement"][dof]) * sign >= MOTION_THRESHOLD)
        if hit.size:
            out.append((start, int(t[a + int(hit[0])])))
    return out


def stage_latencies(session: Session) -> dict[str, dict[str, float] | None]:
    """Per stage: p50/p95/p99/max in ms. Master: glove read → recognised → sent; link:
    sent → received (:func:`match_received`); slave: received → commanded (the target
    given to the robot after the datagram); object: commanded → moved (:func:`moved_times`,
    per run of commands in one direction) and glove read → moved (the frame whose
    datagram the slave had received last when it commanded the run)."""
    timing = [m.data for m in session.messages("/master/timing")]
    glove = {m.data["frame"] for m in session.messages("/glove/raw")}
    rec = [t["recognised"] - t["glove_read"] for t in timing if t["frame"] in glove]
    send = [t["sent"] - t["recognised"] for t in timing if t["frame"] in glove]
    pairs = match_received(session)
    link = [r.log_time - s.log_time for s, r in pairs]
    commanded = []
    states = sorted(
        (m for m in session.messages("/slave/state") if m.data["received"]),
        key=lambda m: m.log_time,
    )
    received = sorted(session.messages("/link/received"), key=lambda m: m.log_time)
    j = 0
    for r in received:
        while j < len(states) and states[j].log_time < r.log_time:
            j += 1
        if j < len(states):
            commanded.append(states[j].log_time - r.log_time)
    read_at = {t["frame"]: t["glove_read"] for t in timing}
    total = [r.log_time - read_at[s.data["frame"]] for s, r in pairs if s.data["frame"] in read_at]
    moved = moved_times(session)
    arrivals = np.array([r.log_time for _, r in pairs], dtype=np.int64)  # (p,) ns, sorted
    order = np.argsort(arrivals)
    arrivals = arrivals[order]
    first_read = []
    for begun, at in moved:
        k = int(np.searchsorted(arrivals, begun, side="right")) - 1
        if k >= 0:
            frame = pairs[int(order[k])][0].data["frame"]
            if frame in read_at:
                first_read.append(at - read_at[frame])
    return {
        "glove_read_to_recognised": _percentiles(rec),
        "recognised_to_sent": _percentiles(send),
        "sent_to_received": _percentiles(link),
        "received_to_commanded": _percentiles(commanded),
        "glove_read_to_received": _percentiles(total),
        "commanded_to_moved": _percentiles([at - c for c, at in moved]),
        "glove_read_to_moved": _percentiles(first_read),
    }


def summarise(session: Session) -> dict[str, Any]:
    """Everything ``session info`` prints, JSON-ready."""
    info = session.info
    master = info.get("master", {})
    return {
        "file": str(session.path),
        "size_bytes": session.path.stat().st_size,
        "sides": info.get("sides", []),
        "duration_s": round((int(info["ended_ns"]) - int(info["started_ns"])) / 1e9, 3),
        "clocks": info.get("clocks", {}),
        "engine": master.get("engine"),
        "glove": master.get("glove"),
        "rate_hz": master.get("rate"),
        "speed": master.get("speed"),
        "library_sha256": master.get("library_sha256"),
        "library_source": master.get("library_source"),
        "channels": [channel_summary(t, m).as_dict() for t, m in session.channels.items()],
        "absent": absent_channels(session),
        "latency": stage_latencies(session),
        "recorders": {
            k.removeprefix("handyman.recorder."): v
            for k, v in session.metadata.items()
            if k.startswith("handyman.recorder.")
        },
    }
