"""What a demo run shows, from its logs and traces alone (pure): master and slave states on
one axis, the slave's lag behind the master, the missed frames the coach explains, the
snapshots' captions, and every number of the report (:func:`demo_results`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.master.guard import GuardEvent
from ...core.vocabulary import DOFS, MASTER_STATES
from ...edges.net.auth import DATAGRAM_SIZE
from ..experiments import Trace
from .motion import object_motion

if TYPE_CHECKING:
    from ...core.gestures import GestureLibrary
    from .run import DemoRun


# -- what the run shows ------------------------------------------------------------------

#: Master and slave states on one axis: the slave's (state, mode) named like the master's.
STATE_ORDER: tuple[str, ...] = (
    *MASTER_STATES[:3],  # standby and the formations
    "release",  # the slave's own state, between the formations and the grasps
    *MASTER_STATES[3:],
)


def slave_state_name(state: str, mode: str | None) -> str:
    """The slave's (state, mode) as a name on :data:`STATE_ORDER` (``grasp`` in mode 3 →
    ``grasp3``; the slave's release and standby have no mode)."""
    if state in ("standby", "release") or mode is None:
        return state
    return f"{state}_pistol" if mode == "pistol" else f"{state}{mode}"


def expected_slave(master_state: str) -> set[str]:
    """Slave state names in step with a master state (``docs/state-machines.md``, "How
    they meet"): a formation is standby, or release right after holding something."""
    if master_state.startswith("formation"):
        return {"standby", "release"}
    return {master_state}


def slave_per_frame(run: DemoRun) -> list[str]:
    """The slave's state name on each of the master's frames, from its ``state`` events put
    on the master's send times by wall clock."""
    n = len(run.trace)
    events = [e for e in run.slave_events if e["event"] == "state"]
    wall = np.array([run.slave_start + e["t"] for e in events])  # (events,)
    idx = np.searchsorted(wall, run.send_wall[:n], side="right") - 1  # (n,) last event before
    return [
        slave_state_name(events[i]["state"], events[i]["mode"]) if i >= 0 else "standby"
        for i in idx.tolist()
    ]


def _lags(run: DemoRun) -> dict[str, Any]:
    """Wall-clock time from each master change into a grasp, manipulation or standby state
    (its first state word leaving the socket) until the slave's ``state`` event shows it
    in step; changes the master left before the slave followed are counted apart."""
    tr = run.trace
    events = [e for e in run.slave_events if e["event"] == "state"]
    wall = np.array([run.slave_start + e["t"] for e in events])  # (events,)
    lags: list[float] = []
    missed = 0
    for i in range(1, len(tr)):
        now = (tr.states[i], tr.manipulation[i])
        if now == (tr.states[i - 1], tr.manipulation[i - 1]) or tr.states[i].startswith(
            "formation"
        ):
            continue
        until = next(
            (j for j in range(i + 1, len(tr)) if (tr.states[j], tr.manipulation[j]) != now),
            len(tr),
        )
        end = run.send_wall[until] if until < len(tr) else np.inf
        hit = [
            k
            for k in np.flatnonzero((wall >= run.send_wall[i]) & (wall <= end)).tolist()
            if slave_state_name(events[k]["state"], events[k]["mode"]) == tr.states[i]
            and events[k]["manipulation"] == tr.manipulation[i]
        ]
        if hit:
            lags.append(float(wall[hit[0]] - run.send_wall[i]))
        else:
            missed += 1
    ms = np.array(lags) * 1e3
    return {
        "changes": len(lags),
        "not_followed": missed,
        "p50_ms": float(np.percentile(ms, 50)) if len(ms) else None,
        "max_ms": float(ms.max()) if len(ms) else None,
    }


