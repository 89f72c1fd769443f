"""The whole grid of ``handyman eval`` (:func:`run_experiments`): every manipulation type,
subject, trial and mode, then the sweep, the sessions, everyday movement, NinaPro, latency
and the link.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.recognizers import make_recognizer
from .. import evaluation as ev
from .config import PISTOL, EvalConfig, Progress, _Counter, eval_cells
from .everyday import _everyday, _everyday_plan, ninapro_activations
from .sessions import _sessions
from .sweep import _run_sweep, _sweep_cells
from .trace import Trace, trace_master
from .truth import TrialMetrics, TruthMetrics, _pooled_follow, manipulation_metrics

if TYPE_CHECKING:
    from ...core.gestures import GestureLibrary
    from ...core.recognizers.fuzzy import Recognizer
    from ...edges.glove.recording import Recording
    from ...sim.operator import Truth
    from ...sim.scenarios import Scenario


@dataclass
class ExperimentResults:
    """What :func:`run_experiments` returns.

    Attributes:
        results: every number, JSON-ready (written to ``results.json``).
        examples: representative traces for figures, keyed by (manipulation, engine).
        library: the gesture library used.
    """

    results: dict[str, Any]
    examples: dict[tuple[str, str], Trace] = field(default_factory=dict)
    library: Any = None


@dataclass(frozen=True)
class _Trial:
    """One trial of the grid: where it ran, and its metrics."""

    manipulation: str
    mode: str
    subject: int
    trial: int
    seed: int
    engine: str
    metrics: TrialMetrics

    def as_dict(self) -> dict[str, Any]:
        """The trial's entry in ``results.json``."""
        return {
            "manipulation": self.manipulation,
            "mode": self.mode,
            "subject": self.subject,
            "trial": self.trial,
            "seed": self.seed,
            "engine": self.engine,
            "metrics": self.metrics.as_dict(),
        }


def _summarise(trials: list[_Trial]) -> dict[str, Any]:
    """Aggregate the trials of one (mode, manipulation, engine) cell."""
    metrics = [t.metrics for t in trials]
    drift = [m.drift for m in metrics]
    dofs = list(drift[0].total)
    by_subject: dict[int, list[list[float]]] = {}
    for t in trials:
        by_subject.setdefault(t.subject, []).append(list(t.metrics.range.peaks))
    reps = [ev.repeatability(p) for p in by_subject.values()]
    stroke_sd = [r.stroke_sd for r in reps if r.stroke_sd is not None]
    trial_sd = [r.trial_sd for r in reps if r.trial_sd is not None]

    def mean(values: Iterable[float | np.floating[Any]]) -> float:
        return float(np.mean(np.fromiter(values, dtype=np.float64)))

    truth = [m.truth for m in metrics if m.truth is not None]
    return {
        "trials": len(trials),
        "drift_total": {d: mean(x.total[d] for x in drift) for d in dofs},
        "drift_total_sum": mean(x.total_sum for x in drift),
        "drift_peak": {d: float(max(x.peak[d] for x in drift)) for d in dofs},
        "drift_peak_max": float(max(max(x.peak.values()) for x in drift)),
        "drift_fraction": mean(x.fraction for x in drift),
        "trials_with_drift": int(sum(x.any for x in drift)),
        "drift_performing_sum": mean(m.drift_performing.total_sum for m in metrics),
        "trials_with_performing_drift": int(sum(m.drift_performing.total_sum > 0 for m in metrics)),
        "trials_with_entering_drift": int(sum(m.drift_entering > 0 for m in metrics)),
        "trials_with_leaving_drift": int(sum(m.drift_leaving > 0 for m in metrics)),
        "unintended_recognition": mean(m.unintended_recognition for m in metrics),
        "jitter": mean(m.jitter.per_second for m in metrics),
        "jitter_unquantized": mean(m.jitter_unquantized.per_second for m in metrics),
        "jitter_onset": mean(m.jitter_onset.per_second for m in metrics),
        "jitter_later": mean(m.jitter_later.per_second for m in metrics),
        "flicker": mean(m.flicker.per_second for m in metrics),
        "flicker_onset": mean(m.flicker_onset.per_second for m in metrics),
        "flicker_later": mean(m.flicker_later.per_second for m in metrics),
        "recognised": mean(m.flicker.recognised for m in metrics),
        "onset_offset": mean(m.onset_offset for m in metrics),
        "onset_offset_max": float(max(m.onset_offset for m in metrics)),
        "rom_mean": mean(m.range.mean for m in metrics),
        "rom_peak": float(max(m.range.peak for m in metrics)),
        "reach": mean(m.range.reach for m in metrics),
        "excursion_mean": mean(np.mean(m.range.excursions or [0.0]) for m in metrics),
        "limit": float(metrics[0].range.limit),
        "follow": mean(np.mean(m.range.excursions or [0.0]) / m.range.limit for m in metrics),
        "strokes": mean(m.range.strokes for m in metrics),
        "stroke_sd": float(np.mean(stroke_sd)) if stroke_sd else None,
        "trial_sd": float(np.mean(trial_sd)) if trial_sd else None,
        **(_summarise_truth(truth) if truth else {}),
    }


