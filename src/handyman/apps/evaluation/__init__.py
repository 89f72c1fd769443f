"""Metrics of the thesis's experiments (chapter 4), as pure functions on per-frame arrays.

Each function takes what one run of the master produced, frame by frame, and returns a
small frozen result with :meth:`as_dict` for ``results.json``. Nothing here runs the
master, reads a file or plots: :mod:`handyman.apps.experiments` produces the arrays,
:mod:`handyman.apps.report` shows the numbers.

Definitions (units: task values in deg or mm, as on the link; time from the frame rate):

* **Drift** in an unintended DoF (thesis 4: "manipulation in one DoF had drifting of
  other DoF commands"): its *total* commanded travel ``Σ|v[k+1] − v[k]|``, its *peak*
  ``max|v|``, and the *fraction* of frames on which any unintended DoF is not zero.
* **Steady motion**: frames on which the operator's measuring joint moves at least at the
  recognisers' motion threshold in one direction, in runs of at least
  :data:`MIN_RUN_FRAMES` frames.
* **Jitter**: sign changes of the commanded displacement's frame-to-frame increments
  (zero increments skipped) within runs of steady motion, per second of steady motion.
  A command that follows the hand one way never changes sign; one that shakes does.
* **Flicker**: times per second of steady motion the recognised gesture leaves the
  intended one (thesis Fig. 4.3's "jitter while starting the manipulation").
* **Strokes**: an outward run of steady motion, up to the next outward run; the stroke's
  *peak* is the farthest the intended DoF's command got in the direction of motion.
  **Range of motion** is the largest and the mean stroke peak (and their share of the
  DoF's limit); **repeatability** the spread of stroke peaks (within a trial) and of trial
  means (across trials).
* **Recognition**: a confusion matrix of labelled gesture against recognised gesture (or
  none), with precision and recall per gesture.
* **Activations**: commands the master issued (entering a formation, a grasp, a
  manipulation, or changing the manipulation type), per minute.
* **Link**: payload and on-the-wire bit rates of one-byte datagrams; latency percentiles.

Against the operator's ground truth (``handyman.sim.operator.Truth``: phase and stroke
number per frame), not against the recognisers' own rate features:

* **Moving frames** (:func:`moving_frames`): the frames inside a stroke (phase out or
  back) on which every joint the manipulation's rules test for motion moves, by the
  operator's intent, at least at the motion floor (counts/s). A minimum-jerk stroke starts
  and ends at rest: with one-count glove resolution its first and last part move the joint
  by less than a count, and below the floor no estimator (and no rate set) can tell the
  joint from a held one, so those frames are not ones a recogniser can be asked to see.
* **Moving recall**: share of the moving frames of a stroke of the manipulation (labelled
  with it) that are recognised as it, in total and per direction, so a recogniser that
  sees one direction only shows as such.
* **Follow**: per stroke, the change of the command over the stroke (and the held frames
  after it, while the command settles) over the change a perfect follower would send:
  ``gain ×`` the measured joint's change in glove counts, clipped at the DoF's limits.
  A stroke whose perfect change is clipped to (almost) nothing is *saturated*.
* **Entry offset**: the intended DoF's command before the first stroke, in link
  quantizer steps.
* **False onsets**: a run of the master in one manipulation state that commands what the
  operator did not intend: entering it on a frame not labelled with its type, or any
  other DoF's command changing on frames not labelled with that DoF; per minute.
* **Longest unrecognised hold**: the longest time the master stayed in one state other
  than standby while no gesture was recognised.

The package, one concept per module: :mod:`.common` (runs; DoF names are the vocabulary's
``DOFS``), :mod:`.motion` (drift, steady motion, jitter, flicker, strokes, range,
repeatability), :mod:`.recognition` (confusion, activations), :mod:`.link` (bandwidth,
latency), :mod:`.truth` (moving and visible frames, moving recall, follow, entry offset),
:mod:`.onsets` (false onsets, the longest unrecognised hold).
"""

from __future__ import annotations

from ...core.vocabulary import DOFS
from .common import (
    ACTIVATION_KINDS,
    FOLLOW_TARGET,
    MIN_RUN_FRAMES,
    NONE,
    PHASE_BACK,
    PHASE_OUT,
    UDP_IPV4_OVERHEAD,
    runs,
)
from .link import Bandwidth, Latency, bandwidth, latency
from .motion import (
    Drift,
    Flicker,
    Jitter,
    Range,
    Repeatability,
    drift,
    flicker,
    jitter,
    range_of_motion,
    repeatability,
    steady_motion,
    strokes,
)
from .onsets import Hold, Onsets, false_onsets, longest_unrecognised_hold
from .recognition import Activations, Recognition, activations, confusion, state_kind
from .truth import (
    VISIBLE_COUNTS,
    Follow,
    MovingRecall,
    entry_offset,
    follow,
    moving_frames,
    moving_recall,
    visible_frames,
)

#: The old name of :data:`~handyman.core.vocabulary.DOFS`, kept for one release.
DOF_NAMES = DOFS

__all__ = [
    "ACTIVATION_KINDS",
    "DOFS",
    "DOF_NAMES",
    "FOLLOW_TARGET",
    "MIN_RUN_FRAMES",
    "NONE",
    "PHASE_BACK",
    "PHASE_OUT",
    "UDP_IPV4_OVERHEAD",
    "VISIBLE_COUNTS",
    "Activations",
    "Bandwidth",
    "Drift",
    "Flicker",
    "Follow",
    "Hold",
    "Jitter",
    "Latency",
    "MovingRecall",
    "Onsets",
    "Range",
    "Recognition",
    "Repeatability",
    "activations",
    "bandwidth",
    "confusion",
    "drift",
    "entry_offset",
    "false_onsets",
    "flicker",
    "follow",
    "jitter",
    "latency",
    "longest_unrecognised_hold",
    "moving_frames",
    "moving_recall",
    "range_of_motion",
    "repeatability",
    "runs",
    "state_kind",
    "steady_motion",
    "strokes",
    "visible_frames",
]
