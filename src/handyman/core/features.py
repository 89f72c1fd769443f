"""Raw glove counts → the thesis's 22 FIS inputs: 10 joint angles and 12 joint rates.

Angles are the raw 8-bit counts of the ten finger sensors (the thesis's Table 3.2 ranges
are raw counts). Rates are in **counts per second**, from a motion estimator chosen from
the glove's noise model (docs/gestures.md, "Noise model and motion floor"):

1. **Despiking.** A sample that jumps more than :data:`SPIKE_JUMP` counts from the previous
   one is replaced by the median of the last three samples: a one-sample spike of tens of
   counts never reaches the slope, and a genuine jump that fast (> 720 counts/s) only
   comes one frame later. Smaller steps pass unchanged, with no delay.
2. **Multi-scale least-squares slopes.** Causal slopes over the last k frames for every k
   in :data:`RATE_WINDOWS`::

       slope_k[n] = rate_hz · Σ_i a_i · z[n-k+1+i] / (Σ_i a_i² / 2),   a_i = 2i - (k-1)

   A window's slope is **significant** when its magnitude reaches the window's threshold
   (:data:`RATE_THRESHOLDS`, counts/s at 90 Hz, scaled with the frame rate): above what a
   held joint's noise reaches in that window. The rate is the slope of the shortest
   significant window, so a fast stroke is measured with 3 frames of delay and a slow one
   with the long window it needs to rise above the noise.
3. **Hysteresis.** Once a joint moves, it stays moving while the slope of the release
   window (:data:`RELEASE_WINDOW`, 25 frames) is at least :data:`RATE_RELEASE` (the rate
   is then that slope), which carries a stroke through its slow ends and short pauses;
   when it falls below, the rate is 0. A joint at rest has rate **exactly 0**.

So a rate is either 0 or at least :data:`RATE_RELEASE` in magnitude, and a joint at rest
reaches a non-zero rate only through a significant window: the motion floor is the
longest window's threshold (:func:`motion_floor`, 9 counts/s at 90 Hz).

Properties (tested in ``tests/test_features.py``):

* **Ramp**: a ramp of m counts/frame gives exactly ``m · rate_hz`` once a window is full
  and significant (integer sums, one final division).
* **Delay**: a window's slope is the slope at its centre, (k-1)/2 frames back: 3 frames
  (33 ms at 90 Hz) for a fast stroke (:func:`rate_delay_frames`), 22 frames for the
  slowest; the time to the first non-zero rate is measured per stroke speed in
  docs/gestures.md ("Noise model and motion floor").
* **Still hand**: constant input, and the noise model's held joint, give rate 0.
* **Spikes**: a one-sample spike of more than :data:`SPIKE_JUMP` counts leaves the rates
  unchanged.
* **Start**: the first k-1 frames have no slope of window k; the first 6 frames rate 0.

``window=k`` selects the single k-frame least-squares slope instead (no despiking, no
threshold: the estimator of the thesis-era library, for comparison).

:func:`compute_features` works on a batch; :class:`FeatureExtractor` is the same filter
for the frame-by-frame loop and returns bit-identical numbers.
"""

from __future__ import annotations

import math
from operator import itemgetter
from typing import TYPE_CHECKING

import numpy as np

from .sensors import THESIS_SENSORS, sensor_index

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "ANGLE_INPUTS",
    "FEATURE_NAMES",
    "RATE_INPUTS",
    "RATE_RELEASE",
    "RATE_THRESHOLDS",
    "RATE_WINDOW",
    "RATE_WINDOWS",
    "REFERENCE_RATE_HZ",
    "RELEASE_WINDOW",
    "SPIKE_JUMP",
    "THESIS_SENSORS",
    "Despiker",
    "FeatureExtractor",
    "compute_features",
    "despike",
    "motion_floor",
    "rate_delay_frames",
]

