"""The glove's noise model, and the rate estimator's noise floor and delay derived from it.

A sensor model written from the figures in docs/gestures.md ("Noise model and motion
floor"), sharing no code or parameters with ``handyman.sim.operator``:

* the bend: a held posture (anywhere in 40..200 counts) plus physiological tremor
  (band-limited noise centred anywhere in 6-12 Hz, 2 Hz wide, 0.1-0.4 count rms) and
  postural sway (0.05-1 Hz, 0.2-0.6 count rms), plus the stroke under test;
* the read-out: a value changes only after the bend moved ``H`` from it (``H`` uniform
  0.5-1 count per trial; 0.5 is plain rounding), then 8-bit counts;
* one-sample spikes: per frame and sensor with probability 2e-3 (one every 5.6 s), ±10..60
  counts, isolated (none within two frames of another).

For every still trial it runs the estimator's despiking stage and each least-squares
window, and prints the percentiles and the maximum of |slope| per window (the basis of
``handyman.core.features.RATE_THRESHOLDS``); ``--strokes`` then runs minimum-jerk out-and-back
strokes through the same model and ``handyman.core.features.compute_features`` and prints the
fraction of stroke frames with a non-zero rate and the onset delay (frames from stroke
onset to the first non-zero rate), per mean speed and amplitude.

Run: ``PYTHONPATH=src python scripts/noise_floor.py [--minutes 100] [--strokes]``.
"""

from __future__ import annotations

import argparse

import numpy as np

from handyman.core.features import (
    RATE_RELEASE,
    RATE_THRESHOLDS,
    RATE_WINDOWS,
    SPIKE_JUMP,
    compute_features,
    despike,
)

RATE = 90.0  # Hz


def band_noise(rng: np.random.Generator, n: int, lo: float, hi: float, rms: float) -> np.ndarray:
    """(n,) Gaussian noise with a flat spectrum between lo and hi Hz and the given rms."""
    spec = np.fft.rfft(rng.standard_normal(n))
    f = np.fft.rfftfreq(n, 1.0 / RATE)
    x = np.fft.irfft(spec * ((f >= lo) & (f <= hi)), n)
    return x / np.sqrt(np.mean(x * x)) * rms


WORST = False  # --worst: every trial at the model's largest tremor and sway, H = 0.5


