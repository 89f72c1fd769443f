"""The thesis's chapter 4 experiments, repeated over simulated subjects, trials and modes.

For every manipulation type (XR, XT, YR, YT, ZR, ZT and the pistol grip) the virtual
operator (:mod:`handyman.sim.operator`) performs the built-in single-manipulation
scenario (formation, grasp, ten strokes, release). The *same* recording is fed to the
master twice, once with each recogniser (fuzzy and the command algorithm), through the
master's real per-frame path (:class:`~handyman.edges.loops.runner.MasterLoop`: feature
extractor, recogniser in the current master state, state machine, displacement processor,
quantizer and link schedule). The metrics of :mod:`handyman.apps.evaluation` are taken on what
the master sends, per frame.

* Six-DoF types run in every requested finger mode (ZR not in two-finger mode, thesis 2.1).
* The pistol grip is a mode of its own: its grasp starts from standby (thesis 2.1, the
  master's table), and its scenario has no formation step, so it runs once whatever finger
  modes are requested.
* A speed sweep: each type again at fixed mean stroke speeds and amplitudes
  (``simulate_with_truth(..., stroke_speed=, amplitude=)``), scored on the frames the
  operator's ground truth says the manipulating joint moves, per direction.
* Following and entry, against the ground truth: per stroke, the command's change over
  gain × the measured joint's change in glove counts; the command before the first
  stroke in link quantizer steps.
* Mixed sessions (``sim://session``) give the recognition confusion matrix, whether each
  session reaches every manipulation of its mode, and recall pooled over static frames
  and moving frames (:func:`moving_frames`).
* Everyday movement (the ``everyday`` scenario, and NinaPro recordings of real everyday
  finger movements): no task gesture is intended, so every manipulation onset is false;
  also the longest state held with nothing recognised.
* Latency: the master's per-frame path with a real UDP send on 127.0.0.1.

Subjects: :data:`handyman.sim.operator.HELD_OUT_SUBJECTS` by default (nothing is
tuned on them); while that set is empty the design subjects stand in, and the results
say so (:func:`select_subjects`).

Seeds: trial ``k`` of every scenario uses ``seed + k``; the operator also seeds by
subject and mode, so every (scenario, subject, trial, mode) is a different, reproducible
recording.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..core.features import (
    ANGLE_INPUTS,
    FEATURE_NAMES,
    FeatureExtractor,
    compute_features,
    despike,
)
from ..core.master.guard import GuardConfig
from ..core.master.session import MasterSession, sensor_index_from_library
from ..core.recognizers import ENGINES, make_recognizer
from ..core.taskspace import MODE_DOFS, Dof, Mode
from ..edges.loops.runner import MasterLoop, recognize_with
from ..errors import HandymanError
from . import evaluation as ev

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from ..core.gestures import GestureLibrary
    from ..core.link.transport import Sender
    from ..core.recognizers.fuzzy import Recognizer
    from ..edges.glove.recording import Recording
    from ..sim.operator import Truth
    from ..sim.scenarios import Scenario

__all__ = [
    "MANIPULATIONS",
    "PISTOL",
    "SIX_DOF",
    "SPEED_TARGETS",
    "SPEED_TARGET_FRAMES",
    "SUBJECT_SETS",
    "SWEEPS",
    "EvalConfig",
    "ExperimentResults",
    "Progress",
    "SubjectSet",
    "Sweep",
    "Trace",
    "check_targets",
    "compare_with_thesis",
    "eval_cells",
    "everyday_metrics",
    "gesture_expected",
    "manipulation_metrics",
    "motion_threshold",
    "moving_floor",
    "moving_frames",
    "ninapro_activations",
    "run_experiments",
    "select_subjects",
    "session_counted",
    "session_metrics",
    "speed_target",
    "speed_target_frames",
    "sweep_tables",
    "trace_master",
    "truth_metrics",
]

SIX_DOF: tuple[str, ...] = ("XR", "XT", "YR", "YT", "ZR", "ZT")
MANIPULATIONS: tuple[str, ...] = (*SIX_DOF, "PG")
#: The pistol grip's mode name in results (the master's ``Mode.PISTOL``).
PISTOL = "pistol"
_PISTOL_SIM_MODE = 5  # the PG scenario has no formation step: any finger mode gives the same frames

#: ``progress(done, total, message)``: called after each unit of work.
Progress = Callable[[int, int, str], None]

#: The named subject sets of ``handyman eval --subjects``.
SUBJECT_SETS: tuple[str, ...] = ("held-out", "design", "all")
#: Recall a manipulation needs on its stroke frames, by mean stroke speed (issue 13):
#: (from, to, recall), counts/s, ``from <= v < to`` (the last band includes ``to``).
SPEED_TARGETS: tuple[tuple[float, float, float], ...] = ((20.0, 40.0, 0.75), (40.0, 300.0, 0.90))
#: Per band of :data:`SPEED_TARGETS`, the frames its recall is judged on: ``moving`` (every
#: stroke frame at the motion floor or faster) or ``visible`` (those on which the glove
#: already shows the stroke, :func:`handyman.apps.evaluation.visible_frames`). On moving frames
#: 0.90 is above what the glove can show at 40-150 counts/s (its ceiling, the share of
#: visible frames, is 0.77-0.89 there: ``docs/results.md``, "The glove's ceiling"), so the
#: faster band is judged on the frames a causal recogniser can see; the table also gives
#: recall on every moving frame.
SPEED_TARGET_FRAMES: tuple[str, ...] = ("moving", "visible")
#: A command that moved a DoF before the first stroke by more than this many link
#: quantizer steps entered with an offset.
ENTRY_TARGET_STEPS = 1.0
#: False manipulation onsets per minute of everyday movement a user tolerates.
ONSETS_TARGET_PER_MINUTE = 0.1
#: Longest state held with nothing recognised a user tolerates, s.
HOLD_TARGET_S = 10.0
#: Mixed sessions: recall pooled over static and moving frames needed.
SESSION_RECALL_TARGET = 0.95
#: Held frames after a stroke in which the command may still catch up, s.
SETTLE_S = 0.3
#: A claim resting on following (:func:`compare_with_thesis`) needs at least this share
#: of strokes followed; the target (:func:`check_targets`) is every stroke.
FOLLOW_SHARE_GATE = 0.8


@dataclass(frozen=True)
class Sweep:
    """One speed sweep preset: every type at each mean stroke speed and amplitude.

    Attributes:
        speeds: mean stroke speeds, counts/s.
        amplitudes: stroke amplitudes, counts.
        all_modes: run in every requested finger mode (else only the example mode, three
            fingers when requested).
        repetitions: out-and-back strokes per recording.
    """

    speeds: tuple[float, ...]
    amplitudes: tuple[float, ...]
    all_modes: bool
    repetitions: int = 3


#: ``handyman eval --sweep quick|full`` (``off`` runs none).
SWEEPS: dict[str, Sweep] = {
    "quick": Sweep((20.0, 30.0, 60.0, 150.0, 300.0), (30.0,), all_modes=False),
    "full": Sweep(
        (20.0, 25.0, 30.0, 40.0, 60.0, 100.0, 150.0, 200.0, 300.0),
        (15.0, 30.0, 60.0),
        all_modes=True,
    ),
}


def speed_target(speed: float) -> float | None:
    """The recall :data:`SPEED_TARGETS` asks for at mean stroke speed ``speed`` (counts/s),
    None outside the bands."""
    band = _speed_band(speed)
    return None if band is None else SPEED_TARGETS[band][2]


def speed_target_frames(speed: float) -> str | None:
    """The frames (:data:`SPEED_TARGET_FRAMES`) the target at ``speed`` is judged on."""
    band = _speed_band(speed)
    return None if band is None else SPEED_TARGET_FRAMES[band]


def _speed_band(speed: float) -> int | None:
    for i, (lo, hi, _) in enumerate(SPEED_TARGETS):
        if lo <= speed < hi or (speed == hi and hi == SPEED_TARGETS[-1][1]):
            return i
    return None


@dataclass(frozen=True)
class SubjectSet:
    """The simulated subjects a run scores.

    Attributes:
        subjects: built-in subject indices.
        name: ``held-out``, ``design``, ``all`` or ``list`` (given by number).
        note: why the set is not what was asked for (empty when it is).
    """

    subjects: tuple[int, ...]
    name: str
    note: str = ""


def select_subjects(spec: str) -> SubjectSet:
    """The subjects of ``--subjects SPEC``: ``held-out`` (the default: subjects nothing is
    tuned on), ``design``, ``all``, or a comma-separated list of indices.

    While :data:`~handyman.sim.operator.HELD_OUT_SUBJECTS` is empty, ``held-out`` falls
    back to the design subjects and says so in :attr:`SubjectSet.note`.

    Raises:
        ValueError: an unknown name, or an index outside the built-in subjects.
    """
    from ..sim.operator import DESIGN_SUBJECTS, HELD_OUT_SUBJECTS, N_SUBJECTS

    spec = spec.strip()
    if spec == "held-out":
        if HELD_OUT_SUBJECTS:
            return SubjectSet(tuple(HELD_OUT_SUBJECTS), "held-out")
        return SubjectSet(
            tuple(DESIGN_SUBJECTS),
            "design",
            "no held-out subjects are defined yet (HELD_OUT_SUBJECTS is empty): scored on "
            "the design subjects, which the recogniser may have been tuned on",
        )
    if spec == "design":
        return SubjectSet(tuple(DESIGN_SUBJECTS), "design")
    if spec == "all":
        return SubjectSet(tuple(range(N_SUBJECTS)), "all")
    try:
        subjects = tuple(dict.fromkeys(int(x) for x in spec.split(",")))
    except ValueError:
        raise ValueError(
            f"subjects must be {', '.join(SUBJECT_SETS)} or indices like 0,1,5; got {spec!r}"
        ) from None
    bad = [k for k in subjects if not 0 <= k < N_SUBJECTS]
    if bad:
        raise ValueError(f"subject {bad[0]} is not built in (0..{N_SUBJECTS - 1})")
    held = set(HELD_OUT_SUBJECTS)
    name = (
        "held-out"
        if held and set(subjects) <= held
        else "design"
        if not set(subjects) & held and set(subjects) <= set(DESIGN_SUBJECTS)
        else "list"
    )
    return SubjectSet(subjects, name)


def motion_threshold(library: GestureLibrary) -> float:
    """The rate (counts/s) at which the library's rules start to see motion: the smallest
    foot of the rate sets (the command algorithm's default threshold too)."""
    rate_var = library.inputs[len(ANGLE_INPUTS)]
    return float(min(abs(v) for mf in rate_var.mfs for v in (mf.params[0], mf.params[-1])))


def moving_floor(library: GestureLibrary, rate_hz: float) -> float:
    """The slowest intended joint speed (counts/s) on which a recogniser can be asked to
    see a manipulation: the larger of the estimator's motion floor (the slowest rate a
    joint at rest can reach, :func:`handyman.core.features.motion_floor`) and the library's
    :func:`motion_threshold` (below it no moving rate set fires)."""
    from ..core.features import motion_floor

    return max(motion_floor(rate_hz), motion_threshold(library))


def moving_frames(
    truth: Truth, manipulation: str, library: GestureLibrary, rate_hz: float
) -> NDArray[np.bool_]:
    """(n,) stroke frames on which every joint whose rate ``manipulation``'s rules test
    moves, by the operator's intent, at :func:`moving_floor` or faster
    (:func:`handyman.apps.evaluation.moving_frames`)."""
    from ..sim.operator import JOINTS

    motion = library.gestures[manipulation].motion
    if motion is None:
        raise ValueError(f"{manipulation!r} is not a manipulation gesture")
    cols = [JOINTS.index(j) for j in motion.rates]
    return ev.moving_frames(
        truth.phase, truth.joints[:, cols], rate_hz, moving_floor(library, rate_hz)
    )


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
            quantization; columns :data:`handyman.apps.evaluation.DOF_NAMES`.
        sent: (n, 7) the task position as sent on the link (quantized).
        bytes: (n,) the byte sent for each frame.
        features: (n, 22) the frames' features.
        latency: (n,) seconds spent in the master's per-frame path, or None.
        measured: (n, 7) raw glove count of the joint each DoF is measured on (the
            displacement processor's input), or None.
        events: the guard's reports, (frame index, event name) in order
            (:class:`~handyman.core.master.guard.GuardEvent`: ``armed``, ``glove_mismatch``, ...).
        engaged: (n,) the manipulation whose command followed its joint on the frame
            (the guard's clutch engaged), None on other frames.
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
    measured: NDArray[np.float64] | None = None
    events: tuple[tuple[int, str], ...] = ()
    engaged: tuple[str | None, ...] = ()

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
        guard: the master's guard (default :class:`~handyman.core.master.guard.GuardConfig`: on).
    """
    recognizer.reset()
    index = sensor_index_from_library(library, recording.sensors)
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
    engaged: list[str | None] = []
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
        engaged.append(None if out.engaged is None else out.engaged.value)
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
        measured=np.stack(
            [recording.raw[:, index[d]] if d in index else np.zeros(n) for d in dofs], axis=1
        ).astype(np.float64),
        events=tuple(events),
        engaged=tuple(engaged),
    )


# -- one trial ---------------------------------------------------------------------------


def _direction_and_limit(dof: Dof, outward: int) -> tuple[int, float]:
    """Which way the command moves when the measuring joint moves ``outward``, and the
    DoF's saturation that way."""
    from ..core.master.displacement import DEFAULT_DOF_SETTINGS

    s = DEFAULT_DOF_SETTINGS[dof]
    direction = 1 if outward * s.gain > 0 else -1
    return direction, (s.upper if direction > 0 else -s.lower)


def truth_metrics(
    trace: Trace, truth: Truth, manipulation: str, library: GestureLibrary
) -> dict[str, Any]:
    """The metrics of one trial of ``manipulation`` that need the operator's ground truth:
    recall on its moving frames (:func:`moving_frames`; per direction; a frame is
    recognised when its gesture is the manipulation and the master runs that
    manipulation), follow per stroke, and the entry offset in link quantizer steps
    (:mod:`handyman.apps.evaluation`).

    Gains and limits are :data:`handyman.core.master.displacement.DEFAULT_DOF_SETTINGS` (what the
    master runs with), the measured joint the library's (``trace.measured``).
    """
    from ..core.link.codec import STEP
    from ..core.master.displacement import DEFAULT_DOF_SETTINGS

    if trace.measured is None:
        raise ValueError("the trace has no measured joint counts")
    dof = Dof(manipulation)
    k = ev.DOF_NAMES.index(manipulation)
    s = DEFAULT_DOF_SETTINGS[dof]
    mine = (truth.stroke >= 0) & (trace.labels == manipulation)  # (n,)
    stroke = np.where(mine, truth.stroke, -1)
    first = np.flatnonzero(mine)
    # the joint's counts without the glove's one-sample spikes: a spike is no joint motion
    counts = despike(trace.measured[:, k : k + 1])[:, 0].astype(np.float64)  # (n,)
    fol = ev.follow(
        trace.sent[:, k],
        counts,
        stroke,
        truth.phase,
        gain=s.gain,
        lower=s.lower,
        upper=s.upper,
        settle=round(SETTLE_S * trace.rate),
        min_change=STEP[dof],
    )
    # a frame counts as recognised when the master's command follows the manipulation's
    # joint on it (the guard's clutch engaged): a gesture reported but not (yet) committed
    # to, by a dwell say, commands nothing
    committed = list(trace.engaged)
    moving = moving_frames(truth, manipulation, library, trace.rate)
    visible = ev.visible_frames(moving & (trace.labels == manipulation), stroke, counts)
    return {
        "moving_recall": ev.moving_recall(
            committed, trace.labels, truth.phase, manipulation, moving
        ).as_dict(),
        "visible_recall": ev.moving_recall(
            committed, trace.labels, truth.phase, manipulation, visible
        ).as_dict(),
        "follow": fol.as_dict(),
        "entry_offset_steps": ev.entry_offset(
            trace.sent[:, k], int(first[0]) if len(first) else len(trace), STEP[dof]
        ),
    }


def manipulation_metrics(
    trace: Trace, manipulation: str, library: GestureLibrary, truth: Truth | None = None
) -> dict[str, Any]:
    """Every metric of one trial in which the operator performs ``manipulation``.

    The frames labelled ``manipulation`` are the ones the operator performs it on; steady
    motion is taken on the rate of the joint the DoF is measured on. With the operator's
    ``truth``, also :func:`truth_metrics`.
    """
    motion = library.gestures[manipulation].motion
    if motion is None:
        raise ValueError(f"{manipulation!r} is not a manipulation gesture")
    k = ev.DOF_NAMES.index(manipulation)
    active = trace.labels == manipulation  # (n,)
    rate = trace.features[:, FEATURE_NAMES.index(f"D_{motion.measured_on}")]
    idx = np.flatnonzero(active)
    end = int(idx[-1]) + 1 if len(idx) else 0
    first_active = int(idx[0]) if len(idx) else 0
    frame = np.arange(len(trace))
    # With the truth, steady motion starts at the first stroke: the labelled frames begin
    # while the hand still settles into the posture (overshoot, the rate's release window),
    # motion that is not a stroke of the manipulation.
    performing = active
    if truth is not None:
        begun = np.flatnonzero(active & (truth.stroke >= 0))
        performing = active & (frame >= (begun[0] if len(begun) else end))
    steady = ev.steady_motion(rate, threshold=motion_threshold(library), active=performing)
    # Outward is the library's direction, not the first motion seen: the labelled frames
    # begin while the rate still carries the tail of the move into the posture, which can
    # run the other way (the pistol grip's index straightening before its first pull).
    outward = motion.direction(motion.measured_on)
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
        **({} if truth is None else truth_metrics(trace, truth, manipulation, library)),
    }


# -- the grid ----------------------------------------------------------------------------


@dataclass(frozen=True)
class EvalConfig:
    """What ``handyman eval`` runs.

    Attributes:
        subjects: built-in subject indices; empty (the default) for
            :func:`select_subjects` of ``held-out``.
        trials: trials per subject and scenario.
        modes: finger modes for the six-DoF types (2, 3, 5).
        seed: base seed; trial k uses ``seed + k``.
        engines: recognisers compared.
        ninapro: NinaPro ``.mat`` files to replay.
        sessions: also run the mixed ``session`` scenario for the confusion matrix.
        fit: the simulated gloves' misfit factor (``sim://...&fit=``; 1 = as built in).
        library: where the recognisers' library came from (recorded; the library itself
            is :func:`run_experiments`'s ``library``), None for the shipped one.
        subject_set: which set ``subjects`` is (:attr:`SubjectSet.name`); empty (the
            default) to work it out from ``subjects``.
        subject_note: why the set is not the one asked for, or "".
        sweep: the speed sweep preset (:data:`SWEEPS`) or ``"off"``.
        everyday: the everyday-movement scenario (a built-in name or a ``.toml`` path),
            or None for none.
        everyday_minutes: how much everyday movement to run, minutes, over the subjects
            in turn.
        guard: the master's guard in every run.
    """

    subjects: tuple[int, ...] = ()
    trials: int = 2
    modes: tuple[int, ...] = (2, 3, 5)
    seed: int = 7
    engines: tuple[str, ...] = ENGINES
    ninapro: tuple[str, ...] = ()
    sessions: bool = True
    fit: float = 1.0
    library: str | None = None
    subject_set: str = ""
    subject_note: str = ""
    sweep: str = "quick"
    everyday: str | None = "everyday"
    everyday_minutes: float = 20.0
    guard: GuardConfig = field(default_factory=GuardConfig)

    def __post_init__(self) -> None:
        if not self.subjects:
            chosen = select_subjects("held-out")
            object.__setattr__(self, "subjects", chosen.subjects)
            object.__setattr__(self, "subject_set", self.subject_set or chosen.name)
            object.__setattr__(self, "subject_note", self.subject_note or chosen.note)
        elif not self.subject_set:
            spec = ",".join(map(str, self.subjects))
            object.__setattr__(self, "subject_set", select_subjects(spec).name)
        if self.sweep != "off" and self.sweep not in SWEEPS:
            raise ValueError(f"sweep must be off, {', '.join(SWEEPS)}; got {self.sweep!r}")
        if not self.everyday_minutes >= 0:
            raise ValueError(f"everyday_minutes must be >= 0, got {self.everyday_minutes}")

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "subjects": list(self.subjects),
            "subject_set": self.subject_set,
            "subject_note": self.subject_note,
            "trials": self.trials,
            "modes": list(self.modes),
            "seed": self.seed,
            "engines": list(self.engines),
            "ninapro": list(self.ninapro),
            "sessions": self.sessions,
            "fit": self.fit,
            "library": self.library,
            "sweep": self.sweep,
            "everyday": self.everyday,
            "everyday_minutes": self.everyday_minutes,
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
    sample = trials[0]["metrics"]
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
        **(_summarise_truth([t["metrics"] for t in trials]) if "follow" in sample else {}),
    }


def _pooled_follow(follows: list[dict[str, Any]], direction: int | None = None) -> float | None:
    """Share of the measured strokes followed, pooled over trials."""
    got = [
        f >= x["target"]
        for x in follows
        for f, d in zip(x["follow"], x["direction"], strict=True)
        if f is not None and (direction is None or d == direction)
    ]
    return float(np.mean(got)) if got else None


def _summarise_truth(metrics: list[dict[str, Any]]) -> dict[str, Any]:
    """Aggregate :func:`truth_metrics` over the trials of one cell (strokes and frames
    pooled)."""
    follows = [m["follow"] for m in metrics]
    rec = sum(
        (ev.MovingRecall(*(m["moving_recall"][k] for k in _RECALL_FIELDS)) for m in metrics),
        ev.MovingRecall(0, 0, 0, 0, 0, 0),
    )
    medians = [f for x in follows for f in x["follow"] if f is not None]
    return {
        "moving_recall": rec.recall,
        "moving_recall_out": rec.recall_out,
        "moving_recall_back": rec.recall_back,
        "follow_fraction": _pooled_follow(follows),
        "follow_fraction_out": _pooled_follow(follows, 1),
        "follow_fraction_back": _pooled_follow(follows, -1),
        "follow_median": float(np.median(medians)) if medians else None,
        "strokes_measured": int(sum(x["measured"] for x in follows)),
        "strokes_saturated": int(sum(x["saturated"] for x in follows)),
        "trials_saturated_before_first": int(sum(x["saturated_first"] for x in follows)),
        "entry_offset_steps": float(np.mean([m["entry_offset_steps"] for m in metrics])),
        "entry_offset_steps_max": float(max(m["entry_offset_steps"] for m in metrics)),
    }


_RECALL_FIELDS = ("frames", "hits", "frames_out", "hits_out", "frames_back", "hits_back")


def _latency(library: GestureLibrary, recording: Recording, engine: str) -> dict[str, Any]:
    """Per-frame master latency with real UDP sends to a socket on 127.0.0.1."""
    from ..edges.net.udp import UdpReceiver, UdpSender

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
    from ..core.gestures import load_library
    from ..sim.operator import simulate_with_truth
    from ..sim.scenarios import resolve_scenario

    lib = library if library is not None else load_library()
    performed = operator_library if operator_library is not None else lib

    def simulate(scenario: Scenario, **kw: Any) -> tuple[Recording, Truth]:
        return simulate_with_truth(scenario, library=performed, fit=config.fit, **kw)

    recognizers = {e: make_recognizer(e, lib) for e in config.engines}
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
    trials: list[dict[str, Any]] = []
    started = time.perf_counter()
    for manipulation, mode_name, sim_mode in cells:
        scenario = resolve_scenario(manipulation)
        for subject in config.subjects:
            for trial in range(config.trials):
                seed = config.seed + trial
                rec, truth = simulate(scenario, subject=subject, seed=seed, mode=sim_mode)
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
                            "metrics": manipulation_metrics(trace, manipulation, performed, truth),
                        }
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
                if t["manipulation"] == manipulation
                and t["mode"] == mode_name
                and t["engine"] == engine
            ]
            summary.setdefault(mode_name, {}).setdefault(manipulation, {})[engine] = _summarise(
                cell
            )
    out.results["manipulation"] = {"summary": summary, "trials": trials}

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
    out.results["latency"] = {e: _latency(lib, session, e) for e in config.engines}
    out.results["link"] = _link(session, lib, recognizers)
    out.results["elapsed_s"] = time.perf_counter() - started
    return out


