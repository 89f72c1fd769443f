"""Mixed sessions (``sim://session``): the recognition confusion matrix, whether each
session reaches every manipulation of its mode, recall on static and moving frames.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import evaluation as ev
from ..evaluation.expected import moving_frames, session_counted
from .config import EvalConfig, _Counter
from .trace import Trace, trace_master

if TYPE_CHECKING:
    from ...core.gestures import GestureLibrary
    from ...core.recognizers.fuzzy import Recognizer
    from ...edges.glove.recording import Recording
    from ...sim.operator import Truth

# -- mixed sessions ----------------------------------------------------------------------


def session_metrics(trace: Trace, truth: Truth, library: GestureLibrary) -> dict[str, Any]:
    """One mixed session against the operator's truth: which of the manipulations it
    performs the master reached (in a manipulation state with that type), and recall
    pooled over the frames of static gestures and the moving frames of manipulations
    (:func:`moving_frames`)."""
    labels = trace.labels
    manips = [n for n in library.names if library.gestures[n].motion is not None]
    statics = [n for n in library.names if library.gestures[n].motion is None]
    performed = [m for m in manips if np.any(labels == m)]
    reached = {
        m
        for s, m in zip(trace.states, trace.manipulation, strict=True)
        if m is not None and ev.state_kind(s) == "manipulation"
    }
    static = np.isin(labels, statics)  # (n,)
    moving = np.zeros(len(trace), dtype=bool)  # (n,)
    visible = np.zeros(len(trace), dtype=bool)  # (n,) the moving frames the glove shows
    for m in performed:
        mine = (labels == m) & moving_frames(truth, m, library, trace.rate)
        moving |= mine
        if trace.measured is not None:
            stroke = np.where(labels == m, truth.stroke, -1)
            visible |= ev.visible_frames(mine, stroke, trace.joint_counts(m))
    # static frames: the gesture recognised; moving frames: the command follows the
    # manipulation's joint (:func:`truth_metrics`)
    hit = np.fromiter(
        (
            (e if lab in manips else g) == lab
            for g, e, lab in zip(trace.gestures, trace.engaged, labels, strict=True)
        ),
        dtype=bool,
        count=len(trace),
    )
    counted = static | moving
    return {
        "performed": performed,
        "reached": [m for m in performed if m in reached],
        "missing": [m for m in performed if m not in reached],
        "reaches_all": all(m in reached for m in performed),
        "frames": int(counted.sum()),
        "hits": int((hit & counted).sum()),
        "recall": float((hit & counted).sum() / counted.sum()) if counted.any() else None,
        "static_frames": int(static.sum()),
        "static_recall": float((hit & static).sum() / static.sum()) if static.any() else None,
        "moving_frames": int(moving.sum()),
        "moving_recall": float((hit & moving).sum() / moving.sum()) if moving.any() else None,
        "visible_frames": int(visible.sum()),
        "visible_recall": float((hit & visible).sum() / visible.sum()) if visible.any() else None,
        # static frames and the moving frames the glove shows (the target's frames)
        "seen_frames": int((static | visible).sum()),
        "seen_hits": int((hit & (static | visible)).sum()),
    }


def _sessions(
    config: EvalConfig,
    lib: GestureLibrary,
    performed: GestureLibrary,
    recognizers: dict[str, Recognizer],
    simulate: Callable[..., tuple[Recording, Truth]],
    progress: _Counter,
) -> tuple[dict[str, Any], dict[str, Any]]:
    """The confusion matrix over every mixed session, and the sessions one by one
    (:func:`session_metrics`) with their summary per engine."""
    from ...sim.scenarios import resolve_scenario

    scenario = resolve_scenario("session")
    labels: dict[str, list[str]] = {e: [] for e in recognizers}
    got: dict[str, list[str | None]] = {e: [] for e in recognizers}
    counted: dict[str, list[bool]] = {e: [] for e in recognizers}
    per_session: list[dict[str, Any]] = []
    frames = 0
    for mode in config.modes:
        for subject in config.subjects:
            for trial in range(config.trials):
                rec, truth = simulate(
                    scenario, subject=subject, seed=config.seed + trial, mode=mode
                )
                frames += len(rec)
                item: dict[str, Any] = {"mode": str(mode), "subject": subject, "trial": trial}
                for engine, recognizer in recognizers.items():
                    trace = trace_master(rec, recognizer, lib, guard=config.guard)
                    labels[engine].extend(trace.labels.tolist())
                    got[engine].extend(trace.gestures)
                    counted[engine].extend(session_counted(trace, performed).tolist())
                    item[engine] = session_metrics(trace, truth, performed)
                per_session.append(item)
                progress.step(f"session mode {mode} subject {subject} trial {trial}")
    recognition = {
        "frames": frames,
        "engines": {
            e: ev.confusion(labels[e], got[e], lib.names, counted=counted[e]).as_dict()
            for e in recognizers
        },
    }
    summary: dict[str, Any] = {}
    for e in recognizers:
        summary[e] = {}
        for key in [*map(str, config.modes), "all"]:
            sel = [s[e] for s in per_session if key in ("all", s["mode"])]
            n, hits = sum(x["frames"] for x in sel), sum(x["hits"] for x in sel)
            seen, seen_hits = sum(x["seen_frames"] for x in sel), sum(x["seen_hits"] for x in sel)
            summary[e][key] = {
                "sessions": len(sel),
                "reaching_all": sum(x["reaches_all"] for x in sel),
                "recall": hits / n if n else None,
                "frames": n,
                "recall_visible": seen_hits / seen if seen else None,
                "frames_visible": seen,
            }
    return recognition, {"summary": summary, "sessions": per_session}
