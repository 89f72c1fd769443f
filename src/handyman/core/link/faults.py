"""Seeded link faults: loss, bursts, duplication, reordering, bit flips and delay jitter.

A :class:`FaultyChannel` turns the stream of datagrams a master sends, ``(t, data)``, into
the stream a slave receives, ``(t', data')``. It is pure (no sockets, no clock: times are
given) and deterministic for a seed: every decision depends only on the datagram's index
and the seeded generator, so the same :class:`FaultModel` drops, flips and reorders the
same datagrams in process (fast, exhaustive tests) and in a real UDP relay
(:mod:`handyman.edges.net.relay`). Datagrams are opaque bytes; a bit flip may hit any bit of
any length, so sealed datagrams of the authenticated mode pass through unchanged in kind.

Per datagram, in this order:

1. *Loss*: inside an outage (``outages``: fixed runs of datagrams, e.g. 90 = 1 s at
   90 Hz), in the bad state of a Gilbert–Elliott chain (``burst_enter``/``burst_exit``),
   or at random (``loss``).
2. *Corruption*: with ``corrupt``, one uniformly chosen bit is flipped.
3. *Duplication*: with ``duplicate``, a second copy follows.
4. *Delay*: each copy arrives ``delay + U(0, jitter)`` seconds later (jitter alone can
   reorder datagrams that are sent closer together than the jitter).
5. *Reordering*: with ``reorder``, the first copy is held back until ``1..reorder_depth``
   later datagrams (uniform) have gone straight through, and arrives right after the
   last of them (later datagrams that were held for less may overtake it too).

Faults apply only to datagrams ``first <= index < stop``; the others pass untouched (a
held datagram is still released by the ones after the window).

:func:`run_link` plays a master's byte stream through a channel into a
:class:`~handyman.core.slave.SlaveMachine`, next to a reference slave that hears every byte,
and measures what the faults did: frames the slave held or was out of step, the resync
time after the last fault, every move that went beyond what the master commanded, and
every value outside what the master sent in that manipulation (the no-overshoot
invariant of ``docs/protocol.md``).
"""

from __future__ import annotations

import heapq
import math
import random
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from ..master.session import LinkConfig
from ..slave import SlaveConfig, SlaveMachine, SlaveState, SlaveStats, TaskTarget
from ..vocabulary import Dof
from .codec import STEP, ValueWord, decode

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = ["Delivery", "FaultModel", "FaultStats", "FaultyChannel", "LinkRun", "run_link"]


