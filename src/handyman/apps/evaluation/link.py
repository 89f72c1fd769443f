"""The link's bandwidth and the master's per-frame latency."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .common import UDP_IPV4_OVERHEAD, _rounded

if TYPE_CHECKING:
    from numpy.typing import ArrayLike


# -- link --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Bandwidth:
    """Bit rates of a stream of equal-sized datagrams.

    Attributes:
        datagrams: datagrams sent.
        seconds: over this duration.
        payload_bytes: payload bytes per datagram.
        payload_bps: payload bits per second.
        wire_bps: bits per second including IPv4 and UDP headers.
    """

    datagrams: int
    seconds: float
    payload_bytes: int
    payload_bps: float
    wire_bps: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return _rounded(asdict(self))


def bandwidth(
    datagrams: int, seconds: float, *, payload_bytes: int = 1, overhead: int = UDP_IPV4_OVERHEAD
) -> Bandwidth:
    """Bit rates of ``datagrams`` datagrams of ``payload_bytes`` over ``seconds``."""
    if seconds <= 0:
        raise ValueError(f"seconds must be positive, got {seconds}")
    per_s = datagrams / seconds
    return Bandwidth(
        datagrams,
        float(seconds),
        payload_bytes,
        8.0 * payload_bytes * per_s,
        8.0 * (payload_bytes + overhead) * per_s,
    )


@dataclass(frozen=True)
class Latency:
    """Latency percentiles in microseconds.

    Attributes:
        samples: how many latencies.
        p50_us, p99_us, max_us: median, 99th percentile and maximum.
    """

    samples: int
    p50_us: float
    p99_us: float
    max_us: float

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return _rounded(asdict(self))


def latency(seconds: ArrayLike) -> Latency:
    """Percentiles (linear interpolation, numpy's default) of latencies in seconds."""
    x = np.asarray(seconds, dtype=np.float64) * 1e6
    if x.size == 0:
        raise ValueError("no latency samples")
    p50, p99 = np.percentile(x, [50, 99])
    return Latency(int(x.size), float(p50), float(p99), float(x.max()))