ANGLE_INPUTS: tuple[str, ...] = (
    "TBase",
    "TProx",
    "IBase",
    "IProx",
    "MBase",
    "MProx",
    "RBase",
    "RProx",
    "PBase",
    "PProx",
)
_RATE_JOINTS = (*ANGLE_INPUTS, "P2", "P3")
RATE_INPUTS: tuple[str, ...] = tuple(f"D_{j}" for j in _RATE_JOINTS)
FEATURE_NAMES: tuple[str, ...] = ANGLE_INPUTS + RATE_INPUTS

#: Frames of the least-squares windows, shortest first (7 frames: 3 frames of delay for
#: fast strokes; 45 frames, 0.5 s at 90 Hz: what a 9 counts/s stroke needs to rise above
#: the noise of a held joint).
RATE_WINDOWS: tuple[int, ...] = (7, 13, 25, 45)
#: Per window, the smallest significant |slope|, counts/s at :data:`REFERENCE_RATE_HZ`:
#: at or above the largest |slope| of a held joint in 100 minutes of the noise model at
#: its worst (largest tremor and sway, least hysteresis: ``scripts/noise_floor.py
#: --worst``; docs/gestures.md, "Noise model and motion floor").
RATE_THRESHOLDS: tuple[float, ...] = (70.0, 32.0, 12.5, 9.0)
#: The window whose slope keeps a moving joint moving (index into RATE_WINDOWS: 25 frames).
RELEASE_WINDOW = 2
#: A moving joint stays moving while that window's |slope| is at least this,
#: counts/s at :data:`REFERENCE_RATE_HZ` (above the noise model's 99th percentile there,
#: 6.4 at its worst).
RATE_RELEASE = 6.5
#: Frame rate the thresholds are stated for; at another rate they scale with it (the
#: noise they bound is per frame: count steps of quantisation and hysteresis).
REFERENCE_RATE_HZ = 90.0
#: A jump of more than this many counts from the previous sample is a suspected spike.
SPIKE_JUMP = 8
#: The shortest window: the estimator's delay for fast strokes is (RATE_WINDOW - 1) / 2.
RATE_WINDOW = RATE_WINDOWS[0]


def rate_delay_frames(window: int = RATE_WINDOW) -> float:
    """Group delay of a least-squares window in frames, (window - 1) / 2; by default the
    shortest window's: the rate's delay for fast strokes."""
    return (window - 1) / 2


def motion_floor(rate_hz: float = REFERENCE_RATE_HZ) -> float:
    """The slowest rate a joint starting from rest can reach, counts/s: the longest
    window's threshold at ``rate_hz``."""
    return _thresholds(rate_hz)[-2]


