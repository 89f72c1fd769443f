"""What every metric shares: the run length of steady motion, the name of no gesture, and
runs of a mask.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import ArrayLike


#: Shortest run of same-direction motion, in frames, that counts as the operator moving
#: (6 frames = 67 ms at 90 Hz: shorter runs are tremor crossing the threshold).
MIN_RUN_FRAMES = 6
#: Column of the confusion matrix for frames without a gesture.
NONE = "none"
#: Bytes of IPv4 (20) and UDP (8) header around every datagram.
UDP_IPV4_OVERHEAD = 28
#: Master state kinds whose entry counts as a command (standby is the safe return).
ACTIVATION_KINDS: tuple[str, ...] = ("formation", "grasp", "manipulation")
#: Ground-truth phases of a stroke (``handyman.sim.operator.Truth.phase``).
PHASE_OUT, PHASE_BACK = 2, 3
#: A stroke is followed when the command moved at least this share of what it should.
FOLLOW_TARGET = 0.8


def _rounded(d: dict[str, Any]) -> dict[str, Any]:
    return {k: (float(v) if isinstance(v, np.floating) else v) for k, v in d.items()}


def runs(mask: ArrayLike) -> list[tuple[int, int]]:
    """Half-open ``[start, stop)`` index ranges of the True runs of a (n,) bool array."""
    m = np.asarray(mask, dtype=bool)
    edges = np.diff(np.r_[0, m.astype(np.int8), 0])
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return [(int(a), int(b)) for a, b in zip(starts, stops, strict=True)]
