"""The fixed-bin duration histogram (``handyman.core.histogram``): its percentiles against
numpy's on the same durations, its bins, its summary."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from handyman.core.histogram import EDGES, DurationHistogram, DurationSummary


def _width(x: float) -> float:
    """The width of the bin holding ``x`` (s)."""
    i = int(np.searchsorted(EDGES, x, side="right")) - 1
    return float(EDGES[i + 1] - EDGES[i])


def _filled(values) -> DurationHistogram:
    h = DurationHistogram()
    for v in values:
        h.add(v)
    return h


# Durations as a tick's are spread: mostly under 2 ms, some to 20 ms, a few to 1 s.
durations = st.one_of(
    st.floats(0.0, 2e-3, exclude_max=True),
    st.floats(2e-3, 20e-3, exclude_max=True),
    st.floats(20e-3, 1.0, exclude_max=True),
)
qs = st.floats(0.0, 100.0)


@settings(max_examples=300, deadline=None)
@given(st.lists(durations, min_size=1, max_size=300), qs)
def test_percentiles_are_within_one_bin_of_numpys(values, q):
    (got,) = _filled(values).percentiles((q,))
    want = float(np.percentile(values, q))
    # numpy's value lies between two order statistics; each is read as its bin's middle,
    # so the error is at most the wider of their two bins (half of it, with float slack).
    k = math.floor((len(values) - 1) * q / 100)
    ordered = sorted(values)
    around = ordered[k : k + 2]
    assert abs(got - want) <= max(_width(v) for v in around) + 1e-12


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(0.0, 2e-3, exclude_max=True), min_size=1, max_size=500))
def test_the_tick_range_reads_to_10_us(values):
    h = _filled(values)
    s = h.summary()
    assert s.count == len(values) and s.max == max(values)
    assert abs(s.p50 - np.percentile(values, 50)) <= 10e-6 + 1e-12
    assert abs(s.p99 - np.percentile(values, 99)) <= 10e-6 + 1e-12
    assert min(values) <= s.p50 <= s.p99 <= s.max


@given(st.lists(durations, min_size=1, max_size=100))
def test_extremes_are_exact(values):
    lo, hi = _filled(values).percentiles((0.0, 100.0))
    assert (lo, hi) == (min(values), max(values))


def test_the_bins_have_the_stated_widths():
    widths = np.diff(EDGES)
    assert EDGES[0] == 0.0 and EDGES[-1] == 1.0
    assert np.allclose(widths[EDGES[:-1] < 2e-3], 10e-6)
    assert np.allclose(widths[(EDGES[:-1] >= 2e-3) & (EDGES[:-1] < 20e-3)], 100e-6)
    assert np.allclose(widths[EDGES[:-1] >= 20e-3], 1e-3)


@pytest.mark.parametrize(
    "value, index",
    [(0.0, 0), (-1e-9, 0), (15e-6, 1), (1.995e-3, 199), (2e-3, 200), (2.05e-3, 200),
     (19.95e-3, 379), (20e-3, 380), (0.9995, 1359), (1.0, 1360), (7.0, 1360)],
)  # fmt: skip
def test_each_duration_lands_in_its_bin(value, index):
    counts = _filled([value]).counts()
    assert counts.sum() == 1 and counts[index] == 1


def test_a_stall_reads_as_the_maximum():
    h = _filled([3.0, 5.0])
    assert h.summary() == DurationSummary(2, 4.0, 4.98, 5.0)  # between the two maxima


def test_an_empty_histogram_has_no_figures():
    h = DurationHistogram()
    assert h.percentiles((50.0,)) is None
    assert h.summary() == DurationSummary(0, None, None, None)
    assert h.summary().as_json() == {"count": 0, "p50_us": None, "p99_us": None, "max_us": None}


def test_the_summary_in_microseconds():
    h = _filled([400e-6] * 99 + [1.5e-3])
    got = h.summary().as_json()
    # p99: 1 % of the way from the 99th duration (the middle of its 400-410 µs bin) to
    # the 100th (exact, the maximum), as numpy interpolates.
    assert got == {"count": 100, "p50_us": 405.0, "p99_us": got["p99_us"], "max_us": 1500.0}
    assert got["p99_us"] == pytest.approx(405 + 0.01 * (1500 - 405), abs=0.1)
