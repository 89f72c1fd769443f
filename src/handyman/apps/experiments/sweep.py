"""The speed sweep: each type again at fixed mean stroke speeds and amplitudes, scored per
direction on moving and visible frames (:func:`sweep_tables`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING, Any

from .. import evaluation as ev
from .config import (
    PISTOL,
    SPEED_TARGET_FRAMES,
    SPEED_TARGETS,
    SWEEPS,
    EvalConfig,
    _Counter,
    eval_cells,
    speed_target,
    speed_target_frames,
)
from .trace import trace_master
from .truth import _RECALL_FIELDS, _pooled_follow, truth_metrics

if TYPE_CHECKING:
    from ...core.gestures import GestureLibrary
    from ...core.recognizers.fuzzy import Recognizer
    from ...edges.glove.recording import Recording
    from ...sim.operator import Truth
    from ...sim.scenarios import Scenario

# -- the speed sweep ---------------------------------------------------------------------


def _sweep_cells(config: EvalConfig) -> list[tuple[str, str, int, float, float]]:
    """(manipulation, mode name, simulator mode, amplitude, speed) of every sweep
    recording per subject."""
    if config.sweep == "off":
        return []
    preset = SWEEPS[config.sweep]
    modes = config.modes
    if not preset.all_modes and modes:
        modes = (3,) if 3 in modes else modes[:1]
    types = eval_cells(replace(config, modes=modes))
    return [
        (m, mode_name, sim_mode, amp, v)
        for m, mode_name, sim_mode in types
        for amp in preset.amplitudes
        for v in preset.speeds
    ]


def _sweep_scenario(manipulation: str, repetitions: int) -> Scenario:
    """The built-in scenario of ``manipulation`` with ``repetitions`` strokes, up to its
    last stroke and pause (the release after it scores nothing in the sweep)."""
    from ...sim.scenarios import resolve_scenario

    sc = resolve_scenario(manipulation)
    last = max(i for i, st in enumerate(sc.steps) if st.repetitions > 0)
    steps = tuple(
        replace(st, repetitions=repetitions) if st.repetitions > 0 else st
        for st in sc.steps[: last + 1]
    )
    return replace(sc, steps=steps)


def _run_sweep(
    config: EvalConfig,
    cells: list[tuple[str, str, int, float, float]],
    lib: GestureLibrary,
    recognizers: dict[str, Recognizer],
    simulate: Callable[..., tuple[Recording, Truth]],
    progress: _Counter,
) -> dict[str, Any]:
    """Recall on moving frames and follow, per (mode, type, amplitude, speed), every
    subject pooled; see :func:`sweep_tables` for the tables."""
    preset = SWEEPS[config.sweep]
    scenarios = {m: _sweep_scenario(m, preset.repetitions) for m, *_ in cells}
    rows: list[dict[str, Any]] = []
    for m, mode_name, sim_mode, amp, v in cells:
        row: dict[str, Any] = {"mode": mode_name, "type": m, "amplitude": amp, "speed": v}
        recall = {e: ev.MovingRecall(0, 0, 0, 0, 0, 0) for e in recognizers}
        visible = {e: ev.MovingRecall(0, 0, 0, 0, 0, 0) for e in recognizers}
        follows: dict[str, list[ev.Follow]] = {e: [] for e in recognizers}
        for subject in config.subjects:
            rec, truth = simulate(
                scenarios[m],
                subject=subject,
                seed=config.seed,
                mode=sim_mode,
                stroke_speed=v,
                amplitude=amp,
            )
            for e, recognizer in recognizers.items():
                got = truth_metrics(
                    trace_master(rec, recognizer, lib, guard=config.guard), truth, m, lib
                )
                recall[e] += got.moving_recall
                visible[e] += got.visible_recall
                follows[e].append(got.follow)
            progress.step(f"sweep {m} mode {mode_name} {amp:g} counts at {v:g}/s subject {subject}")
        for e in recognizers:
            row[e] = {
                "recall": recall[e].recall,
                "recall_out": recall[e].recall_out,
                "recall_back": recall[e].recall_back,
                "frames": recall[e].frames,
                "hits": recall[e].hits,
                "frames_out": recall[e].frames_out,
                "hits_out": recall[e].hits_out,
                "frames_back": recall[e].frames_back,
                "hits_back": recall[e].hits_back,
                "visible": {k: getattr(visible[e], k) for k in _RECALL_FIELDS},
                "visible_recall": visible[e].recall,
                "visible_recall_out": visible[e].recall_out,
                "visible_recall_back": visible[e].recall_back,
                "visible_share": visible[e].frames / recall[e].frames if recall[e].frames else None,
                "follow_fraction": _pooled_follow(follows[e]),
                "strokes_saturated": int(sum(f.saturated for f in follows[e])),
            }
        row["target"] = speed_target(v)
        row["target_frames"] = speed_target_frames(v)
        rows.append(row)
    result = {
        "preset": config.sweep,
        "speeds": list(preset.speeds),
        "amplitudes": list(preset.amplitudes),
        "modes": sorted({r["mode"] for r in rows}, key=lambda x: (x == PISTOL, x)),
        "repetitions": preset.repetitions,
        "subjects": list(config.subjects),
        "targets": [
            {"from": lo, "to": hi, "recall": r, "frames": f}
            for (lo, hi, r), f in zip(SPEED_TARGETS, SPEED_TARGET_FRAMES, strict=True)
        ],
        "rows": rows,
    }
    result.update(sweep_tables(rows, list(recognizers), list(preset.speeds)))
    return result


def _worse(row: dict[str, Any], engine: str, frames: str) -> float | None:
    """The worse direction's recall of one sweep row on ``frames`` (moving or visible)."""
    pre = "" if frames == "moving" else "visible_"
    dirs = [row[engine][f"{pre}recall_{d}"] for d in ("out", "back")]
    got = [x for x in dirs if x is not None]
    return min(got) if got else None