def _summarise_truth(metrics: list[TruthMetrics]) -> dict[str, Any]:
    """Aggregate :func:`truth_metrics` over the trials of one cell (strokes and frames
    pooled)."""
    follows = [m.follow for m in metrics]
    rec = sum((m.moving_recall for m in metrics), ev.MovingRecall(0, 0, 0, 0, 0, 0))
    medians = [f for x in follows for f in x.follow if f is not None]
    return {
        "moving_recall": rec.recall,
        "moving_recall_out": rec.recall_out,
        "moving_recall_back": rec.recall_back,
        "follow_fraction": _pooled_follow(follows),
        "follow_fraction_out": _pooled_follow(follows, 1),
        "follow_fraction_back": _pooled_follow(follows, -1),
        "follow_median": float(np.median(medians)) if medians else None,
        "strokes_measured": int(sum(x.measured for x in follows)),
        "strokes_saturated": int(sum(x.saturated for x in follows)),
        "trials_saturated_before_first": int(sum(x.saturated_first for x in follows)),
        "entry_offset_steps": float(np.mean([m.entry_offset_steps for m in metrics])),
        "entry_offset_steps_max": float(max(m.entry_offset_steps for m in metrics)),
    }


def _latency(
    library: GestureLibrary, recording: Recording, engine: str, backend: str
) -> dict[str, Any]:
    """Per-frame master latency with real UDP sends to a socket on 127.0.0.1."""
    from ...edges.net.udp import UdpReceiver, UdpSender

    with (
        UdpReceiver(("127.0.0.1", 0)) as receiver,
        UdpSender(receiver.address) as sender,
    ):
        trace = trace_master(
            recording,
            make_recognizer(engine, library, backend=backend),
            library,
            sender=sender,
            timed=True,
        )
    assert trace.latency is not None  # timed=True
    return ev.latency(trace.latency).as_dict()


