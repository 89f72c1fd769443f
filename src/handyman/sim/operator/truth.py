"""What the virtual operator intended on every frame."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .timeline import _OUT

if TYPE_CHECKING:
    from numpy.typing import NDArray


@dataclass(frozen=True, eq=False)
class Truth:
    """What the virtual operator intended on every frame (ground truth for evaluation).

    Attributes:
        phase: (n,) int8: 0 a posture held (or a pause between strokes), 1 a transition
            between postures (or an everyday movement), 2 a stroke outward, 3 a stroke
            back.
        stroke: (n,) int: the stroke's number within the recording (out and back are two
            strokes), -1 outside strokes.
        speed: (n,) float64: intended speed of the fastest moving manipulation joint,
            counts/s (0 outside strokes).
        joints: (n, 12) float64: the intended joint positions (:data:`JOINTS`, counts,
            with onset delays, overshoot and enslaving), before the glove's cross-talk,
            gain, offset, slip, noise and read-out.
    """

    phase: NDArray[np.int8]
    stroke: NDArray[np.int64]
    speed: NDArray[np.float64]
    joints: NDArray[np.float64]

    @property
    def moving(self) -> NDArray[np.bool_]:
        """(n,) frames inside a stroke (out or back)."""
        return np.asarray(self.phase >= _OUT)