@dataclass(frozen=True)
class FaultModel:
    """What the channel does to datagrams (see the module docstring).

    Attributes:
        loss: probability a datagram is lost (independently, in the good state).
        burst_enter: Gilbert–Elliott: probability per datagram of entering a loss burst.
        burst_exit: probability per datagram of leaving it (mean burst 1/burst_exit).
        outages: ``(first, count)`` runs of datagram indices that are all lost.
        duplicate: probability a datagram arrives twice.
        reorder: probability a datagram is held back behind later ones.
        reorder_depth: at most this many later datagrams overtake a held one.
        corrupt: probability one bit of a datagram is flipped.
        delay: seconds every datagram takes.
        jitter: extra delay, uniform in ``[0, jitter]`` seconds.
        first: index of the first datagram faults apply to.
        stop: index of the first datagram after the faulty window; None: no end.
        seed: the generator's seed.
    """

    loss: float = 0.0
    burst_enter: float = 0.0
    burst_exit: float = 1.0
    outages: tuple[tuple[int, int], ...] = ()
    duplicate: float = 0.0
    reorder: float = 0.0
    reorder_depth: int = 1
    corrupt: float = 0.0
    delay: float = 0.0
    jitter: float = 0.0
    first: int = 0
    stop: int | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("loss", "burst_enter", "burst_exit", "duplicate", "reorder", "corrupt"):
            p = getattr(self, name)
            if not (isinstance(p, int | float) and 0.0 <= p <= 1.0):
                raise ValueError(f"{name} must be a probability in [0, 1], got {p!r}")
        if self.burst_enter > 0 and self.burst_exit == 0:
            raise ValueError("burst_exit must be > 0 when bursts can start (or they never end)")
        for name in ("delay", "jitter"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a non-negative number of seconds, got {v!r}")
        if self.reorder_depth < 1:
            raise ValueError(f"reorder_depth must be >= 1, got {self.reorder_depth}")
        if self.first < 0 or (self.stop is not None and self.stop < self.first):
            raise ValueError(f"bad window first={self.first}, stop={self.stop}")
        for first, count in self.outages:
            if first < 0 or count < 1:
                raise ValueError(f"outage ({first}, {count}): need first >= 0 and count >= 1")

    def applies(self, index: int) -> bool:
        """Whether datagram ``index`` is inside the faulty window."""
        return index >= self.first and (self.stop is None or index < self.stop)


@dataclass(frozen=True)
class Delivery:
    """One datagram as it arrives.

    Attributes:
        t: arrival time, s.
        data: the bytes (flipped if corrupted).
        index: the position of the datagram in the sent stream (0-based).
        sent: its send time, s.
        corrupted: a bit was flipped.
        duplicate: this is the second copy.
        held: it was held back behind later datagrams.
    """

    t: float
    data: bytes
    index: int
    sent: float
    corrupted: bool = False
    duplicate: bool = False
    held: bool = False


@dataclass(frozen=True)
class FaultStats:
    """What the channel did so far.

    Attributes:
        seen: datagrams pushed.
        lost: of those, lost.
        corrupted: had a bit flipped.
        duplicated: arrived twice.
        reordered: were held back behind later ones.
        delivered: deliveries handed out (copies included).
        last_fault: index of the last datagram a fault touched (-1: none yet); jitter
            alone does not count.
    """

    seen: int = 0
    lost: int = 0
    corrupted: int = 0
    duplicated: int = 0
    reordered: int = 0
    delivered: int = 0
    last_fault: int = -1

    def as_dict(self) -> dict[str, int]:
        """The counters by name."""
        return asdict(self)


class FaultyChannel:
    """Applies a :class:`FaultModel` to datagrams pushed in send order.

    :meth:`push` a datagram with its send time, then collect what has arrived by a time
    with :meth:`due` (or everything with :meth:`flush`). Arrivals come out in time order;
    equal times keep push order.
    """

    def __init__(self, model: FaultModel) -> None:
        self.model = model
        self._rng = random.Random(model.seed)
        self._bad = False  # Gilbert–Elliott state
        self._outages = sorted((a, a + n) for a, n in model.outages)
        self._queue: list[tuple[float, int, Delivery]] = []  # heap of (t, order, delivery)
        self._order = 0
        self._held: list[tuple[int, Delivery]] = []  # (datagrams still to pass, held one)
        self._counts = dict.fromkeys(FaultStats.__dataclass_fields__, 0)
        self._counts["last_fault"] = -1

    @property
    def stats(self) -> FaultStats:
        """Counters so far."""
        return FaultStats(**self._counts)

    @property
    def next_due(self) -> float | None:
        """The arrival time of the next datagram in flight, or None."""
        return self._queue[0][0] if self._queue else None

    @property
    def in_flight(self) -> int:
        """Datagrams scheduled or held back, not yet handed out."""
        return len(self._queue) + len(self._held)

    def push(self, t: float, data: bytes) -> None:
        """Send one datagram at time ``t``."""
        m, rng, c = self.model, self._rng, self._counts
        index = c["seen"]
        c["seen"] += 1
        if not m.applies(index):
            self._pass(Delivery(t, bytes(data), index, t))
            return
        # Draw every random number for every datagram, so one fault's probability does
        # not shift the others' pattern (runs with different settings stay comparable).
        u_loss, u_burst, u_corrupt, u_bit = rng.random(), rng.random(), rng.random(), rng.random()
        u_dup, u_reorder, u_depth = rng.random(), rng.random(), rng.random()
        jitters = (rng.random(), rng.random())
        self._bad = u_burst < (1.0 - m.burst_exit if self._bad else m.burst_enter)
        if self._in_outage(index) or self._bad or u_loss < m.loss:
            c["lost"] += 1
            c["last_fault"] = index
            return
        corrupted = u_corrupt < m.corrupt and len(data) > 0
        payload = bytes(data)
        if corrupted:
            bit = min(int(u_bit * 8 * len(payload)), 8 * len(payload) - 1)
            flipped = bytearray(payload)
            flipped[bit // 8] ^= 1 << (bit % 8)
            payload = bytes(flipped)
            c["corrupted"] += 1
        copies = [Delivery(t + m.delay + jitters[0] * m.jitter, payload, index, t, corrupted)]
        if u_dup < m.duplicate:
            copies.append(
                Delivery(t + m.delay + jitters[1] * m.jitter, payload, index, t, corrupted, True)
            )
            c["duplicated"] += 1
        if corrupted or len(copies) > 1:
            c["last_fault"] = index
        if u_reorder < m.reorder:
            c["reordered"] += 1
            c["last_fault"] = index
            depth = 1 + min(int(u_depth * m.reorder_depth), m.reorder_depth - 1)
            held = replace(copies.pop(0), held=True)
            for d in copies:
                self._pass(d)
            self._held.append((depth, held))
            return
        for d in copies:
            self._pass(d)

    def due(self, t: float) -> list[Delivery]:
        """Every datagram that has arrived by time ``t``, in arrival order."""
        out = []
        while self._queue and self._queue[0][0] <= t:
            out.append(heapq.heappop(self._queue)[2])
        self._counts["delivered"] += len(out)
        return out

    def flush(self) -> list[Delivery]:
        """Everything still in flight, in arrival order (the stream has ended).

        Held (reordered) datagrams are released at their own arrival times, so they come
        out among the others by time, not necessarily last.
        """
        for _, d in self._held:
            self._schedule(d)
        self._held = []
        return self.due(math.inf)

    # -- internals -----------------------------------------------------------------------

    def _in_outage(self, index: int) -> bool:
        return any(a <= index < b for a, b in self._outages)

    def _schedule(self, d: Delivery) -> None:
        heapq.heappush(self._queue, (d.t, self._order, d))
        self._order += 1

    def _pass(self, d: Delivery) -> None:
        """``d`` goes out; held datagrams it was the last to overtake follow it."""
        self._schedule(d)
        still = []
        for left, held in self._held:
            if left <= 1:
                self._schedule(replace(held, t=max(held.t, d.t)))
            else:
                still.append((left - 1, held))
        self._held = still


# -- a master's stream through a faulty channel into a slave -----------------------------

_SOURCE = ("127.0.0.1", 40001)  # the master's address as the simulated slave sees it
_DOFS = tuple(Dof)


@dataclass(frozen=True, eq=False)
class LinkRun:
    """What a slave did with a master's stream through a :class:`FaultyChannel`.

    Attributes:
        frames: master frames played.
        in_step: (frames,) after each frame, the slave's state, task and holding flag equal
            those of a reference slave that heard every byte.
        holding: (frames,) the slave held its pose (out of step or link lost).
        fault_start: the first frame on which a fault touched a datagram (a loss, or the
            arrival of a corrupted, duplicated, held or delayed one), or the restart;
            ``frames`` if none did.
        fault_end: the frame after the last such frame; 0 if none.
        resync: frames from ``fault_end`` until the slave is in step for good; None if it
            is still out of step at the last frame.
        unintended: moves of a DoF the master did not command in the last ``window``
            frames to anything but the master's value for it.
        over: the largest move beyond what the master commanded for that DoF in the last
            ``window`` frames, in the move's direction, in steps (levels) of the DoF.
        over_dof: the DoF of that move, or None.
        corrupted_state: state changes made on a corrupted datagram.
        corrupted_value: DoF values changed on a corrupted datagram (possibly to a value
            the master did send: the corrupted byte completed a pair).
        invented: DoF values set to a value the master did not send for that DoF in the
            last ``window`` frames.
        invented_error: the largest distance of such a value from the master's value at
            that frame, in steps.
        lone: actions (state changes, or invented values) on a corrupted datagram that
            did not directly follow another corrupted one: what one flipped bit did.
        outside: the no-overshoot invariant: the largest distance, in steps, of a value
            the slave commanded for a DoF in manipulation from the range of values the
            master sent for it in that manipulation (the grasp pose, 0, included), 0 if
            it held. "That manipulation" runs from the start of the master's manipulation
            in which the slave's began (a slave that lost the link across a release and
            a new grasp is still in its first one) to the frame of the datagram.
        unsent: values the slave commanded for a DoF in manipulation that the master did
            not send for it in that manipulation (within the range or not).
        faults: the channel's counters.
        slave: the slave's counters.
        violations: the first few moves counted in ``unintended``, ``over`` or ``unsent``,
            described.
    """

    frames: int
    in_step: NDArray[np.bool_]
    holding: NDArray[np.bool_]
    fault_start: int
    fault_end: int
    resync: int | None
    unintended: int
    over: float
    over_dof: Dof | None
    corrupted_state: int
    corrupted_value: int
    invented: int
    invented_error: float
    lone: int
    outside: float
    unsent: int
    faults: FaultStats
    slave: SlaveStats
    violations: tuple[str, ...]


def _same(a: TaskTarget, b: TaskTarget) -> bool:
    return a.status == b.status and a.task == b.task and a.holding == b.holding


def run_link(
    stream: Sequence[int],
    commanded: ArrayLike,
    active: Sequence[Dof | None],
    model: FaultModel,
    *,
    rate: float = 90.0,
    slave: SlaveConfig | None = None,
    restart: int | None = None,
    window: int | None = None,
    slave_type: type[SlaveMachine] = SlaveMachine,
) -> LinkRun:
    """Play a master's bytes through ``model`` into a slave and measure what it did.

    Args:
        stream: (n,) the byte the master sent on each frame (frame ``i`` at ``(i+1)/rate``).
        commanded: (n, 7) the task position the master sent after each frame (quantized,
            deg and mm), columns in :class:`~handyman.core.vocabulary.Dof` order.
        active: (n,) the DoF the master was manipulating on each frame, or None.
        model: the faults.
        rate: frames per second.
        slave: the slave's settings (watchdog on the frame clock).
        restart: at this frame the slave is replaced by a fresh one (a restarted slave
            process); its resync is measured from there.
        window: frames of the master's history a move is judged against (default: the
            resync bound, :attr:`LinkConfig.resync_frames`).
        slave_type: the slave's class (for the reference too), to compare other rules.
    """
    cmd = np.asarray(commanded, dtype=float)  # (n, 7)
    n = len(stream)
    if cmd.shape != (n, len(_DOFS)) or len(active) != n:
        raise ValueError(f"stream, commanded and active must have {n} frames")
    w = LinkConfig().resync_frames if window is None else window
    config = slave or SlaveConfig()
    ref, machine = slave_type(config, start=0.0), slave_type(config, start=0.0)
    channel = FaultyChannel(model)
    in_step = np.zeros(n, dtype=bool)
    holding = np.zeros(n, dtype=bool)
    # Per frame and DoF: whether the master commanded the DoF (it was the active one).
    commanding = np.array([[a is d for d in _DOFS] for a in active], dtype=bool)  # (n, 7)
    # The value word each frame's datagram carried (None: a state word).
    decoded = [decode(b) for b in stream]
    sent = [x if isinstance(x, ValueWord) else None for x in decoded]
    episode = 0  # the first frame of the master's latest manipulation
    since: dict[Dof, set[float]] = {d: {0.0} for d in _DOFS}  # sent since the slave's start
    outside, unsent = 0.0, 0
    fault_start, fault_end = n, 0
    unintended = corrupted_state = corrupted_value = invented = lone = 0
    over, over_dof, invented_error = 0.0, None, 0.0
    prev_corrupted = False
    violations: list[str] = []
    for i in range(n):
        t = (i + 1) / rate
        if active[i] is not None and (i == 0 or active[i - 1] is None):
            episode = i
        if (word := sent[i]) is not None:
            since[word.dof].add(word.value)
        data = bytes((stream[i],))
        ref.receive(data, _SOURCE, t)
        if restart is not None and i == restart:
            machine = slave_type(config, start=t)
            fault_start, fault_end = min(fault_start, i), max(fault_end, i)
        lost = channel.stats.lost
        channel.push(t, data)
        if channel.stats.lost > lost:
            fault_start, fault_end = min(fault_start, i), max(fault_end, i + 1)
        for d in channel.due(t):
            if d.corrupted or d.duplicate or d.held or d.t > d.sent:
                fault_start, fault_end = min(fault_start, i), max(fault_end, i + 1)
            before = machine.target
            after = machine.receive(d.data, _SOURCE, d.t)
            alone, prev_corrupted = d.corrupted and not prev_corrupted, d.corrupted
            if after.state is SlaveState.MANIPULATION:
                begins = before.state is not SlaveState.MANIPULATION
                if begins:
                    since = {dof: {0.0} for dof in _DOFS}
                    for earlier in sent[episode : i + 1]:
                        if earlier is not None:
                            since[earlier.dof].add(earlier.value)
                for dof in _DOFS:
                    v, values = after.task[dof], since[dof]
                    if (begins or v != before.task[dof]) and v not in values:
                        unsent += 1
                        gap = max(v - max(values), min(values) - v, 0.0) / STEP[dof]
                        outside = max(outside, gap)
                        if len(violations) < 10:
                            violations.append(
                                f"frame {i}: {dof.value} = {v:g} {dof.unit}, not sent in this "
                                f"manipulation ({min(values):g}..{max(values):g})"
                                f"{' on a corrupted datagram' if d.corrupted else ''}"
                            )
            if before.status != after.status:
                corrupted_state += d.corrupted
                lone += alone
                continue  # a state change: the task resets to the grasp pose or stays
            lo_i = max(0, i - w)
            for k, dof in enumerate(_DOFS):
                x, v = before.task[dof], after.task[dof]
                if x == v:
                    continue
                corrupted_value += d.corrupted
                recent = cmd[lo_i : i + 1, k]
                if not np.any(recent == v):
                    invented += 1
                    lone += alone
                    invented_error = max(invented_error, abs(v - cmd[i, k]) / STEP[dof])
                beyond = v - recent.max() if v > x else recent.min() - v
                steps = max(0.0, beyond) / STEP[dof]
                idle = not commanding[lo_i : i + 1, k].any()
                if idle and v != cmd[i, k]:
                    unintended += 1
                if steps > over:
                    over, over_dof = steps, dof
                if ((idle and v != cmd[i, k]) or steps > 0) and len(violations) < 10:
                    violations.append(
                        f"frame {i}: {dof.value} {x:g} -> {v:g} {dof.unit}; master sent "
                        f"{recent.min():g}..{recent.max():g} in the last {i + 1 - lo_i} "
                        f"frames{' (idle)' if idle else ''}"
                        f"{' on a corrupted datagram' if d.corrupted else ''}"
                    )
        now = machine.tick(t)
        holding[i] = now.holding
        in_step[i] = _same(now, ref.target)
    out_of_step = np.flatnonzero(~in_step[fault_end:])
    if len(out_of_step) == 0:
        resync: int | None = 0
    elif out_of_step[-1] + fault_end == n - 1:
        resync = None
    else:
        resync = int(out_of_step[-1]) + 1
    return LinkRun(
        frames=n,
        in_step=in_step,
        holding=holding,
        fault_start=fault_start,
        fault_end=fault_end,
        resync=resync,
        unintended=unintended,
        over=over,
        over_dof=over_dof,
        corrupted_state=corrupted_state,
        corrupted_value=corrupted_value,
        invented=invented,
        invented_error=invented_error,
        lone=lone,
        outside=outside,
        unsent=unsent,
        faults=channel.stats,
        slave=machine.stats,
        violations=tuple(violations),
    )
