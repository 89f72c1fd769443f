"""The thesis's chapter 4 experiments, repeated over simulated subjects, trials and modes.

For every manipulation type (XR, XT, YR, YT, ZR, ZT and the pistol grip) the virtual
operator (:mod:`handyman.glove.operator`) performs the built-in single-manipulation
scenario (formation, grasp, ten strokes, release). The *same* recording is fed to the
master twice, once with each recogniser (fuzzy and the command algorithm), through the
master's real per-frame path (:class:`~handyman.link.runner.MasterLoop`: feature
extractor, recogniser in the current master state, state machine, displacement processor,
quantizer and link schedule). The metrics of :mod:`handyman.evaluation` are taken on what
the master sends, per frame.

* Six-DoF types run in every requested finger mode (ZR not in two-finger mode, thesis 2.1).
* The pistol grip is a mode of its own: its grasp starts from standby (thesis 2.1, the
  master's table), and its scenario has no formation step, so it runs once whatever finger
  modes are requested.
* Mixed sessions (``sim://session``) give the recognition confusion matrix.
* NinaPro recordings (everyday finger movements, no task gestures) give false activations.
* Latency: the master's per-frame path with a real UDP send on 127.0.0.1.

Seeds: trial ``k`` of every scenario uses ``seed + k``; the operator also seeds by
subject and mode, so every (scenario, subject, trial, mode) is a different, reproducible
recording.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from . import evaluation as ev
from .features import ANGLE_INPUTS, FEATURE_NAMES, FeatureExtractor, compute_features
from .guard import GuardConfig
from .link.runner import MasterLoop, recognize_with
from .link.session import MasterSession
from .recognizer import ENGINES, make_recognizer
from .taskspace import MODE_DOFS, Dof, Mode

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from .gestures import GestureLibrary
    from .glove.recording import Recording
    from .glove.scenarios import Scenario
    from .link.transport import Sender
    from .recognizer import Recognizer

__all__ = [
    "MANIPULATIONS",
    "PISTOL",
    "SIX_DOF",
    "EvalConfig",
    "ExperimentResults",
    "Progress",
    "Trace",
    "compare_with_thesis",
    "eval_cells",
    "gesture_expected",
    "manipulation_metrics",
    "motion_threshold",
    "ninapro_activations",
    "run_experiments",
    "session_counted",
    "trace_master",
]

SIX_DOF: tuple[str, ...] = ("XR", "XT", "YR", "YT", "ZR", "ZT")
MANIPULATIONS: tuple[str, ...] = (*SIX_DOF, "PG")
#: The pistol grip's mode name in results (the master's ``Mode.PISTOL``).
PISTOL = "pistol"
_PISTOL_SIM_MODE = 5  # the PG scenario has no formation step: any finger mode gives the same frames

#: ``progress(done, total, message)``: called after each unit of work.
Progress = Callable[[int, int, str], None]


def motion_threshold(library: GestureLibrary) -> float:
    """The rate (counts/s) at which the library's rules start to see motion: the smallest
    foot of the rate sets (the command algorithm's default threshold too)."""
    rate_var = library.inputs[len(ANGLE_INPUTS)]
    return float(min(abs(v) for mf in rate_var.mfs for v in (mf.params[0], mf.params[-1])))


class _NullSender:
    """Counts datagrams instead of sending them (offline experiments)."""

    def __init__(self) -> None:
        self.sent = 0

    def send(self, data: bytes) -> None:
        self.sent += 1


@dataclass(frozen=True, eq=False)
class Trace:
    """One master run, frame by frame (arrays batch first).

    Attributes:
        t: (n,) frame times, s.
        rate: frame rate, Hz.
        labels: (n,) ground-truth labels ("" when unlabelled).
        gestures: (n,) recognised gesture per frame, None for none.
        states: (n,) the master's state name after the frame.
        manipulation: (n,) the manipulation type after the frame, None outside
            manipulation.
        task: (n, 7) the displacement processor's task position (deg, mm), before
            quantization; columns :data:`handyman.evaluation.DOF_NAMES`.
        sent: (n, 7) the task position as sent on the link (quantized).
        bytes: (n,) the byte sent for each frame.
        features: (n, 22) the frames' features.
        latency: (n,) seconds spent in the master's per-frame path, or None.
        events: the guard's reports, (frame index, event name) in order
            (:class:`~handyman.guard.GuardEvent`: ``armed``, ``glove_mismatch``, ...).
    """

    t: NDArray[np.float64]
    rate: float
    labels: NDArray[np.str_]
    gestures: tuple[str | None, ...]
    states: tuple[str, ...]
    manipulation: tuple[str | None, ...]
    task: NDArray[np.float64]
    sent: NDArray[np.float64]
    bytes: NDArray[np.uint8]
    features: NDArray[np.float64]
    latency: NDArray[np.float64] | None = None
    events: tuple[tuple[int, str], ...] = ()

    def __len__(self) -> int:
        return int(self.t.shape[0])


def trace_master(
    recording: Recording,
    recognizer: Recognizer,
    library: GestureLibrary,
    *,
    sender: Sender | None = None,
    timed: bool = False,
    guard: GuardConfig | None = None,
) -> Trace:
    """Run the master's per-frame path over ``recording`` and record every frame.

    Args:
        recording: the glove frames.
        recognizer: the recogniser (reset here; its engines should be prepared).
        library: the gesture library (for the displacement sensors).
        sender: where the bytes go (default: nowhere, only counted).
        timed: measure each frame's time in the path (recognise, step, send).
        guard: the master's guard (default :class:`~handyman.guard.GuardConfig`: on).
    """
    recognizer.reset()
    session = MasterSession.for_library(
        library, sensors=recording.sensors, rate=recording.rate, guard=guard
    )
    extractor = FeatureExtractor(recording.rate, sensors=recording.sensors)
    loop = MasterLoop(recognize_with(recognizer, extractor), session, sender or _NullSender())
    n = len(recording)
    dofs = tuple(Dof)
    gestures: list[str | None] = []
    states: list[str] = []
    manip: list[str | None] = []
    task = np.zeros((n, len(dofs)))  # (n, 7)
    sent = np.zeros((n, len(dofs)))
    out_bytes = np.zeros(n, dtype=np.uint8)
    events: list[tuple[int, str]] = []
    lat = np.zeros(n) if timed else None
    clock = time.perf_counter
    for i, frame in enumerate(recording.frames()):
        if lat is not None:
            t0 = clock()
            out = loop.process(frame)
            lat[i] = clock() - t0
        else:
            out = loop.process(frame)
        status = out.step.status
        gestures.append(out.gesture)
        states.append(status.state.value)
        manip.append(None if status.manipulation is None else status.manipulation.value)
        proc = session.processor.task
        task[i] = [proc[d] for d in dofs]
        sent[i] = [out.task[d] for d in dofs]
        out_bytes[i] = out.byte
        events.extend((i, e.value) for e in out.events)
    labels = recording.labels if recording.labels is not None else np.full(n, "", dtype=str)
    return Trace(
        t=recording.t,
        rate=recording.rate,
        labels=labels,
        gestures=tuple(gestures),
        states=tuple(states),
        manipulation=tuple(manip),
        task=task,
        sent=sent,
        bytes=out_bytes,
        features=compute_features(recording.raw, recording.rate),
        latency=lat,
        events=tuple(events),
    )


# -- one trial ---------------------------------------------------------------------------


def _direction_and_limit(dof: Dof, outward: int) -> tuple[int, float]:
    """Which way the command moves when the measuring joint moves ``outward``, and the
    DoF's saturation that way."""
    from .displacement import DEFAULT_DOF_SETTINGS

    s = DEFAULT_DOF_SETTINGS[dof]
    direction = 1 if outward * s.gain > 0 else -1
    return direction, (s.upper if direction > 0 else -s.lower)


def manipulation_metrics(
    trace: Trace, manipulation: str, library: GestureLibrary
) -> dict[str, Any]:
    """Every metric of one trial in which the operator performs ``manipulation``.

    The frames labelled ``manipulation`` are the ones the operator performs it on; steady
    motion is taken on the rate of the joint the DoF is measured on.
    """
    motion = library.gestures[manipulation].motion
    if motion is None:
        raise ValueError(f"{manipulation!r} is not a manipulation gesture")
    k = ev.DOF_NAMES.index(manipulation)
    active = trace.labels == manipulation  # (n,)
    rate = trace.features[:, FEATURE_NAMES.index(f"D_{motion.measured_on}")]
    steady = ev.steady_motion(rate, threshold=motion_threshold(library), active=active)
    idx = np.flatnonzero(active)
    end = int(idx[-1]) + 1 if len(idx) else 0
    first_active = int(idx[0]) if len(idx) else 0
    frame = np.arange(len(trace))
    first = np.flatnonzero(steady)
    outward = int(steady[first[0]]) if len(first) else motion.direction(motion.measured_on)
    spans = ev.strokes(steady, outward, end=end)
    onset = np.zeros(len(trace), dtype=bool)
    if spans:
        onset[spans[0][0] : spans[0][1]] = True
    later = (steady != 0) & ~onset & active
    values = trace.sent[:, k]
    # A release returns the task position to zero on purpose: only changes made while the
    # master stays in manipulation count as drift.
    manipulating = np.array([s.startswith("manipulation") for s in trace.states])
    # Commanded in the intended DoF before the operator's first stroke: the hand moving
    # into the manipulation posture, taken as the manipulation itself.
    before = manipulating & (frame < (spans[0][0] if spans else end))
    direction, limit = _direction_and_limit(Dof(manipulation), outward)
    others = [m for m in MANIPULATIONS if m != manipulation]
    unintended = np.array([g in others for g in trace.gestures]) & active
    return {
        "frames": len(trace),
        "active_frames": int(active.sum()),
        "drift": ev.drift(trace.sent, manipulation, counted=manipulating, frames=active).as_dict(),
        "drift_performing": ev.drift(
            trace.sent, manipulation, counted=manipulating & active, frames=active
        ).as_dict(),
        "drift_entering": ev.drift(
            trace.sent, manipulation, counted=manipulating & (frame < first_active)
        ).total_sum,
        "drift_leaving": ev.drift(
            trace.sent, manipulation, counted=manipulating & (frame >= end)
        ).total_sum,
        "unintended_recognition": float(unintended.sum() / active.sum()) if active.any() else 0.0,
        "jitter": ev.jitter(values, steady, trace.rate).as_dict(),
        "jitter_unquantized": ev.jitter(trace.task[:, k], steady, trace.rate).as_dict(),
        "jitter_onset": ev.jitter(values, np.where(onset, steady, 0), trace.rate).as_dict(),
        "jitter_later": ev.jitter(values, np.where(later, steady, 0), trace.rate).as_dict(),
        "flicker": ev.flicker(trace.gestures, manipulation, steady, trace.rate).as_dict(),
        "flicker_onset": ev.flicker(
            trace.gestures, manipulation, np.where(onset, steady, 0), trace.rate
        ).as_dict(),
        "flicker_later": ev.flicker(
            trace.gestures, manipulation, np.where(later, steady, 0), trace.rate
        ).as_dict(),
        "range": ev.range_of_motion(values, spans, limit, direction).as_dict(),
        "onset_offset": float(np.abs(values[before]).max()) if before.any() else 0.0,
    }


# -- the grid ----------------------------------------------------------------------------


@dataclass(frozen=True)
class EvalConfig:
    """What ``handyman eval`` runs.

    Attributes:
        subjects: built-in subject indices.
        trials: trials per subject and scenario.
        modes: finger modes for the six-DoF types (2, 3, 5).
        seed: base seed; trial k uses ``seed + k``.
        engines: recognisers compared.
        ninapro: NinaPro ``.mat`` files to replay.
        sessions: also run the mixed ``session`` scenario for the confusion matrix.
        fit: the simulated gloves' misfit factor (``sim://...&fit=``; 1 = as built in).
        library: where the recognisers' library came from (recorded; the library itself
            is :func:`run_experiments`'s ``library``), None for the shipped one.
        guard: the master's guard in every run.
    """

    subjects: tuple[int, ...] = (0, 1, 2, 3)
    trials: int = 2
    modes: tuple[int, ...] = (2, 3, 5)
    seed: int = 7
    engines: tuple[str, ...] = ENGINES
    ninapro: tuple[str, ...] = ()
    sessions: bool = True
    fit: float = 1.0
    library: str | None = None
    guard: GuardConfig = field(default_factory=GuardConfig)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "subjects": list(self.subjects),
            "trials": self.trials,
            "modes": list(self.modes),
            "seed": self.seed,
            "engines": list(self.engines),
            "ninapro": list(self.ninapro),
            "sessions": self.sessions,
            "fit": self.fit,
            "library": self.library,
            "guard": self.guard.as_dict(),
        }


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


