"""The glove stages, from intended joints to bytes: sensor map, cross-talk, tremor, slip,
read-out and spikes, and the glove adjustments' offsets (stages 6-9).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.sensors import RAW_MAX, RAW_MIN, SENSORS_22, THESIS_SENSORS
from .body import minimum_jerk
from .subjects import _J, _S, JOINTS

if TYPE_CHECKING:
    from numpy.typing import NDArray

#: Fraction of an abduction sensor's change seen on each neighbouring flex sensor.
AB_TO_FLEX = 0.10
#: Flex-to-abduction cross-talk: FLEX_TO_AB·d·|d|/128 counts for a flex change of d.
FLEX_TO_AB = 0.15

_SLIP_HORIZON = 300.0  # s: glove slip reaches its rms amplitude after this long
_SPIKE = (15.0, 60.0)  # counts: size range of a one-sample spike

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