class _Counter:
    """Counts finished units of work and reports each to a :data:`Progress` callback."""

    def __init__(self, progress: Progress | None, total: int) -> None:
        self.progress = progress
        self.total = total
        self.done = 0

    def step(self, what: str) -> None:
        self.done += 1
        if self.progress is not None:
            self.progress(self.done, self.total, what)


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
    from ..sim.scenarios import resolve_scenario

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
        follows: dict[str, list[dict[str, Any]]] = {e: [] for e in recognizers}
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
                recall[e] += ev.MovingRecall(*(got["moving_recall"][k] for k in _RECALL_FIELDS))
                visible[e] += ev.MovingRecall(*(got["visible_recall"][k] for k in _RECALL_FIELDS))
                follows[e].append(got["follow"])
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
                "strokes_saturated": int(sum(f["saturated"] for f in follows[e])),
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
            k = ev.DOF_NAMES.index(m)
            counts = despike(trace.measured[:, k : k + 1])[:, 0]  # (n,) without spikes
            visible |= ev.visible_frames(mine, stroke, counts)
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
    from ..sim.scenarios import resolve_scenario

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
        "moved_dofs": [d for i, d in enumerate(ev.DOF_NAMES) if np.any(trace.sent[:, i])],
    }


def _everyday_plan(
    config: EvalConfig, simulate: Callable[..., tuple[Recording, Truth]]
) -> tuple[Scenario | None, list[tuple[int, int, int]], str]:
    """The everyday scenario, the (subject, seed, mode) recordings that make up
    ``config.everyday_minutes`` (subjects in turn, seeds counting up), and why it is
    skipped when it is."""
    from ..sim.scenarios import resolve_scenario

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
    from ..edges.glove.ninapro import load_ninapro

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
    return [_gate(c, results) for c in claims]


