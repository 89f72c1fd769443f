"""What the live page shows, as values: a snapshot, its JSON shape and a rolling history.

Pure: snapshots in, JSON-ready dicts out; no sockets, threads or clocks (the server in
:mod:`handyman.edges.live.server` samples and serves them). ``docs/hand.md`` ("The live
page") lists every field.

The two sides know different things. The master knows its state, the gesture it
recognised on each frame and the glove time exactly. The slave knows what the link tells
it: the master's state from the last state word heard (one word per state, so a state
word names the master's state and manipulation type, but not the gesture of the frame:
the operator may be pausing on the grasp gesture or between gestures), and the glove time
only as a count: each datagram is one glove frame, so frames heard ÷ 90 frames/s is the
glove time since the slave first heard the master, behind by any datagram lost.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Any

from ...core.histogram import DurationSummary
from ...core.master.machine import MasterState, MasterStatus
from ...core.vocabulary import Dof, TaskPosition

__all__ = [
    "GLOVE_RATE",
    "History",
    "LinkHealth",
    "LiveState",
    "implied_gesture",
    "master_label",
    "state_json",
]

#: Glove frames per second, one datagram each (thesis 2.1): the slave's frame clock.
GLOVE_RATE = 90.0

_MODE_NAMES = {"2": "2 fingers", "3": "3 fingers", "5": "5 fingers", "pistol": "pistol grip"}
_KIND_NAMES = {
    "standby": "standby",
    "formation": "formation",
    "grasp": "grasp",
    "manipulation": "manipulation",
}


@dataclass(frozen=True)
class LinkHealth:
    """The link as one side sees it.

    Attributes:
        datagrams: datagrams received (slave, from the paired master) or sent (master).
        invalid: slave: datagrams that were not a valid word; master: sends that failed.
        unknown_peer: slave: datagrams from another sender (dropped); None on the master.
        rejected: authenticated slave: datagrams refused (forged, replayed, stale,
            malformed); None otherwise.
        last_seen: slave: seconds since the last valid byte (None before the first);
            None on the master.
        lost: slave: the watchdog expired and the hand holds its pose.
        losses: slave: times the link was lost since start.
    """

    datagrams: int
    invalid: int
    unknown_peer: int | None = None
    rejected: int | None = None
    last_seen: float | None = None
    lost: bool = False
    losses: int = 0


@dataclass(frozen=True)
class LiveState:
    """One snapshot of a side, taken off its hot path.

    Attributes:
        role: ``"slave"`` or ``"master"``.
        t: seconds on the view's clock (monotonic; the history's time base).
        uptime: seconds since the side started.
        glove_time: glove time (s): exact on the master, counted from datagrams on the
            slave (see the module docstring); None before the first frame.
        master: the master's state (exact on the master; on the slave the last state
            word heard), or None before the first.
        gesture: the gesture: recognised (master: the last one recognised on any frame)
            or implied by the state word (slave, see :func:`implied_gesture`); None if
            unknown.
        slave_state: the slave's task state (``standby``, ``grasp``, ...), or None on
            the master.
        slave_mode: the slave's grasp mode, or None.
        slave_manipulation: the DoF the slave manipulates, or None.
        holding: the slave holds its pose (start-up, link lost).
        hand_phase: what the simulated hand does (``approach``, ``hold``, ...), or None.
        task: the commanded task position (deg, mm): as sent (master), as commanded by
            the slave machine (slave).
        hand_task: the displacement the hand has given the object (after its speed
            limits), or None when there is no hand.
        link: the link's health.
        armed: master: the guard lets gestures through (None on the slave).
        tick: the simulated hand's tick times since start (wall time of each 1 ms tick),
            or None when there is no hand.
    """

    role: str
    t: float
    uptime: float
    glove_time: float | None
    master: MasterStatus | None
    gesture: str | None
    link: LinkHealth
    task: TaskPosition = TaskPosition.ZERO
    hand_task: TaskPosition | None = None
    slave_state: str | None = None
    slave_mode: str | None = None
    slave_manipulation: Dof | None = None
    holding: bool = False
    hand_phase: str | None = None
    armed: bool | None = None
    tick: DurationSummary | None = None


def implied_gesture(status: MasterStatus) -> str:
    """The gesture a master state stands for: the one that leads into it (``standby``,
    ``formation3``, ``grasp5``; in a manipulation its type, ``XR``). Within a
    manipulation the operator may be pausing on the grasp gesture, which keeps the type,
    so on the slave this is the gesture class the state word implies, not the frame's."""
    state = status.state
    if state.kind == "manipulation":
        assert status.manipulation is not None  # set exactly in the manipulation states
        return status.manipulation.value
    return state.value


def master_label(status: MasterStatus) -> str:
    """A master state for a person: ``manipulation · 3 fingers · XR``."""
    state: MasterState = status.state
    parts = [_KIND_NAMES[state.kind]]
    if state.mode is not None:
        parts.append(_MODE_NAMES[state.mode.value])
    if status.manipulation is not None:
        parts.append(status.manipulation.value)
    return " · ".join(parts)


