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
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from ..core.features import ANGLE_INPUTS
from ..core.sensors import RAW_MAX, RAW_MIN, SENSORS_22, THESIS_SENSORS
from ..edges.glove.recording import Recording
from ..errors import ScenarioError
from .scenarios import EVERYDAY, MODES, Scenario, resolve_gesture

if TYPE_CHECKING:
    from numpy.typing import NDArray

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

#: Subjects anything may be tuned on (thresholds, sets, windows, scenario speeds).
DESIGN_SUBJECTS: tuple[int, ...] = tuple(range(12))
#: Subjects only ``handyman eval`` and the published figures use.
HELD_OUT_SUBJECTS: tuple[int, ...] = tuple(range(12, 24))
#: Number of built-in subjects (design and held-out).
N_SUBJECTS = len(DESIGN_SUBJECTS) + len(HELD_OUT_SUBJECTS)
#: Largest glove misfit factor: at 3 the lowest built-in gain (0.7) becomes 0.1.
MAX_FIT = 3.0
TRANSITION = "transition"  # label of frames moving between postures
JOINTS: tuple[str, ...] = (*ANGLE_INPUTS, "P2", "P3")  # the 12 modelled joints, raw counts
WRIST_NEUTRAL = {"P2": 128.0, "P3": 128.0}  # nominal wrist counts, hand in line with forearm
#: Subject 0's mean stroke speed, counts/s (a peak of 150 counts/s).
NOMINAL_STROKE_SPEED = 80.0
#: Subject 0's stroke amplitude, counts: a step's amplitude is performed as is by it.
NOMINAL_AMPLITUDE = 30.0
TRIAL_SIGMA = 1.5  # counts: how much one repetition of a posture differs from the next
MAX_OVERSHOOT = 6.0  # counts: the largest overshoot at the end of a transition
#: Fraction of an abduction sensor's change seen on each neighbouring flex sensor.
AB_TO_FLEX = 0.10
#: Flex-to-abduction cross-talk: FLEX_TO_AB·d·|d|/128 counts for a flex change of d.
FLEX_TO_AB = 0.15
_DESIGN_SEED = 0x48414E44  # seeds the design subjects ("HAND")
_HELD_OUT_SEED = 0x484F4C44  # seeds the held-out subjects ("HOLD")
_SLIP_HORIZON = 300.0  # s: glove slip reaches its rms amplitude after this long
_SPIKE = (15.0, 60.0)  # counts: size range of a one-sample spike

_J = {name: i for i, name in enumerate(JOINTS)}
_S = {name: i for i, name in enumerate(SENSORS_22)}

# Fraction of finger B's movement seen at finger A (A <- B), of the order reported for
# individuated finger movements: middle/ring/little strongly coupled, the thumb hardly.
_FINGER_COUPLING = {
    ("I", "T"): 0.05, ("T", "I"): 0.03,
    ("M", "I"): 0.20, ("I", "M"): 0.15,
    ("R", "M"): 0.30, ("M", "R"): 0.30,
    ("P", "R"): 0.35, ("R", "P"): 0.30,
    ("R", "I"): 0.08, ("I", "R"): 0.05,
    ("P", "M"): 0.10, ("M", "P"): 0.10,
}  # fmt: skip
_WITHIN_FINGER = 0.10  # base <-> proximal joint of the same finger
# Wrist abduction and flexion go together: thesis 3.2.1 notes that users performing
# Y-translation (P3) tend to perform Z-translation (P2), and the reverse.
_WRIST_COUPLING = 0.20
# Glove fabric pulled by the wrist: fraction of wrist movement at each finger base sensor.
_WRIST_CROSSTALK = {
    "P2": {"TBase": 0.04, "IBase": 0.06, "MBase": 0.06, "RBase": 0.06, "PBase": 0.06},
    "P3": {"TBase": 0.05, "IBase": 0.04, "MBase": 0.02, "PBase": 0.04},
}
# Sensors the thesis does not use: nominal open-hand count and (joint, gain) drivers.
_DERIVED: dict[str, tuple[float, tuple[tuple[str, float], ...]]] = {
    "ThumbIP": (110.0, (("TProx", 0.70),)),
    "ThumbAb": (120.0, (("TBase", 0.35),)),
    "IndexDIP": (60.0, (("IProx", 0.65),)),
    "MiddleDIP": (60.0, (("MProx", 0.65),)),
    "MiddleIndexAb": (120.0, (("IBase", -0.15), ("MBase", -0.15))),
    "RingDIP": (60.0, (("RProx", 0.65),)),
    "RingMiddleAb": (115.0, (("MBase", -0.12), ("RBase", -0.12))),
    "PinkieDIP": (60.0, (("PProx", 0.65),)),
    "PinkieRingAb": (120.0, (("RBase", -0.12), ("PBase", -0.15))),
    "PalmArch": (90.0, (("PBase", 0.25), ("RBase", 0.15), ("TBase", 0.10))),
}
# Abduction sensor -> the flex sensors on either side of it (cross-talk, stage 6).
_AB_NEIGHBOURS = {
    "ThumbAb": ("ThumbRotate", "IndexMCP"),
    "MiddleIndexAb": ("IndexMCP", "MiddleMCP"),
    "RingMiddleAb": ("MiddleMCP", "RingMCP"),
    "PinkieRingAb": ("RingMCP", "PinkieMCP"),
}
# Tremor weight per sensor: fingers full, thumb a little less, the rest half.
_TREMOR_WEIGHT = np.array(
    [0.8, 0.8, 0.8, 0.5] + [1.0, 1.0, 1.0] * 2 + [0.5] + [1.0, 1.0, 1.0, 0.5] * 2 + [0.5, 0.5, 0.5]
)


