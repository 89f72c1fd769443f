"""Everyday movement (the ``everyday`` scenario and NinaPro recordings): no task gesture
is intended, so every manipulation onset is false; also the longest state held with
nothing recognised.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.master.guard import GuardConfig
from ...errors import HandymanError
from .. import evaluation as ev
from .config import EvalConfig, _Counter
from .trace import Trace, trace_master

if TYPE_CHECKING:
    from ...core.gestures import GestureLibrary
    from ...core.recognizers.fuzzy import Recognizer
    from ...edges.glove.recording import Recording
    from ...sim.operator import Truth
    from ...sim.scenarios import Scenario

# -- everyday movement -------------------------------------------------------------------


def everyday_metrics(trace: Trace) -> dict[str, Any]:
    """False manipulation onsets (:func:`handyman.apps.evaluation.false_onsets`), the longest
    state held with nothing recognised, and every command issued, over one trace in which
    the operator intends no manipulation."""
    onsets = ev.false_onsets(trace.states, trace.manipulation, trace.sent, trace.labels, trace.rate)
    hold = ev.longest_unrecognised_hold(trace.states, trace.gestures, trace.rate)
    act = ev.activations(trace.states, trace.manipulation, trace.rate)
    return {
        "onsets": onsets.as_dict(),
        "longest_hold": hold.as_dict(),
        "activations": act.as_dict(),
        "frames_with_gesture": sum(g is not None for g in trace.gestures),
        "moved_dofs": [d for i, d in enumerate(ev.DOFS) if np.any(trace.sent[:, i])],
    }


def _everyday_plan(
    config: EvalConfig, simulate: Callable[..., tuple[Recording, Truth]]
) -> tuple[Scenario | None, list[tuple[int, int, int]], str]:
    """The everyday scenario, the (subject, seed, mode) recordings that make up
    ``config.everyday_minutes`` (subjects in turn, seeds counting up), and why it is
    skipped when it is."""
    from ...sim.scenarios import resolve_scenario

    if config.everyday is None or config.everyday_minutes == 0 or not config.subjects:
        return None, [], "not asked for"
    try:
        scenario = resolve_scenario(config.everyday)
    except (HandymanError, OSError) as exc:
        return None, [], f"no everyday-movement scenario {config.everyday!r}: {exc}"
    mode = 3 if 3 in scenario.modes else scenario.modes[0]
    first, _ = simulate(scenario, subject=config.subjects[0], seed=config.seed, mode=mode)
    seconds = len(first) / first.rate
    if seconds <= 0:
        return None, [], f"the everyday scenario {scenario.name!r} has no frames"
    count = math.ceil(config.everyday_minutes * 60.0 / seconds)
    n = len(config.subjects)
    plan = [(config.subjects[k % n], config.seed + k // n, mode) for k in range(count)]
    return scenario, plan, ""


def _everyday(
    scenario: Scenario,
    plan: list[tuple[int, int, int]],
    minutes_wanted: float,
    lib: GestureLibrary,
    recognizers: dict[str, Recognizer],
    simulate: Callable[..., tuple[Recording, Truth]],
    progress: _Counter,
    guard: GuardConfig,
) -> dict[str, Any]:
    recordings: list[dict[str, Any]] = []
    subjects = list(dict.fromkeys(s for s, _, _ in plan))
    todo = list(plan)
    while todo:
        subject, seed, mode = todo.pop(0)
        rec, _ = simulate(scenario, subject=subject, seed=seed, mode=mode)
        item: dict[str, Any] = {
            "subject": subject,
            "seed": seed,
            "mode": mode,
            "seconds": len(rec) / rec.rate,
        }
        for e, recognizer in recognizers.items():
            item[e] = everyday_metrics(trace_master(rec, recognizer, lib, guard=guard))
        recordings.append(item)
        progress.step(f"everyday subject {subject} seed {seed}")
        if not todo and sum(r["seconds"] for r in recordings) < minutes_wanted * 60.0:
            # the plan was sized on the first recording; later ones may run shorter
            k = len(recordings)
            todo.append((subjects[k % len(subjects)], plan[0][1] + k // len(subjects), mode))
            progress.total += 1
    minutes = sum(r["seconds"] for r in recordings) / 60.0
    summary = {}
    for e in recognizers:
        onsets = sum(r[e]["onsets"]["onsets"] for r in recordings)
        longest = max(recordings, key=lambda r: r[e]["longest_hold"]["seconds"])
        summary[e] = {
            "onsets": onsets,
            "per_minute": onsets / minutes if minutes > 0 else 0.0,
            "longest_hold_s": longest[e]["longest_hold"]["seconds"],
            "longest_hold_state": longest[e]["longest_hold"]["state"],
            "commands": sum(r[e]["activations"]["total"] for r in recordings),
        }
    return {
        "scenario": scenario.name,
        "minutes": minutes,
        "subjects": sorted({r["subject"] for r in recordings}),
        "summary": summary,
        "recordings": recordings,
    }


def ninapro_activations(
    path: str,
    lib: GestureLibrary,
    recognizers: dict[str, Recognizer],
    guard: GuardConfig | None = None,
) -> dict[str, Any]:
    """Replay a NinaPro recording through the master with each recogniser and count the
    commands it issued (:func:`handyman.apps.evaluation.activations`): none are intended, so
    every one is a false activation; also the false manipulation onsets and the longest
    state held with nothing recognised (:func:`everyday_metrics`)."""
    from ...edges.glove.ninapro import load_ninapro

    rec = load_ninapro(path)
    result: dict[str, Any] = {"file": path, "frames": len(rec), "seconds": len(rec) / rec.rate}
    for engine, recognizer in recognizers.items():
        trace = trace_master(rec, recognizer, lib, guard=guard)
        got = everyday_metrics(trace)
        result[engine] = {
            **got["activations"],
            "frames_with_gesture": got["frames_with_gesture"],
            "moved_dofs": got["moved_dofs"],
            "onsets": got["onsets"],
            "longest_hold": got["longest_hold"],
            "glove_mismatch": any(e == "glove_mismatch" for _, e in trace.events),
        }
    return result