def _columns(k: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Wire positions of the 10 angle sensors and the 12 rate sensors for a k-sensor glove."""
    angles = np.array([sensor_index(j, k) for j in ANGLE_INPUTS], dtype=np.intp)
    rates = np.array([sensor_index(j, k) for j in _RATE_JOINTS], dtype=np.intp)
    return angles, rates


def _weights(window: int) -> tuple[NDArray[np.int64], int]:
    if window < 2:
        raise ValueError(f"rate window must be at least 2 frames, got {window}")
    a = 2 * np.arange(window, dtype=np.int64) - (window - 1)  # integer slope weights
    return a, int(np.sum(a * a))


def _scale(rate_hz: float) -> float:
    if not rate_hz > 0:
        raise ValueError(f"rate_hz must be positive, got {rate_hz}")
    return 2.0 * rate_hz


def _thresholds(rate_hz: float) -> tuple[float, ...]:
    f = rate_hz / REFERENCE_RATE_HZ
    return (*(t * f for t in RATE_THRESHOLDS), RATE_RELEASE * f)


def _integer_limits(rate_hz: float) -> tuple[int, ...]:
    """The thresholds as integers on the exact slope sums S = Σ a_i z_i, per window, then
    the release on the longest window: |rate| >= t  ⟺  |S| >= ceil(t · Σa² / (2 rate_hz)),
    so the tests are exact and batch and stream take them on the very same integers."""
    *limits, release = _thresholds(rate_hz)
    sums = [_weights(k)[1] for k in RATE_WINDOWS]
    scale = _scale(rate_hz)
    out = [math.ceil(t * a2 / scale) for t, a2 in zip(limits, sums, strict=True)]
    return (*out, math.ceil(release * sums[RELEASE_WINDOW] / scale))


def _slopes(xr: NDArray[np.int64], window: int) -> NDArray[np.int64]:
    """(n, j) int64 → (n, j) exact slope sums S of ``window`` frames (0 before it fills)."""
    a, _ = _weights(window)
    n = xr.shape[0]
    acc = np.zeros_like(xr)
    if n >= window:
        m = n - window + 1
        for i in range(window):  # exact integer sums: push() reaches the same ones
            acc[window - 1 :] += a[i] * xr[i : i + m]
    return acc


def despike(x: ArrayLike, jump: int = SPIKE_JUMP) -> NDArray[np.int64]:
    """(n, j) counts → (n, j) int64 with one-sample spikes removed, causally.

    ``z[n] = x[n]`` unless ``|x[n] - x[n-1]| > jump``; then ``z[n]`` is the median of
    ``x[n-2], x[n-1], x[n]`` (before the recording, the first sample repeats).
    """
    xr = np.asarray(x).astype(np.int64)
    if xr.shape[0] == 0:
        return xr
    p1 = np.concatenate([xr[:1], xr[:-1]])
    p2 = np.concatenate([xr[:1], p1[:-1]])
    med = np.maximum(np.minimum(p2, p1), np.minimum(np.maximum(p2, p1), xr))
    return np.where(np.abs(xr - p1) > jump, med, xr)


class Despiker:
    """Suspected one-sample spikes out of whole frames, one frame at a time, for the
    master's displacement and guard: a sensor that jumps more than ``jump`` counts from
    the previous raw sample keeps its previous value for that frame (what
    :func:`despike` calls a spike; holding, not the median, because the command must
    never go beyond what the hand did). A genuine jump that fast comes one frame later.
    """

    def __init__(self, jump: int = SPIKE_JUMP) -> None:
        self.jump = jump
        self.reset()

    def reset(self) -> None:
        """Forget the last sample."""
        self._last: list[int] | None = None  # the last raw sample
        self._out: list[int] | None = None  # the last frame given out

    def push(self, raw_frame: ArrayLike) -> ArrayLike:
        """One frame of raw counts (sensors,) → the frame with suspected spikes held: the
        very same object when nothing jumped, a new array when something did."""
        arr = np.asarray(raw_frame)
        x: list[int] = arr.tolist()
        last, out = self._last, self._out
        self._last = x
        jump = self.jump
        if last is None or out is None or max(map(abs, map(int.__sub__, x, last))) <= jump:
            self._out = x
            return raw_frame
        held = [o if abs(v - p) > jump else v for v, p, o in zip(x, last, out, strict=True)]
        self._out = held
        return np.asarray(held, dtype=arr.dtype)


def compute_features(
    raw: ArrayLike, rate_hz: float = REFERENCE_RATE_HZ, *, window: int | None = None
) -> NDArray[np.float64]:
    """The 22 FIS inputs for a sequence of frames.

    Args:
        raw: (n, 22) or (n, 18) raw counts, consecutive frames at ``rate_hz``.
        rate_hz: frame rate, Hz.
        window: None for the motion estimator (module docstring); k for the single
            k-frame least-squares slope.

    Returns:
        (n, 22) float64 in :data:`FEATURE_NAMES` order: angles in counts, rates in
        counts/s.
    """
    x = np.asarray(raw)
    if x.ndim != 2 or x.shape[1] not in (18, 22):
        raise ValueError(f"raw must have shape (n, 22) or (n, 18), got {x.shape}")
    scale = _scale(rate_hz)
    i_ang, i_rate = _columns(x.shape[1])
    n = x.shape[0]
    out = np.zeros((n, len(FEATURE_NAMES)), dtype=np.float64)
    out[:, : len(ANGLE_INPUTS)] = x[:, i_ang]
    xr = x[:, i_rate].astype(np.int64)  # (n, 12)
    if window is not None:
        _, sum_a2 = _weights(window)
        out[:, len(ANGLE_INPUTS) :] = _slopes(xr, window) * scale / sum_a2
        return out
    z = despike(xr)
    *limits, release = _integer_limits(rate_hz)
    rate = np.zeros((n, xr.shape[1]))
    found = np.zeros(rate.shape, dtype=bool)
    for w, (k, limit) in enumerate(zip(RATE_WINDOWS, limits, strict=True)):
        S = _slopes(z, k)  # (n, 12) exact sums, 0 before the window fills
        hit = ~found & (np.abs(S) >= limit)
        rate[hit] = (S * scale / _weights(k)[1])[hit]
        found |= hit
        if w == RELEASE_WINDOW:
            S_release = S
    # Hysteresis: moving from a significant frame on, while |S| of the longest window
    # reaches the release (S is 0 before that window fills).
    idx = np.arange(n)[:, None]
    S = S_release
    stop = ~found & (np.abs(S) < release)
    last_found = np.maximum.accumulate(np.where(found, idx, -1), axis=0)
    last_stop = np.maximum.accumulate(np.where(stop, idx, -1), axis=0)
    held = ~found & ~stop & (last_found > last_stop)
    rate[held] = (S * scale / _weights(RATE_WINDOWS[RELEASE_WINDOW])[1])[held]
    out[:, len(ANGLE_INPUTS) :] = rate
    return out


class FeatureExtractor:
    """:func:`compute_features` one frame at a time, for the real-time loop.

    Args:
        rate_hz: frame rate, Hz.
        window: None for the motion estimator, k for the single k-frame slope.
        sensors: 22 or 18, the width of the frames to be pushed.

    Per frame it keeps, for the last frames, the prefix sums P1[n] = Σ z[m] and
    P2[n] = Σ m·z[m] (m ≤ n) of each rate joint's despiked samples, and reads every
    window's slope sum S = Σ_i a_i · z[n-k+1+i] from them::

        S = 2 · (P2[n] - P2[n-k]) - (2n - k + 1) · (P1[n] - P1[n-k])

    All exact Python integers, so S is the very integer :func:`compute_features` sums
    (before the first frame the sums are 0, the windows starting as zero frames), the
    significance tests compare integers, and the rates come out bit for bit. Plain Python
    numbers, not numpy, because numpy's per-call overhead dominates on 12 values (an
    all-numpy version measured slower).
    """

    def __init__(
        self, rate_hz: float = REFERENCE_RATE_HZ, *, window: int | None = None, sensors: int = 22
    ) -> None:
        self.rate_hz = rate_hz
        self.window = window
        self.sensors = sensors
        self._windows = RATE_WINDOWS if window is None else (window,)
        self._sum_a2 = [_weights(k)[1] for k in self._windows]
        self._scale = _scale(rate_hz)
        *limits, release = _integer_limits(rate_hz)
        self._limits, self._release = limits, release
        self._i_ang, self._i_rate = _columns(sensors)
        self._get_angles = itemgetter(*self._i_ang.tolist())
        self._get_rates = itemgetter(*self._i_rate.tolist())
        self.reset()

    def reset(self) -> None:
        """Forget the past: the next frames behave like the first ones."""
        zeros = (0,) * len(_RATE_JOINTS)
        self._size = max(self._windows) + 1
        # Prefix sums P1 = Σ z[m], P2 = Σ m·z[m] after each of the last frames; before the
        # first frame both are 0, which is the windows starting as zero frames.
        self._p1: list[tuple[int, ...]] = [zeros] * self._size
        self._p2: list[tuple[int, ...]] = [zeros] * self._size
        self._prev: tuple[int, ...] | None = None  # the last two raw samples
        self._prev2: tuple[int, ...] | None = None
        self._moving = [False] * len(_RATE_JOINTS)
        self._count = 0

    def _despike(self, new: tuple[int, ...]) -> tuple[int, ...]:
        p1 = new if self._prev is None else self._prev
        p2 = p1 if self._prev2 is None else self._prev2
        self._prev2, self._prev = p1, new
        if max(map(abs, map(int.__sub__, new, p1))) <= SPIKE_JUMP:
            return new
        return tuple(
            max(min(b, a), min(max(b, a), x)) if abs(x - a) > SPIKE_JUMP else x
            for x, a, b in zip(new, p1, p2, strict=True)
        )

    def push(self, raw_frame: ArrayLike) -> NDArray[np.float64]:
        """Add one frame, (sensors,) raw counts; returns its (22,) features."""
        x = np.asarray(raw_frame)
        if x.shape != (self.sensors,):
            raise ValueError(f"frame must have shape ({self.sensors},), got {x.shape}")
        values = x.tolist()
        if x.dtype.kind == "i" or (x.dtype.kind == "u" and x.dtype.itemsize < 8):
            new: tuple[int, ...] = self._get_rates(values)
        else:  # the int64 conversion compute_features applies (floats truncate)
            new = tuple(x[self._i_rate].astype(np.int64).tolist())
        if self.window is None:
            new = self._despike(new)
        size, n = self._size, self._count  # n: this frame's index
        p1, p2 = self._p1, self._p2
        q1, q2 = p1[(n - 1) % size], p2[(n - 1) % size]
        p1[n % size] = c1 = tuple(a + z for a, z in zip(q1, new, strict=True))
        p2[n % size] = c2 = tuple(a + n * z for a, z in zip(q2, new, strict=True))
        self._count = count = n + 1
        # S_k = Σ_i (2i - (k-1)) z[n-k+1+i] = 2 (P2[n] - P2[n-k]) - (2n - k + 1)(P1[n] - P1[n-k])
        slopes: list[list[int] | None] = []
        for k in self._windows:
            if count >= k:
                o1, o2, c = p1[(n - k) % size], p2[(n - k) % size], 2 * n - k + 1
                slopes.append(
                    [
                        2 * (a2 - b2) - c * (a1 - b1)
                        for a1, b1, a2, b2 in zip(c1, o1, c2, o2, strict=True)
                    ]
                )
            else:
                slopes.append(None)
        out = list(self._get_angles(values))
        scale = self._scale
        if self.window is not None:
            if slopes[0] is not None:
                sum_a2 = self._sum_a2[0]
                out += [s * scale / sum_a2 for s in slopes[0]]
            else:
                out += [0.0] * len(new)
            return np.array(out, dtype=np.float64)
        rates = [0.0] * len(new)
        moving = self._moving
        live = [
            (w, slope, limit)
            for w, (slope, limit) in enumerate(zip(slopes, self._limits, strict=True))
            if slope is not None and max(map(abs, slope)) >= limit
        ]
        found = [False] * len(new)
        for w, slope, limit in live:  # shortest window first
            sum_a2 = self._sum_a2[w]
            for j, s in enumerate(slope):
                if not found[j] and abs(s) >= limit:
                    found[j] = moving[j] = True
                    rates[j] = s * scale / sum_a2
        if any(moving):
            w = RELEASE_WINDOW if self.window is None else 0
            longest, sum_a2 = slopes[w] or [0] * len(new), self._sum_a2[w]
            for j, s in enumerate(longest):
                if moving[j] and not found[j]:
                    if abs(s) >= self._release:
                        rates[j] = s * scale / sum_a2
                    else:
                        moving[j] = False
        out += rates
        return np.array(out, dtype=np.float64)
