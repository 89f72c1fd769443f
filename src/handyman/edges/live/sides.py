"""What each side's live snapshot is read from, on the view's sampler thread.

Neither reader calls into a loop: :class:`SlaveSide` reads the slave machine's counters
and the simulated hand's last target, command and tick times (attribute reads, and the
tick histogram's summary once every :data:`TICK_REFRESH` seconds; the figures may be a
tick apart, which a display does not mind), :class:`MasterSide` keeps references to the
master's last frame (:meth:`MasterSide.observe`, O(1) per frame) and reads the loop's
counters.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ...core.master.machine import MasterStatus
from ...core.vocabulary import TaskPosition
from .state import GLOVE_RATE, LinkHealth, LiveState, implied_gesture

if TYPE_CHECKING:
    from ...core.histogram import DurationSummary
    from ...core.master.session import MasterFrame
    from ...core.slave import SlaveMachine, TaskTarget
    from ..loops.master import MasterLoop
    from ..mujoco.sim import SimRobot
    from ..net.auth import Opener

__all__ = ["TICK_REFRESH", "MasterSide", "SlaveSide"]

#: Seconds between reads of the simulated hand's tick figures (they are since start).
TICK_REFRESH = 1.0


class SlaveSide:
    """The slave's snapshot: its machine (once :meth:`attach` ed) and its simulated hand
    (before that, or without a machine, the hand's own target and no link).

    Args:
        robot: the simulated hand, or None.
    """

    def __init__(self, robot: SimRobot | None = None) -> None:
        self.robot = robot
        self.machine: SlaveMachine | None = None
        self.start = 0.0
        self.opener: Opener | None = None
        self._master: MasterStatus | None = None
        self._tick_summary: DurationSummary | None = None
        self._tick_at = 0.0

    def _tick(self, robot: SimRobot, now: float) -> DurationSummary:
        # Since start, so once a second is plenty: a summary costs tens of µs of the
        # interpreter, which the stepping thread would wait for 20 times a second.
        if self._tick_summary is None or now - self._tick_at >= TICK_REFRESH:
            self._tick_summary, self._tick_at = robot.stats.ticks.summary(), now
        return self._tick_summary

    def attach(self, machine: SlaveMachine, *, start: float, opener: Opener | None) -> None:
        """Read ``machine`` (started at ``start`` on the sampler's clock) from now on."""
        self.machine, self.start, self.opener = machine, start, opener

    def _heard(self, machine: SlaveMachine) -> MasterStatus | None:
        # The last state word heard (the machine forgets it when the link is lost; the page
        # keeps showing it beside the "link lost" flag), read here, off the loop.
        word = machine.heard_state
        if word is not None:
            self._master = word.status
        return self._master

    def __call__(self, now: float) -> LiveState:
        """The slave at ``now``."""
        robot, machine = self.robot, self.machine
        cmd = None if robot is None else robot.command
        tick = None if robot is None else self._tick(robot, now)
        hand_task = None if cmd is None else cmd.task
        phase = None if cmd is None else cmd.phase.value
        if machine is None:  # not (yet) a slave's: the hand's own target, no link
            target = None if robot is None else robot.target
            uptime = 0.0 if robot is None else robot.time  # the hand's simulated seconds
            # No target yet: the controller starts in standby, holding still.
            fields = (
                {"slave_state": "standby", "holding": True}
                if target is None
                else _target_fields(target)
            )
            return LiveState(
                role="slave",
                t=now,
                uptime=uptime,
                glove_time=None,
                master=None,
                gesture=None,
                link=LinkHealth(0, 0, 0, lost=True),  # no link (yet): nothing commands
                hand_task=hand_task,
                hand_phase=phase,
                tick=tick,
                **fields,
            )
        target, stats, last = machine.target, machine.stats, machine.last_valid
        master = self._heard(machine)
        return LiveState(
            role="slave",
            t=now,
            uptime=now - self.start,
            glove_time=stats.received / GLOVE_RATE if stats.received else None,
            master=master,
            gesture=None if master is None else implied_gesture(master),
            link=LinkHealth(
                datagrams=stats.received,
                invalid=stats.invalid,
                unknown_peer=stats.unknown_peer,
                rejected=None if self.opener is None else self.opener.stats.rejected,
                last_seen=None if last is None else max(0.0, now - last),
                lost=target.link_lost,
                losses=stats.link_losses,
            ),
            hand_task=hand_task,
            hand_phase=phase,
            tick=tick,
            **_target_fields(target),
        )


def _target_fields(target: TaskTarget) -> dict[str, Any]:
    return {
        "task": target.task,
        "slave_state": target.state.value,
        "slave_mode": None if target.mode is None else target.mode.value,
        "slave_manipulation": target.manipulation,
        "holding": target.holding,
    }


class MasterSide:
    """The master's snapshot: :meth:`observe` each frame; the sampler reads the rest.

    Args:
        loop: the master loop (its session and counters).
        start: the master's start on the sampler's clock.
    """

    def __init__(self, loop: MasterLoop, *, start: float) -> None:
        self.loop = loop
        self.start = start
        self._t: float | None = None
        self._out: MasterFrame | None = None
        self._gesture: str | None = None

    def observe(self, t: float, out: MasterFrame) -> None:
        """Take the frame at glove time ``t`` (keeps references only)."""
        self._t, self._out = t, out
        if out.gesture is not None:
            self._gesture = out.gesture

    def __call__(self, now: float) -> LiveState:
        """The master at ``now``."""
        loop = self.loop
        session = loop.session
        out = self._out
        return LiveState(
            role="master",
            t=now,
            uptime=now - self.start,
            glove_time=self._t,
            master=session.status if out is not None else None,
            gesture=self._gesture,
            link=LinkHealth(datagrams=loop.sent, invalid=loop.send_errors),
            task=out.task if out is not None else TaskPosition.ZERO,
            armed=session.armed,
        )
