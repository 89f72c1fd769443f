"""What link faults do to a slave: a master's stream through a faulty channel into a slave.

:func:`run_link` plays a master's byte stream through a
:class:`~handyman.core.link.faults.FaultyChannel` into a
:class:`~handyman.core.slave.SlaveMachine`, next to a reference slave that hears every byte,
and measures what the faults did: frames the slave held or was out of step, the resync
time after the last fault, every move that went beyond what the master commanded, and
every value outside what the master sent in that manipulation (the no-overshoot
invariant of ``docs/protocol.md``). Pure: bytes and times in, a :class:`LinkRun` out.
``docs/reliability.md`` reports the study.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..core.link.codec import STEP, ValueWord, decode
from ..core.link.faults import FaultModel, FaultStats, FaultyChannel
from ..core.master.session import LinkConfig
from ..core.slave import SlaveConfig, SlaveMachine, SlaveState, SlaveStats, TaskTarget
from ..core.vocabulary import Dof

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = ["LinkRun", "run_link"]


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
