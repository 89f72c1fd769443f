"""A fixed-size histogram of durations, for the percentiles of a loop that runs for hours.

:class:`DurationHistogram` keeps counts in fixed bins (no list that grows with the run:
a slave runs for hours at 1000 ticks a second) plus the exact minimum and maximum, and
gives the count, percentiles and maximum as a :class:`DurationSummary`. Pure: durations
in (seconds, measured by the caller), figures out.

Resolution (the bins' widths):

* 10 µs from 0 to 2 ms (200 bins): the 1 ms tick's range, read to a hundredth of it;
* 100 µs from 2 ms to 20 ms (180 bins);
* 1 ms from 20 ms to 1 s (980 bins);
* one bin above 1 s (a stall), whose percentiles read as the maximum.

A percentile is found as numpy's default (linear between the two order statistics round
its rank), with each order statistic taken as its bin's middle, clipped to the exact
minimum and maximum (the smallest and the largest are exact); below 1 s it is therefore
within one bin's width of numpy's on the same durations (``tests/test_histogram.py``
checks it). The maximum is exact.
"""

from __future__ import annotations

import math
from array import array
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["EDGES", "DurationHistogram", "DurationSummary"]


def _edges() -> NDArray[np.float64]:
    fine = np.arange(0, 200) * 10e-6  # 0, 10 µs, ... 1.99 ms
    mid = 2e-3 + np.arange(0, 180) * 100e-6  # 2 ms ... 19.9 ms
    coarse = 20e-3 + np.arange(0, 981) * 1e-3  # 20 ms ... 1 s
    # Integer multiples rounded to whole ns: the edges are exact decimal figures.
    edges: NDArray[np.float64] = np.round(np.concatenate([fine, mid, coarse]), 9)
    return edges


#: ``(1361,)`` the bins' lower edges (s); bin ``i`` holds ``[EDGES[i], EDGES[i + 1])``,
#: the last one everything from 1 s up.
EDGES = _edges()
_FINE_END, _MID_END, _COARSE_END = 2e-3, 20e-3, 1.0
_MIDDLES = (EDGES + np.append(EDGES[1:], math.inf)) / 2  # (bins,) the last one unused
_MID_FIRST, _COARSE_FIRST, _OVER = 200, 380, len(EDGES) - 1


@dataclass(frozen=True)
class DurationSummary:
    """The figures of a :class:`DurationHistogram`.

    Attributes:
        count: durations added.
        p50, p99: the median and the 99th percentile (s), or None before the first.
        max: the longest (s, exact), or None before the first.
    """

    count: int
    p50: float | None
    p99: float | None
    max: float | None

    def as_json(self) -> dict[str, Any]:
        """``{"count", "p50_us", "p99_us", "max_us"}``: microseconds to 0.1 µs (null
        before the first), for the logs."""

        def us(x: float | None) -> float | None:
            return None if x is None else round(x * 1e6, 1)

        return {
            "count": self.count,
            "p50_us": us(self.p50),
            "p99_us": us(self.p99),
            "max_us": us(self.max),
        }


class DurationHistogram:
    """Durations (s) counted in the fixed bins of :data:`EDGES` (see the module docstring
    for the resolution), with the exact minimum and maximum.

    :meth:`add` is a few comparisons and one increment, cheap enough for every 1 ms
    tick (``benchmarks/bench_slave_tick.py`` measures it). Another thread may call
    :meth:`summary` while one adds: it reads the counts as one copy, so its figures are
    those of some moment, at most a duration apart from the extremes.
    """

    __slots__ = ("_counts", "_max", "_min")

    def __init__(self) -> None:
        # Machine integers, not a list: a reader copies them in one memcpy.
        self._counts = array("q", bytes(8 * len(EDGES)))
        self._min = math.inf
        self._max = -math.inf

    def add(self, seconds: float) -> None:
        """Count one duration (s, >= 0; a negative one counts as 0)."""
        if seconds < _FINE_END:
            i = int(seconds * 1e5) if seconds > 0.0 else 0
        elif seconds < _MID_END:
            i = _MID_FIRST + int((seconds - _FINE_END) * 1e4)
        elif seconds < _COARSE_END:
            i = _COARSE_FIRST + int((seconds - _MID_END) * 1e3)
        else:
            i = _OVER
        self._counts[i] += 1
        if seconds > self._max:
            self._max = seconds
        if seconds < self._min:
            self._min = seconds

    @property
    def count(self) -> int:
        """Durations added so far."""
        return int(np.frombuffer(self._counts, dtype=np.int64).sum())

    def counts(self) -> NDArray[np.int64]:
        """``(len(EDGES),)`` a copy of the counts per bin."""
        return np.frombuffer(self._counts, dtype=np.int64).copy()

    def percentiles(self, qs: tuple[float, ...]) -> tuple[float, ...] | None:
        """The percentiles ``qs`` (each in [0, 100]) of the durations (s), or None
        before the first."""
        return self._figures(self.counts(), qs)

    def summary(self) -> DurationSummary:
        """The count, median, 99th percentile and maximum (of one copy of the counts)."""
        counts = self.counts()
        got = self._figures(counts, (50.0, 99.0))
        if got is None:
            return DurationSummary(0, None, None, None)
        return DurationSummary(int(counts.sum()), got[0], got[1], self._max)

    def _figures(
        self, counts: NDArray[np.int64], qs: tuple[float, ...]
    ) -> tuple[float, ...] | None:
        cum = np.cumsum(counts)  # (bins,) order statistics 0 .. cum[i] - 1 are in bins <= i
        n = int(cum[-1])
        if n == 0:
            return None
        lo, hi = max(0.0, self._min), self._max
        h = [(n - 1) * q / 100.0 for q in qs]
        ks = [min(math.floor(x), n - 1) for x in h]
        # The bins of the order statistics k and k + 1 of every q, in one search.
        ranks = [j for k in ks for j in (k, min(k + 1, n - 1))]
        bins = np.searchsorted(cum, np.array(ranks) + 1).tolist()

        def statistic(j: int, i: int) -> float:  # the j-th smallest (0-based), in bin i
            if j == 0:
                return lo
            if j == n - 1 or i == _OVER:  # the largest, or above 1 s: the maximum
                return hi
            return min(max(float(_MIDDLES[i]), lo), hi)

        out = []
        for m, (x, k) in enumerate(zip(h, ks, strict=True)):
            a = statistic(k, bins[2 * m])
            b = statistic(ranks[2 * m + 1], bins[2 * m + 1])
            out.append(a + (x - k) * (b - a))
        return tuple(out)