def _short(kind: str, manipulation: Dof | None) -> str:
    return kind if manipulation is None else f"{kind} {manipulation.value}"


def _slave_label(s: LiveState) -> str | None:
    if s.slave_state is None:
        return None
    parts = [s.slave_state]
    if s.slave_mode is not None:
        parts.append(_MODE_NAMES[s.slave_mode])
    if s.slave_manipulation is not None:
        parts.append(s.slave_manipulation.value)
    return " · ".join(parts)


def _round(task: TaskPosition) -> dict[str, float]:
    return {k: round(v, 2) for k, v in task.as_dict().items()}


def state_json(s: LiveState) -> dict[str, Any]:
    """``s`` as the page's ``state.json`` (readable keys, names not enum dumps)."""
    exact = s.role == "master"
    m = s.master
    link = s.link
    return {
        "role": s.role,
        "uptime_s": round(s.uptime, 2),
        "glove_time": {
            "seconds": None if s.glove_time is None else round(s.glove_time, 2),
            "exact": exact,
            "how": "the glove frame's own time"
            if exact
            else f"datagrams heard ÷ {GLOVE_RATE:g} frames/s since the first one "
            "(behind by any datagram lost)",
        },
        "master": None
        if m is None
        else {
            "state": m.state.value,
            "manipulation": None if m.manipulation is None else m.manipulation.value,
            "label": master_label(m),
            "short": _short(m.state.kind, m.manipulation),
            "mode": None if m.state.mode is None else m.state.mode.value,
            "mode_name": None if m.state.mode is None else _MODE_NAMES[m.state.mode.value],
            "how": "the master's own state" if exact else "the last state word heard on the link",
        },
        "gesture": {
            "name": s.gesture,
            "exact": exact,
            "how": "the last gesture the recogniser reported"
            if exact
            else "implied by the master's state word: the gesture that leads to that "
            "state (the operator may be pausing on the grasp gesture)",
        },
        "slave": None
        if s.slave_state is None
        else {
            "state": s.slave_state,
            "mode": s.slave_mode,
            "manipulation": None if s.slave_manipulation is None else s.slave_manipulation.value,
            "label": _slave_label(s),
            "short": _short(s.slave_state, s.slave_manipulation),
            "mode_name": None if s.slave_mode is None else _MODE_NAMES[s.slave_mode],
            "holding": s.holding,
            "hand": s.hand_phase,
        },
        "task": _round(s.task),
        "hand_task": None if s.hand_task is None else _round(s.hand_task),
        "units": {d.value: d.unit for d in Dof},
        "link": {
            "datagrams": link.datagrams,
            "invalid": link.invalid,
            "unknown_peer": link.unknown_peer,
            "rejected": link.rejected,
            "last_seen_s": None if link.last_seen is None else round(link.last_seen, 3),
            "lost": link.lost,
            "losses": link.losses,
        },
        "armed": s.armed,
        "tick": None if s.tick is None else s.tick.as_json(),
    }


@dataclass
class History:
    """The task position over the last ``window`` seconds, sampled by the view: a bounded
    ring (``maxlen`` samples) numbered from 0, so a page asks only for what is new.

    Attributes:
        window: seconds a page plots.
        maxlen: the ring's capacity (samples).
    """

    window: float = 10.0
    maxlen: int = 400
    _ring: deque[tuple[int, float, TaskPosition, TaskPosition | None]] = field(
        init=False, repr=False
    )
    _next: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        self._ring = deque(maxlen=self.maxlen)

    @property
    def next(self) -> int:
        """The number the next sample gets (samples so far)."""
        return self._next

    def __len__(self) -> int:
        return len(self._ring)

    def add(self, s: LiveState) -> None:
        """Keep ``s``'s task positions at its time ``s.t``."""
        self._ring.append((self._next, s.t, s.task, s.hand_task))
        self._next += 1

    def since(self, n: int | None, now: float) -> dict[str, Any]:
        """The samples numbered ``n`` or later within ``window`` of ``now`` (all kept
        within it for None), as ``{"next", "now", "t", "task", "hand_task"}``: times on
        the view's clock (s), one list of values per DoF."""
        first = 0 if n is None else n
        rows = [r for r in self._ring if r[0] >= first and now - r[1] <= self.window]
        names = [d.value for d in Dof]
        hand = [r[3] for r in rows]
        return {
            "next": self._next,
            "now": round(now, 3),
            "t": [round(r[1], 3) for r in rows],
            "task": {k: [round(getattr(r[2], k), 2) for r in rows] for k in names},
            "hand_task": None
            if any(h is None for h in hand) or not rows
            else {k: [round(getattr(h, k), 2) for h in hand] for k in names},
        }