def still_bend(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n,) bend of a held joint, counts: posture + tremor + sway."""
    f0 = rng.uniform(6.0, 12.0)
    tremor = band_noise(rng, n, f0 - 1.0, f0 + 1.0, 0.4 if WORST else rng.uniform(0.1, 0.4))
    sway = band_noise(rng, n, 0.05, 1.0, 0.6 if WORST else rng.uniform(0.2, 0.6))
    return rng.uniform(40.0, 200.0) + tremor + sway


def read_out(rng: np.random.Generator, bend: np.ndarray, spike_p: float = 2e-3) -> np.ndarray:
    """(n,) 8-bit counts: hysteresis of H = 0.5..1 count, rounding, one-sample spikes."""
    h = 0.5 if WORST else rng.uniform(0.5, 1.0)
    out = np.empty(len(bend), dtype=np.int64)
    cur = int(np.rint(bend[0]))
    for i, x in enumerate(bend):
        if abs(x - cur) >= h:
            cur = int(np.rint(x))
        out[i] = cur
    spikes = rng.random(len(bend)) < spike_p
    for i in np.flatnonzero(spikes):  # one-sample spikes: isolated, none within 2 frames
        if spikes[max(0, i - 2) : i].any():
            spikes[i] = False
    out += spikes * rng.choice([-1, 1], len(bend)) * rng.integers(10, 61, len(bend))
    return np.clip(out, 0, 255)


def ls_slope(x: np.ndarray, k: int) -> np.ndarray:
    """(n,) causal k-frame least-squares slope, counts/s (0 until the window is full)."""
    a = 2 * np.arange(k) - (k - 1)
    out = np.zeros(len(x))
    for i in range(k):
        out[k - 1 :] += a[i] * x[i : len(x) - k + 1 + i]
    return out * 2 * RATE / np.sum(a * a)


def as_frames(counts: np.ndarray) -> np.ndarray:
    """(n,) counts of one joint → (n, 22) raw frames with that joint on every sensor."""
    return np.repeat(counts[:, None], 22, axis=1).astype(np.uint8)


def still_floor(rng: np.random.Generator, minutes: float) -> None:
    trials = max(1, int(minutes * 2))  # 30-s trials
    per = {k: [] for k in RATE_WINDOWS}
    nonzero = 0
    total = 0
    for _ in range(trials):
        counts = read_out(rng, still_bend(rng, int(30 * RATE)))
        z = despike(counts[:, None], SPIKE_JUMP)[:, 0]
        for k in RATE_WINDOWS:
            per[k].append(np.abs(ls_slope(z, k))[60:])
        r = compute_features(as_frames(counts), RATE)[60:, 10]
        nonzero += int(np.count_nonzero(r))
        total += len(r)
    print(f"still joint, {trials} x 30 s ({trials / 2:g} min), |slope| counts/s after despiking:")
    print("| window | 99 % | 99.9 % | 99.99 % | 99.999 % | max | threshold |")
    print("|---|---|---|---|---|---|---|")
    for k, t in zip(RATE_WINDOWS, RATE_THRESHOLDS, strict=True):
        v = np.concatenate(per[k])
        p = np.percentile(v, [99, 99.9, 99.99, 99.999])
        print(f"| {k} | " + " | ".join(f"{x:.1f}" for x in p) + f" | {v.max():.1f} | {t:g} |")
    print(f"estimator (compute_features): non-zero rate on {nonzero} of {total} still frames")


def strokes(rng: np.random.Generator, reps: int) -> None:
    print(
        "\nmin-jerk out-and-back strokes (0.3 s pause), fraction of stroke frames with a "
        "non-zero rate / median onset delay in frames:"
    )
    speeds = (20, 25, 30, 40, 60, 100, 150, 200, 300)
    amps = (15, 30, 60)
    print("| A \\ mean speed | " + " | ".join(str(v) for v in speeds) + " |")
    print("|---|" + "---|" * len(speeds))
    for a in amps:
        cells = []
        for v in speeds:
            frac, delays = [], []
            for _ in range(reps):
                ns = max(2, round(a / v * RATE))
                tau = np.arange(ns) / ns
                s = tau**3 * (10 - 15 * tau + 6 * tau**2)
                pause = round(0.3 * RATE * rng.uniform(0.8, 1.2))
                prof = np.r_[np.zeros(90), a * s, np.full(pause, a), a * (1 - s), np.zeros(90)]
                moving = np.r_[np.zeros(90, bool), np.ones(ns, bool), np.zeros(pause, bool),
                               np.ones(ns, bool), np.zeros(90, bool)]  # fmt: skip
                counts = read_out(rng, still_bend(rng, len(prof)) + prof)
                r = compute_features(as_frames(counts), RATE)[:, 10]
                frac.append(np.mean(r[moving] != 0))
                hit = np.flatnonzero(r[90:] != 0)
                delays.append(hit[0] if len(hit) else np.nan)
            cells.append(f"{np.mean(frac):.2f} / {np.nanmedian(delays):.0f}")
        print(f"| {a} | " + " | ".join(cells) + " |")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--minutes", type=float, default=100.0, help="still-joint minutes")
    p.add_argument("--strokes", action="store_true", help="also run the stroke table")
    p.add_argument("--reps", type=int, default=20, help="strokes per cell")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument(
        "--worst",
        action="store_true",
        help="every trial at the largest tremor and sway and the least hysteresis",
    )
    args = p.parse_args()
    global WORST
    WORST = args.worst
    rng = np.random.default_rng(args.seed)
    print(
        f"windows {RATE_WINDOWS}, thresholds {RATE_THRESHOLDS} counts/s, "
        f"release {RATE_RELEASE} counts/s, spike jump > {SPIKE_JUMP} counts"
    )
    still_floor(rng, args.minutes)
    if args.strokes:
        strokes(rng, args.reps)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