def run_experiments(
    config: EvalConfig,
    *,
    progress: Progress | None = None,
    library: GestureLibrary | None = None,
    example_subject: int | None = None,
    operator_library: GestureLibrary | None = None,
    backend: str = "auto",
) -> ExperimentResults:
    """Run the whole grid; see the module docstring.

    Args:
        config: what to run.
        progress: called after each recording with (done, total, what).
        library: the recognisers' gesture library (default: the shipped one), e.g. a
            user library from ``handyman calibrate``.
        operator_library: the library whose postures the virtual operator performs, and
            whose motion thresholds decide which frames are scored (default:
            ``library``). Give the shipped library here when ``library`` is a calibrated
            one: a person does not change how they hold a gesture because the recogniser
            was fitted to them, and both libraries must be scored on the same frames.
        backend: the fuzzy engines' path (the same numbers either way; the command line
            reads ``HANDYMAN_ENGINE``).
        example_subject: the subject whose first trial (three-finger mode when run)
            becomes the figures' example traces (default: the first subject).
    """
    from ...edges.library import load_library
    from ...sim.operator import simulate_with_truth
    from ...sim.scenarios import resolve_scenario

    lib = library if library is not None else load_library()
    performed = operator_library if operator_library is not None else lib

    def simulate(scenario: Scenario, **kw: Any) -> tuple[Recording, Truth]:
        return simulate_with_truth(scenario, library=performed, fit=config.fit, **kw)

    recognizers = {e: make_recognizer(e, lib, backend=backend) for e in config.engines}
    cells = eval_cells(config)
    example_mode = "3" if 3 in config.modes else str(config.modes[0]) if config.modes else None
    ex_subject = config.subjects[0] if example_subject is None else example_subject
    n_sessions = len(config.modes) if config.sessions else 0
    sweep_cells = _sweep_cells(config)
    everyday, everyday_plan, everyday_reason = _everyday_plan(config, simulate)
    n_subjects, n_trials = len(config.subjects), config.trials
    total = (
        (len(cells) + n_sessions) * n_subjects * n_trials
        + len(sweep_cells) * n_subjects
        + len(everyday_plan)
        + len(config.ninapro)
    )
    progress_state = _Counter(progress, total)
    out = ExperimentResults(results={}, library=lib)
    trials: list[_Trial] = []
    started = time.perf_counter()
    for manipulation, mode_name, sim_mode in cells:
        scenario = resolve_scenario(manipulation)
        for subject in config.subjects:
            for trial in range(config.trials):
                seed = config.seed + trial
                rec, truth = simulate(scenario, subject=subject, seed=seed, mode=sim_mode)
                for engine, recognizer in recognizers.items():
                    trace = trace_master(rec, recognizer, lib, guard=config.guard)
                    metrics = manipulation_metrics(trace, manipulation, performed, truth)
                    trials.append(
                        _Trial(manipulation, mode_name, subject, trial, seed, engine, metrics)
                    )
                    is_example = mode_name in (example_mode, PISTOL)
                    if is_example and subject == ex_subject and trial == 0:
                        out.examples[(manipulation, engine)] = trace
                progress_state.step(
                    f"{manipulation} mode {mode_name} subject {subject} trial {trial}"
                )
    summary: dict[str, dict[str, dict[str, Any]]] = {}
    for manipulation, mode_name, _ in cells:
        for engine in config.engines:
            cell = [
                t
                for t in trials
                if t.manipulation == manipulation and t.mode == mode_name and t.engine == engine
            ]
            summary.setdefault(mode_name, {}).setdefault(manipulation, {})[engine] = _summarise(
                cell
            )
    out.results["manipulation"] = {"summary": summary, "trials": [t.as_dict() for t in trials]}

    if sweep_cells:
        out.results["sweep"] = _run_sweep(
            config, sweep_cells, lib, recognizers, simulate, progress_state
        )
    if config.sessions:
        out.results["recognition"], out.results["sessions"] = _sessions(
            config, lib, performed, recognizers, simulate, progress_state
        )
    if everyday is not None:
        out.results["everyday"] = _everyday(
            everyday,
            everyday_plan,
            config.everyday_minutes,
            lib,
            recognizers,
            simulate,
            progress_state,
            config.guard,
        )
    else:
        out.results["everyday"] = {"skipped": everyday_reason}
    ninapro: list[dict[str, Any]] = []
    for path in config.ninapro:
        ninapro.append(ninapro_activations(path, lib, recognizers, config.guard))
        progress_state.step(f"NinaPro {path}")
    out.results["ninapro"] = ninapro

    session, _ = simulate(resolve_scenario("session"), subject=ex_subject, seed=config.seed, mode=3)
    out.results["latency"] = {e: _latency(lib, session, e, backend) for e in config.engines}
    out.results["link"] = _link(session, lib, recognizers)
    out.results["elapsed_s"] = time.perf_counter() - started
    return out


def _link(
    session: Recording, lib: GestureLibrary, recognizers: dict[str, Recognizer]
) -> dict[str, Any]:
    """Bandwidth of the master's datagrams over a session, against raw-sensor streaming."""
    seconds = len(session) / session.rate
    engine, recognizer = next(iter(recognizers.items()))
    trace = trace_master(session, recognizer, lib)
    ours = ev.bandwidth(len(trace.bytes), seconds)
    raw = ev.bandwidth(len(session), seconds, payload_bytes=session.sensors)
    floats = ev.bandwidth(len(session), seconds, payload_bytes=4 * session.sensors)
    return {
        "engine": engine,
        "seconds": seconds,
        "one_byte": ours.as_dict(),
        "raw_sensors_8bit": raw.as_dict(),
        "float32_angles": floats.as_dict(),
        "thesis_bps": 8000.0,
    }