def eval_cells(config: EvalConfig) -> list[tuple[str, str, int]]:
    """(manipulation, mode name, simulator mode) for every scenario ``handyman eval``
    runs: each six-DoF type in every finger mode that has it, and the pistol grip once."""
    cells = [
        (m, str(mode), mode)
        for mode in config.modes
        for m in SIX_DOF
        if Dof(m) in MODE_DOFS[Mode(str(mode))]
    ]
    cells.append(("PG", PISTOL, _PISTOL_SIM_MODE))
    return cells


def gesture_expected(
    library: GestureLibrary,
    name: str,
    features: NDArray[np.float64],
    threshold: float | None = None,
) -> NDArray[np.bool_]:
    """(n,) frames of gesture ``name`` on which it is the right answer: all of a static
    gesture's; a manipulation's only while every tested joint moves at ``threshold``
    counts/s or faster (default :func:`motion_threshold`), because while its posture is
    held still no gesture is the right answer. ``features``: (n, 22)."""
    ok = np.ones(len(features), dtype=bool)
    motion = library.gestures[name].motion
    if motion is not None:
        t = motion_threshold(library) if threshold is None else threshold
        for j in motion.rates:
            ok &= np.abs(features[:, FEATURE_NAMES.index(f"D_{j}")]) >= t
    return ok


