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

What the faults do to a slave is measured by :func:`handyman.apps.reliability.run_link`;
the channel itself knows nothing of masters or slaves.
"""

from __future__ import annotations

import heapq
import math
import random
from dataclasses import asdict, dataclass, replace
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    pass

__all__ = ["Delivery", "FaultModel", "FaultStats", "FaultyChannel"]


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
