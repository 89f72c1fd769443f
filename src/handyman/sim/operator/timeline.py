"""The timeline a performance is built on: segments of held postures, transitions and strokes."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .subjects import JOINTS, Subject

if TYPE_CHECKING:
    from numpy.typing import NDArray

MAX_OVERSHOOT = 6.0  # counts: the largest overshoot at the end of a transition

_HOLD, _MOVE, _OUT, _BACK = 0, 1, 2, 3  # timeline phases: held, transition, stroke out/back


@dataclass
class _Timeline:
    """Segments, each with posture and motion displacement at its start and end."""

    t0: list[float] = field(default_factory=list)
    dur: list[float] = field(default_factory=list)
    p0: list[NDArray[np.float64]] = field(default_factory=list)
    p1: list[NDArray[np.float64]] = field(default_factory=list)
    m0: list[NDArray[np.float64]] = field(default_factory=list)
    m1: list[NDArray[np.float64]] = field(default_factory=list)
    label: list[str] = field(default_factory=list)
    phase: list[int] = field(default_factory=list)  # _HOLD, _MOVE, _OUT or _BACK
    stroke: list[int] = field(default_factory=list)  # stroke number, -1 outside strokes
    delay: list[NDArray[np.float64]] = field(default_factory=list)  # (12,) onset delays, s
    over: list[NDArray[np.float64]] = field(default_factory=list)  # (12,) overshoot, counts
    # glove adjustments: start, duration, (22,) lasting offset shift, (22,) transient bend
    tugs: list[tuple[float, float, NDArray[np.float64], NDArray[np.float64]]] = field(
        default_factory=list
    )
    strokes: list[tuple[float, float]] = field(default_factory=list)  # per manipulation step
    end: float = 0.0

    def add(
        self,
        dur: float,
        p0: Any,
        p1: Any,
        m0: Any,
        m1: Any,
        label: str,
        phase: int = 0,
        stroke: int = -1,
        delay: Any = None,
        over: Any = None,
    ) -> None:
        if dur <= 0:
            return
        zero = np.zeros(len(JOINTS))
        self.phase.append(phase)
        self.stroke.append(stroke)
        self.t0.append(self.end)
        self.dur.append(dur)
        self.p0.append(np.asarray(p0, dtype=np.float64))
        self.p1.append(np.asarray(p1, dtype=np.float64))
        self.m0.append(np.asarray(m0, dtype=np.float64))
        self.m1.append(np.asarray(m1, dtype=np.float64))
        self.delay.append(zero if delay is None else np.asarray(delay, dtype=np.float64))
        self.over.append(zero if over is None else np.asarray(over, dtype=np.float64))
        self.label.append(label)
        self.end += dur

    def move(
        self,
        dur: float,
        q0: NDArray[np.float64],
        q1: NDArray[np.float64],
        label: str,
        subject: Subject,
        rng: np.random.Generator,
    ) -> None:
        """A transition from ``q0`` to ``q1`` with per-joint onset delays and overshoot."""
        n = len(JOINTS)
        delay = rng.uniform(0.0, min(subject.onset, 0.4 * dur), n)
        travel = q1 - q0
        over = np.sign(travel) * np.minimum(
            subject.overshoot * np.abs(travel) * rng.uniform(0.5, 1.0, n), MAX_OVERSHOOT
        )
        zero = np.zeros(n)
        self.add(dur, q0, q1, zero, zero, label, _MOVE, delay=delay, over=over)