def session_counted(trace: Trace, library: GestureLibrary) -> NDArray[np.bool_]:
    """Frames of a mixed session that count for recognition: labelled with a gesture,
    and expected (:func:`gesture_expected`) there."""
    threshold = motion_threshold(library)
    counted = np.isin(trace.labels, library.names)
    for name in library.names:
        m = trace.labels == name
        counted[m] &= gesture_expected(library, name, trace.features[m], threshold)
    return counted


def _summarise(trials: list[dict[str, Any]]) -> dict[str, Any]:
    """Aggregate the trials of one (mode, manipulation, engine) cell."""
    drift = [t["metrics"]["drift"] for t in trials]
    dofs = list(drift[0]["total"])
    by_subject: dict[int, list[list[float]]] = {}
    for t in trials:
        by_subject.setdefault(t["subject"], []).append(t["metrics"]["range"]["peaks"])
    reps = [ev.repeatability(p) for p in by_subject.values()]
    stroke_sd = [r.stroke_sd for r in reps if r.stroke_sd is not None]
    trial_sd = [r.trial_sd for r in reps if r.trial_sd is not None]

    def mean(key: str, sub: str) -> float:
        return float(np.mean([t["metrics"][key][sub] for t in trials]))

    return {
        "trials": len(trials),
        "drift_total": {d: float(np.mean([x["total"][d] for x in drift])) for d in dofs},
        "drift_total_sum": float(np.mean([sum(x["total"].values()) for x in drift])),
        "drift_peak": {d: float(max(x["peak"][d] for x in drift)) for d in dofs},
        "drift_peak_max": float(max(max(x["peak"].values()) for x in drift)),
        "drift_fraction": float(np.mean([x["fraction"] for x in drift])),
        "trials_with_drift": int(sum(any(v > 0 for v in x["peak"].values()) for x in drift)),
        "drift_performing_sum": float(
            np.mean([sum(t["metrics"]["drift_performing"]["total"].values()) for t in trials])
        ),
        "trials_with_performing_drift": int(
            sum(sum(t["metrics"]["drift_performing"]["total"].values()) > 0 for t in trials)
        ),
        "trials_with_entering_drift": int(sum(t["metrics"]["drift_entering"] > 0 for t in trials)),
        "trials_with_leaving_drift": int(sum(t["metrics"]["drift_leaving"] > 0 for t in trials)),
        "unintended_recognition": float(
            np.mean([t["metrics"]["unintended_recognition"] for t in trials])
        ),
        "jitter": mean("jitter", "per_second"),
        "jitter_unquantized": mean("jitter_unquantized", "per_second"),
        "jitter_onset": mean("jitter_onset", "per_second"),
        "jitter_later": mean("jitter_later", "per_second"),
        "flicker": mean("flicker", "per_second"),
        "flicker_onset": mean("flicker_onset", "per_second"),
        "flicker_later": mean("flicker_later", "per_second"),
        "recognised": mean("flicker", "recognised"),
        "onset_offset": float(np.mean([t["metrics"]["onset_offset"] for t in trials])),
        "onset_offset_max": float(max(t["metrics"]["onset_offset"] for t in trials)),
        "rom_mean": mean("range", "mean"),
        "rom_peak": float(max(t["metrics"]["range"]["peak"] for t in trials)),
        "reach": mean("range", "reach"),
        "excursion_mean": float(
            np.mean([np.mean(t["metrics"]["range"]["excursions"] or [0.0]) for t in trials])
        ),
        "limit": float(trials[0]["metrics"]["range"]["limit"]),
        "follow": float(
            np.mean(
                [
                    np.mean(t["metrics"]["range"]["excursions"] or [0.0])
                    / t["metrics"]["range"]["limit"]
                    for t in trials
                ]
            )
        ),
        "strokes": float(np.mean([t["metrics"]["range"]["strokes"] for t in trials])),
        "stroke_sd": float(np.mean(stroke_sd)) if stroke_sd else None,
        "trial_sd": float(np.mean(trial_sd)) if trial_sd else None,
    }


