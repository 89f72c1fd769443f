"""The hand's own mechanics: minimum-jerk motion and enslaving between joints (stage 5)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .subjects import _J, JOINTS

if TYPE_CHECKING:
    from numpy.typing import NDArray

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


def minimum_jerk(tau: NDArray[np.float64]) -> NDArray[np.float64]:
    """Minimum-jerk position profile s(τ) for τ in [0, 1] (clipped outside)."""
    x = np.clip(tau, 0.0, 1.0)
    return np.asarray(x * x * x * (10.0 + x * (-15.0 + 6.0 * x)), dtype=np.float64)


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
