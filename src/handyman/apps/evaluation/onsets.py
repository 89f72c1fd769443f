"""Everyday movement: false manipulation onsets and the longest unrecognised hold."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.vocabulary import DOFS
from .common import _rounded
from .recognition import state_kind

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray


@dataclass(frozen=True)
class Onsets:
    """Manipulation commands nobody intended.

    Attributes:
        entries: entries into a manipulation state on a frame not labelled with its type.
        changes: (run, DoF) pairs in which a DoF's command changed on frames not labelled
            with it, other than a counted entry's own DoF.
        frames: per onset, the frame it happened on.
        minutes: duration.
    """

    entries: int
    changes: int
    frames: tuple[int, ...]
    minutes: float

    @property
    def onsets(self) -> int:
        """All false onsets."""
        return self.entries + self.changes

    @property
    def per_minute(self) -> float:
        """Onsets per minute (0 over no time)."""
        return self.onsets / self.minutes if self.minutes > 0 else 0.0

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "onsets": self.onsets,
            "entries": self.entries,
            "changes": self.changes,
            "frames": list(self.frames),
            "minutes": self.minutes,
            "per_minute": self.per_minute,
        }


def false_onsets(
    states: Sequence[str],
    manipulation: Sequence[str | None],
    task: ArrayLike,
    labels: Sequence[str] | NDArray[np.str_],
    rate_hz: float,
    *,
    dofs: Sequence[str] = DOFS,
) -> Onsets:
    """Count false manipulation onsets (see :class:`Onsets`).

    Every run of frames with one manipulation state and type is looked at once: entering
    it on a frame not labelled with its type is one onset; a DoF whose command changes
    inside the run on a frame not labelled with that DoF is one more (per DoF, and not
    again for the entry's own DoF). Changes outside manipulation states (the return to
    zero on a release) are not commands to move.

    Args:
        states: (n,) master state name per frame.
        manipulation: (n,) manipulation type per frame, None outside manipulation.
        task: (n, len(dofs)) the command as sent.
        labels: (n,) ground-truth label per frame.
        rate_hz: frame rate.
        dofs: column names of ``task`` (manipulation types are DoF names).
    """
    v = np.asarray(task, dtype=np.float64)
    lab = np.asarray(labels)
    n = len(states)
    if len(manipulation) != n or v.shape != (n, len(dofs)) or lab.shape != (n,):
        raise ValueError(
            f"states ({n}), manipulation ({len(manipulation)}), task {v.shape} and labels "
            f"{lab.shape} disagree"
        )
    moved = np.vstack([np.zeros((min(n, 1), len(dofs)), bool), v[1:] != v[:-1]])  # (n, 7)
    in_manip = np.array([state_kind(x) == "manipulation" for x in states], dtype=bool)
    key = [(s, m) if k else None for s, m, k in zip(states, manipulation, in_manip, strict=True)]
    entries = changes = 0
    frames: list[int] = []
    a = 0
    while a < n:
        b = a + 1
        while b < n and key[b] == key[a]:
            b += 1
        run = key[a]
        if run is not None:
            m = run[1]
            counted: set[str] = set()
            if lab[a] != m:
                entries += 1
                frames.append(a)
                if m is not None:
                    counted.add(m)
            for j, d in enumerate(dofs):
                if d in counted:
                    continue
                bad = np.flatnonzero(moved[a:b, j] & (lab[a:b] != d))
                if bad.size:
                    changes += 1
                    frames.append(a + int(bad[0]))
        a = b
    return Onsets(entries, changes, tuple(sorted(frames)), n / rate_hz / 60.0)


@dataclass(frozen=True)
class Hold:
    """The longest time one state other than standby was held with nothing recognised.

    Attributes:
        seconds: its duration (0 when there was none).
        state: the state, or None.
        start: its first frame, or None.
    """

    seconds: float
    state: str | None
    start: int | None

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return _rounded(asdict(self))


def longest_unrecognised_hold(
    states: Sequence[str], gestures: Sequence[str | None], rate_hz: float, *, rest: str = "standby"
) -> Hold:
    """The longest run of frames in one state other than ``rest`` with no gesture
    recognised (a run ends when a gesture is recognised or the state changes)."""
    if len(states) != len(gestures):
        raise ValueError(f"{len(states)} states for {len(gestures)} gestures")
    best: tuple[int, str | None, int | None] = (0, None, None)
    start: int | None = None
    for i, (s, g) in enumerate(zip(states, gestures, strict=True)):
        idle = s != rest and g is None
        if start is not None and (not idle or states[start] != s):
            if i - start > best[0]:
                best = (i - start, states[start], start)
            start = None
        if idle and start is None:
            start = i
    if start is not None and len(states) - start > best[0]:
        best = (len(states) - start, states[start], start)
    return Hold(best[0] / rate_hz, best[1], best[2])