def demo_results(run: DemoRun) -> dict[str, Any]:
    """Every number of the demo report, JSON-ready (without provenance)."""
    from ...edges.library import load_library
    from .. import evaluation as ev
    from ..evaluation.expected import session_counted
    from ..experiments import manipulation_metrics

    library = run.library if run.library is not None else load_library()
    tr, rec = run.trace, run.recording
    seconds = len(rec) / rec.rate
    master_final = run.master_events[-1]
    slave_final = run.slave_events[-1]
    sent = int(master_final["stats"]["sent"])
    received = int(slave_final["stats"]["received"])
    stats = [e for e in run.slave_events if e["event"] == "stats"]
    expected = expected_slave(master_final["state"])
    live_engine = run.config.engine
    offline_live = run.offline[live_engine]
    matches = bool(
        offline_live.gestures == tr.gestures
        and offline_live.states == tr.states
        and np.array_equal(offline_live.bytes, tr.bytes)
    )
    manipulations: dict[str, dict[str, Any]] = {}
    present = [m for m in DOFS if np.any(tr.labels == m)]
    not_entered = []
    for m in present:
        on = np.flatnonzero(tr.labels == m)
        if not any(tr.manipulation[i] == m for i in on):
            states = sorted({tr.states[i] for i in on})
            not_entered.append({"manipulation": m, "frames": len(on), "master_states": states})
        manipulations[m] = {}
        for engine, trace in run.offline.items():
            x = manipulation_metrics(trace, m, library)
            manipulations[m][engine] = {
                "frames": x.active_frames,
                "unintended_travel": x.drift_performing.total_sum,
                "unintended_recognition": x.unintended_recognition,
                "jitter": x.jitter.per_second,
                "dropouts": x.flicker.per_second,
                "recognised": x.flicker.recognised,
                "rom_mean": x.range.mean,
                "rom_peak": x.range.peak,
                "strokes": x.range.strokes,
            }
    recognition = {
        e: ev.confusion(
            t.labels.tolist(), t.gestures, library.names, counted=session_counted(t, library)
        ).as_dict()
        for e, t in run.offline.items()
    }
    latency = ev.latency(tr.latency if tr.latency is not None else []).as_dict()
    changes = [
        {
            "t": float(tr.t[i]),
            "master": tr.states[i] + (f" {tr.manipulation[i]}" if tr.manipulation[i] else ""),
        }
        for i in range(len(tr))
        if i == 0
        or (tr.states[i], tr.manipulation[i]) != (tr.states[i - 1], tr.manipulation[i - 1])
    ]
    return {
        "config": run.config.as_dict(),
        "timings": dict(run.timings),
        "glove": {"frames": len(rec), "seconds": seconds, "rate": rec.rate},
        "master": master_final,
        "guard": {
            **run.config.guard.as_dict(),
            "glove_mismatch": bool(master_final["stats"].get("glove_mismatch", False)),
            "stuck_timeouts": int(master_final["stats"].get("stuck_timeouts", 0)),
            "deferred": int(master_final["stats"].get("deferred", 0)),
            "events": [e for e in run.master_events if e["event"] in {g.value for g in GuardEvent}],
        },
        "slave": slave_final,
        "consistency": {
            "master_final": master_final["state"],
            "slave_final": slave_state_name(slave_final["state"], slave_final["mode"]),
            "state_in_step": slave_state_name(slave_final["state"], slave_final["mode"])
            in expected,
            "manipulation_matches": slave_final["manipulation"] == master_final["manipulation"],
            "task_matches": slave_final["task"] == master_final["task"],
            "offline_matches_live": matches,
        },
        "link": {
            "sent": sent,
            "received": received,
            "lost": sent - received,
            "invalid": int(slave_final["stats"]["invalid"]),
            "unknown_peer": int(slave_final["stats"]["unknown_peer"]),
            "gaps": int(stats[-1]["gaps"]) if stats else 0,
            "link_losses": int(stats[-1]["link_losses"]) if stats else 0,
            "ignored": int(stats[-1]["ignored"]) if stats else 0,
            "bandwidth": ev.bandwidth(
                len(rec), seconds, payload_bytes=DATAGRAM_SIZE if run.config.auth else 1
            ).as_dict(),
            "auth": slave_final["stats"].get("auth"),
            "lag": _lags(run),
        },
        "latency": latency,
        "latency_ms": {
            k.removesuffix("_us"): v / 1e3
            for k, v in latency.items()
            if k.endswith("_us") and isinstance(v, float)
        },
        "scenario": [
            {"label": s["label"], "from": s["from"], "to": s["to"]}
            for s in scenario_segments(tr.t, tr.labels)
        ],
        "review": manipulation_review(tr),
        "manipulations": manipulations,
        "not_entered": not_entered,
        "recognition": recognition,
        "changes": changes,
        "snapshots": _snapshots(run),
        "missed": missed_frames(run.offline["fuzzy"], library),
        "object_motion": object_motion(run),
        "session": None
        if run.session is None
        else {k: run.session[k] for k in ("file", "size_bytes", "duration_s", "latency")},
    }


