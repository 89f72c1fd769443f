"""The virtual operator: a person wearing a CyberGlove, performing a scenario.

The model, from intention to bytes (each stage vectorised over all frames):

1. **Postures** come from the gesture library (:func:`handyman.gestures.load_library`):
   ``lib.prototype(name)`` gives nominal raw counts for the ten angle joints; the wrist
   (P2 = WristPitch, P3 = WristYaw) rests at :data:`WRIST_NEUTRAL` unless it is the moving
   joint. Each subject performs each gesture a little differently (a fixed per-subject,
   per-gesture bias), and each repetition again (a per-step jitter drawn from ``seed``).
2. **Transitions** between postures follow minimum-jerk trajectories,
   s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, lasting 0.25 s + distance / 300 counts/s, scaled by the
   subject's speed and clipped to 0.3–0.8 s.
3. **Manipulations** move the gesture's joints (``motion.joints``, with their directions)
   in out-and-back minimum-jerk strokes of the step's amplitude; a stroke of amplitude A
   at peak speed v lasts 1.875·A/v. The default peak speed is 15 % of the library's rate
   range (150 counts/s for ±1000), inside its rate sets.
4. **Enslaving**: moving one finger moves its neighbours by a fraction (ring and middle
   the most, the thumb hardly); wrist abduction and flexion drag each other along (20 %,
   the thesis's Y/Z-translation overlap); wrist motion disturbs the finger base sensors a
   little.
   During transitions the neighbours overshoot transiently and settle on the target.
5. **Sensors**: the 12 modelled joints drive the other 10 sensors (DIP follows PIP,
   abductions close as the fingers flex, the palm arches with the ring and little finger).
6. **Subject**: per-sensor gain about the open-hand reading (hand size, glove fit) and
   offset; then physiological tremor (8–12 Hz, common to the hand plus a per-sensor part),
   postural sway (< 1.5 Hz), slow drift (30–120 s periods), white sensor noise, and
   rounding to 8-bit counts clipped to 1..254. A held posture is never perfectly still.

Every frame carries its ground-truth label: the gesture's name while its posture is held
or its joints perform its motion, ``"transition"`` while moving between postures.

Subjects 0..:data:`N_SUBJECTS`−1 are built in. Subject 0 is the nominal, calibrated
subject (gain 1, offset 0, no posture bias); the others are drawn from a fixed seed and
differ in gains, offsets, style, speed, noise, tremor and enslaving. For a given scenario,
subject, seed and mode the output is identical on every run.

**Glove fit** (``fit``, default 1): how badly the glove sits on the hand, as a factor on
the subject's own gain deviation and offsets: gain ``1 + fit·(gain − 1)``, offset
``fit·offset``. ``fit=1`` is the subject as built in (bit for bit), ``fit=0`` a perfectly
fitted glove, ``fit=2`` a loose or ill-sized one (gains 0.5–1.6, offsets up to ±40 counts):
the case per-user calibration (:mod:`handyman.calibration`) is for. At most
:data:`MAX_FIT`, where the lowest gain is still positive. Subject 0 has gain 1
and offset 0, so its glove fits at any ``fit``.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ScenarioError
from ..features import ANGLE_INPUTS
from .recording import Recording
from .scenarios import MODES, Scenario, resolve_gesture
from .sensors import RAW_MAX, RAW_MIN, SENSORS_22, THESIS_SENSORS

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = [
    "DESIGN_SUBJECTS",
    "HELD_OUT_SUBJECTS",
    "JOINTS",
    "MAX_FIT",
    "N_SUBJECTS",
    "TRANSITION",
    "WRIST_NEUTRAL",
    "Subject",
    "Truth",
    "enslaving_matrix",
    "get_subject",
    "minimum_jerk",
    "simulate",
    "simulate_with_truth",
]

N_SUBJECTS = 12
#: Subjects anything may be tuned on (thresholds, sets, windows, scenario speeds).
DESIGN_SUBJECTS: tuple[int, ...] = tuple(range(N_SUBJECTS))
#: Subjects only ``handyman eval`` and the published figures use.
HELD_OUT_SUBJECTS: tuple[int, ...] = ()
#: Largest glove misfit factor: at 3 the lowest built-in gain (0.75) becomes 0.25.
MAX_FIT = 3.0
TRANSITION = "transition"  # label of frames moving between postures
JOINTS: tuple[str, ...] = (*ANGLE_INPUTS, "P2", "P3")  # the 12 modelled joints, raw counts
WRIST_NEUTRAL = {"P2": 128.0, "P3": 128.0}  # nominal wrist counts, hand in line with forearm
SPEED_FRACTION = 0.15  # default stroke peak speed, as a fraction of the rate range
TRIAL_SIGMA = 1.5  # counts: how much one repetition of a posture differs from the next
_SUBJECT_SEED = 0x48414E44  # seeds the built-in subjects ("HAND")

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
# Tremor weight per sensor: fingers full, thumb a little less, the rest half.
_TREMOR_WEIGHT = np.array(
    [0.8, 0.8, 0.8, 0.5] + [1.0, 1.0, 1.0] * 2 + [0.5] + [1.0, 1.0, 1.0, 0.5] * 2 + [0.5, 0.5, 0.5]
)


@dataclass(frozen=True, eq=False)
class Subject:
    """One simulated person (see the module docstring).

    Attributes:
        index: subject number.
        gain: (22,) per-sensor gain about the open-hand reading.
        offset: (22,) per-sensor offset, counts.
        style: σ of the per-gesture posture bias, counts.
        speed: movement speed factor (1 = nominal).
        noise: white sensor noise σ, counts.
        tremor_hz: tremor centre frequency, Hz (8–12).
        tremor: tremor RMS at a full-weight sensor, counts.
        sway: postural sway RMS, counts.
        drift: slow drift amplitude, counts.
        enslaving: scale of the finger-coupling fractions (1 = nominal).
        crosstalk: scale of the wrist-to-finger crosstalk (1 = nominal).
    """

    index: int
    gain: NDArray[np.float64]
    offset: NDArray[np.float64]
    style: float
    speed: float
    noise: float
    tremor_hz: float
    tremor: float
    sway: float
    drift: float
    enslaving: float
    crosstalk: float

    def posture_bias(self, gesture: str) -> NDArray[np.float64]:
        """(12,) this subject's fixed way of deviating from ``gesture``'s prototype."""
        if self.style == 0:
            return np.zeros(len(JOINTS))
        rng = np.random.default_rng([_SUBJECT_SEED, self.index, zlib.crc32(gesture.encode())])
        bias = rng.normal(0.0, self.style, len(JOINTS))
        bias[-2:] *= 0.5  # the wrist is held more consistently than finger postures
        return bias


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


def _builtin_subject(index: int) -> Subject:
    if index == 0:
        ones = np.ones(len(SENSORS_22))
        return Subject(0, ones, 0 * ones, 0.0, 1.0, 0.25, 10.0, 0.2, 0.4, 1.0, 1.0, 1.0)
    rng = np.random.default_rng([_SUBJECT_SEED, index])
    n = len(SENSORS_22)
    return Subject(
        index=index,
        gain=np.clip(rng.normal(1.0, 0.12, n), 0.75, 1.3),
        offset=np.clip(rng.normal(0.0, 8.0, n), -20.0, 20.0),
        style=float(rng.uniform(2.0, 6.0)),
        speed=float(rng.uniform(0.7, 1.35)),
        noise=float(rng.uniform(0.15, 0.45)),
        tremor_hz=float(rng.uniform(8.0, 12.0)),
        tremor=float(rng.uniform(0.1, 0.35)),
        sway=float(rng.uniform(0.2, 0.6)),
        drift=float(rng.uniform(0.5, 3.0)),
        enslaving=float(rng.uniform(0.5, 1.5)),
        crosstalk=float(rng.uniform(0.5, 1.5)),
    )


def minimum_jerk(tau: NDArray[np.float64]) -> NDArray[np.float64]:
    """Minimum-jerk position profile s(τ) for τ in [0, 1] (clipped outside)."""
    x = np.clip(tau, 0.0, 1.0)
    return x * x * x * (10.0 + x * (-15.0 + 6.0 * x))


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


def _band_noise(
    rng: np.random.Generator, n: int, rate: float, channels: int, shape: Any
) -> NDArray[np.float64]:
    """(n, channels) Gaussian noise of unit RMS with spectrum ``shape(f)`` (FFT shaping)."""
    if n < 8:
        return np.zeros((n, channels))
    spectrum = np.fft.rfft(rng.standard_normal((n, channels)), axis=0)
    x = np.fft.irfft(spectrum * shape(np.fft.rfftfreq(n, 1.0 / rate))[:, None], n, axis=0)
    rms = np.sqrt(np.mean(x * x, axis=0))
    return np.asarray(x / np.where(rms > 0, rms, 1.0))


@dataclass
class _Timeline:
    """Segments, each with posture and motion displacement at its start and end."""

    t0: list[float]
    dur: list[float]
    p0: list[NDArray[np.float64]]
    p1: list[NDArray[np.float64]]
    m0: list[NDArray[np.float64]]
    m1: list[NDArray[np.float64]]
    label: list[str]
    phase: list[int] = field(default_factory=list)  # _HOLD, _MOVE, _OUT or _BACK
    stroke: list[int] = field(default_factory=list)  # stroke number, -1 outside strokes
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
    ) -> None:
        if dur <= 0:
            return
        self.phase.append(phase)
        self.stroke.append(stroke)
        self.t0.append(self.end)
        self.dur.append(dur)
        self.p0.append(np.asarray(p0, dtype=np.float64))
        self.p1.append(np.asarray(p1, dtype=np.float64))
        self.m0.append(np.asarray(m0, dtype=np.float64))
        self.m1.append(np.asarray(m1, dtype=np.float64))
        self.label.append(label)
        self.end += dur


def _prototype(lib: Any, name: str) -> NDArray[np.float64]:
    proto = lib.prototype(name)
    q = np.array([WRIST_NEUTRAL.get(j, 0.0) for j in JOINTS])
    for j in ANGLE_INPUTS:
        q[_J[j]] = float(proto[j])
    return q


def _library_speed(lib: Any) -> float:
    lo, hi = lib.rate_range
    return SPEED_FRACTION * max(abs(float(lo)), abs(float(hi)))


_HOLD, _MOVE, _OUT, _BACK = 0, 1, 2, 3  # timeline phases: held, transition, stroke out/back


def _timeline(
    scenario: Scenario,
    subject: Subject,
    mode: int,
    lib: Any,
    rng: np.random.Generator,
    stroke_speed: float | None = None,
    amplitude: float | None = None,
) -> _Timeline:
    zero = np.zeros(len(JOINTS))
    tl = _Timeline([], [], [], [], [], [], [])
    default_speed = _library_speed(lib)
    q = zero
    current = ""
    for step in scenario.steps:
        if mode not in step.modes:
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
        if name != current:
            target = _prototype(lib, name) + subject.posture_bias(name)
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
                tl.add(dur, q, target, zero, zero, TRANSITION, _MOVE)
                q = target
            current = name
        tl.add(step.hold * rng.uniform(0.9, 1.1), q, q, zero, zero, name)
        if not moving:
            continue
        direction = np.zeros(len(JOINTS))
        for joint, sign in gesture.motion.joints:
            direction[_J[joint]] = float(sign)
        # A minimum-jerk stroke's peak speed is 1.875 times its mean speed.
        if stroke_speed is not None:
            peak = 1.875 * stroke_speed
        else:
            peak = (step.speed or default_speed) * subject.speed
        nominal = step.amplitude if amplitude is None else np.copysign(amplitude, step.amplitude)
        for _ in range(step.repetitions):
            amp = nominal * rng.uniform(0.85, 1.15)
            stroke = 1.875 * abs(amp) / (peak * rng.uniform(0.9, 1.1))
            out = direction * amp
            number = max(tl.stroke, default=-1) + 1
            tl.add(stroke, q, q, zero, out, name, _OUT, number)
            tl.add(step.pause * rng.uniform(0.8, 1.2), q, q, out, out, name)
            tl.add(stroke, q, q, out, zero, name, _BACK, number + 1)
            tl.add(step.pause * rng.uniform(0.8, 1.2), q, q, zero, zero, name)
    if not current:
        raise ScenarioError(f"no step is performed in {mode}-finger mode", source=scenario.source)
    return tl


@dataclass(frozen=True, eq=False)
class Truth:
    """What the virtual operator intended on every frame (ground truth for evaluation).

    Attributes:
        phase: (n,) int8: 0 a posture held (or a pause between strokes), 1 a transition
            between postures, 2 a stroke outward, 3 a stroke back.
        stroke: (n,) int: the stroke's number within the recording (out and back are two
            strokes), -1 outside strokes.
        speed: (n,) float64: intended speed of the fastest moving manipulation joint,
            counts/s (0 outside strokes).
        joints: (n, 12) float64: the intended joint positions (:data:`JOINTS`, counts),
            before the glove's gain, offset and noise.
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
) -> tuple[Recording, Truth]:
    """Generate the glove frames of ``subject`` performing ``scenario``, with the truth.

    Args:
        scenario: what to perform (:func:`~handyman.glove.scenarios.resolve_scenario`).
        subject: built-in subject 0..N_SUBJECTS-1.
        seed: session seed (timing jitter, noise); the subject stays the same person.
        mode: finger mode 2, 3 or 5 (picks the formation and grasp gestures).
        rate: frame rate, Hz.
        library: a gesture library; default :func:`handyman.gestures.load_library`'s.
        url: recorded in the result's metadata.
        fit: glove misfit factor (module docstring, "Glove fit"); 1 is the subject as
            built in.
        stroke_speed: mean stroke speed, counts/s, for every stroke (overrides the
            scenario's and the subject's speed; each stroke still varies by ±10 %).
        amplitude: stroke amplitude, counts, for every manipulation step (overrides the
            scenario's; each stroke still varies by ±15 %).

    Returns:
        A labelled 22-sensor :class:`~handyman.glove.recording.Recording` and the
        operator's :class:`Truth`.

    Raises:
        ScenarioError: the scenario names an unknown gesture, gives a static gesture a
            motion, or does not support ``mode``.
        ValueError: subject, mode, rate, stroke speed or amplitude out of range.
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
    if stroke_speed is not None and not stroke_speed > 0:
        raise ValueError(f"stroke_speed must be positive, got {stroke_speed}")
    if amplitude is not None and not amplitude > 0:
        raise ValueError(f"amplitude must be positive, got {amplitude}")
    subj = get_subject(subject, fit=fit)
    if library is None:
        from ..gestures import load_library

        library = load_library()
    rng = np.random.default_rng([seed, subject, mode])
    tl = _timeline(scenario, subj, mode, library, rng, stroke_speed, amplitude)

    n = int(np.floor(tl.end * rate + 1e-9))
    t = np.arange(n) / rate  # (n,)
    t0 = np.array(tl.t0)
    seg = np.clip(np.searchsorted(t0, t, side="right") - 1, 0, len(t0) - 1)  # (n,)
    dur = np.array(tl.dur)[seg]  # (n,)
    tau = (t - t0[seg]) / dur  # (n,)
    s = minimum_jerk(tau)[:, None]  # (n, 1)
    p0, p1 = np.array(tl.p0)[seg], np.array(tl.p1)[seg]  # (n, 12)
    m0, m1 = np.array(tl.m0)[seg], np.array(tl.m1)[seg]
    e = enslaving_matrix(subj.enslaving, subj.crosstalk)
    e_off = e - np.eye(len(JOINTS))
    motion = m0 + (m1 - m0) * s  # (n, 12) intended manipulation displacement
    transient = (p1 - p0) * (2.0 * s * (1.0 - s))  # (n, 12) zero at both ends of a move
    q = p0 + (p1 - p0) * s + motion @ e.T + transient @ e_off.T  # (n, 12)

    rest = _prototype(library, "standby")
    base, d = _sensor_map(rest)
    nominal = base + (q - rest) @ d.T  # (n, 22)
    raw = base + subj.gain * (nominal - base) + subj.offset

    noise_rng = np.random.default_rng([seed, subject, mode, 1])
    k = len(SENSORS_22)
    f0 = subj.tremor_hz
    tremor = _band_noise(noise_rng, n, rate, k + 1, lambda f: np.exp(-0.5 * ((f - f0) / 0.8) ** 2))
    raw += subj.tremor * _TREMOR_WEIGHT * (0.8 * tremor[:, :1] + 0.6 * tremor[:, 1:])
    raw += subj.sway * _band_noise(noise_rng, n, rate, k, lambda f: 1.0 / (1.0 + (f / 0.7) ** 4))
    periods = noise_rng.uniform(30.0, 120.0, k)
    phases = noise_rng.uniform(0.0, 2 * np.pi, k)
    amps = subj.drift * noise_rng.uniform(0.3, 1.0, k)
    raw += amps * np.sin(2 * np.pi * t[:, None] / periods + phases)
    raw += noise_rng.normal(0.0, subj.noise, (n, k))
    counts = np.clip(np.rint(raw), RAW_MIN, RAW_MAX).astype(np.uint8)  # (n, 22)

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
    phase = np.array(tl.phase, dtype=np.int8)[seg]  # (n,)
    tc = np.clip(tau, 0.0, 1.0)
    ds = 30.0 * tc * tc * (1.0 - tc) * (1.0 - tc) / dur  # (n,) minimum-jerk ds/dt, 1/s
    speed = np.where(phase >= _OUT, ds * np.max(np.abs(m1 - m0), axis=1), 0.0)
    truth = Truth(phase, np.array(tl.stroke, dtype=np.int64)[seg], speed, q)
    return Recording(t, counts, rate, labels, None, meta, url), truth
