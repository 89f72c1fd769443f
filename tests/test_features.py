"""Features: the 22 FIS inputs from raw counts, and the rate estimator's stated properties."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from handyman.core.features import (
    ANGLE_INPUTS,
    FEATURE_NAMES,
    RATE_INPUTS,
    RATE_RELEASE,
    RATE_THRESHOLDS,
    RATE_WINDOW,
    RATE_WINDOWS,
    SPIKE_JUMP,
    THESIS_SENSORS,
    FeatureExtractor,
    compute_features,
    despike,
    motion_floor,
    rate_delay_frames,
)
from handyman.core.sensors import SENSORS_18, SENSORS_22

RATE_HZ = 90.0
K = RATE_WINDOW
N_ANG = len(ANGLE_INPUTS)
QUANT_SIGMA = 1 / np.sqrt(12)  # count: quantisation noise of a rounded signal
SUM_TOL = 1e-12  # relative: float summation of a step response


def rate_col(name):
    return N_ANG + RATE_INPUTS.index(f"D_{name}")


def test_names_are_the_thesis_inputs_in_fis_order():
    assert ANGLE_INPUTS == (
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
    assert tuple(f"D_{j}" for j in (*ANGLE_INPUTS, "P2", "P3")) == RATE_INPUTS
    assert FEATURE_NAMES == ANGLE_INPUTS + RATE_INPUTS and len(FEATURE_NAMES) == 22
    assert THESIS_SENSORS["TBase"] == "ThumbRotate"
    assert THESIS_SENSORS["PProx"] == "PinkiePIP"
    assert (THESIS_SENSORS["P2"], THESIS_SENSORS["P3"]) == ("WristPitch", "WristYaw")
    assert len(THESIS_SENSORS) == 12


@pytest.mark.parametrize("names", [SENSORS_22, SENSORS_18])
def test_angles_are_the_raw_counts_of_the_ten_sensors(names):
    raw = np.tile(np.arange(1, len(names) + 1, dtype=np.uint8), (3, 1))
    f = compute_features(raw)
    assert f.shape == (3, 22) and f.dtype == np.float64
    expected = [names.index(THESIS_SENSORS[j]) + 1 for j in ANGLE_INPUTS]
    assert f[0, :N_ANG].tolist() == expected


def _joint(values) -> np.ndarray:
    """(n,) counts of one joint → (n, 22) frames with it on every sensor."""
    return np.repeat(np.asarray(values)[:, None], 22, axis=1).astype(np.uint8)


def _noise_model_still(rng: np.random.Generator, seconds: float) -> np.ndarray:
    """(n,) counts of a held joint from the noise model of docs/gestures.md: tremor
    (6-12 Hz, up to 0.4 count rms), sway (< 1 Hz, up to 0.6 rms), read-out hysteresis
    (0.5-1 count), rounding, and isolated one-sample spikes of 10-60 counts."""
    n = int(seconds * RATE_HZ)
    f = np.fft.rfftfreq(n, 1 / RATE_HZ)

    def band(lo, hi, rms):
        x = np.fft.irfft(np.fft.rfft(rng.standard_normal(n)) * ((f >= lo) & (f <= hi)), n)
        return x / np.sqrt(np.mean(x * x)) * rms

    f0 = rng.uniform(6, 12)
    bend = 120 + band(f0 - 1, f0 + 1, 0.4) + band(0.05, 1.0, 0.6)
    h, cur, out = rng.uniform(0.5, 1.0), round(bend[0]), np.empty(n, dtype=np.int64)
    for i, x in enumerate(bend):
        if abs(x - cur) >= h:
            cur = round(x)
        out[i] = cur
    spikes = np.arange(5, n, 97)  # isolated, every ~1.1 s
    out[spikes] += rng.choice([-1, 1], len(spikes)) * rng.integers(10, 61, len(spikes))
    return out


@pytest.mark.parametrize("sensors", [22, 18])
@pytest.mark.parametrize("slope", [1, -3, 7])
def test_ramp_gives_the_exact_slope_once_the_window_is_full(sensors, slope):
    n = 18
    raw = np.tile(128 + slope * np.arange(n)[:, None], (1, sensors))  # every sensor ramps
    assert raw.min() >= 1 and raw.max() <= 254
    for window in (None, K):  # the estimator's shortest window, and the single window
        f = compute_features(raw.astype(np.uint8), RATE_HZ, window=window)
        rates = f[:, N_ANG:]
        assert np.all(rates[: K - 1] == 0.0)  # window not full yet
        assert np.all(rates[K - 1 :] == slope * RATE_HZ)  # exact, no tolerance


@pytest.mark.parametrize("period", [4, 6, 8, 9])
def test_slow_staircase_is_measured_by_a_long_window(period):
    # One count every `period` frames (22.5 .. 10 counts/s): a quantised slow ramp, what
    # a fine stroke looks like through 8-bit counts. The shortest window never sees it;
    # a longer one does, within 20 % once the longest window is full.
    n = 200
    x = 60 + np.arange(n) // period
    r = compute_features(_joint(x), RATE_HZ)[:, N_ANG]
    true = RATE_HZ / period
    assert true > motion_floor()
    tail = r[max(RATE_WINDOWS) :]
    assert np.all(tail != 0) and np.all(np.abs(tail / true - 1) < 0.2)


def test_single_window_step_response():
    h = 20
    n = 30
    raw = np.full((n, 22), 100, dtype=np.uint8)
    raw[15:, :] += h  # step at frame 15
    r = compute_features(raw, RATE_HZ, window=K)[:, rate_col("MBase")]
    nonzero = np.flatnonzero(r)
    assert nonzero.tolist() == list(range(15, 15 + K - 1))  # exactly k-1 frames
    assert r.max() == pytest.approx(h * RATE_HZ * 6 / 28, rel=1e-15)
    assert r.sum() / RATE_HZ == pytest.approx(h, rel=SUM_TOL)  # integrates to the step
    assert np.all(r >= 0)


def test_delay_is_half_the_window():
    # The least-squares slope of a parabola is its derivative at the window's centre, so
    # the rate lags by exactly (k - 1) / 2 frames: 3 frames, 33.3 ms at 90 Hz.
    i = np.arange(16)
    raw = np.tile((i * i)[:, None], (1, 22)).astype(np.uint8)  # x = i², up to 225 counts
    rates = compute_features(raw, RATE_HZ, window=K)[:, N_ANG]
    d = rate_delay_frames()
    assert d == 3.0 and d / RATE_HZ == pytest.approx(0.0333, abs=1e-4)
    assert np.all(rates[K - 1 :] == 2 * (i[K - 1 :] - d) * RATE_HZ)  # exact
    # The estimator measures a fast stroke with its shortest window: the same numbers.
    x = 100 + 5 * i  # 450 counts/s
    assert np.array_equal(compute_features(_joint(x)), compute_features(_joint(x), window=K))


def test_still_hand_gives_exactly_zero():
    assert not compute_features(np.full((400, 22), 77, dtype=np.uint8)).any(axis=0)[N_ANG:].any()
    rng = np.random.default_rng(3)
    for _ in range(5):
        counts = _noise_model_still(rng, 60.0)
        r = compute_features(_joint(counts), RATE_HZ)[:, N_ANG:]
        assert not r.any()  # tremor, sway, hysteresis and spikes: never motion


def test_one_sample_spikes_are_rejected():
    x = np.full(60, 100)
    for k, h in enumerate((SPIKE_JUMP + 1, 25, -60, 150)):
        x[10 + 12 * k] += h
    r = compute_features(_joint(x), RATE_HZ)[:, N_ANG:]
    assert not r.any()
    assert np.array_equal(despike(x[:, None])[:, 0], np.full(60, 100))
    # A jump the size of a spike that stays is motion, one frame late.
    step = np.r_[np.full(30, 100), np.full(30, 140)]
    late = np.r_[np.full(31, 100), np.full(29, 140)]
    assert np.array_equal(despike(step[:, None])[:, 0], late)
    r = compute_features(_joint(step), RATE_HZ)[:, N_ANG]
    assert np.flatnonzero(r)[0] == 31
    # Smaller jumps pass with no delay.
    assert np.array_equal(despike(np.arange(0, 80, SPIKE_JUMP)[:, None])[:, 0],
                          np.arange(0, 80, SPIKE_JUMP))  # fmt: skip


def test_rates_are_zero_or_beyond_the_release_and_stop_after_motion():
    x = np.r_[np.full(50, 100), 100 + np.arange(40), np.full(120, 139)]
    r = compute_features(_joint(x), RATE_HZ)[:, N_ANG]
    assert r[:50].tolist() == [0.0] * 50
    assert r[50 + K - 1 : 90].min() == RATE_HZ  # the ramp, exact
    nz = np.flatnonzero(r)
    assert np.all(np.abs(r[nz]) >= RATE_RELEASE)
    assert nz[-1] < 90 + max(RATE_WINDOWS)  # back to 0 within the longest window


def test_thresholds_and_floor():
    assert RATE_WINDOWS[0] == RATE_WINDOW and list(RATE_WINDOWS) == sorted(RATE_WINDOWS)
    assert list(RATE_THRESHOLDS) == sorted(RATE_THRESHOLDS, reverse=True)
    assert motion_floor() == RATE_THRESHOLDS[-1] and motion_floor() > RATE_RELEASE
    assert 2 * motion_floor() == motion_floor(180.0)


def test_rate_noise_gain_from_the_impulse_response():
    # Quantisation noise (σ = 1/√12 count, white) through the 7-frame fit:
    # rate_hz·σ·2/√Σa² = 4.9 counts/s, against 36.7 counts/s for a first difference.
    n = 20
    raw = np.full((n, 22), 100, dtype=np.uint8)
    raw[10, :] += 1
    impulse = compute_features(raw, RATE_HZ, window=K)[:, N_ANG]
    noise = QUANT_SIGMA * np.sqrt(np.sum(impulse**2))
    assert noise == pytest.approx(4.91, abs=0.005)
    first_difference = QUANT_SIGMA * RATE_HZ * np.sqrt(2)
    assert first_difference == pytest.approx(36.7, abs=0.05)


@settings(max_examples=100, deadline=None)
@given(
    steps=arrays(
        np.int8,
        st.tuples(st.integers(0, 120), st.sampled_from([22, 18])),
        elements=st.integers(-12, 12),
    ),
    start=st.integers(0, 255),
    window=st.one_of(st.none(), st.integers(2, 12)),
    rate=st.sampled_from([90.0, 100.0, 33.3]),
)
def test_streaming_equals_batch_exactly(steps, start, window, rate):
    raw = np.clip(start + np.cumsum(steps.astype(np.int64), axis=0), 0, 255).astype(np.uint8)
    batch = compute_features(raw, rate, window=window)
    fx = FeatureExtractor(rate, window=window, sensors=raw.shape[1])
    stream = np.array([fx.push(row) for row in raw]).reshape(-1, 22)
    assert np.array_equal(stream, batch)
    fx.reset()
    again = np.array([fx.push(row) for row in raw]).reshape(-1, 22)
    assert np.array_equal(again, batch)
    if window is None:
        r = batch[:, N_ANG:]
        assert np.all((r == 0) | (np.abs(r) >= RATE_RELEASE * rate / RATE_HZ - 1e-9))


@settings(max_examples=30, deadline=None)
@given(raw=arrays(np.uint8, st.tuples(st.integers(0, 60), st.just(22))))
def test_streaming_equals_batch_on_arbitrary_bytes(raw):
    batch = compute_features(raw)
    fx = FeatureExtractor()
    assert np.array_equal(np.array([fx.push(row) for row in raw]).reshape(-1, 22), batch)


def test_bad_input():
    with pytest.raises(ValueError, match=r"\(n, 22\) or \(n, 18\)"):
        compute_features(np.zeros((5, 21)))
    with pytest.raises(ValueError, match="at least 2"):
        compute_features(np.zeros((5, 22)), window=1)
    with pytest.raises(ValueError, match="positive"):
        compute_features(np.zeros((5, 22)), rate_hz=0)
    with pytest.raises(ValueError, match=r"shape \(22,\)"):
        FeatureExtractor().push(np.zeros(18))


def test_the_despiker_holds_a_spike_and_passes_a_step_one_frame_late():
    from handyman.core.features import SPIKE_JUMP, Despiker

    d = Despiker()
    frames = [np.array([100, 50], dtype=np.uint8) for _ in range(3)]
    assert all(d.push(f) is f for f in frames)  # nothing jumped: the very same frame
    spike = np.array([100 + SPIKE_JUMP + 1, 50], dtype=np.uint8)
    assert d.push(spike).tolist() == [100, 50]  # held
    assert d.push(frames[0]).tolist() == [100, 50]  # and back: still the held value
    step = np.array([100, 50 + SPIKE_JUMP], dtype=np.uint8)  # within the jump: passes
    assert d.push(step) is step
    high = np.array([200, 50 + SPIKE_JUMP], dtype=np.uint8)
    assert d.push(high).tolist() == [100, 50 + SPIKE_JUMP]  # a real jump: one frame late
    assert d.push(high) is high