@dataclass(frozen=True, eq=False)
class Subject:
    """One simulated person (see the module docstring for the distributions).

    Attributes:
        index: subject number.
        gain: (22,) per-sensor gain about the open-hand reading.
        offset: (22,) per-sensor offset, counts.
        style: σ of the per-gesture bias of don't-care joints, counts (0: none, and the
            constrained joints at the set peaks).
        speed: transition speed factor (1 = nominal).
        stroke_speed: mean stroke speed, counts/s.
        amplitude: habitual stroke amplitude, counts.
        onset: largest per-joint onset delay in a transition, s.
        overshoot: overshoot at a transition's end, as a fraction of the joint's travel.
        settle: time the overshoot takes to settle, s.
        noise: white sensor noise σ, counts.
        tremor_hz: tremor centre frequency, Hz (6–12).
        tremor: tremor RMS at a full-weight sensor, counts.
        sway: postural sway RMS, counts.
        drift: slow drift amplitude, counts.
        slip: glove slip, rms offset change after 5 minutes, counts.
        hysteresis: read-out backlash width, counts (0.5–1).
        spike_rate: one-sample spikes per sensor per minute.
        enslaving: scale of the finger-coupling fractions (1 = nominal).
        crosstalk: scale of the wrist-to-finger crosstalk (1 = nominal).
        abduction: scale of the abduction/flex glove cross-talk (1 = nominal).
    """

    index: int
    gain: NDArray[np.float64]
    offset: NDArray[np.float64]
    style: float
    speed: float
    stroke_speed: float
    amplitude: float
    onset: float
    overshoot: float
    settle: float
    noise: float
    tremor_hz: float
    tremor: float
    sway: float
    drift: float
    slip: float
    hysteresis: float
    spike_rate: float
    enslaving: float
    crosstalk: float
    abduction: float

    @property
    def held_out(self) -> bool:
        """True for a subject of :data:`HELD_OUT_SUBJECTS`."""
        return self.index in HELD_OUT_SUBJECTS

    def posture(self, lib: Any, gesture: str) -> NDArray[np.float64]:
        """(12,) :data:`JOINTS` counts at which this subject holds ``gesture``.

        A joint the gesture constrains sits at a fixed point drawn uniformly inside its
        required label's region of membership >= 0.5 (:func:`label_region`); subject 0
        holds the set peaks. Don't-care joints and the wrist get a bias of σ ``style``.
        """
        q = _prototype(lib, gesture)
        if self.style == 0:
            return q
        seed = _HELD_OUT_SEED if self.held_out else _DESIGN_SEED
        rng = np.random.default_rng([seed, self.index, zlib.crc32(gesture.encode())])
        u = rng.uniform(0.0, 1.0, len(ANGLE_INPUTS))
        bias = rng.normal(0.0, self.style, len(JOINTS))
        bias[-2:] *= 0.5  # the wrist is held more consistently than finger postures
        posture = lib.gestures[gesture].posture
        sets = {v.name: {mf.name: mf for mf in v.mfs} for v in lib.inputs[: len(ANGLE_INPUTS)]}
        # The placement is where this person's own glove (as built in, fit 1) reads the
        # joint: they hold the posture the way the library describes it, as their glove
        # shows it. A misfit beyond their own (fit != 1) moves the reading off it.
        own = _builtin_subject(self.index)
        rest = _prototype(lib, "standby")
        for k, joint in enumerate(ANGLE_INPUTS):
            labels = posture.get(joint)
            if labels:
                lo, hi = label_region(sets[joint][labels[0]])
                sensor = _S[THESIS_SENSORS[joint]]
                reading = lo + u[k] * (hi - lo)
                q[k] = rest[k] + (reading - rest[k] - own.offset[sensor]) / own.gain[sensor]
            else:
                q[k] += bias[k]
        q[-2:] += bias[-2:]
        return q


def label_region(mf: Any) -> tuple[float, float]:
    """The interval where a ``trimf``/``trapmf`` set's membership is >= 0.5."""
    p = [float(x) for x in mf.params]
    if mf.type == "trimf":
        return (p[0] + p[1]) / 2.0, (p[1] + p[2]) / 2.0
    if mf.type == "trapmf":
        return (p[0] + p[1]) / 2.0, (p[2] + p[3]) / 2.0
    raise ValueError(f"label_region needs a trimf or trapmf set, not {mf.type}")


def get_subject(index: int, *, fit: float = 1.0) -> Subject:
    """Built-in subject ``index`` (0..N_SUBJECTS-1); 0 is the nominal subject.

    ``fit`` scales the glove's misfit: the gain deviation and the offsets (module
    docstring, "Glove fit"); 1 leaves the subject as built in.

    Raises:
        ValueError: index out of range, or ``fit`` outside 0..:data:`MAX_FIT`.
    """
    if not 0 <= index < N_SUBJECTS:
        raise ValueError(f"subject must be in 0..{N_SUBJECTS - 1}, got {index}")
    if not 0.0 <= fit <= MAX_FIT:
        raise ValueError(f"fit must be in 0..{MAX_FIT:g}, got {fit}")
    subject = _builtin_subject(index)
    if fit == 1.0:  # exactly the built-in subject, not 1 + 1·(gain - 1)
        return subject
    return replace(subject, gain=1.0 + fit * (subject.gain - 1.0), offset=fit * subject.offset)


