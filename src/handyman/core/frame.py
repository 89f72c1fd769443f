"""One glove sample, as every source delivers it.

A :class:`GloveFrame` is a message: frozen, with its raw values held in a read-only
``uint8`` array. ``t`` is in seconds: the host's receive time for a live glove (from the
source's opening), the recorded time for a recording, the simulated time for ``sim://``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .sensors import SENSOR_COUNTS, sensor_names

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = ["BUTTON_BIT", "PLUGGED_BIT", "GloveFrame"]

# Status byte bits (CyberGlove II with the status byte on): bit 0 = glove plugged into the
# interface unit, bit 1 = wrist button pressed, bit 2 = wrist light on.
PLUGGED_BIT = 0x01
BUTTON_BIT = 0x02


@dataclass(frozen=True, eq=False, init=False, repr=False)
class GloveFrame:
    """A glove sample.

    Attributes:
        t: time in seconds.
        values: raw counts, ``uint8`` of shape (22,) or (18,), in wire order; read-only.
        status: the glove's raw status byte, or None when the glove did not send one.
        button: wrist button state: from ``status`` when that is given, else as passed
            (recordings keep only this bit), or None when unknown.
        label: ground-truth gesture (simulated operator, labelled recordings) or None.
    """

    t: float
    values: NDArray[np.uint8]
    status: int | None = None
    button: bool | None = None
    label: str | None = None

    def __init__(
        self,
        t: float,
        values: ArrayLike,
        status: int | None = None,
        button: bool | None = None,
        label: str | None = None,
    ) -> None:
        arr = np.array(values, dtype=np.uint8)  # copy: the frame owns its values
        if arr.ndim != 1 or arr.shape[0] not in SENSOR_COUNTS:
            raise ValueError(f"frame values must have shape (22,) or (18,), got {arr.shape}")
        arr.setflags(write=False)
        if status is not None:
            if not 0 <= status <= 255:
                raise ValueError(f"status byte must be in 0..255, got {status}")
            button = bool(status & BUTTON_BIT)
        object.__setattr__(self, "t", float(t))
        object.__setattr__(self, "values", arr)
        object.__setattr__(self, "status", status)
        object.__setattr__(self, "button", button)
        object.__setattr__(self, "label", label)

    @property
    def sensors(self) -> int:
        """Number of sensors (22 or 18)."""
        return int(self.values.shape[0])

    def as_dict(self) -> dict[str, int]:
        """The raw values keyed by sensor name."""
        return dict(zip(sensor_names(self.sensors), self.values.tolist(), strict=True))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, GloveFrame):
            return NotImplemented
        return (
            self.t == other.t
            and np.array_equal(self.values, other.values)
            and self.status == other.status
            and self.button == other.button
            and self.label == other.label
        )

    __hash__ = None  # type: ignore[assignment]  # holds an array: not hashable

    def __repr__(self) -> str:
        extra = "".join(
            f", {k}={v!r}"
            for k, v in (("status", self.status), ("button", self.button), ("label", self.label))
            if v is not None
        )
        return f"GloveFrame(t={self.t!r}, values={self.values.tolist()!r}{extra})"
