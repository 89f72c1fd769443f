"""The built-in subjects: who they are, their parameters and where each holds a posture.

See :mod:`handyman.sim.operator` for the distributions and the design/held-out split.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.features import ANGLE_INPUTS
from ...core.sensors import SENSORS_22, THESIS_SENSORS

if TYPE_CHECKING:
    from numpy.typing import NDArray

#: Subjects anything may be tuned on (thresholds, sets, windows, scenario speeds).
DESIGN_SUBJECTS: tuple[int, ...] = tuple(range(12))
#: Subjects only ``handyman eval`` and the published figures use.
HELD_OUT_SUBJECTS: tuple[int, ...] = tuple(range(12, 24))
#: Number of built-in subjects (design and held-out).
N_SUBJECTS = len(DESIGN_SUBJECTS) + len(HELD_OUT_SUBJECTS)
#: Largest glove misfit factor: at 3 the lowest built-in gain (0.7) becomes 0.1.
MAX_FIT = 3.0

JOINTS: tuple[str, ...] = (*ANGLE_INPUTS, "P2", "P3")  # the 12 modelled joints, raw counts
WRIST_NEUTRAL = {"P2": 128.0, "P3": 128.0}  # nominal wrist counts, hand in line with forearm
#: Subject 0's mean stroke speed, counts/s (a peak of 150 counts/s).
NOMINAL_STROKE_SPEED = 80.0
#: Subject 0's stroke amplitude, counts: a step's amplitude is performed as is by it.
NOMINAL_AMPLITUDE = 30.0

_DESIGN_SEED = 0x48414E44  # seeds the design subjects ("HAND")
_HELD_OUT_SEED = 0x484F4C44  # seeds the held-out subjects ("HOLD")

_J = {name: i for i, name in enumerate(JOINTS)}
_S = {name: i for i, name in enumerate(SENSORS_22)}


@dataclass(frozen=True, eq=False)
class Subject:
    """One simulated person (:mod:`handyman.sim.operator` gives the distributions).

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

    ``fit`` scales the glove's misfit: the gain deviation and the offsets
    (:mod:`handyman.sim.operator`, "Glove fit"); 1 leaves the subject as built in.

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


def _prototype(lib: Any, name: str) -> NDArray[np.float64]:
    proto = lib.prototype(name)
    q = np.array([WRIST_NEUTRAL.get(j, 0.0) for j in JOINTS])
    for j in ANGLE_INPUTS:
        q[_J[j]] = float(proto[j])
    return q
