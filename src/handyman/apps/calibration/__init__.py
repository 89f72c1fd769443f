"""Per-user calibration: fit the gesture library's membership functions to one person.

The shipped library's sets were set for a nominal glove (thesis Table 3.2, widened for an
uncalibrated one, ``docs/gestures.md``). A glove that sits differently on another hand
reads every joint with its own gain and offset, and each person holds each gesture a
little differently, so a set may miss the posture it was made for. :func:`calibrate`
takes the frames one person recorded while holding each gesture (the guided session of
``handyman calibrate``) and returns a *user library*: the same gestures, rules, codes and
states, with the joint sets and the rate sets moved to that person. It is pure: feature
frames in, a frozen :class:`Calibration` out. The session, the files and the clock are
the CLI's (:mod:`handyman.cli.calibrate`).

What is fitted, per angle joint (each step only moves sets; labels and rules stay):

1. **Gain and offset.** Each label's recorded centre (the mean over the gestures that
   require it of their median reading) against the base set's core centre gives a
   straight line ``user = gain · base + offset`` (offset only when one label was
   recorded), and every set of the joint, recorded or not, is mapped through it. An
   increasing affine map leaves every overlap between two sets of the joint unchanged,
   so this step alone keeps the uniqueness proof (:func:`handyman.core.gestures.check_uniqueness`)
   exactly as it was.
2. **Coverage.** Each recorded label's set must give every value of that label's
   recorded range (the 0.5–99.5 % quantiles of each gesture requiring it, pooled, plus
   :data:`MARGIN` counts) a membership of at least :data:`COVER`. A set that does is
   left as step 1 made it; otherwise it is shifted, and only when shifting cannot do it,
   centred on the range and widened. Values of a gesture that accepts several labels
   count for the label whose step-1 set holds them best.
3. **Back-off.** Step 2 can make neighbouring sets overlap. While the uniqueness check
   fails, the joints that told a failing pair apart in the base library are moved back
   along base → step 1 → step 2 (in quarter steps), and a note says so.

The rate sets (one ladder shared by the twelve rate inputs) are mapped to this person's
motion. Everything is read from the base library (its sets, their labels and its motion
floor, the smallest foot: :func:`handyman.apps.experiments.motion_threshold`) and every rate is
computed by :func:`handyman.core.features.compute_features`, so another ladder or another rate
estimator is fitted the same way:

* **Noise.** The held hand's rate noise is the :data:`NOISE_PERCENTILE` percentile of
  ``|rate|`` over the held (static) gestures' frames, on the rate inputs some manipulation
  tests, computed from counts with one-sample spikes removed (:func:`despike`, a running
  median of 3, applied by :func:`samples_from_recording`), and never below what the rate
  estimator makes of a one-count step (:func:`quantum_rate`): a real glove's read-out
  glitch and an 8-bit count's flip move no rate set.
* **Floor.** The fitted motion floor is ``max(noise, min(base floor, slowest stroke /
  SPEED_TO_FOOT))``, a manipulation's stroke speed being the 90th percentile of its
  tested joints' slowest rate: the shipped library's design rule (a still hand fires no
  moving set), and a floor no higher than the base's where the noise allows, low enough
  that the slowest stroke still fires it. A library with a still set (one covering 0,
  the shipped one's ``still``) keeps its floor at least at the base floor, the still
  set's foot: the estimator reads a held joint as exactly 0 and a moving one above that
  foot, so a lower floor would gain no stroke, and the map keeps the still set clear of
  every moving set.
* **Strokes.** Every set's feet and peaks move by ``|v| -> floor + (|v| - base floor) ·
  k``, sign kept, values on the range's edge kept. ``k`` is ``floor / base floor`` (the
  ladder scaled as a whole), larger only where the ladder's outermost set ends inside the
  range below :data:`TOP_MARGIN` times this person's fastest stroke (99th percentile of
  the tested joints' fastest rate), so their fast strokes stay inside the ladder.

Finally the base library, the fitted postures with the base rate sets, and the fitted
postures with the fitted rate sets are evaluated in batch (the engine on all recorded
frames at once, in every master state each gesture is admissible in): per-gesture recall.
A manipulation frame counts while its tested joints move faster than the lower of the
base and the fitted floor, the same frames for all three (a floor is credited with the
strokes it gains and charged with those it loses; a held posture that fires a
manipulation where both are admissible costs the held gesture's recall). The fitted rate
sets are kept unless they recognise the frames worse than the base ones, and the fitted
postures unless they do worse than the base library; a note says what was kept. A part
that does worse is dropped on its own, so a poor rate fit never costs the posture fit.

A user library is an ordinary library file (:func:`dumps_library`, :func:`save_library`);
:func:`load_user_library` also checks that it still fits its base library (same gestures,
labels, codes, states and motions; sets inside their ranges), naming file, line and field.

The package, one concept a module:

* :mod:`~handyman.apps.calibration.session`: :func:`plan` (the gestures asked for) and
  :func:`samples_from_recording` (their frames, despiked by :func:`despike`, settled);
* :mod:`~handyman.apps.calibration.postures`: steps 1 and 2 for one angle joint;
* :mod:`~handyman.apps.calibration.rates`: the rate sets (:func:`held_rate_noise`,
  :func:`quantum_rate`, the floor and the map);
* :mod:`~handyman.apps.calibration.fit`: :func:`calibrate`, with step 3 and the choice of
  what is kept;
* :mod:`~handyman.apps.calibration.result`: :class:`Calibration`, :class:`JointFit`,
  :class:`SetChange`;
* :mod:`~handyman.apps.calibration.scoring`: :func:`recall`;
* :mod:`~handyman.apps.calibration.userlib`: :func:`check_user_library`,
  :func:`load_user_library`.

The library's text is :func:`handyman.core.gestures.dumps_library` (beside its reader), its
files :func:`handyman.edges.library.save_library`; both are re-exported here.
"""

from __future__ import annotations

from ...core.gestures import dumps_library
from ...edges.library import save_library
from .fit import calibrate
from .postures import COVER, GAIN_LIMITS, MARGIN
from .rates import (
    NOISE_PERCENTILE,
    RATE_SCALE_LIMITS,
    SPEED_TO_FOOT,
    TOP_MARGIN,
    held_rate_noise,
    quantum_rate,
)
from .result import Calibration, JointFit, SetChange
from .scoring import recall
from .session import (
    MIN_FRAMES,
    SETTLE_SECONDS,
    TIME_EPS,
    despike,
    plan,
    samples_from_recording,
)
from .userlib import check_user_library, load_user_library

__all__ = [
    "COVER",
    "GAIN_LIMITS",
    "MARGIN",
    "MIN_FRAMES",
    "NOISE_PERCENTILE",
    "RATE_SCALE_LIMITS",
    "SETTLE_SECONDS",
    "SPEED_TO_FOOT",
    "TIME_EPS",
    "TOP_MARGIN",
    "Calibration",
    "JointFit",
    "SetChange",
    "calibrate",
    "check_user_library",
    "despike",
    "dumps_library",
    "held_rate_noise",
    "load_user_library",
    "plan",
    "quantum_rate",
    "recall",
    "samples_from_recording",
    "save_library",
]