def _latency(library: GestureLibrary, recording: Recording, engine: str) -> dict[str, Any]:
    """Per-frame master latency with real UDP sends to a socket on 127.0.0.1."""
    from .link.udp import UdpReceiver, UdpSender

    with (
        UdpReceiver(("127.0.0.1", 0)) as receiver,
        UdpSender(receiver.address) as sender,
    ):
        trace = trace_master(
            recording, make_recognizer(engine, library), library, sender=sender, timed=True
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
        example_subject: the subject whose first trial (three-finger mode when run)
            becomes the figures' example traces (default: the first subject).
    """
    from .gestures import load_library
    from .glove.operator import simulate as simulate_
    from .glove.scenarios import resolve_scenario

    lib = library if library is not None else load_library()
    performed = operator_library if operator_library is not None else lib

    def simulate(scenario: Scenario, **kw: Any) -> Recording:
        return simulate_(scenario, library=performed, fit=config.fit, **kw)

    recognizers = {e: make_recognizer(e, lib) for e in config.engines}
    cells = eval_cells(config)
    example_mode = "3" if 3 in config.modes else str(config.modes[0]) if config.modes else None
    ex_subject = config.subjects[0] if example_subject is None else example_subject
    n_sessions = len(config.modes) if config.sessions else 0
    total = (len(cells) + n_sessions) * len(config.subjects) * config.trials + len(config.ninapro)
    done = 0
    report = progress or (lambda d, t, m: None)
    out = ExperimentResults(results={}, library=lib)
    trials: list[dict[str, Any]] = []
    started = time.perf_counter()
    for manipulation, mode_name, sim_mode in cells:
        scenario = resolve_scenario(manipulation)
        for subject in config.subjects:
            for trial in range(config.trials):
                seed = config.seed + trial
                rec = simulate(scenario, subject=subject, seed=seed, mode=sim_mode)
                for engine, recognizer in recognizers.items():
                    trace = trace_master(rec, recognizer, lib, guard=config.guard)
                    trials.append(
                        {
                            "manipulation": manipulation,
                            "mode": mode_name,
                            "subject": subject,
                            "trial": trial,
                            "seed": seed,
                            "engine": engine,
                            "metrics": manipulation_metrics(trace, manipulation, performed),
                        }
                    )
                    is_example = mode_name in (example_mode, PISTOL)
                    if is_example and subject == ex_subject and trial == 0:
                        out.examples[(manipulation, engine)] = trace
                done += 1
                report(
                    done, total, f"{manipulation} mode {mode_name} subject {subject} trial {trial}"
                )
    summary: dict[str, dict[str, dict[str, Any]]] = {}
    for manipulation, mode_name, _ in cells:
        for engine in config.engines:
            cell = [
                t
                for t in trials
                if t["manipulation"] == manipulation
                and t["mode"] == mode_name
                and t["engine"] == engine
            ]
            summary.setdefault(mode_name, {}).setdefault(manipulation, {})[engine] = _summarise(
                cell
            )
    out.results["manipulation"] = {"summary": summary, "trials": trials}

    if config.sessions:
        out.results["recognition"] = _sessions(
            config, lib, performed, recognizers, simulate, report, done, total
        )
        done += n_sessions * len(config.subjects) * config.trials
    ninapro: list[dict[str, Any]] = []
    for path in config.ninapro:
        ninapro.append(ninapro_activations(path, lib, recognizers, config.guard))
        done += 1
        report(done, total, f"NinaPro {path}")
    out.results["ninapro"] = ninapro

    session = simulate(resolve_scenario("session"), subject=ex_subject, seed=config.seed, mode=3)
    out.results["latency"] = {e: _latency(lib, session, e) for e in config.engines}
    out.results["link"] = _link(session, lib, recognizers)
    out.results["elapsed_s"] = time.perf_counter() - started
    return out


def _sessions(
    config: EvalConfig,
    lib: GestureLibrary,
    performed: GestureLibrary,
    recognizers: dict[str, Recognizer],
    simulate: Callable[..., Recording],
    report: Progress,
    done: int,
    total: int,
) -> dict[str, Any]:
    from .glove.scenarios import resolve_scenario

    scenario = resolve_scenario("session")
    labels: dict[str, list[str]] = {e: [] for e in recognizers}
    got: dict[str, list[str | None]] = {e: [] for e in recognizers}
    counted: dict[str, list[bool]] = {e: [] for e in recognizers}
    frames = 0
    for mode in config.modes:
        for subject in config.subjects:
            for trial in range(config.trials):
                rec = simulate(scenario, subject=subject, seed=config.seed + trial, mode=mode)
                frames += len(rec)
                for engine, recognizer in recognizers.items():
                    trace = trace_master(rec, recognizer, lib, guard=config.guard)
                    labels[engine].extend(trace.labels.tolist())
                    got[engine].extend(trace.gestures)
                    counted[engine].extend(session_counted(trace, performed).tolist())
                done += 1
                report(done, total, f"session mode {mode} subject {subject} trial {trial}")
    return {
        "frames": frames,
        "engines": {
            e: ev.confusion(labels[e], got[e], lib.names, counted=counted[e]).as_dict()
            for e in recognizers
        },
    }


def ninapro_activations(
    path: str,
    lib: GestureLibrary,
    recognizers: dict[str, Recognizer],
    guard: GuardConfig | None = None,
) -> dict[str, Any]:
    """Replay a NinaPro recording through the master with each recogniser and count the
    commands it issued (:func:`handyman.evaluation.activations`): none are intended, so
    every one is a false activation."""
    from .glove.ninapro import load_ninapro

    rec = load_ninapro(path)
    result: dict[str, Any] = {"file": path, "frames": len(rec), "seconds": len(rec) / rec.rate}
    for engine, recognizer in recognizers.items():
        trace = trace_master(rec, recognizer, lib, guard=guard)
        act = ev.activations(trace.states, trace.manipulation, trace.rate)
        with_gesture = sum(g is not None for g in trace.gestures)
        result[engine] = {
            **act.as_dict(),
            "frames_with_gesture": with_gesture,
            "glove_mismatch": any(e == "glove_mismatch" for _, e in trace.events),
            "moved_dofs": [d for i, d in enumerate(ev.DOF_NAMES) if np.any(trace.sent[:, i])],
        }
    return result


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


# -- the thesis's claims, beside what we measure -----------------------------------------


def _claim(cid: str, thesis: str, measured: str, verdict: str, note: str) -> dict[str, str]:
    return {"id": cid, "thesis": thesis, "measured": measured, "verdict": verdict, "note": note}


def _pct(x: float) -> str:
    return f"{100 * x:.0f} %"


def compare_with_thesis(results: dict[str, Any]) -> list[dict[str, str]]:
    """The thesis's chapter 4 claims, each with our measured numbers, a verdict
    (``agrees``, ``partly`` or ``differs``, decided by the numbers) and a plain note on
    where and why we differ.

    Works on the ``results`` of :func:`run_experiments` plus ``config``; claims whose data
    were not run (no six-DoF mode, no pistol grip, one engine only) are left out.
    """
    summary = results["manipulation"]["summary"]
    claims: list[dict[str, str]] = []
    if not {"fuzzy", "command"} <= set(results["config"]["engines"]):
        return claims
    mode = "3" if "3" in summary else next((m for m in summary if m != PISTOL), None)
    if mode is not None:
        claims += _six_dof_claims(summary[mode], mode)
    if PISTOL in summary and "PG" in summary[PISTOL]:
        claims.append(_pistol_claim(summary[PISTOL]["PG"]))
    modes = [m for m in summary if m != PISTOL]
    if len(modes) > 1:
        per = {
            m: (
                sum(summary[m][t]["fuzzy"]["trials_with_performing_drift"] for t in summary[m]),
                sum(summary[m][t]["fuzzy"]["trials"] for t in summary[m]),
                float(np.mean([summary[m][t]["fuzzy"]["reach"] for t in summary[m]])),
            )
            for m in modes
        }
        same = len({d == 0 for d, _, _ in per.values()}) == 1
        reaches = [r for _, _, r in per.values()]
        claims.append(
            _claim(
                "same-gestures-all-modes",
                "The same six gestures serve two-, three- and five-finger modes with the "
                "same result.",
                "Fuzzy: "
                + "; ".join(
                    f"mode {m}: {d} of {n} trials drift while performing, reach {_pct(r)}"
                    for m, (d, n, r) in per.items()
                )
                + ".",
                "agrees" if same and max(reaches) - min(reaches) <= 0.1 else "partly",
                "Two-finger mode has no ZR (thesis 2.1), so it runs five types; the "
                "virtual operator performs the same postures in every mode.",
            )
        )
    link = results.get("link")
    if link:
        ours, raw = link["one_byte"], link["raw_sensors_8bit"]
        claims.append(
            _claim(
                "link-bandwidth",
                "The link needs about 8 kbit/s (thesis 2.1).",
                f"One byte per frame: {ours['payload_bps']:.0f} bit/s payload, "
                f"{ours['wire_bps']:.0f} bit/s with IPv4/UDP headers; streaming the "
                f"{raw['payload_bytes']} raw sensors would take {raw['wire_bps']:.0f} bit/s.",
                "partly",
                "Our payload is below 8 kbit/s and our wire rate above it: with one byte per "
                "datagram the 28 header bytes dominate (docs/thesis-notes.md, Bandwidth).",
            )
        )
    return claims


def _six_dof_claims(cells: dict[str, Any], mode: str) -> list[dict[str, str]]:
    types = [m for m in SIX_DOF if m in cells]
    fz = {m: cells[m]["fuzzy"] for m in types}
    cm = {m: cells[m]["command"] for m in types}

    def total(side: dict[str, Any], key: str) -> int:
        return int(sum(c[key] for c in side.values()))

    def avg(side: dict[str, Any], key: str) -> float:
        return float(np.mean([c[key] for c in side.values()]))

    n = total(fz, "trials")
    out = []
    any_f, perf_f = total(fz, "trials_with_drift"), total(fz, "trials_with_performing_drift")
    enter_f, leave_f = (
        total(fz, "trials_with_entering_drift"),
        total(fz, "trials_with_leaving_drift"),
    )
    peak_f = max(c["drift_peak_max"] for c in fz.values())
    out.append(
        _claim(
            "fuzzy-no-drift",
            "Fuzzy recognition: manipulating one DoF moves no other DoF (Figs. 4.1, 4.3; the "
            "other types 'show similar patterns').",
            f"Mode {mode}, {', '.join(types)}: an unintended DoF moved in {any_f} of {n} "
            f"trials: {perf_f} while the manipulation was performed, {enter_f} while the hand "
            f"moved into its posture, {leave_f} while it moved out; peak {peak_f:g} deg/mm.",
            "agrees" if any_f == 0 else "partly" if perf_f == 0 else "differs",
            ""
            if any_f == 0
            else "Between postures the fingers pass through another manipulation's posture, "
            "and the master, already holding the object, accepts that manipulation for a "
            "few frames; the offset then holds (Appendix C). The thesis's figures show the "
            "manipulation itself, where we measure none.",
        )
    )
    any_c, perf_c = total(cm, "trials_with_drift"), total(cm, "trials_with_performing_drift")
    enter_c, leave_c = (
        total(cm, "trials_with_entering_drift"),
        total(cm, "trials_with_leaving_drift"),
    )
    urec_c, urec_f = avg(cm, "unintended_recognition"), avg(fz, "unintended_recognition")
    out.append(
        _claim(
            "command-drift",
            "Command algorithm: manipulating one DoF drifts the other DoFs' commands "
            "(Figs. 4.2, 4.4).",
            f"Mode {mode}: an unintended DoF moved in {any_c} of {n} trials ({perf_c} while "
            f"performing, {enter_c} entering, {leave_c} leaving the posture), mean travel "
            f"{avg(cm, 'drift_total_sum'):.1f} deg/mm per trial, peak "
            f"{max(c['drift_peak_max'] for c in cm.values()):g}. While performing it "
            f"recognised another type on {100 * urec_c:.2f} % of frames (fuzzy "
            f"{100 * urec_f:.2f} %).",
            "agrees" if any_c >= n / 2 else "partly" if any_c else "differs",
            "The rate-only patterns read the fingers moving between postures as a "
            "manipulation, so most drift arises there. While a manipulation is performed "
            "they still switch type now and then, but the displacement processor measures "
            "each type from the frame its run starts (docs/thesis-notes.md), so a false type "
            "lasting a frame or two commands almost nothing: the thesis's drift shows here "
            "mostly as recognition, less as motion.",
        )
    )
    onset, later = avg(fz, "flicker_onset"), avg(fz, "flicker_later")
    offset = avg(fz, "onset_offset")
    with_offset = [m for m in types if fz[m]["onset_offset_max"] > 0]
    verdict = (
        "agrees" if onset > 1.5 * later else "partly" if onset > later or with_offset else "differs"
    )
    out.append(
        _claim(
            "jitter-at-start",
            "Fuzzy recognition jitters while the manipulation starts, then manipulates "
            "finely (Fig. 4.3); jitter was 'very low' overall.",
            f"Mode {mode}, fuzzy: the intended gesture drops out {onset:.2f}/s in the first "
            f"stroke and {later:.2f}/s in later ones; the command reverses "
            f"{avg(fz, 'jitter'):.2f}/s during steady motion "
            f"({avg(fz, 'jitter_unquantized'):.2f}/s before the link's quantizer). Before the "
            f"first stroke the intended DoF is already commanded by {offset:.1f} deg/mm on "
            f"average ({', '.join(with_offset) if with_offset else 'no type'}).",
            verdict,
            (
                "What starts badly here is not shaking but the entry: the move from the grasp "
                "into the manipulation posture moves the measuring joint and is recognised as "
                "the manipulation, so the command starts from an offset. "
                if with_offset
                else ""
            )
            + "Dropouts only pause the command (offsets hold), and the dead band and the "
            "quantizer's hysteresis remove reversals.",
        )
    )
    sd_f = [fz[m]["stroke_sd"] for m in types if fz[m]["stroke_sd"] is not None]
    sd_c = [cm[m]["stroke_sd"] for m in types if cm[m]["stroke_sd"] is not None]
    if sd_f and sd_c:
        f_sd, c_sd = float(np.mean(sd_f)), float(np.mean(sd_c))
        out.append(
            _claim(
                "command-repeatability",
                "The command algorithm had very good repeatability.",
                f"Mode {mode}: stroke-to-stroke SD of the peak command {c_sd:.2f} (command) "
                f"vs {f_sd:.2f} (fuzzy) deg/mm.",
                "agrees" if c_sd <= f_sd else "partly",
                ""
                if c_sd <= f_sd
                else (
                    "Both repeat within about one quantization step (2 deg, 1 mm). "
                    if max(c_sd, f_sd) <= 2.0
                    else ""
                )
                + "The command algorithm's false type switches restart the measuring "
                "baseline mid-stroke, which spreads its peaks.",
            )
        )
    reach_f, reach_c = avg(fz, "reach"), avg(cm, "reach")
    better = [m for m in types if fz[m]["reach"] > cm[m]["reach"] + 0.02]
    worse = [m for m in types if fz[m]["reach"] < cm[m]["reach"] - 0.02]
    offset_worse = [m for m in worse if fz[m]["onset_offset_max"] > 0]
    out.append(
        _claim(
            "range-of-motion",
            "The range of motion reached was better than with the original work; full range "
            "is not always achieved.",
            f"Mode {mode}: mean stroke peak {_pct(reach_f)} of the DoF's limit (fuzzy) vs "
            f"{_pct(reach_c)} (command); fuzzy better on {', '.join(better) or 'none'}, "
            f"worse on {', '.join(worse) or 'none'}.",
            "agrees"
            if reach_f > reach_c + 0.02
            else "differs"
            if reach_f < reach_c - 0.02
            else "partly",
            (
                f"Of the types where fuzzy falls short, {', '.join(offset_worse)} "
                f"{'starts' if len(offset_worse) == 1 else 'start'} from the entry offset "
                "(previous row), on the wrong side of zero. "
                if offset_worse
                else ""
            )
            + "Where the command algorithm falls short, its false type switches restart a "
            "stroke's measurement. The scenarios' 30-count strokes are sized to the link's "
            "range; the subject's glove gain and the 2-count dead band decide how close a "
            "clean stroke comes to the limit.",
        )
    )
    return out


def _pistol_claim(pg: dict[str, Any]) -> dict[str, str]:
    f, c = pg["fuzzy"], pg["command"]
    drift_free = f["trials_with_drift"] == 0 and c["trials_with_drift"] == 0
    command_better = c["follow"] > f["follow"] + 0.02 or (
        f["jitter"] + f["flicker"] > c["jitter"] + c["flicker"]
    )
    return _claim(
        "pistol-grip",
        "Pistol grip: no drift with either recogniser; the fuzzy one jitters and needs "
        "proper joint angles on entry; the command algorithm neither drifts nor jitters and "
        "is superior (Figs. 4.5, 4.6).",
        f"Drift in {f['trials_with_drift']} (fuzzy) and {c['trials_with_drift']} (command) "
        f"of {f['trials']} trials. Reversals {f['jitter']:.2f}/s vs {c['jitter']:.2f}/s, "
        f"dropouts {f['flicker']:.2f}/s vs {c['flicker']:.2f}/s. Trigger commanded before "
        f"the first pull: {f['onset_offset']:.1f} vs {c['onset_offset']:.1f} mm; the trigger "
        f"followed each pull by {_pct(f['follow'])} vs {_pct(c['follow'])} of its travel.",
        "agrees" if drift_free and command_better else "partly" if drift_free else "differs",
        "The master admits only PG in the pistol-grip states, so no other DoF can move "
        "there: no drift by construction. "
        + (
            "Our fuzzy PG does not shake; its problem is the entry the thesis warns about: "
            "the index finger flexing from the pistol grasp into the PG posture is recognised "
            "as a pull, so the trigger is already commanded before the first stroke and the "
            "pulls, which start from there, hardly move it."
            if f["onset_offset"] > 0 and f["follow"] < c["follow"]
            else ""
        ),
    )