#: Missed spans the demo report explains (the longest; results.json counts them all).
MISSED_SHOWN = 12
#: Missed frames of one expected gesture closer than this (s) belong to one span.
MISSED_GAP_S = 0.2


def missed_frames(
    trace: Trace, library: GestureLibrary, *, shown: int = MISSED_SHOWN
) -> dict[str, Any]:
    """Frames where a gesture was expected but not recognised, explained by the coach.

    A frame is expected to be its label's gesture when it counts for recognition
    (:func:`handyman.apps.experiments.session_counted`). Missed frames with one label and
    less than :data:`MISSED_GAP_S` apart form a span; the ``shown`` spans with the most
    missed frames (in time order) each get the coach's advice
    (:meth:`handyman.apps.coach.Coach.advise`) for their middle missed frame, in the master
    state the recogniser saw (the state before the frame).

    Returns:
        ``counted`` and ``missed`` frames, ``spans`` (how many), ``by_gesture`` (missed
        frames per expected gesture) and ``shown``: one entry per explained span.
    """
    from ..coach import Coach
    from ..evaluation.expected import session_counted

    counted = session_counted(trace, library)  # (n,)
    got = np.array([g or "" for g in trace.gestures])
    missed = counted & (got != trace.labels)  # (n,)
    gap = max(1, round(MISSED_GAP_S * trace.rate))
    spans: list[list[int]] = []  # the missed frames of each span
    for i in np.flatnonzero(missed).tolist():
        last = spans[-1][-1] if spans else -gap - 1
        if i - last <= gap and trace.labels[i] == trace.labels[last]:
            spans[-1].append(i)
        else:
            spans.append([i])
    longest = sorted(sorted(spans, key=lambda s: -len(s))[:shown])
    before = ("standby", *trace.states[:-1])  # the state each frame was recognised in
    coach = Coach(library)
    entries = []
    for frames in longest:
        a, b = frames[0], frames[-1] + 1
        k = frames[(len(frames) - 1) // 2]
        expected = str(trace.labels[k])
        advice = coach.advise(expected, trace.features[k], before[k])
        seen = [trace.gestures[i] or "none" for i in frames]
        recognised = max(dict.fromkeys(seen), key=seen.count)
        entries.append(
            {
                "expected": expected,
                "start_t": float(trace.t[a]),
                "end_t": float(trace.t[b - 1]),
                "frames": len(frames),
                "recognised": recognised,
                "frame_t": float(trace.t[k]),
                "state": before[k],
                "strength": advice.strength,
                "posture": advice.posture,
                "worst": advice.worst or "none",
                "firing": ", ".join(f"{n} {v:.2f}" for n, v in advice.firing.items()) or "none",
                "hint": "; ".join(advice.hints()) or "every input is inside its range",
                "advice": advice.as_dict(),
            }
        )
    labels = trace.labels[missed]
    return {
        "engine": "fuzzy",
        "counted": int(counted.sum()),
        "missed": int(missed.sum()),
        "spans": len(spans),
        "by_gesture": {g: int(np.sum(labels == g)) for g in library.names if np.any(labels == g)},
        "shown": entries,
    }


def snapshot_label(name: str, *, final: bool = False) -> tuple[float | None, str]:
    """The slave time and a caption from a snapshot file name
    (``03-012.345s-manipulation-3-xt.png`` → ``(12.345, "end of manipulation 3 XT")``;
    the slave writes its last one when it stops, ``final`` then)."""
    parts = name.removesuffix(".png").split("-")
    t: float | None = None
    if len(parts) >= 3 and parts[1].endswith("s"):
        try:
            t = float(parts[1][:-1])
        except ValueError:
            t = None
    if t is None:
        return None, name
    words = [w.upper() if w in ("xr", "xt", "yr", "yt", "zr", "zt", "pg") else w for w in parts[2:]]
    return t, f"{'final' if final else 'end of'} {' '.join(words)}"


def _snapshots(run: DemoRun) -> list[dict[str, Any]]:
    """Each snapshot with its caption and the glove time of the frame sent last before it.

    The slave writes a snapshot just before its status changes, so snapshot k belongs to
    the slave's state event k + 1 (whose time is on the wall clock), and the last one to
    its stop; the simulation's own clock, in the file name, may have skipped ahead less
    than the wall clock when the slave fell behind, so it is used only when the counts do
    not match.
    """
    events = [e for e in run.slave_events if e["event"] == "state"]
    paired = len(events) == len(run.snapshots)
    out = []
    for i, p in enumerate(run.snapshots):
        last = i == len(run.snapshots) - 1
        t, label = snapshot_label(p.name, final=last)
        if paired:
            wall = run.send_wall[-1] if last else run.slave_start + events[i + 1]["t"]
        else:
            wall = None if t is None else run.slave_start + t
        glove_t = None
        if wall is not None:
            k = int(np.searchsorted(run.send_wall, wall, side="right")) - 1
            glove_t = float(run.trace.t[min(max(k, 0), len(run.trace) - 1)])
        out.append(
            {"file": f"snapshots/{p.name}", "slave_t": t, "glove_t": glove_t, "label": label}
        )
    return out


# -- what the operator meant, what was recognised, what was commanded ---------------------

#: The virtual operator's label between two postures.
BETWEEN = "transition"


def scenario_segments(t: np.ndarray, labels: np.ndarray) -> list[dict[str, Any]]:
    """The scenario as the operator performed it: runs of one label ``(n,)`` at glove
    times ``t`` ``(n,)``, each ``{"label", "from", "to", "first", "last"}`` (times in s,
    frame indices inclusive)."""
    out: list[dict[str, Any]] = []
    for i, label in enumerate(labels.tolist()):
        if out and out[-1]["label"] == label:
            out[-1]["last"] = i
            out[-1]["to"] = float(t[i])
        else:
            out.append(
                {"label": label, "from": float(t[i]), "to": float(t[i]), "first": i, "last": i}
            )
    return out


def _intended(labels: np.ndarray, dofs: set[str]) -> list[frozenset[str]]:
    """Per frame, the manipulation types the operator means: the frame's label when it is
    one; between two postures, the manipulation before and the one after (the switch
    may come on either side of the transition); nothing elsewhere."""
    n = len(labels)
    before: list[str | None] = [None] * n
    after: list[str | None] = [None] * n
    last: str | None = None
    for i in range(n):
        lab = str(labels[i])
        if lab != BETWEEN:
            last = lab
        before[i] = last
    last = None
    for i in range(n - 1, -1, -1):
        lab = str(labels[i])
        if lab != BETWEEN:
            last = lab
        after[i] = last
    out = []
    for i in range(n):
        lab = str(labels[i])
        names = {lab} if lab != BETWEEN else {before[i], after[i]}
        out.append(frozenset(x for x in names if x in dofs))
    return out


def manipulation_review(trace: Trace) -> dict[str, Any]:
    """Intended (the scenario's labels) against recognised against commanded, for the
    manipulations of ``trace``.

    * ``switches``: every change of the master's manipulation type (entering a
      manipulation included), ``{"t", "to", "intended", "spurious"}``: spurious when the
      new type is not one the operator means then (:func:`_intended`).
    * ``spurious_recognitions``: runs of frames on which a manipulation gesture the
      operator does not mean was recognised, ``{"t", "gesture", "frames", "intended",
      "master_followed"}`` (whether the master switched to it during the run; the guard's
      dwell usually holds brief ones back).
    * ``per_manipulation``: per scenario manipulation (a run of its label):
      ``{"intended", "from", "to", "frames", "recognised_share", "others", "entered_t",
      "entry_offset", "types", "peak", "unit", "others_moved"}``: the share of its frames
      recognised as it, the other gestures recognised on them (frame counts), when the
      master entered it (searched from the end of the posture before) and the offset
      from the label's start (s; negative: before), every type the master commanded
      from then until the label's end, the intended DoF's largest |task position| and
      the net change of the other DoFs over it (deg / mm, DoF → value, only those that moved); the
      ``*_text`` fields put ``others``, ``types`` and ``others_moved`` in words.
    """
    from ...core.vocabulary import Dof

    dofs = {d.value for d in Dof}
    names = [d.value for d in Dof]
    units = {d.value: d.unit for d in Dof}
    t, labels = trace.t, trace.labels
    intended = _intended(labels, dofs)
    switches = []
    for i in range(len(trace)):
        m = trace.manipulation[i]
        if m is not None and (i == 0 or trace.manipulation[i - 1] != m):
            switches.append(
                {
                    "t": float(t[i]),
                    "to": m,
                    "intended": sorted(intended[i]),
                    "spurious": m not in intended[i],
                }
            )
    recognitions: list[dict[str, Any]] = []
    run_start: int | None = None
    for i in range(len(trace) + 1):
        g = trace.gestures[i] if i < len(trace) else None
        wrong = g in dofs and g not in intended[i] if i < len(trace) else False
        if run_start is not None and (not wrong or g != trace.gestures[run_start]):
            a, b = run_start, i
            gesture = str(trace.gestures[a])
            recognitions.append(
                {
                    "t": float(t[a]),
                    "gesture": gesture,
                    "frames": b - a,
                    "intended": sorted(intended[a]),
                    "master_followed": any(trace.manipulation[j] == gesture for j in range(a, b)),
                }
            )
            run_start = None
        if wrong and run_start is None:
            run_start = i
    segments = scenario_segments(t, labels)
    per = []
    for seg in segments:
        m = seg["label"]
        if m not in dofs:
            continue
        a, b = seg["first"], seg["last"] + 1
        search = a
        while search > 0 and str(labels[search - 1]) == BETWEEN:
            search -= 1
        entered = next((j for j in range(search, b) if trace.manipulation[j] == m), None)
        since = b if entered is None else max(entered, a)
        types = sorted({x for x in trace.manipulation[since:b] if x is not None})
        got = [trace.gestures[j] or "none" for j in range(a, b)]
        others = {g: got.count(g) for g in dict.fromkeys(got) if g != m}
        col = names.index(m)
        moved = {
            d: float(trace.sent[b - 1, j] - trace.sent[a, j])
            for j, d in enumerate(names)
            if d != m and trace.sent[b - 1, j] != trace.sent[a, j]
        }
        per.append(
            {
                "intended": m,
                "from": seg["from"],
                "to": seg["to"],
                "frames": b - a,
                "recognised_share": got.count(m) / (b - a),
                "others": others,
                "entered_t": None if entered is None else float(t[entered]),
                "entry_offset": None if entered is None else float(t[entered] - t[a]),
                "types": types,
                "peak": float(np.max(np.abs(trace.sent[a:b, col]))),
                "unit": units[m],
                "others_moved": moved,
                "others_text": ", ".join(f"{g} ×{c}" for g, c in others.items()) or "–",
                "types_text": ", ".join(types) or "none",
                "moved_text": ", ".join(f"{d} {v:+.0f} {units[d]}" for d, v in moved.items())
                or "–",
            }
        )
    return {
        "switches": switches,
        "spurious_switches": sum(s["spurious"] for s in switches),
        "spurious_recognitions": recognitions,
        "per_manipulation": per,
    }