# Parameter ranges (design, held-out); "log" ranges are drawn log-uniformly.
_RANGES: dict[str, tuple[tuple[float, float], tuple[float, float]]] = {
    "style": ((2.0, 6.0), (2.0, 8.0)),
    "speed": ((0.7, 1.35), (0.5, 1.6)),
    "stroke_speed": ((25.0, 250.0), (20.0, 300.0)),
    "amplitude": ((18.0, 50.0), (15.0, 60.0)),
    "onset": ((0.05, 0.12), (0.03, 0.15)),
    "overshoot": ((0.02, 0.06), (0.0, 0.08)),
    "settle": ((0.15, 0.3), (0.1, 0.4)),
    "noise": ((0.15, 0.45), (0.1, 0.6)),
    "tremor_hz": ((7.0, 11.0), (6.0, 12.0)),
    "tremor": ((0.1, 0.3), (0.1, 0.4)),
    "sway": ((0.2, 0.6), (0.2, 0.8)),
    "drift": ((0.5, 3.0), (0.5, 4.0)),
    "slip": ((1.0, 3.0), (1.0, 5.0)),
    "hysteresis": ((0.5, 1.0), (0.5, 1.0)),
    "spike_rate": ((0.5, 1.5), (0.2, 3.0)),
    "enslaving": ((0.5, 1.5), (0.3, 1.8)),
    "crosstalk": ((0.5, 1.5), (0.3, 1.8)),
    "abduction": ((0.5, 1.5), (0.3, 2.0)),
}
_LOG_UNIFORM = ("stroke_speed",)
# (σ, low, high) of the per-sensor gain and the offset, design and held-out.
_GAIN = ((0.12, 0.75, 1.3), (0.16, 0.7, 1.4))
_OFFSET = ((8.0, -20.0, 20.0), (10.0, -25.0, 25.0))


def _builtin_subject(index: int) -> Subject:
    n = len(SENSORS_22)
    if index == 0:
        ones = np.ones(n)
        return Subject(
            0, ones, 0 * ones, style=0.0, speed=1.0, stroke_speed=NOMINAL_STROKE_SPEED,
            amplitude=NOMINAL_AMPLITUDE, onset=0.1, overshoot=0.04, settle=0.2, noise=0.25,
            tremor_hz=10.0, tremor=0.2, sway=0.4, drift=1.0, slip=2.0, hysteresis=0.75,
            spike_rate=1.0, enslaving=1.0, crosstalk=1.0, abduction=1.0,
        )  # fmt: skip
    held = int(index in HELD_OUT_SUBJECTS)
    rng = np.random.default_rng([(_DESIGN_SEED, _HELD_OUT_SEED)[held], index])
    gs, glo, ghi = _GAIN[held]
    os_, olo, ohi = _OFFSET[held]
    gain = np.clip(rng.normal(1.0, gs, n), glo, ghi)
    offset = np.clip(rng.normal(0.0, os_, n), olo, ohi)
    params: dict[str, float] = {}
    for name, ranges in _RANGES.items():
        lo, hi = ranges[held]
        if name in _LOG_UNIFORM:
            params[name] = float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
        else:
            params[name] = float(rng.uniform(lo, hi))
    return Subject(index=index, gain=gain, offset=offset, **params)


def minimum_jerk(tau: NDArray[np.float64]) -> NDArray[np.float64]:
    """Minimum-jerk position profile s(τ) for τ in [0, 1] (clipped outside)."""
    x = np.clip(tau, 0.0, 1.0)
    return np.asarray(x * x * x * (10.0 + x * (-15.0 + 6.0 * x)), dtype=np.float64)


def enslaving_matrix(enslaving: float = 1.0, crosstalk: float = 1.0) -> NDArray[np.float64]:
    """(12, 12) E with E[a, b] = movement of joint a per count of intended movement of b."""
    e = np.eye(len(JOINTS))
    fingers = {f: (_J[f"{f}Base"], _J[f"{f}Prox"]) for f in "TIMRP"}
    for (to, frm), c in _FINGER_COUPLING.items():
        for k in range(2):
            e[fingers[to][k], fingers[frm][k]] += enslaving * c
            e[fingers[to][k], fingers[frm][1 - k]] += enslaving * c * 0.5
    for base, prox in fingers.values():
        e[base, prox] += enslaving * _WITHIN_FINGER
        e[prox, base] += enslaving * _WITHIN_FINGER
    e[_J["P2"], _J["P3"]] += enslaving * _WRIST_COUPLING
    e[_J["P3"], _J["P2"]] += enslaving * _WRIST_COUPLING
    for wrist, targets in _WRIST_CROSSTALK.items():
        for joint, c in targets.items():
            e[_J[joint], _J[wrist]] += crosstalk * c
    return e