#: Which features each claim rests on (:func:`_broken`): a claim is never "agrees" while
#: one of them does not work, whatever its own numbers say.
_CLAIM_FEATURES: dict[str, tuple[str, ...]] = {
    "fuzzy-no-drift": ("recall",),
    "jitter-at-start": ("entry",),
    "range-of-motion": ("follow",),
    "pistol-grip": ("pg",),
    "same-gestures-all-modes": ("follow", "recall"),
}


def _broken(results: dict[str, Any], feature: str) -> tuple[list[str], bool]:
    """What does not work of ``feature`` with the fuzzy engine (plain phrases), and
    whether it fails outright (nothing followed, a limit reached before the first
    stroke)."""
    summary = results["manipulation"]["summary"]
    six = [(mode, m, cells[m]["fuzzy"]) for mode, cells in summary.items() if mode != PISTOL
           for m in cells if "fuzzy" in cells[m]]  # fmt: skip
    out: list[str] = []
    severe = False
    if feature == "follow":
        for mode, m, c in six:
            f = c.get("follow_fraction")
            if f is not None and f < FOLLOW_SHARE_GATE:
                out.append(f"{m} mode {mode} follows {_pct(f)} of strokes")
                severe = severe or f == 0.0
            if c.get("trials_saturated_before_first"):
                # its reach is the limit it entered at, not strokes followed
                out.append(
                    f"{m} mode {mode} sits at its limit before the first stroke in "
                    f"{c['trials_saturated_before_first']} of {c['trials']} trials"
                )
    elif feature == "entry":
        for mode, m, c in six:
            if c.get("entry_offset_steps_max", 0.0) > ENTRY_TARGET_STEPS:
                out.append(f"{m} mode {mode} enters {c['entry_offset_steps_max']:g} steps off")
    elif feature == "recall":
        sweep = results.get("sweep")
        if sweep and sweep["verdict"]["fuzzy"]["below_target"]:
            v = sweep["verdict"]["fuzzy"]
            w = v["worst"]
            out.append(
                f"{v['below_target']} of {v['rows']} speed-sweep cells miss their recall "
                f"target (worst {w['type']} at {w['speed']:g} counts/s)"
            )
    elif feature == "pg":
        pg = summary.get(PISTOL, {}).get("PG", {}).get("fuzzy")
        if pg is not None and "follow_fraction" in pg:
            f = pg["follow_fraction"]
            if f is None or f < FOLLOW_SHARE_GATE:
                out.append(f"the trigger follows {_pct(f or 0.0)} of pulls and releases")
                severe = severe or not f
            if pg["trials_saturated_before_first"]:
                out.append(
                    f"it sits at its limit before the first pull in "
                    f"{pg['trials_saturated_before_first']} of {pg['trials']} trials"
                )
                severe = True
    return out, severe


