"""The virtual operator: a person wearing a CyberGlove, performing a scenario.

The model, from intention to bytes (each stage vectorised over all frames; the stages
that are functions of their own are public and tested one by one):

1. **Postures** come from the gesture library (:func:`handyman.edges.library.load_library`).
   Each subject holds each gesture at a fixed **placement** of its own
   (:meth:`Subject.posture`): every joint the gesture constrains is held where the
   subject's own glove (as built in, ``fit=1``) reads a point drawn uniformly inside the
   region where the label the posture requires (its first accepted label) has membership
   >= 0.5 (:func:`label_region`), not at the set's peak; a
   don't-care joint sits at the library's prototype value plus a per-subject bias (σ
   ``style``); the wrist (P2 = WristPitch, P3 = WristYaw) at :data:`WRIST_NEUTRAL` plus
   half that bias. Each repetition adds a small jitter (σ :data:`TRIAL_SIGMA`).
2. **Transitions** between postures follow minimum-jerk trajectories,
   s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, lasting 0.25 s + distance / 300 counts/s, scaled by the
   subject's speed and clipped to 0.3–0.8 s. Joints do not move in lockstep: each starts
   after its own **onset delay** (0 to the subject's ``onset`` ≤ 150 ms, drawn per
   transition and joint; it still arrives at the transition's end) and **overshoots** its
   target by ``overshoot`` of its travel (at most :data:`MAX_OVERSHOOT` counts), settling
   back in ``settle`` seconds of minimum-jerk motion after the transition.
3. **Manipulations** move the gesture's joints (``motion.joints``, with their directions)
   in out-and-back minimum-jerk strokes, all joints together. The subject's own mean
   stroke speed ``stroke_speed`` (counts/s; a minimum-jerk stroke of amplitude A lasting T
   has mean speed A/T and peak 1.875·A/T) and habitual amplitude ``amplitude`` scale what
   a step asks: a step's amplitude by ``amplitude`` / :data:`NOMINAL_AMPLITUDE`, a step's
   peak ``speed`` (if given) by ``stroke_speed`` / :data:`NOMINAL_STROKE_SPEED`. Each
   stroke varies by ±15 % in amplitude and ±10 % in speed.
4. **Everyday movement** (a scenario step ``activity = "everyday"``, frames labelled
   :data:`EVERYDAY`): individual finger flexions and extensions (1–4 in a row), fist,
   point, pinch, wrist flexion/extension and radial/ulnar deviation, glove adjustments
   and rest poses, in random order (seeded; each movement once in every block of 13),
   each reached in 0.2–2.5 s and held 0.2–2.5 s, then back to the open hand or into a
   relaxed rest pose (1–5 s). These are no library gestures: the postures are built from
   the library's open hand and its most flexed sets. A glove adjustment is a quick tug
   (0.2–0.4 s) that bends 2–5 sensors by 5–20 counts for its duration and leaves their
   offsets shifted by 2–6 counts.
5. **Enslaving**: moving one finger moves its neighbours by a fraction (ring and middle
   the most, the thumb hardly); wrist abduction and flexion drag each other along (20 %,
   the thesis's Y/Z-translation overlap); wrist motion disturbs the finger base sensors a
   little. During transitions the neighbours overshoot transiently and settle on the
   target; in everyday movement the neighbours also follow the intended posture.
6. **Sensors**: the 12 modelled joints drive the other 10 sensors (DIP follows PIP,
   abductions close as the fingers flex, the palm arches with the ring and little finger).
   **Glove cross-talk** (:func:`crosstalk`): each abduction sensor's change is seen on its
   two neighbouring flex (MCP) sensors (:data:`AB_TO_FLEX` of it), and each flex sensor's
   change reaches its neighbouring abduction sensor non-linearly (:data:`FLEX_TO_AB` ×
   d·|d|/128 counts for a change of d), scaled by the subject's ``abduction``.
7. **Glove and body**: per-sensor gain about the open-hand reading (hand size, glove fit)
   and offset; the glove adjustments' offset shifts; **glove slip** (:func:`glove_slip`): a
   random walk of every sensor's offset, ``slip`` counts rms after 5 minutes; slow drift
   (30–120 s periods); **physiological tremor** (:func:`tremor`): a narrow band at the
   subject's ``tremor_hz`` (6–12 Hz), ``tremor`` counts rms at a finger sensor, part
   common to the hand and part per sensor; postural sway (< 1.5 Hz); white sensor noise.
8. **Read-out** (:func:`readout`): the glove's read-out hysteresis, a backlash of width
   ``hysteresis`` (0.5–1 count) between the bend and the converted value: a count that
   has changed changes back only after the bend has moved ``hysteresis`` past the point
   of the change, so a bend wandering less than that never makes a count flicker; then
   rounding to 8-bit counts clipped to 1..254. A held posture is never perfectly still
   (sway and drift move it past the backlash).
9. **Spikes** (:func:`spikes`): rarely (``spike_rate`` per sensor per minute, Poisson), a
   single frame of one sensor reads 15–60 counts off; the next frame is normal again.

Every frame carries its ground-truth label: the gesture's name while its posture is held
or its joints perform its motion, ``"transition"`` while moving between postures,
``"everyday"`` during everyday movement. :class:`Truth` gives each frame's phase, stroke,
intended speed and intended joints (stages 1–5, before the glove).

**Subjects.** Subjects 0..:data:`N_SUBJECTS`−1 are built in, split in two sets:

* :data:`DESIGN_SUBJECTS` (0–11): anything may be tuned on them. Subject 0 is the
  nominal, calibrated subject: gain 1, offset 0, placement at the set peaks, no posture
  bias, mean stroke speed :data:`NOMINAL_STROKE_SPEED`, amplitude
  :data:`NOMINAL_AMPLITUDE`, and mid-range physiology (tremor 10 Hz 0.2 counts,
  hysteresis 0.75, one spike per sensor per minute). 1–11 are drawn from ``_DESIGN_SEED``.
* :data:`HELD_OUT_SUBJECTS` (12–23): drawn from another seed (``_HELD_OUT_SEED``) and
  from wider distributions. Only ``handyman eval`` and published figures use them.

Distributions (U uniform, logU log-uniform, N(μ, σ) clipped to the range given):

=================  ==========================  ============================
parameter          design (1–11)               held-out (12–23)
=================  ==========================  ============================
gain               N(1, 0.12) in 0.75–1.3      N(1, 0.16) in 0.7–1.4
offset, counts     N(0, 8) in ±20              N(0, 10) in ±25
placement          U(mu >= 0.5 region)         U(mu >= 0.5 region)
style, counts      U(2, 6)                     U(2, 8)
speed (moves)      U(0.7, 1.35)                U(0.5, 1.6)
stroke_speed       logU(25, 250) counts/s      logU(20, 300) counts/s
amplitude          U(18, 50) counts            U(15, 60) counts
onset              U(50, 120) ms               U(30, 150) ms
overshoot          U(0.02, 0.06)               U(0, 0.08)
settle             U(0.15, 0.3) s              U(0.1, 0.4) s
noise, counts      U(0.15, 0.45)               U(0.1, 0.6)
tremor_hz          U(7, 11)                    U(6, 12)
tremor, counts     U(0.1, 0.3)                 U(0.1, 0.4)
sway, counts       U(0.2, 0.6)                 U(0.2, 0.8)
drift, counts      U(0.5, 3)                   U(0.5, 4)
slip, counts       U(1, 3)                     U(1, 5)
hysteresis         U(0.5, 1)                   U(0.5, 1)
spike_rate /min    U(0.5, 1.5)                 U(0.2, 3)
enslaving          U(0.5, 1.5)                 U(0.3, 1.8)
crosstalk (wrist)  U(0.5, 1.5)                 U(0.3, 1.8)
abduction          U(0.5, 1.5)                 U(0.3, 2)
=================  ==========================  ============================

For a given scenario, subject, seed and mode the output is identical on every run.

**Glove fit** (``fit``, default 1): how badly the glove sits on the hand, as a factor on
the subject's own gain deviation and offsets: gain ``1 + fit·(gain − 1)``, offset
``fit·offset``. ``fit=1`` is the subject as built in (bit for bit), whose postures are
placed where their own glove reads them; any other ``fit`` moves every reading off that
placement by ``(fit − 1)`` times the subject's own deviation: ``fit=0`` a glove fitted to
the nominal hand, ``fit=3`` a loose or ill-sized one (readings off by twice the subject's
own offsets, up to ±50 counts): the case per-user calibration
(:mod:`handyman.apps.calibration`) is for. At most :data:`MAX_FIT`, where the lowest gain is
still positive. Subject 0 has gain 1 and offset 0, so its glove fits at any ``fit``.

**Wrist button** (``button=True``): the CyberGlove's wrist button used as a dead-man
clutch: pressed from 0.15–0.25 s before the first stroke of each manipulation step until
0.15–0.25 s after its last stroke, released otherwise (drawn from its own generator, so
the sensor values do not depend on it).

**Modules.** :mod:`.subjects` (the subjects and their parameters, stage 1's placement),
:mod:`.body` (minimum-jerk motion and enslaving, stage 5), :mod:`.glove` (stages 6–9),
:mod:`.timeline` (the segments a performance is built on), :mod:`.performer` (a
scenario's steps on a timeline, stages 1–3), :mod:`.everyday` (stage 4), :mod:`.truth`
(:class:`Truth`) and :mod:`.synthesis` (:func:`simulate_with_truth`, all stages end to end).
"""

