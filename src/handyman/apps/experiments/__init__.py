"""The thesis's chapter 4 experiments, repeated over simulated subjects, trials and modes.

For every manipulation type (XR, XT, YR, YT, ZR, ZT and the pistol grip) the virtual
operator (:mod:`handyman.sim.operator`) performs the built-in single-manipulation
scenario (formation, grasp, ten strokes, release). The *same* recording is fed to the
master twice, once with each recogniser (fuzzy and the command algorithm), through the
master's real per-frame path (:class:`~handyman.core.master.pipeline.MasterPipeline` in a
:class:`~handyman.edges.loops.runner.MasterLoop`: feature extractor, recogniser in the
current master state, guard, state machine, displacement processor, quantizer and link
schedule), recorded frame by frame by :class:`TraceRecorder`. The metrics of
:mod:`handyman.apps.evaluation` are taken on what the master sends, per frame.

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

The package, one concept per module: :mod:`.config` (what runs: types, subject sets, sweep
presets, target thresholds, :class:`EvalConfig`), :mod:`.trace` (one master run, frame
by frame), :mod:`.truth` (one trial against the ground truth), :mod:`.grid`
(:func:`run_experiments`), :mod:`.sweep`, :mod:`.sessions`, :mod:`.everyday` (and NinaPro),
:mod:`.claims` (the thesis's) and :mod:`.targets` (a user's). Which frames count for which
gesture is :mod:`handyman.apps.evaluation.expected` (calibration and the coach use it too);
its names are re-exported here.
"""

from __future__ import annotations

from ..evaluation.expected import (
    gesture_expected,
    motion_threshold,
    moving_floor,
    moving_frames,
    session_counted,
)
from .claims import compare_with_thesis
from .config import (
    MANIPULATIONS,
    PISTOL,
    SIX_DOF,
    SPEED_TARGET_FRAMES,
    SPEED_TARGETS,
    SUBJECT_SETS,
    SWEEPS,
    EvalConfig,
    Progress,
    SubjectSet,
    Sweep,
    eval_cells,
    select_subjects,
    speed_target,
    speed_target_frames,
)
from .everyday import everyday_metrics, ninapro_activations
from .grid import ExperimentResults, run_experiments
from .sessions import session_metrics
from .sweep import sweep_tables
from .targets import check_targets
from .trace import Trace, TraceRecorder, trace_master
from .truth import manipulation_metrics, truth_metrics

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
    "TraceRecorder",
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
