"""The slave loop: datagrams → slave machine → robot, with the watchdog and auth hints."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, Protocol

from ...core.link.transport import Address, Receiver
from ...core.slave import SlaveMachine, SlaveStats, SlaveStatus, TaskTarget
from ...errors import LinkError
from ..net.auth import DATAGRAM_SIZE, AuthStats, Opened, Opener, Rejected
from .logs import JsonLog, _dof, _mode, _t, _task

if TYPE_CHECKING:
    pass


#: The most datagrams read in one pass before the robot is stepped (and ``stop`` checked).
DRAIN = 64


class Robot(Protocol):
    """What the slave drives: called with the target after each pass over the waiting
    datagrams, and on each watchdog tick."""

    def update(self, target: TaskTarget, t: float) -> None:
        """Take the latest target; ``t`` is seconds since the slave started."""
        ...


# The first rejection of each kind, explained (None: plain mode got a sealed datagram).
_AUTH_HINTS: dict[Rejected | None, str] = {
    Rejected.MALFORMED: "rejected a {n}-byte datagram from {source}: authenticated mode expects "
    f"{DATAGRAM_SIZE} bytes (a 1-byte one comes from a master without --auth)",
    Rejected.FORGED: "rejected a datagram from {source} with a wrong tag: the master uses "
    "another key, or someone is forging or altering datagrams",
    Rejected.REPLAYED: "rejected a replayed datagram from {source} (its sequence number was "
    "already accepted)",
    Rejected.STALE: "rejected a stale datagram from {source}: its sequence number is older "
    "than the replay window or than this slave (a master started before the slave must "
    "be restarted)",
    None: "got a {n}-byte datagram from {source}; the link's plain mode expects 1 byte "
    "(is the master running with --auth?)",
}


@dataclass(frozen=True)
class SlaveSummary:
    """How a slave run ended.

    Attributes:
        target: the last target.
        stats: the counters.
        reason: ``"stopped"`` (signal or ``stop``) or ``"idle"`` (``idle_exit``).
        auth: the opener's counters in authenticated mode, else None.
    """

    target: TaskTarget
    stats: SlaveStats
    reason: str
    auth: AuthStats | None = None


def _slave_state_event(t: float, target: TaskTarget) -> dict[str, Any]:
    return {
        "event": "state",
        "t": _t(t),
        "state": target.state.value,
        "mode": _mode(target.mode),
        "manipulation": _dof(target.manipulation),
        "task": _task(target.task),
    }


def run_slave(
    receiver: Receiver,
    machine: SlaveMachine,
    *,
    log: JsonLog | None = None,
    stop: threading.Event | None = None,
    clock: Callable[[], float] = time.monotonic,
    start: float | None = None,
    idle_exit: float | None = None,
    robot: Robot | None = None,
    poll: float = 0.01,
    stats_period: float = 1.0,
    opener: Opener | None = None,
    notice: Callable[[str], None] | None = None,
    figures: Callable[[], Mapping[str, Any]] | None = None,
) -> SlaveSummary:
    """Run the slave until ``stop`` is set or ``idle_exit`` seconds pass without traffic.

    Args:
        receiver: where datagrams come from.
        machine: the slave state machine (constructed with ``start`` on ``clock``).
        log: where the JSON-lines events go.
        stop: set it to stop; the final line is written either way.
        clock: monotonic seconds.
        start: the machine's start time on ``clock`` (default: now).
        idle_exit: stop after this many seconds without a valid byte from the master
            (counted from the start until the first one); None: never.
        robot: gets the target after every pass: the datagrams waiting (up to
            :data:`DRAIN`, and up to the first that changes the status) all reach
            ``machine`` first; or the watchdog's tick.
        poll: longest wait for a datagram before the watchdog and ``stop`` are checked.
        stats_period: seconds between ``stats`` events.
        opener: authenticated mode (:mod:`handyman.edges.net.auth`): every datagram must open,
            and only its command byte reaches ``machine``; a rejected one never does (so
            it cannot feed the watchdog) and is counted by reason. A datagram from a
            sender the machine does not accept (:meth:`SlaveMachine.accepts`) is not
            opened, so it cannot use up a sequence number; the machine counts it as from
            an unknown peer.
        notice: called with a one-line explanation the first time a datagram is
            rejected for each reason, or (plain mode) when one looks sealed: a master
            and slave that disagree on ``--auth`` or the key say so at once.

    Raises:
        LinkError: the opener's checkpoint (:class:`~handyman.edges.net.auth.ReplayState`)
            could not be saved; ``robot`` was first told to hold, and the final line is
            written.
    """
    log = log or JsonLog(None)
    stop = stop or threading.Event()
    t0 = clock() if start is None else start
    noticed: set[Rejected | None] = set()

    def tell(now: float, why: Rejected | None, data: bytes, source: Address) -> None:
        noticed.add(why)
        text = _AUTH_HINTS[why].format(n=len(data), source=f"{source[0]}:{source[1]}")
        log.write(
            {
                "event": "auth",
                "t": _t(now - t0),
                "rejected": None if why is None else why.value,
                "length": len(data),
                "source": f"{source[0]}:{source[1]}",
                "message": text,
            }
        )
        if notice is not None:
            notice(text)

    def unseal(got: tuple[bytes, Address], now: float) -> tuple[bytes, Address] | None:
        data, source = got
        if opener is None:
            if len(data) == DATAGRAM_SIZE and None not in noticed:
                tell(now, None, data, source)
            return got
        machine.tick(now)  # so that a link that just expired lets a new master pair
        if not machine.accepts(source):
            # Unopened: a copy re-sent from elsewhere must not use up the master's
            # sequence number; the machine counts it as from an unknown peer.
            return got
        verdict = opener.open(data)
        if isinstance(verdict, Opened):
            return bytes((verdict.byte,)), source
        if verdict not in noticed:
            tell(now, verdict, data, source)
        return None

    last_status: SlaveStatus | None = None
    next_stats = t0 + stats_period
    reason = "stopped"
    target = machine.target

    def stats_event(now: float) -> dict[str, Any]:
        s = machine.stats
        return {
            "event": "stats",
            "t": _t(now - t0),
            "received": s.received,
            "invalid": s.invalid,
            "unknown_peer": s.unknown_peer,
            "gaps": s.gaps,
            "link_lost": machine.target.link_lost,
            "ignored": s.ignored,
            "link_losses": s.link_losses,
            **({} if opener is None else {"auth": opener.stats.as_dict()}),
            **({} if figures is None else figures()),
        }

    try:
        while not stop.is_set():
            now = clock()
            quiet_since = machine.last_valid if machine.last_valid is not None else t0
            if idle_exit is not None and now - quiet_since > idle_exit:
                reason = "idle"
                break
            got = receiver.receive(poll)
            # The datagrams already waiting reach the machine before the robot is
            # stepped: a robot slower than the link (a loaded machine) then costs
            # simulation time, never datagrams (the socket's buffer overflowing). A
            # change of status ends the pass, so the robot is given every status.
            for read in range(DRAIN):
                if read:
                    got = receiver.receive(0.0)
                    if got is None:
                        break
                now = clock()
                opened = None if got is None else unseal(got, now)
                target = machine.receive(*opened, now) if opened else machine.tick(now)
                changed = target.status != last_status
                if changed:
                    log.write(_slave_state_event(now - t0, target))
                    last_status = target.status
                if got is None or changed:  # the robot sees every status
                    break
            if robot is not None:
                robot.update(target, now - t0)
            if now >= next_stats:
                log.write(stats_event(now))
                next_stats = now + stats_period
    except LinkError:
        # The replay state could not be saved: stop, and the robot holds still.
        if robot is not None:
            robot.update(replace(machine.target, holding=True), clock() - t0)
        raise
    finally:
        target = machine.target
        s = machine.stats
        log.write(
            {
                "event": "final",
                "state": target.state.value,
                "mode": _mode(target.mode),
                "manipulation": _dof(target.manipulation),
                "task": _task(target.task),
                "stats": {
                    "received": s.received,
                    "invalid": s.invalid,
                    "unknown_peer": s.unknown_peer,
                    **({} if opener is None else {"auth": opener.stats.as_dict()}),
                    **({} if figures is None else figures()),
                },
            }
        )
    return SlaveSummary(target, s, reason, None if opener is None else opener.stats)