def _sweep_verdict(
    rows: list[dict[str, Any]], engine: str, judged: Callable[[dict[str, Any]], str]
) -> dict[str, Any]:
    """Rows below target for ``engine``, each judged on the frames ``judged(row)``."""
    scored = [
        (r, w) for r in rows if r["target"] is not None
        for w in [_worse(r, engine, judged(r))] if w is not None
    ]  # fmt: skip
    below = [r for r, w in scored if w < r["target"]]
    worst = min(scored, key=lambda rw: rw[1] - rw[0]["target"], default=None)
    out: dict[str, Any] = {"rows": len(scored), "below_target": len(below), "worst": None}
    if worst is not None:
        r, _ = worst
        pre = "" if judged(r) == "moving" else "visible_"
        out["worst"] = {
            "mode": r["mode"],
            "type": r["type"],
            "amplitude": r["amplitude"],
            "speed": r["speed"],
            "frames": judged(r),
            "recall_out": r[engine][f"{pre}recall_out"],
            "recall_back": r[engine][f"{pre}recall_back"],
            "target": r["target"],
        }
    return out


def sweep_tables(
    rows: list[dict[str, Any]], engines: list[str], speeds: list[float]
) -> dict[str, Any]:
    """The sweep pooled over modes and amplitudes, per type and engine, one value per
    speed (``by_speed``: recall on moving frames, on visible frames, and the glove's
    ceiling, the share of moving frames that are visible), and per engine the rows below
    target (``verdict``: each band judged on its :data:`SPEED_TARGET_FRAMES`;
    ``verdict_moving``: every band on moving frames, as issue 13 states it)."""
    by_speed: dict[str, dict[str, dict[str, list[float | None]]]] = {}
    for m in dict.fromkeys(r["type"] for r in rows):
        by_speed[m] = {}
        for e in engines:
            cols: dict[str, list[float | None]] = {
                k: []
                for k in (
                    "recall", "recall_out", "recall_back", "recall_worse_direction",
                    "visible_recall", "visible_worse_direction", "ceiling",
                )
            }  # fmt: skip
            for v in speeds:
                sel = [r[e] for r in rows if r["type"] == m and r["speed"] == v]
                pooled = ev.MovingRecall(*(sum(x[k] for x in sel) for k in _RECALL_FIELDS))
                seen = ev.MovingRecall(*(sum(x["visible"][k] for x in sel) for k in _RECALL_FIELDS))
                cols["recall"].append(pooled.recall)
                cols["recall_out"].append(pooled.recall_out)
                cols["recall_back"].append(pooled.recall_back)
                dirs = [x for x in (pooled.recall_out, pooled.recall_back) if x is not None]
                cols["recall_worse_direction"].append(min(dirs) if dirs else None)
                cols["visible_recall"].append(seen.recall)
                vdirs = [x for x in (seen.recall_out, seen.recall_back) if x is not None]
                cols["visible_worse_direction"].append(min(vdirs) if vdirs else None)
                cols["ceiling"].append(seen.frames / pooled.frames if pooled.frames else None)
            by_speed[m][e] = cols
    return {
        "by_speed": by_speed,
        "verdict": {
            e: _sweep_verdict(rows, e, lambda r: r.get("target_frames") or "moving")
            for e in engines
        },
        "verdict_moving": {e: _sweep_verdict(rows, e, lambda r: "moving") for e in engines},
    }
