"""The object's motion, measured: the slave's object-pose log against what was commanded
(pure: records and arrays in, numbers out).

* :func:`pose_series` reads the ``pose`` records of ``handyman slave --pose-log``
  (``docs/protocol.md``, "The object-pose log") into arrays.
* :func:`glove_time` puts instants of the slave's clock on glove time, through the
  master's send log.
* :func:`tracking` and :func:`unintended_motion`: per manipulation type, how far the
  object's pose in the commanded DoF is from the command, and how far it moved in the
  DoFs that were not commanded (the physical counterpart of the command's drift).
* :func:`stroke_latencies` and :func:`latency_summary`: from a stroke's onset in the
  glove stream to the first object motion it causes, stage by stage.

Units: deg for XR/YR/ZR, mm for XT/YT/ZT and PG (trigger travel), ms for latencies.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ...core.link.codec import ValueWord, decode
from ...core.vocabulary import DOFS
from ...errors import HandymanError

__all__ = [
    "MOTION_THRESHOLD",
    "ONSET_COUNTS",
    "STAGES",
    "PoseSeries",
    "StrokeLatency",
    "first_departure",
    "glove_time",
    "latency_summary",
    "pose_series",
    "stroke_latencies",
    "stroke_windows",
    "tracking",
    "unintended_motion",
]

#: The glove stream's stroke onset: the first frame the measured joint is this many raw
#: counts from its value on the frame before the stroke (the glove's still-hand noise is
#: below 0.3 counts frame to frame, and one count at most).
ONSET_COUNTS = 2.0
#: The first object motion: the object's pose in the stroke's DoF this far (deg or mm)
#: from where it was when the command reached the slave (the held object's sag and the
#: weld's give move it by hundredths while still).
MOTION_THRESHOLD = 0.1
#: The latency's stages, in order; their sum is the end-to-end latency.
STAGES: tuple[str, ...] = (
    "recogniser",  # onset → the manipulation recognised (rate filter, fuzzy dwell)
    "guard",  # recognised → the guard's clutch engaged
    "displacement",  # engaged → the sent level changes (dead band, quantum, hysteresis)
    # → the first byte carrying a value past the old one (the link schedule: a state word
    # or refresh pair in the way, the previous value's run of three still going out)
    "schedule",
    # that byte sent → the slave's first record with a command past the old value: the
    # socket, the receive loop, the slave's rule that an active DoF's value acts only
    # after three identical bytes in a row, and the record grid
    "link",
    "controller",  # → first object motion, simulated time (ramp, speed limit, weld)
    "sim_lag",  # how much further the simulation fell behind the wall clock meanwhile
)
_ROTATIONAL = {"XR", "YR", "ZR"}


#: Half the last digit of the pose log's task values (written to 4 decimals), plus float
#: error: a logged value within it of a sent one is that value.
_LOG_TOLERANCE = 0.5e-4 + 1e-9


def _unit(dof: str) -> str:
    return "deg" if dof in _ROTATIONAL else "mm"


@dataclass(frozen=True)
class PoseSeries:
    """The ``pose`` records as arrays (batch first; columns :data:`DOFS`).

    Attributes:
        t: (m,) the simulated instant of each record, s on the slave's clock.
        wall: (m,) when it was written, s on the slave's clock (``>= t``: the
            simulation runs behind the wall clock by the difference).
        start: the monotonic time of the slave's ``t = 0`` (None if not logged).
        state, manipulation: (m,) the slave's state and manipulation type ("" for none).
        held: (m,) the object is held.
        command: (m, 7) the slave's commanded task position.
        target: (m, 7) the controller's target (after ramp, speed and reach limits).
        pose: (m, 7) the held object's measured displacement from its grasp pose; NaN
            when nothing is held.
    """

    t: NDArray[np.float64]
    wall: NDArray[np.float64]
    start: float | None
    state: NDArray[np.str_]
    manipulation: NDArray[np.str_]
    held: NDArray[np.bool_]
    command: NDArray[np.float64]
    target: NDArray[np.float64]
    pose: NDArray[np.float64]

    def __len__(self) -> int:
        return int(self.t.shape[0])


def pose_series(records: Sequence[Mapping[str, Any]], source: str = "pose log") -> PoseSeries:
    """The ``pose`` records (and the ``pose_log`` header's ``start``) of a pose log.

    Raises:
        HandymanError: a record lacks a field or has one of the wrong type (names the
            record's line in ``source``).
    """
    start: float | None = None
    rows: list[tuple[Any, ...]] = []
    for n, r in enumerate(records, start=1):
        kind = r.get("event")
        if kind == "pose_log":
            start = r.get("start")
            continue
        if kind != "pose":
            continue
        try:
            pose = r["pose"]
            rows.append(
                (
                    float(r["t"]),
                    float(r["wall"]),
                    r["state"] or "",
                    r["manipulation"] or "",
                    bool(r["held"]),
                    [float(r["command"][d]) for d in DOFS],
                    [float(r["target"][d]) for d in DOFS],
                    [np.nan] * 7 if pose is None else [float(pose[d]) for d in DOFS],
                )
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise HandymanError(f"{source}: line {n}: not a pose record ({exc!r})") from None
    cols = list(zip(*rows, strict=True)) if rows else [()] * 8
    return PoseSeries(
        t=np.array(cols[0], dtype=np.float64),
        wall=np.array(cols[1], dtype=np.float64),
        start=None if start is None else float(start),
        state=np.array(cols[2], dtype=np.str_),
        manipulation=np.array(cols[3], dtype=np.str_),
        held=np.array(cols[4], dtype=np.bool_),
        command=np.array(cols[5], dtype=np.float64).reshape(-1, 7),
        target=np.array(cols[6], dtype=np.float64).reshape(-1, 7),
        pose=np.array(cols[7], dtype=np.float64).reshape(-1, 7),
    )


def glove_time(
    wall: NDArray[np.float64], send_wall: NDArray[np.float64], frame_t: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Instants ``wall (m,)`` of the master's clock on glove time.

    An instant is put after the last frame sent at or before it, by the wall time since
    that frame's send: ``frame_t[k] + (wall − send_wall[k])`` (before the first send, from
    the first frame). So the slave's time after a send counts at its real length whatever
    the replay speed; at speed 1 this is the plain line through the send log.

    Args:
        wall: (m,) instants on the clock of ``send_wall``.
        send_wall: (n,) when each frame's byte was sent, ascending.
        frame_t: (n,) the frames' glove times.
    """
    k = np.clip(np.searchsorted(send_wall, wall, side="right") - 1, 0, len(send_wall) - 1)
    out: NDArray[np.float64] = frame_t[k] + (wall - send_wall[k])
    return out


def first_departure(x: NDArray[np.float64], baseline: float, threshold: float) -> int | None:
    """The first index where ``x (m,)`` is at least ``threshold`` from ``baseline`` (NaN
    never is), or None."""
    hit = np.flatnonzero(np.abs(x - baseline) >= threshold)
    return int(hit[0]) if hit.size else None


def stroke_windows(stroke: NDArray[np.int64]) -> list[tuple[int, int]]:
    """``[start, stop)`` frame spans of each stroke of a per-frame stroke number
    ``(n,)`` (-1 outside strokes; an out and a back stroke are two)."""
    out: list[tuple[int, int]] = []
    edges = np.flatnonzero(np.diff(stroke) != 0) + 1
    for a, b in zip(np.r_[0, edges], np.r_[edges, len(stroke)], strict=True):
        if stroke[a] >= 0:
            out.append((int(a), int(b)))
    return out


@dataclass(frozen=True)
class StrokeLatency:
    """One stroke's way from the glove to the object.

    Attributes:
        dof: the manipulation type.
        onset_t: the onset's glove time (s).
        stages: seconds per stage of :data:`STAGES`; those after the last one reached
            are missing.
        total: onset → first object motion (s), None if the object did not move.
    """

    dof: str
    onset_t: float
    stages: dict[str, float]
    total: float | None


def _byte_tables() -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Per byte 0..255 (256,): the :data:`DOFS` column of the value word it is (-1: not a
    value word), and the value (deg or mm)."""
    col = np.full(256, -1, dtype=np.int64)
    value = np.zeros(256, dtype=np.float64)
    for b in range(256):
        word = decode(b)
        if isinstance(word, ValueWord):
            col[b], value[b] = DOFS.index(word.dof.value), word.value
    return col, value


_BYTE_DOF, _BYTE_VALUE = _byte_tables()


def _first(mask: NDArray[np.bool_], start: int, stop: int) -> int | None:
    hit = np.flatnonzero(mask[start:stop])
    return start + int(hit[0]) if hit.size else None


def stroke_latencies(
    *,
    frame_t: NDArray[np.float64],
    labels: NDArray[np.str_],
    gestures: Sequence[str | None],
    engaged: Sequence[str | None],
    sent: NDArray[np.float64],
    sent_bytes: NDArray[np.uint8],
    counts: Mapping[str, NDArray[np.float64]],
    stroke: NDArray[np.int64],
    send_wall: NDArray[np.float64],
    series: PoseSeries,
    onset_counts: float = ONSET_COUNTS,
    threshold: float = MOTION_THRESHOLD,
) -> list[StrokeLatency]:
    """Per stroke of a manipulation, the time from its onset in the glove stream to the
    first object motion it causes, by stage (:data:`STAGES`).

    The glove side is on glove time (frames); the slave side is on the slave's clock,
    which the master's ``send_wall`` shares (the same monotonic clock, ``series.start``):
    the time from a frame's send to the slave counts at its real length (see
    :func:`glove_time`). Each stage is searched from the previous one's frame until the
    stroke's next stroke begins (or the recording ends), except the first two: the
    master follows the stroke from the first frame at or after the onset with its clutch
    engaged in the stroke's DoF, and the recogniser's stage ends at the first frame it
    reports the gesture, or at the clutch's if it does not before (a stroke repeating
    the manipulation under way finds the clutch engaged at its onset, whenever the
    recogniser reports it). A stroke whose chain breaks (not followed, nothing sent, the
    object not moving) keeps the stages it reached and has no total. Values count from
    the one sent on the frame before the onset.

    Args:
        frame_t: (n,) frame times (s).
        labels: (n,) the operator's intended gesture per frame.
        gestures: (n,) the recognised gesture per frame (None: none).
        engaged: (n,) the manipulation the guard's clutch engaged on each frame.
        sent: (n, 7) the task position as sent (columns :data:`DOFS`).
        sent_bytes: (n,) the byte sent on each frame.
        counts: per manipulation type, (n,) the raw count of the joint it is measured on.
        stroke: (n,) the operator's stroke number per frame (-1 outside strokes).
        send_wall: (n,) when each frame's byte was sent, monotonic s.
        series: the slave's pose records.
        onset_counts: :data:`ONSET_COUNTS`.
        threshold: :data:`MOTION_THRESHOLD`.
    """
    if series.start is None:
        raise ValueError("the pose log has no start time: it cannot be put on the master's clock")
    rec_wall = series.start + series.wall  # (m,) monotonic
    rec_t = series.start + series.t  # (m,) simulated instants, monotonic
    n = len(frame_t)
    windows = stroke_windows(stroke)
    recognised = {d: np.array([g == d for g in gestures]) for d in DOFS}
    clutched = {d: np.array([e == d for e in engaged]) for d in DOFS}
    byte_dof = _BYTE_DOF[sent_bytes]  # (n,)
    byte_value = _BYTE_VALUE[sent_bytes]  # (n,)
    out: list[StrokeLatency] = []
    for w, (a, b) in enumerate(windows):
        dof = str(labels[a])
        if dof not in DOFS or a == 0:
            continue
        col = DOFS.index(dof)
        until = windows[w + 1][0] if w + 1 < len(windows) else n
        k = first_departure(counts[dof][a:b], float(counts[dof][a - 1]), onset_counts)
        if k is None:
            continue
        i0 = a + k
        stages: dict[str, float] = {}
        total = None
        # The master follows the stroke from the first frame its clutch is engaged on. A
        # stroke that repeats the manipulation under way finds it engaged already (the
        # recogniser may report the gesture only later, or never during the stroke):
        # then recognising and the guard cost it nothing.
        i2 = _first(clutched[dof], i0, until)
        i1 = _first(recognised[dof], i0, until if i2 is None else i2 + 1)
        if i1 is None:
            i1 = i2
        old = sent[i0 - 1, col]  # the value sent before the stroke
        i3 = None if i2 is None else _first(sent[:, col] != old, i2, until)
        if i1 is not None:
            stages["recogniser"] = float(frame_t[i1] - frame_t[i0])
        if i1 is not None and i2 is not None:
            stages["guard"] = float(frame_t[i2] - frame_t[i1])
        i4 = None
        if i3 is not None:
            sign = np.sign(sent[i3, col] - old)
            carries = (byte_dof == col) & ((byte_value - old) * sign > 0)
            i4 = _first(carries, i3, until)
        if i2 is not None and i3 is not None:
            stages["displacement"] = float(frame_t[i3] - frame_t[i2])
        if i3 is not None and i4 is not None:
            stages["schedule"] = float(frame_t[i4] - frame_t[i3])
            sent_at = float(send_wall[i4])
            end = float(send_wall[until]) if until < n else np.inf
            window = (rec_wall >= sent_at) & (rec_wall < end)
            # The slave's command changing, after the send, to a value this stroke sent,
            # past the old one in the stroke's direction; then the object past where it
            # was, in that direction. A slave still working off earlier bytes (a busy
            # machine) shows old values, and the object may still be moving back.
            cmd = series.command[:, col]
            changed = np.r_[False, cmd[1:] != cmd[:-1]]
            # The log writes the command to 4 decimals: compare within half its last digit.
            ours_bytes = byte_dof[i4:until] == col
            values = np.unique(byte_value[i4:until][ours_bytes])  # (v,)
            ours = np.any(np.abs(cmd[:, None] - values[None, :]) <= _LOG_TOLERANCE, axis=1)
            past = (cmd - old) * sign > _LOG_TOLERANCE
            r = _first(window & changed & ours & past, 0, len(series))
            if r is not None:
                stages["link"] = float(rec_wall[r] - sent_at)
                ahead = (series.pose[r:, col] - series.pose[r, col]) * sign  # (m - r,)
                m = _first(window[r:] & (ahead >= threshold), 0, len(ahead))
                if m is not None:
                    stages["controller"] = float(rec_t[r + m] - rec_t[r])
                    stages["sim_lag"] = float(
                        (rec_wall[r + m] - rec_t[r + m]) - (rec_wall[r] - rec_t[r])
                    )
                    total = float(frame_t[i4] - frame_t[i0]) + float(rec_wall[r + m] - sent_at)
        out.append(StrokeLatency(dof, float(frame_t[i0]), stages, total))
    return out


def _ms(x: Sequence[float]) -> dict[str, float | None]:
    if not x:
        return {"p50": None, "p95": None, "max": None}
    a = np.asarray(x) * 1e3
    p50, p95 = np.percentile(a, [50, 95])
    return {"p50": float(p50), "p95": float(p95), "max": float(a.max())}


def latency_summary(strokes: Sequence[StrokeLatency]) -> dict[str, Any]:
    """Per manipulation type (and ``all``): strokes, how many moved the object, the
    end-to-end latency's p50/p95/max (ms) and each stage's p50 (ms) over the strokes that
    moved the object (their stage p50s do not add up to the total's p50 exactly)."""
    out: dict[str, Any] = {}
    groups = {d: [s for s in strokes if s.dof == d] for d in DOFS}
    groups = {d: g for d, g in groups.items() if g}
    groups["all"] = list(strokes)
    for name, group in groups.items():
        moved = [s for s in group if s.total is not None]
        out[name] = {
            "strokes": len(group),
            "moved": len(moved),
            "total_ms": _ms([s.total for s in moved if s.total is not None]),
            "stages_p50_ms": {st: _ms([s.stages[st] for s in moved])["p50"] for st in STAGES},
        }
    return out


def _segments(manipulation: NDArray[np.str_], held: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """``[start, stop)`` runs of records in one manipulation type with the object held."""
    key = np.where(held, manipulation, "")
    edges = np.flatnonzero(key[1:] != key[:-1]) + 1
    return [
        (int(a), int(b))
        for a, b in zip(np.r_[0, edges], np.r_[edges, len(key)], strict=True)
        if key[a]
    ]


def unintended_motion(series: PoseSeries) -> dict[str, Any]:
    """Per manipulation type, how far the held object moved in the DoFs not commanded.

    Per run of records in one manipulation type with the object held (a *segment*), the
    largest distance of each DoF's pose from its value at the segment's first record;
    per type, the largest over its segments. ``rotation_deg`` and ``translation_mm`` are
    the largest over the uncommanded rotations and translations (PG, the trigger, only
    counts for PG); ``commanded`` is the commanded DoF's own range for scale. The same of
    the slave's command (``command_per_dof``, ``command_rotation_deg``,
    ``command_translation_mm``) tells what of it was commanded: the command's drift, or a
    held DoF's value the link brought late.
    """
    out: dict[str, Any] = {}
    for a, b in _segments(series.manipulation, series.held):
        dof = str(series.manipulation[a])
        moved = np.nanmax(np.abs(series.pose[a:b] - series.pose[a]), axis=0)  # (7,)
        ordered = np.max(np.abs(series.command[a:b] - series.command[a]), axis=0)  # (7,)
        entry = out.setdefault(
            dof,
            {
                "segments": 0,
                "records": 0,
                "per_dof": dict.fromkeys(DOFS, 0.0),
                "command_per_dof": dict.fromkeys(DOFS, 0.0),
            },
        )
        entry["segments"] += 1
        entry["records"] += b - a
        for d, v, c in zip(DOFS, moved.tolist(), ordered.tolist(), strict=True):
            entry["per_dof"][d] = max(entry["per_dof"][d], v)
            entry["command_per_dof"][d] = max(entry["command_per_dof"][d], c)
    for dof, entry in out.items():
        others = [d for d in DOFS if d not in (dof, "PG")]
        entry["commanded"] = entry["per_dof"][dof]
        entry["unit"] = _unit(dof)
        for key, per in (("", "per_dof"), ("command_", "command_per_dof")):
            entry[f"{key}rotation_deg"] = max(entry[per][d] for d in others if d in _ROTATIONAL)
            entry[f"{key}translation_mm"] = max(
                entry[per][d] for d in others if d not in _ROTATIONAL
            )
    return out


def tracking(series: PoseSeries) -> dict[str, Any]:
    """Per manipulation type, the commanded DoF's tracking error over the records with the
    object held: the object's pose against the command (``error``: RMS, p95 and max of
    ``|pose − command|``) and against the controller's target (``physics``: what the
    simulated grasp adds to the controller's own ramp and limits)."""
    out: dict[str, Any] = {}
    for dof in DOFS:
        on = series.held & (series.manipulation == dof)
        if not on.any():
            continue
        k = DOFS.index(dof)
        err = np.abs(series.pose[on, k] - series.command[on, k])
        phys = np.abs(series.pose[on, k] - series.target[on, k])
        out[dof] = {
            "unit": _unit(dof),
            "records": int(on.sum()),
            "error": _stats(err),
            "physics": _stats(phys),
        }
    return out


def _stats(x: NDArray[np.float64]) -> dict[str, float | None]:
    x = x[np.isfinite(x)]
    if not x.size:
        return {"rms": None, "p95": None, "max": None}
    return {
        "rms": float(np.sqrt(np.mean(x**2))),
        "p95": float(np.percentile(x, 95)),
        "max": float(x.max()),
    }