from __future__ import annotations

from ..scenarios import EVERYDAY
from .body import enslaving_matrix, minimum_jerk
from .glove import AB_TO_FLEX, FLEX_TO_AB, crosstalk, glove_slip, readout, spikes, tremor
from .performer import TRANSITION, TRIAL_SIGMA
from .subjects import (
    DESIGN_SUBJECTS,
    HELD_OUT_SUBJECTS,
    JOINTS,
    MAX_FIT,
    N_SUBJECTS,
    NOMINAL_AMPLITUDE,
    NOMINAL_STROKE_SPEED,
    WRIST_NEUTRAL,
    Subject,
    get_subject,
    label_region,
)
from .synthesis import simulate, simulate_with_truth
from .timeline import MAX_OVERSHOOT
from .truth import Truth

__all__ = [
    "AB_TO_FLEX",
    "DESIGN_SUBJECTS",
    "EVERYDAY",
    "FLEX_TO_AB",
    "HELD_OUT_SUBJECTS",
    "JOINTS",
    "MAX_FIT",
    "MAX_OVERSHOOT",
    "NOMINAL_AMPLITUDE",
    "NOMINAL_STROKE_SPEED",
    "N_SUBJECTS",
    "TRANSITION",
    "TRIAL_SIGMA",
    "WRIST_NEUTRAL",
    "Subject",
    "Truth",
    "crosstalk",
    "enslaving_matrix",
    "get_subject",
    "glove_slip",
    "label_region",
    "minimum_jerk",
    "readout",
    "simulate",
    "simulate_with_truth",
    "spikes",
    "tremor",
]