def _sensor_map(rest: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(22,) base and (22, 12) D with sensors = base + D @ (q - rest)."""
    base = np.zeros(len(SENSORS_22))
    d = np.zeros((len(SENSORS_22), len(JOINTS)))
    for joint, sensor in THESIS_SENSORS.items():
        base[_S[sensor]] = rest[_J[joint]]
        d[_S[sensor], _J[joint]] = 1.0
    for sensor, (value, drivers) in _DERIVED.items():
        base[_S[sensor]] = value
        for joint, g in drivers:
            d[_S[sensor], _J[joint]] = g
    return base, d


def crosstalk(
    sensors: NDArray[np.float64], base: NDArray[np.float64], scale: float = 1.0
) -> NDArray[np.float64]:
    """(n, 22) glove cross-talk between abduction and neighbouring flex sensors.

    ``sensors`` (n, 22) are the readings of a glove without cross-talk, ``base`` (22,)
    the open-hand reading the changes are taken from. Each abduction sensor's change ``a``
    adds ``scale·AB_TO_FLEX·a`` to both its neighbouring flex sensors; each of those flex
    sensors' change ``d`` adds ``scale·FLEX_TO_AB·d·|d|/128`` to the abduction sensor.
    """
    out = np.array(sensors, dtype=np.float64)
    for ab, flexes in _AB_NEIGHBOURS.items():
        a = sensors[:, _S[ab]] - base[_S[ab]]  # (n,)
        for flex in flexes:
            d = sensors[:, _S[flex]] - base[_S[flex]]
            out[:, _S[flex]] += scale * AB_TO_FLEX * a
            out[:, _S[ab]] += scale * FLEX_TO_AB * d * np.abs(d) / 128.0
    return out


def _band_noise(
    rng: np.random.Generator, n: int, rate: float, channels: int, shape: Any
) -> NDArray[np.float64]:
    """(n, channels) Gaussian noise of unit RMS with spectrum ``shape(f)`` (FFT shaping)."""
    if n < 8:
        return np.zeros((n, channels))
    m = _fast_length(n)  # an FFT of a length with a large prime factor is slow
    spectrum = np.fft.rfft(rng.standard_normal((m, channels)), axis=0)
    x = np.fft.irfft(spectrum * shape(np.fft.rfftfreq(m, 1.0 / rate))[:, None], m, axis=0)[:n]
    rms = np.sqrt(np.mean(x * x, axis=0))
    return np.asarray(x / np.where(rms > 0, rms, 1.0))


def _fast_length(n: int) -> int:
    """The smallest 2^a·3^b·5^c >= n."""
    best = 1 << max(n - 1, 0).bit_length()
    p5 = 1
    while p5 < best:
        p35 = p5
        while p35 < best:
            p = p35
            while p < n:
                p *= 2
            best = min(best, p)
            p35 *= 3
        p5 *= 5
    return best


def tremor(
    rng: np.random.Generator, n: int, rate: float, hz: float, rms: float
) -> NDArray[np.float64]:
    """(n, 22) physiological tremor, counts: a band of σ 0.8 Hz around ``hz``.

    A full-weight (finger) sensor has ``rms`` counts rms: 0.8 of its unit comes from a
    component common to the whole hand, 0.6 from its own; thumb sensors weigh 0.8, the
    abduction, palm and wrist sensors 0.5.
    """
    k = len(SENSORS_22)
    x = _band_noise(rng, n, rate, k + 1, lambda f: np.exp(-0.5 * ((f - hz) / 0.8) ** 2))
    return np.asarray(rms * _TREMOR_WEIGHT * (0.8 * x[:, :1] + 0.6 * x[:, 1:]))


def glove_slip(rng: np.random.Generator, t: NDArray[np.float64], rms: float) -> NDArray[np.float64]:
    """(n, 22) slow glove slip, counts: a random walk of each sensor's offset.

    Knots 1 s apart, linearly interpolated, start at 0; after 5 minutes the offsets have
    moved ``rms`` counts rms (``rms·sqrt(T/300 s)`` after T seconds).
    """
    k = len(SENSORS_22)
    if len(t) == 0:
        return np.zeros((0, k))
    knots = int(np.ceil(t[-1])) + 2
    steps = rng.normal(0.0, rms / np.sqrt(_SLIP_HORIZON), (knots, k))
    steps[0] = 0.0
    walk = np.cumsum(steps, axis=0)  # (knots, 22)
    i = np.floor(t).astype(np.intp)
    frac = (t - i)[:, None]
    return np.asarray(walk[i] * (1.0 - frac) + walk[i + 1] * frac)


def _backlash(x: NDArray[np.float64], width: float) -> NDArray[np.float64]:
    """(n, k) play operator b_t = clip(b_{t-1}, x_t - w/2, x_t + w/2), b_0 = x_0.

    Every step is a clamp and clamps compose into clamps, so the recursion is an
    associative scan: log2(n) vectorised doubling steps instead of a loop over frames.
    """
    half = width / 2.0
    lo, hi = x - half, x + half  # (n, k): the composed clamp of frames ..t
    k = 1
    while k < len(x):
        # compose the clamp of frames ..t-k (applied first) with that of t-k+1..t
        new_lo = np.minimum(np.maximum(lo[:-k], lo[k:]), hi[k:])
        new_hi = np.minimum(np.maximum(hi[:-k], lo[k:]), hi[k:])
        lo[k:], hi[k:] = new_lo, new_hi
        k *= 2
    return np.minimum(np.maximum(x[:1], lo), hi)


def readout(bend: NDArray[np.float64], hysteresis: float) -> NDArray[np.uint8]:
    """(n, k) counts the glove's read-out gives for the continuous ``bend`` (n, k).

    A backlash of width ``hysteresis`` counts, then rounding to 8-bit counts in 1..254:
    a count that has changed changes back only after the bend has moved ``hysteresis``
    past the point where it changed; a bend that stays within a window narrower than
    ``hysteresis`` changes a count at most once.
    """
    if hysteresis < 0:
        raise ValueError(f"hysteresis must be >= 0, got {hysteresis}")
    b = _backlash(np.array(bend, dtype=np.float64), hysteresis) if len(bend) else bend
    return np.clip(np.rint(b), RAW_MIN, RAW_MAX).astype(np.uint8)


def spikes(
    rng: np.random.Generator, counts: NDArray[np.uint8], rate: float, per_minute: float
) -> NDArray[np.uint8]:
    """(n, k) ``counts`` with one-sample spikes added.

    Each sensor spikes ``per_minute`` times a minute on average (Poisson); a spike moves
    one frame of one sensor by 15–60 counts (up or down, towards the side with room),
    and never two frames in a row of the same sensor.
    """
    n, k = counts.shape
    hit = rng.random((n, k)) < per_minute / 60.0 / rate
    hit[1:] &= ~hit[:-1]  # single frames: a spike right after a spike is dropped
    size = rng.uniform(*_SPIKE, (n, k))
    up = rng.random((n, k)) < 0.5
    c = counts.astype(np.float64)
    up = np.where(c + _SPIKE[1] > RAW_MAX, False, np.where(c - _SPIKE[1] < RAW_MIN, True, up))
    out = np.where(hit, c + np.where(up, size, -size), c)
    return np.clip(np.rint(out), RAW_MIN, RAW_MAX).astype(np.uint8)


@dataclass
class _Timeline:
    """Segments, each with posture and motion displacement at its start and end."""

    t0: list[float] = field(default_factory=list)
    dur: list[float] = field(default_factory=list)
    p0: list[NDArray[np.float64]] = field(default_factory=list)
    p1: list[NDArray[np.float64]] = field(default_factory=list)
    m0: list[NDArray[np.float64]] = field(default_factory=list)
    m1: list[NDArray[np.float64]] = field(default_factory=list)
    label: list[str] = field(default_factory=list)
    phase: list[int] = field(default_factory=list)  # _HOLD, _MOVE, _OUT or _BACK
    stroke: list[int] = field(default_factory=list)  # stroke number, -1 outside strokes
    delay: list[NDArray[np.float64]] = field(default_factory=list)  # (12,) onset delays, s
    over: list[NDArray[np.float64]] = field(default_factory=list)  # (12,) overshoot, counts
    # glove adjustments: start, duration, (22,) lasting offset shift, (22,) transient bend
    tugs: list[tuple[float, float, NDArray[np.float64], NDArray[np.float64]]] = field(
        default_factory=list
    )
    strokes: list[tuple[float, float]] = field(default_factory=list)  # per manipulation step
    end: float = 0.0

    def add(
        self,
        dur: float,
        p0: Any,
        p1: Any,
        m0: Any,
        m1: Any,
        label: str,
        phase: int = 0,
        stroke: int = -1,
        delay: Any = None,
        over: Any = None,
    ) -> None:
        if dur <= 0:
            return
        zero = np.zeros(len(JOINTS))
        self.phase.append(phase)
        self.stroke.append(stroke)
        self.t0.append(self.end)
        self.dur.append(dur)
        self.p0.append(np.asarray(p0, dtype=np.float64))
        self.p1.append(np.asarray(p1, dtype=np.float64))
        self.m0.append(np.asarray(m0, dtype=np.float64))
        self.m1.append(np.asarray(m1, dtype=np.float64))
        self.delay.append(zero if delay is None else np.asarray(delay, dtype=np.float64))
        self.over.append(zero if over is None else np.asarray(over, dtype=np.float64))
        self.label.append(label)
        self.end += dur

    def move(
        self,
        dur: float,
        q0: NDArray[np.float64],
        q1: NDArray[np.float64],
        label: str,
        subject: Subject,
        rng: np.random.Generator,
    ) -> None:
        """A transition from ``q0`` to ``q1`` with per-joint onset delays and overshoot."""
        n = len(JOINTS)
        delay = rng.uniform(0.0, min(subject.onset, 0.4 * dur), n)
        travel = q1 - q0
        over = np.sign(travel) * np.minimum(
            subject.overshoot * np.abs(travel) * rng.uniform(0.5, 1.0, n), MAX_OVERSHOOT
        )
        zero = np.zeros(n)
        self.add(dur, q0, q1, zero, zero, label, _MOVE, delay=delay, over=over)


def _prototype(lib: Any, name: str) -> NDArray[np.float64]:
    proto = lib.prototype(name)
    q = np.array([WRIST_NEUTRAL.get(j, 0.0) for j in JOINTS])
    for j in ANGLE_INPUTS:
        q[_J[j]] = float(proto[j])
    return q


_HOLD, _MOVE, _OUT, _BACK = 0, 1, 2, 3  # timeline phases: held, transition, stroke out/back


def _within(lib: Any, current: str, name: str) -> bool:
    """Whether gesture ``current``'s posture lies inside manipulation ``name``'s: every
    joint ``name`` constrains, ``current`` constrains to the same label (the pistol grasp
    in PG's, whose index is free). A person holding ``current`` is then already in
    ``name``'s posture and starts its strokes from there."""
    new, held = lib.gestures[name], lib.gestures.get(current)
    if held is None or new.motion is None or not new.posture:
        return False
    return all(held.posture.get(joint) == labels for joint, labels in new.posture.items())


def _timeline(
    scenario: Scenario,
    subject: Subject,
    mode: int,
    lib: Any,
    rng: np.random.Generator,
    stroke_speed: float | None = None,
    amplitude: float | None = None,
    minutes: float | None = None,
) -> _Timeline:
    zero = np.zeros(len(JOINTS))
    tl = _Timeline()
    q = zero
    current = ""
    for step in scenario.steps:
        if mode not in step.modes:
            continue
        if step.activity is not None:
            if not current:  # an activity starts from the open hand
                q = subject.posture(lib, "standby")
            duration = step.duration if minutes is None else 60.0 * minutes
            q = _everyday(tl, q, duration, subject, lib, rng)
            current = step.activity
            continue
        name = resolve_gesture(step.gesture, mode)
        gesture = lib.gestures.get(name)
        if gesture is None:
            raise ScenarioError(
                f"unknown gesture {name!r} (library: {', '.join(lib.gestures)})",
                source=scenario.source,
                line=step.line,
                column="gesture",
            )
        moving = gesture.motion is not None and step.repetitions > 0 and step.amplitude != 0
        if (step.repetitions > 0 or step.amplitude != 0) and gesture.motion is None:
            raise ScenarioError(
                f"{name} is a static gesture: it takes no amplitude or repetitions",
                source=scenario.source,
                line=step.line,
                column="amplitude",
            )
        if name != current and current and _within(lib, current, name):
            current = name  # already in the posture (the pistol grasp is PG's): no move
        if name != current:
            target = subject.posture(lib, name)
            target[: len(ANGLE_INPUTS)] += rng.normal(0.0, TRIAL_SIGMA, len(ANGLE_INPUTS))
            if not current:  # the first performed step starts in its posture
                q = target
            else:
                distance = float(np.max(np.abs(target - q)))
                dur = step.transition or float(
                    np.clip(
                        (0.25 + distance / 300.0) / subject.speed * rng.uniform(0.9, 1.1), 0.3, 0.8
                    )
                )
                tl.move(dur, q, target, TRANSITION, subject, rng)
                q = target
            current = name
        tl.add(step.hold * rng.uniform(0.9, 1.1), q, q, zero, zero, name)
        if not moving:
            continue
        direction = np.zeros(len(JOINTS))
        for joint, sign in gesture.motion.joints:
            direction[_J[joint]] = float(sign)
        if stroke_speed is not None:
            mean = stroke_speed
        elif step.speed is not None:  # a step's speed is a peak (1.875 x the mean)
            mean = step.speed / 1.875 * subject.stroke_speed / NOMINAL_STROKE_SPEED
        else:
            mean = subject.stroke_speed
        if amplitude is not None:
            nominal = float(np.copysign(amplitude, step.amplitude))
        else:
            nominal = step.amplitude * subject.amplitude / NOMINAL_AMPLITUDE
        first = tl.end
        for _ in range(step.repetitions):
            amp = nominal * rng.uniform(0.85, 1.15)
            stroke = abs(amp) / (mean * rng.uniform(0.9, 1.1))
            out = direction * amp
            number = max(tl.stroke, default=-1) + 1
            tl.add(stroke, q, q, zero, out, name, _OUT, number)
            tl.add(step.pause * rng.uniform(0.8, 1.2), q, q, out, out, name)
            tl.add(stroke, q, q, out, zero, name, _BACK, number + 1)
            last = tl.end
            tl.add(step.pause * rng.uniform(0.8, 1.2), q, q, zero, zero, name)
        tl.strokes.append((first, last))
    if not current:
        raise ScenarioError(f"no step is performed in {mode}-finger mode", source=scenario.source)
    return tl


# One block of everyday movements, performed in a random order, block after block (as a
# NinaPro exercise goes through all its movements): each finger on its own, then the rest.
_EVERYDAY_BLOCK = (
    *(f"finger {f}" for f in "TIMRP"),
    *("extend", "fist", "point", "pinch", "wrist", "deviate", "tug", "rest"),
)


def _everyday(
    tl: _Timeline,
    q: NDArray[np.float64],
    duration: float,
    subject: Subject,
    lib: Any,
    rng: np.random.Generator,
) -> NDArray[np.float64]:
    """Append ``duration`` s of everyday movement starting in ``q``; returns the end pose."""
    home = q.copy()  # the open hand the movements start from and return to
    full = home.copy()  # each angle joint's most flexed set peak
    for k, var in enumerate(lib.inputs[: len(ANGLE_INPUTS)]):
        full[k] = max(max(label_region(mf)) for mf in var.mfs)
    span = full - home
    e = enslaving_matrix(subject.enslaving, subject.crosstalk)
    zero = np.zeros(len(JOINTS))
    finger = {f: [_J[f"{f}Base"], _J[f"{f}Prox"]] for f in "TIMRP"}
    end = tl.end + duration

    def pose(intent: NDArray[np.float64]) -> NDArray[np.float64]:
        # the neighbours follow what the person means to do (enslaving), up to the
        # joint's most flexed posture
        return np.asarray(np.minimum(home + e @ (intent - home), np.maximum(full, intent)))

    def go(target: NDArray[np.float64], hold: float) -> None:
        # move to target and hold it; the activity ends with the first move past its end
        nonlocal q
        if tl.end >= end:
            return
        dur = float(np.clip(np.exp(rng.uniform(np.log(0.2), np.log(2.5))) / subject.speed,
                            0.2, 2.5))  # fmt: skip
        tl.move(dur, q, target, EVERYDAY, subject, rng)
        q = target
        tl.add(min(hold, max(end - tl.end, 0.2)), q, q, zero, zero, EVERYDAY)

    def rest_pose() -> NDArray[np.float64]:
        intent = home.copy()
        for joints in finger.values():
            intent[joints] += rng.uniform(0.1, 0.4) * span[joints]
        intent[-2:] += rng.normal(0.0, 5.0, 2)
        return pose(intent)

    block: list[str] = []
    while tl.end < end:
        if not block:
            block = [_EVERYDAY_BLOCK[i] for i in rng.permutation(len(_EVERYDAY_BLOCK))]
        kind = block.pop()
        intent = home.copy()
        if kind.startswith("finger"):  # one finger flexes and extends, 1-4 times
            joints = finger[kind[-1]]
            for _ in range(int(rng.integers(1, 5))):
                flexed = home.copy()
                flexed[joints] += rng.uniform(0.3, 1.0) * span[joints]
                go(pose(flexed), rng.uniform(0.1, 1.0))
                go(home, rng.uniform(0.1, 0.8))
            continue
        if kind == "extend":  # a finger stretched back beyond the open hand
            intent[finger[str(rng.choice(list("IMRP")))]] -= rng.uniform(5.0, 20.0)
        elif kind == "fist":
            for f in "IMRP":
                intent[finger[f]] += rng.uniform(0.7, 1.0, 2) * span[finger[f]]
            intent[finger["T"]] += rng.uniform(0.3, 0.6, 2) * span[finger["T"]]
        elif kind == "point":  # index straight, the others curled
            for f in "MRP":
                intent[finger[f]] += rng.uniform(0.6, 1.0, 2) * span[finger[f]]
            intent[finger["T"]] += rng.uniform(0.3, 0.6, 2) * span[finger["T"]]
        elif kind == "pinch":  # thumb and index tips meet
            intent[finger["T"]] += rng.uniform(0.4, 0.7, 2) * span[finger["T"]]
            intent[finger["I"]] += rng.uniform(0.3, 0.6, 2) * span[finger["I"]]
        elif kind == "wrist":  # flexion or extension
            intent[_J["P2"]] += rng.choice([-1.0, 1.0]) * rng.uniform(20.0, 60.0)
        elif kind == "deviate":  # radial or ulnar deviation
            intent[_J["P3"]] += rng.choice([-1.0, 1.0]) * rng.uniform(15.0, 40.0)
        elif kind == "tug":  # the other hand pulls the glove straight
            dur = rng.uniform(0.2, 0.4)
            which = rng.choice(len(SENSORS_22), int(rng.integers(2, 6)), replace=False)
            shift, bend = np.zeros(len(SENSORS_22)), np.zeros(len(SENSORS_22))
            shift[which] = rng.choice([-1.0, 1.0], len(which)) * rng.uniform(2.0, 6.0, len(which))
            bend[which] = rng.choice([-1.0, 1.0], len(which)) * rng.uniform(5.0, 20.0, len(which))
            tl.tugs.append((tl.end, dur, shift, bend))
            tl.add(dur + rng.uniform(0.3, 1.0), q, q, zero, zero, EVERYDAY)
            continue
        if kind == "rest":
            go(rest_pose(), rng.uniform(1.0, 5.0))
        else:
            go(pose(intent), rng.uniform(0.2, 2.5))
        if rng.random() < 0.5:
            go(home, rng.uniform(0.3, 1.5))
        else:
            go(rest_pose(), rng.uniform(1.0, 5.0))
    return q


@dataclass(frozen=True, eq=False)
class Truth:
    """What the virtual operator intended on every frame (ground truth for evaluation).

    Attributes:
        phase: (n,) int8: 0 a posture held (or a pause between strokes), 1 a transition
            between postures (or an everyday movement), 2 a stroke outward, 3 a stroke
            back.
        stroke: (n,) int: the stroke's number within the recording (out and back are two
            strokes), -1 outside strokes.
        speed: (n,) float64: intended speed of the fastest moving manipulation joint,
            counts/s (0 outside strokes).
        joints: (n, 12) float64: the intended joint positions (:data:`JOINTS`, counts,
            with onset delays, overshoot and enslaving), before the glove's cross-talk,
            gain, offset, slip, noise and read-out.
    """

    phase: NDArray[np.int8]
    stroke: NDArray[np.int64]
    speed: NDArray[np.float64]
    joints: NDArray[np.float64]

    @property
    def moving(self) -> NDArray[np.bool_]:
        """(n,) frames inside a stroke (out or back)."""
        return np.asarray(self.phase >= _OUT)


def simulate(scenario: Scenario, **kwargs: Any) -> Recording:
    """Generate the glove frames of a subject performing ``scenario``.

    Keyword arguments as :func:`simulate_with_truth`; returns only the recording.
    """
    return simulate_with_truth(scenario, **kwargs)[0]


def simulate_with_truth(
    scenario: Scenario,
    *,
    subject: int = 0,
    seed: int = 0,
    mode: int = 3,
    rate: float = 90.0,
    library: Any = None,
    url: str | None = None,
    fit: float = 1.0,
    stroke_speed: float | None = None,
    amplitude: float | None = None,
    button: bool = False,
    minutes: float | None = None,
) -> tuple[Recording, Truth]:
    """Generate the glove frames of ``subject`` performing ``scenario``, with the truth.

    Args:
        scenario: what to perform (:func:`~handyman.sim.scenarios.resolve_scenario`).
        subject: built-in subject 0..N_SUBJECTS-1.
        seed: session seed (timing jitter, noise); the subject stays the same person.
        mode: finger mode 2, 3 or 5 (picks the formation and grasp gestures).
        rate: frame rate, Hz.
        library: a gesture library; default :func:`handyman.edges.library.load_library`'s.
        url: recorded in the result's metadata.
        fit: glove misfit factor (module docstring, "Glove fit"); 1 is the subject as
            built in.
        stroke_speed: mean stroke speed, counts/s, for every stroke (overrides the
            scenario's and the subject's speed; each stroke still varies by ±10 %).
        amplitude: stroke amplitude, counts, for every manipulation step (overrides the
            scenario's and the subject's; each stroke still varies by ±15 %).
        button: also give the wrist button (module docstring, "Wrist button"); without
            it ``Recording.button`` is None.
        minutes: length of every activity step (everyday movement), minutes; default
            the scenario's ``duration``.

    Returns:
        A labelled 22-sensor :class:`~handyman.edges.glove.recording.Recording` and the
        operator's :class:`Truth`.

    Raises:
        ScenarioError: the scenario names an unknown gesture, gives a static gesture a
            motion, or does not support ``mode``.
        ValueError: subject, mode, rate, stroke speed, amplitude or minutes out of range.
    """
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode}")
    if mode not in scenario.modes:
        raise ScenarioError(
            f"scenario {scenario.name!r} is not performed in {mode}-finger mode "
            f"(modes: {', '.join(map(str, scenario.modes))})",
            source=scenario.source,
            column="modes",
        )
    if not rate > 0:
        raise ValueError(f"rate must be positive, got {rate}")
    for key, value in (("stroke_speed", stroke_speed), ("amplitude", amplitude),
                       ("minutes", minutes)):  # fmt: skip
        if value is not None and not value > 0:
            raise ValueError(f"{key} must be positive, got {value}")
    subj = get_subject(subject, fit=fit)
    if library is None:
        from ..edges.library import load_library

        library = load_library()
    rng = np.random.default_rng([seed, subject, mode])
    tl = _timeline(scenario, subj, mode, library, rng, stroke_speed, amplitude, minutes)

    n = int(np.floor(tl.end * rate + 1e-9))
    t = np.arange(n) / rate  # (n,)
    t0 = np.array(tl.t0)
    seg = np.clip(np.searchsorted(t0, t, side="right") - 1, 0, len(t0) - 1)  # (n,)
    dur = np.array(tl.dur)[seg]  # (n,)
    tau = (t - t0[seg]) / dur  # (n,)
    s = minimum_jerk(tau)[:, None]  # (n, 1)
    phase = np.array(tl.phase, dtype=np.int8)[seg]  # (n,)
    p0, p1 = np.array(tl.p0)[seg], np.array(tl.p1)[seg]  # (n, 12)
    m0, m1 = np.array(tl.m0)[seg], np.array(tl.m1)[seg]
    e = enslaving_matrix(subj.enslaving, subj.crosstalk)
    e_off = e - np.eye(len(JOINTS))
    motion = m0 + (m1 - m0) * s  # (n, 12) intended manipulation displacement
    transient = (p1 - p0) * (2.0 * s * (1.0 - s))  # (n, 12) zero at both ends of a move
    # Per-joint onset delays: joint j starts delay[j] late and still arrives at the end.
    delay = np.array(tl.delay)[seg]  # (n, 12)
    elapsed = (t - t0[seg])[:, None]  # (n, 1)
    s_joint = minimum_jerk((elapsed - delay) / (dur[:, None] - delay))  # (n, 12)
    # Overshoot settles back after its transition, before the next one starts: a joint
    # given less time than ``settle`` overshoots less, in proportion.
    over = np.array(tl.over)  # (segments, 12)
    moves = np.flatnonzero(np.array(tl.phase) == _MOVE)
    ends = t0[moves] + np.array(tl.dur)[moves]  # (moves,)
    gap = np.r_[t0[moves[1:]], tl.end] - ends
    settle = np.maximum(np.minimum(subj.settle, gap), 1e-9)
    over[moves] *= np.minimum(1.0, gap / subj.settle)[:, None]
    q = p0 + (p1 + over[seg] - p0) * s_joint + motion @ e.T + transient @ e_off.T  # (n, 12)
    last = np.searchsorted(ends, t, side="right") - 1  # (n,) the transition that ended last
    since = (t - ends[np.maximum(last, 0)]) / settle[np.maximum(last, 0)] if len(moves) else t
    settling = (last >= 0) & (since < 1.0) & (phase != _MOVE)
    residue = over[moves[last[settling]]] if len(moves) else np.zeros((0, len(JOINTS)))
    q[settling] += residue * (1.0 - minimum_jerk(since[settling]))[:, None]

    rest = _prototype(library, "standby")
    base, d = _sensor_map(rest)
    nominal = crosstalk(base + (q - rest) @ d.T, base, subj.abduction)  # (n, 22)
    bend = base + subj.gain * (nominal - base) + subj.offset
    bend += _tugs(tl.tugs, t)

    noise_rng = np.random.default_rng([seed, subject, mode, 1])
    k = len(SENSORS_22)
    bend += tremor(noise_rng, n, rate, subj.tremor_hz, subj.tremor)
    bend += subj.sway * _band_noise(noise_rng, n, rate, k, lambda f: 1.0 / (1.0 + (f / 0.7) ** 4))
    periods = noise_rng.uniform(30.0, 120.0, k)
    phases = noise_rng.uniform(0.0, 2 * np.pi, k)
    amps = subj.drift * noise_rng.uniform(0.3, 1.0, k)
    bend += amps * np.sin(2 * np.pi * t[:, None] / periods + phases)
    bend += noise_rng.normal(0.0, subj.noise, (n, k))
    bend += glove_slip(noise_rng, t, subj.slip)
    counts = readout(bend, subj.hysteresis)  # (n, 22)
    counts = spikes(np.random.default_rng([seed, subject, mode, 3]), counts, rate, subj.spike_rate)

    labels = np.array(tl.label, dtype=str)[seg]
    meta = {
        "scenario": scenario.name,
        "subject": str(subject),
        "seed": str(seed),
        "mode": str(mode),
    }
    if fit != 1.0:
        meta["fit"] = f"{fit:g}"
    if url:
        meta["source"] = url
    tc = np.clip(tau, 0.0, 1.0)
    ds = 30.0 * tc * tc * (1.0 - tc) * (1.0 - tc) / dur  # (n,) minimum-jerk ds/dt, 1/s
    speed = np.where(phase >= _OUT, ds * np.max(np.abs(m1 - m0), axis=1), 0.0)
    truth = Truth(phase, np.array(tl.stroke, dtype=np.int64)[seg], speed, q)
    pressed = _button(tl.strokes, t, np.random.default_rng([seed, subject, mode, 2]))
    return Recording(t, counts, rate, labels, pressed if button else None, meta, url), truth


def _tugs(
    tugs: list[tuple[float, float, NDArray[np.float64], NDArray[np.float64]]],
    t: NDArray[np.float64],
) -> NDArray[np.float64]:
    """(n, 22) offsets from glove adjustments: a lasting shift and a bend while pulled."""
    out = np.zeros((len(t), len(SENSORS_22)))
    for start, dur, shift, bend in tugs:
        i0, i1 = np.searchsorted(t, [start, start + dur])
        x = (t[i0:i1] - start) / dur  # (m,)
        out[i0:i1] += np.outer(minimum_jerk(x), shift) + np.outer(np.sin(np.pi * x), bend)
        out[i1:] += shift
    return out


def _button(
    strokes: list[tuple[float, float]], t: NDArray[np.float64], rng: np.random.Generator
) -> NDArray[np.bool_]:
    """(n,) wrist button: pressed ~0.2 s before a manipulation step's strokes to ~0.2 s after."""
    pressed = np.zeros(len(t), dtype=bool)
    for first, last in strokes:
        lead, lag = rng.uniform(0.15, 0.25, 2)
        pressed |= (t >= first - lead) & (t < last + lag)
    return pressed