def _gate(claim: dict[str, str], results: dict[str, Any]) -> dict[str, str]:
    """Cap ``claim``'s verdict while a feature it rests on does not work."""
    reasons: list[str] = []
    severe = False
    for feature in _CLAIM_FEATURES.get(claim["id"], ()):
        r, s = _broken(results, feature)
        reasons += r
        severe = severe or s
    if not reasons:
        return claim
    verdict = claim["verdict"]
    if severe:
        verdict = "differs"
    elif verdict == "agrees":
        verdict = "partly"
    head = f"Not '{claim['verdict']}'" if verdict != claim["verdict"] else "What does not work"
    note = f"{head}: " + "; ".join(reasons) + "."
    return {**claim, "verdict": verdict, "note": (note + " " + claim["note"]).strip()}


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


# -- the targets a user needs (issue 13), beside what we measure --------------------------


def _target(
    tid: str, target: str, measured: str, met: bool | None, note: str = ""
) -> dict[str, Any]:
    verdict = "not run" if met is None else "met" if met else "not met"
    return {"id": tid, "target": target, "measured": measured, "verdict": verdict, "note": note}


def _fmt(x: float | None, digits: int = 2) -> str:
    return "–" if x is None else f"{x:.{digits}f}"


def check_targets(results: dict[str, Any]) -> list[dict[str, Any]]:
    """What a user needs (issue 13's table), each with the fuzzy engine's measured value
    (the command algorithm's beside it) and ``met``, ``not met`` or ``not run``.

    Works on the ``results`` of :func:`run_experiments` plus ``config``. The note says
    when the subjects were not the held-out ones.
    """
    cfg = results["config"]
    engines = cfg["engines"]
    held = cfg.get("subject_set") == "held-out"
    where = (
        ""
        if held
        else (
            f"Scored on the {cfg.get('subject_set', 'given')} subjects, not held-out ones"
            + (f" ({cfg['subject_note']})" if cfg.get("subject_note") else "")
            + ": not evidence for operators nothing was tuned to."
        )
    )
    out: list[dict[str, Any]] = []
    if "fuzzy" not in engines:
        return out
    summary = results["manipulation"]["summary"]
    bands = ", ".join(
        f">= {r:.2f} at {lo:g}-{hi:g} counts/s on {f} frames"
        for (lo, hi, r), f in zip(SPEED_TARGETS, SPEED_TARGET_FRAMES, strict=True)
    )
    stated = ", ".join(f">= {r:.2f} at {lo:g}-{hi:g} counts/s" for lo, hi, r in SPEED_TARGETS)

    sweep = results.get("sweep")
    if sweep:

        def sweep_text(e: str, key: str) -> str:
            v = sweep[key][e]
            w = v["worst"]
            worst = (
                ""
                if w is None
                else f"; worst {w['type']} mode {w['mode']}, {w['amplitude']:g} counts at "
                f"{w['speed']:g} counts/s ({w['frames']} frames): out {_fmt(w['recall_out'])}, "
                f"back {_fmt(w['recall_back'])} (target {w['target']:.2f})"
            )
            return f"{e}: {v['below_target']} of {v['rows']} cells below target{worst}"

        ceilings = [
            c
            for row in sweep["by_speed"].values()
            for c, v in zip(row["fuzzy"]["ceiling"], sweep["speeds"], strict=True)
            if c is not None and speed_target_frames(v) == "visible"
        ]
        ceiling = (
            f" The glove shows {min(ceilings):.2f}-{max(ceilings):.2f} of the moving frames in "
            "the visible band's cells (its ceiling)."
            if ceilings
            else ""
        )
        out.append(
            _target(
                "speed-sweep",
                "Recall, each direction, every type and amplitude: "
                f"{bands} (visible: the glove's reading has left the stroke's start).",
                "; ".join(sweep_text(e, "verdict") for e in engines)
                + f" (sweep {sweep['preset']}).",
                sweep["verdict"]["fuzzy"]["below_target"] == 0,
                where,
            )
        )
        if "verdict_moving" in sweep:
            out.append(
                _target(
                    "speed-sweep-moving",
                    f"As issue 13 states it, on every moving frame: {stated}.",
                    "; ".join(sweep_text(e, "verdict_moving") for e in engines) + "." + ceiling,
                    sweep["verdict_moving"]["fuzzy"]["below_target"] == 0,
                    where,
                )
            )
    else:
        out.append(_target("speed-sweep", f"Recall: {bands}.", "not run", None))

    six = [(mode, m, cells[m]) for mode, cells in summary.items() if mode != PISTOL
           for m in cells]  # fmt: skip
    if six:
        perf = {e: sum(c[e]["trials_with_performing_drift"] for _, _, c in six) for e in engines}
        n = sum(c["fuzzy"]["trials"] for _, _, c in six)
        out.append(
            _target(
                "no-drift-while-performing",
                "No unintended DoF moves while a manipulation is performed, in every trial.",
                "; ".join(f"{e}: {perf[e]} of {n} trials" for e in engines) + ".",
                perf["fuzzy"] == 0,
                where,
            )
        )
    cells = [(mode, m, c) for mode, per in summary.items() for m, c in per.items()]
    if cells and "entry_offset_steps_max" in cells[0][2]["fuzzy"]:
        worst = {e: max(cells, key=lambda x: x[2][e]["entry_offset_steps_max"]) for e in engines}
        bad = [f"{m} mode {mode}" for mode, m, c in cells
               if c["fuzzy"]["entry_offset_steps_max"] > ENTRY_TARGET_STEPS]  # fmt: skip
        out.append(
            _target(
                "entry-offset",
                f"The move into the manipulation posture commands at most "
                f"{ENTRY_TARGET_STEPS:g} link quantizer step, every type.",
                "; ".join(
                    f"{e}: largest {worst[e][2][e]['entry_offset_steps_max']:g} steps "
                    f"({worst[e][1]} mode {worst[e][0]})"
                    for e in engines
                )
                + (f"; fuzzy over the limit: {', '.join(bad)}." if bad else "."),
                not bad,
                where,
            )
        )
        follow_bad = [
            f"{m} mode {mode} ({_pct(c['fuzzy']['follow_fraction'] or 0.0)})"
            for mode, m, c in cells
            if m != "PG" and (c["fuzzy"]["follow_fraction"] or 0.0) < 1.0
        ]
        six_cells = [x for x in cells if x[1] != "PG"]
        if six_cells:
            out.append(
                _target(
                    "follow",
                    f"Every stroke, both directions, followed: commanded change >= "
                    f"{_pct(ev.FOLLOW_TARGET)} of gain × the measured joint's change "
                    "(six-DoF types).",
                    "; ".join(
                        f"{e}: strokes followed "
                        + _pct(
                            float(
                                np.mean([c[e]["follow_fraction"] or 0.0 for _, _, c in six_cells])
                            )
                        )
                        + " on average over the cells"
                        for e in engines
                    )
                    + (
                        f"; fuzzy short of every stroke: {', '.join(follow_bad)}."
                        if follow_bad
                        else "."
                    ),
                    not follow_bad,
                    where,
                )
            )
    pg = summary.get(PISTOL, {}).get("PG")
    if pg and "follow_fraction" in pg["fuzzy"]:

        def pg_text(e: str) -> str:
            c = pg[e]
            return (
                f"{e}: {_pct(c['follow_fraction'] or 0.0)} of strokes followed (pulls "
                f"{_pct(c['follow_fraction_out'] or 0.0)}, releases "
                f"{_pct(c['follow_fraction_back'] or 0.0)}), median follow "
                f"{_fmt(c['follow_median'])}, at the limit before the first pull in "
                f"{c['trials_saturated_before_first']} of {c['trials']} trials"
            )

        f = pg["fuzzy"]
        out.append(
            _target(
                "pg-follow",
                f"The trigger follows each pull and release (>= {_pct(ev.FOLLOW_TARGET)} of "
                "gain × the index finger's change) and is not at its limit before the first "
                "pull.",
                "; ".join(pg_text(e) for e in engines) + ".",
                f["follow_fraction"] == 1.0 and f["trials_saturated_before_first"] == 0,
                where,
            )
        )
    sessions = results.get("sessions")
    if sessions:

        def session_text(e: str) -> str:
            a = sessions["summary"][e]["all"]
            return (
                f"{e}: {a['reaching_all']} of {a['sessions']} sessions reach every "
                f"manipulation, pooled recall {_fmt(a.get('recall_visible'), 3)} on static "
                f"and visible frames ({_fmt(a['recall'], 3)} on static and every moving frame)"
            )

        a = sessions["summary"]["fuzzy"]["all"]
        judged = a.get("recall_visible")
        out.append(
            _target(
                "sessions",
                f"Mixed sessions in modes {', '.join(map(str, cfg['modes']))}: every session "
                f"reaches every manipulation of its mode; recall over static frames and the "
                f"moving frames the glove shows >= {SESSION_RECALL_TARGET:.2f} (issue 13 asks "
                "it over every moving frame: see the speed sweep's ceiling).",
                "; ".join(session_text(e) for e in engines) + ".",
                a["reaching_all"] == a["sessions"]
                and judged is not None
                and judged >= SESSION_RECALL_TARGET,
                where,
            )
        )
    everyday = results.get("everyday") or {}
    target_text = (
        f"Everyday movement: <= {ONSETS_TARGET_PER_MINUTE:g} false manipulation onsets per "
        f"minute over >= 20 minutes, no state held > {HOLD_TARGET_S:g} s with nothing "
        "recognised."
    )
    if "summary" in everyday:

        def everyday_text(e: str) -> str:
            x = everyday["summary"][e]
            return (
                f"{e}: {x['onsets']} onsets ({x['per_minute']:.2f}/min), longest hold "
                f"{x['longest_hold_s']:.1f} s"
            )

        x = everyday["summary"]["fuzzy"]
        out.append(
            _target(
                "everyday",
                target_text,
                f"{everyday['minutes']:.1f} min of {everyday['scenario']!r}: "
                + "; ".join(everyday_text(e) for e in engines)
                + ".",
                x["per_minute"] <= ONSETS_TARGET_PER_MINUTE
                and x["longest_hold_s"] <= HOLD_TARGET_S
                and everyday["minutes"] >= 20.0,
                " ".join(
                    p
                    for p in (
                        where,
                        ""
                        if everyday["minutes"] >= 20.0
                        else f"Only {everyday['minutes']:.1f} min were run: not met by rule.",
                    )
                    if p
                ),
            )
        )
    else:
        out.append(_target("everyday", target_text, everyday.get("skipped", "not run"), None))
    for item in results.get("ninapro", []):
        f = item["fuzzy"]
        out.append(
            _target(
                "ninapro",
                f"A real CyberGlove recording of everyday movement: <= "
                f"{ONSETS_TARGET_PER_MINUTE:g} false manipulation onsets per minute, no state "
                f"held > {HOLD_TARGET_S:g} s with nothing recognised.",
                f"{Path(item['file']).name} ({item['seconds'] / 60:.1f} min): "
                + "; ".join(
                    f"{e}: {item[e]['onsets']['onsets']} onsets "
                    f"({item[e]['onsets']['per_minute']:.2f}/min), longest hold "
                    f"{item[e]['longest_hold']['seconds']:.1f} s"
                    for e in engines
                )
                + ".",
                f["onsets"]["per_minute"] <= ONSETS_TARGET_PER_MINUTE
                and f["longest_hold"]["seconds"] <= HOLD_TARGET_S,
            )
        )
    return out
