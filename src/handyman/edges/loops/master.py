"""The master loop: glove frames → recognizer → session → one datagram per frame."""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ...core.link.transport import Sender
from ...core.master.guard import GuardConfig, GuardEvent
from ...core.master.machine import MasterStatus
from ...core.master.pipeline import MasterPipeline, Recognize
from ...core.master.session import MasterFrame, MasterSession
from ...core.vocabulary import TaskPosition
from ...errors import LinkError, NoListenerError
from ..glove.health import GloveFault, GloveRecovered
from .logs import JsonLog, _dof, _mode, _t, _task

if TYPE_CHECKING:
    from ...core.frame import GloveFrame
    from ..glove.source import Clock


class MasterLoop:
    """One glove frame in, one datagram out: the master's
    :class:`~handyman.core.master.pipeline.MasterPipeline`, then the sender.

    This is the whole per-frame path whose latency ``benchmarks/bench_link.py`` measures.
    """

    def __init__(self, recognize: Recognize, session: MasterSession, sender: Sender) -> None:
        self.pipeline = MasterPipeline(recognize, session)
        self.sender = sender
        self.sent = 0
        self.send_errors = 0
        self.refused = 0  # of send_errors: nothing listening at the destination (ICMP)
        self.last_error: str | None = None

    @classmethod
    def around(cls, pipeline: MasterPipeline, sender: Sender) -> MasterLoop:
        """The loop that sends ``pipeline``'s bytes through ``sender``."""
        loop = cls(pipeline.recognize, pipeline.session, sender)
        loop.pipeline = pipeline
        return loop

    @property
    def recognize(self) -> Recognize:
        """The pipeline's recogniser."""
        return self.pipeline.recognize

    @property
    def session(self) -> MasterSession:
        """The pipeline's session."""
        return self.pipeline.session

    def process(self, frame: GloveFrame) -> MasterFrame:
        """Handle one frame; a failed send is counted, not raised (UDP is best effort)."""
        return self.send(self.pipeline.process(frame))

    def hold(self, raw: Any) -> MasterFrame:
        """A frame without a gesture (the tail after the source ends)."""
        return self.send(self.pipeline.hold(raw))

    def resume(self, frame: GloveFrame) -> MasterFrame:
        """Like :meth:`process`, but any gesture other than ``standby`` counts as none:
        after a glove fault nothing moves until the operator shows standby."""
        return self.send(self.pipeline.resume(frame))

    def send(self, out: MasterFrame) -> MasterFrame:
        """Send ``out``'s byte."""
        try:
            self.sender.send(bytes((out.byte,)))
            self.sent += 1
        except LinkError as exc:
            self.send_errors += 1
            self.refused += isinstance(exc, NoListenerError)
            self.last_error = str(exc)
        return out


@dataclass(frozen=True)
class MasterSummary:
    """How a master run ended.

    Attributes:
        frames: glove frames processed (the tail not included).
        sent: datagrams sent (tail included).
        send_errors: sends the operating system refused.
        inadmissible: gestures ignored as not admissible.
        no_gesture: frames without a gesture.
        status: the final master status.
        task: the final task position as sent.
        interrupted: stopped by a signal before the source ended.
        glove_faults: glove faults (:mod:`handyman.edges.glove.health`) during the run.
        refused: of ``send_errors``, sends refused because the destination host said
            nothing listens there (ICMP port unreachable).
        glove_mismatch: no standby was recognised within the guard's ``mismatch`` time
            of the start: the glove does not match the library (``handyman calibrate``).
        stuck_timeouts: grasp or manipulation states the guard ended because nothing was
            recognised in them.
        armed: whether the master was armed when the run ended.
        deferred: recognised gestures the guard held back (dwell, entry, arming, clutch).
    """

    frames: int
    sent: int
    send_errors: int
    inadmissible: int
    no_gesture: int
    status: MasterStatus
    task: TaskPosition
    interrupted: bool
    glove_faults: int = 0
    refused: int = 0
    glove_mismatch: bool = False
    stuck_timeouts: int = 0
    armed: bool = True
    deferred: int = 0


#: What the master says when the guard reports a glove that does not match the library.
MISMATCH_HINT = (
    "no standby recognised within {seconds:g} s of the start: the glove does not seem to "
    "match the gesture library; the master stays disarmed until standby is held. Fit the "
    "library to this glove with `handyman calibrate`"
)


#: What the master says on the guard's events (None: a log line without a message).
_GUARD_MESSAGES: dict[GuardEvent, str | None] = {
    GuardEvent.ARMED: None,
    GuardEvent.GLOVE_MISMATCH: MISMATCH_HINT,
    GuardEvent.STUCK_TIMEOUT: "nothing recognised for {seconds:g} s in {previous}: back to "
    "standby, which releases the object; hold standby to re-arm",
    GuardEvent.NO_BUTTON: "--clutch button, but the glove source reports no wrist button "
    "(serial:// needs the status byte, replay:// a button column): nothing can be manipulated",
}


def guard_event(
    t: float, out: MasterFrame, event: GuardEvent, config: GuardConfig | None
) -> dict[str, Any]:
    """The log line for a guard ``event`` on frame ``out`` at time ``t``; ``message``, when
    present, is what the operator is told."""
    s, previous = out.step.status, out.step.previous
    line: dict[str, Any] = {"event": event.value, "t": _t(t), "state": s.state.value}
    seconds = 0.0
    if config is not None:
        seconds = config.mismatch if event is GuardEvent.GLOVE_MISMATCH else config.stuck_timeout
    if event is GuardEvent.STUCK_TIMEOUT:
        line["from"] = previous.state.value
        line["manipulation"] = _dof(previous.manipulation)
        line["seconds"] = seconds
    text = _GUARD_MESSAGES[event]
    if text is not None:
        line["message"] = text.format(seconds=seconds, previous=previous.state.value)
    return line


def _master_state_event(t: float, out: MasterFrame) -> dict[str, Any]:
    s = out.step.status
    return {
        "event": "state",
        "t": _t(t),
        "state": s.state.value,
        "mode": _mode(s.mode),
        "manipulation": _dof(s.manipulation),
        "task": _task(out.task),
    }


def run_master(
    frames: Iterable[GloveFrame | GloveFault | GloveRecovered],
    loop: MasterLoop,
    *,
    log: JsonLog | None = None,
    stop: threading.Event | None = None,
    clock: Clock | None = None,
    speed: float = 1.0,
    pace_frames: bool = True,
    rate: float = 90.0,
    tail: int = 0,
    stats_period: float = 1.0,
    notice: Callable[[str], None] | None = None,
    observe: Callable[[float, MasterFrame], None] | None = None,
) -> MasterSummary:
    """Run the master until the frames end (or ``stop`` is set).

    Glove faults: when ``frames`` is a :class:`~handyman.edges.glove.health.GuardedGlove`, a
    :class:`~handyman.edges.glove.health.GloveFault` makes the master fall silent (no frames
    come while the glove is faulty), so the slave's watchdog holds the robot; a
    ``glove_fault`` event and a notice give the reason. After the
    :class:`~handyman.edges.glove.health.GloveRecovered` (a ``glove_ok`` event) the master
    sends again, but applies no gesture but ``standby`` (:meth:`MasterLoop.resume`):
    the operator shows standby, which restarts the task (``glove_resumed``), before
    anything moves again. A run that ends during a fault sends no tail.

    Args:
        frames: the glove source (or a guarded one).
        loop: recognizer, session and sender.
        log: where the JSON-lines events go.
        stop: set it (e.g. from a signal handler) to stop after the current frame.
        clock: pacing clock (default: the real one).
        speed: pace frames on their ``t``: 1.0 real time, 2.0 twice as fast, 0 as fast as
            they come; the tail is paced at ``rate * speed``.
        pace_frames: False when the source paces its frames itself (a live glove, at the
            device's rate): they are passed on as they come, never slowed.
        rate: the glove's frame rate (Hz), for the tail's pace.
        tail: after the source ends, frames without a gesture to send at ``rate`` so the
            slave is in step even if the last datagrams were lost (see
            :attr:`LinkConfig.resync_frames`).
        stats_period: seconds of frame time between ``stats`` events.
        notice: called with a one-line message on each glove fault, recovery and resume,
            and the first time a send is refused because nothing listens at the slave's
            address (also a ``no_listener`` event).
        observe: called with every frame's time and output, tail included (a status
            display, :class:`~handyman.edges.loops.status.MasterWatch`).
    """
    from ..glove.source import SystemClock

    clk = clock or SystemClock()
    log = log or JsonLog(None)
    stop = stop or threading.Event()
    session = loop.session
    last_out: MasterFrame | None = None
    last_raw: Any = None
    t = 0.0
    origin: tuple[float, float] | None = None  # (frame t, clock time) of the first frame
    next_stats: float | None = None
    interrupted = False

    def stats_event(t: float) -> dict[str, Any]:
        m = session.machine
        return {
            "event": "stats",
            "t": _t(t),
            "frames": m.frames,
            "sent": loop.sent,
            "send_errors": loop.send_errors,
            "inadmissible": m.inadmissible_total,
            "no_gesture": m.no_gesture,
        }

    unanswered = False  # told that nothing listens (once per run)
    guard = session.guard
    mismatch = False

    def emit(t: float, out: MasterFrame) -> None:
        nonlocal last_out, next_stats, unanswered, mismatch
        for event in out.events:
            line = guard_event(t, out, event, guard.config if guard is not None else None)
            log.write(line)
            mismatch = mismatch or event is GuardEvent.GLOVE_MISMATCH
            if notice is not None and "message" in line:
                notice(line["message"])
        if last_out is None or out.step.changed:
            log.write(_master_state_event(t, out))
        last_out = out
        if observe is not None:
            observe(t, out)
        if loop.refused and not unanswered:
            unanswered = True
            text = f"{loop.last_error}: is the slave running? (datagrams are lost until it is)"
            log.write({"event": "no_listener", "t": _t(t), "message": text})
            if notice is not None:
                notice(f"warning: {text}")
        if next_stats is None:
            next_stats = t + stats_period
        elif t >= next_stats:
            log.write(stats_event(t))
            next_stats = t + stats_period

    faulty = awaiting_standby = False
    glove_faults = 0

    def health(item: GloveFault | GloveRecovered) -> None:
        # No frame arrives during a fault, so the recovery is stamped fault time + duration.
        nonlocal faulty, awaiting_standby, glove_faults
        if isinstance(item, GloveFault):
            faulty = awaiting_standby = True
            glove_faults += 1
            event = {"event": "glove_fault", "t": _t(t), "reason": item.reason}
            text = f"glove fault ({item.reason}): {item.detail}; sending nothing: the slave holds"
            held = last_out.task if last_out is not None else TaskPosition.ZERO
            state = session.status.state.value
            log.write({**event, "detail": item.detail, "state": state, "task": _task(held)})
        else:
            faulty = False
            event = {"event": "glove_ok", "t": _t(t + item.seconds), "reason": item.fault.reason}
            text = (
                f"glove healthy again after {item.seconds:.1f} s ({item.fault.reason}"
                + (f", reopened {item.reopens}x" if item.reopens else "")
                + "): show standby to resume"
            )
            log.write({**event, "seconds": round(item.seconds, 3), "reopens": item.reopens})
        if notice is not None:
            notice(text)

    for frame in frames:
        if stop.is_set():
            interrupted = True
            break
        if isinstance(frame, GloveFault | GloveRecovered):
            health(frame)
            continue
        if speed > 0 and pace_frames:
            if origin is None:
                origin = (frame.t, clk.now())
            clk.sleep(origin[1] + (frame.t - origin[0]) / speed - clk.now())
        t = frame.t
        last_raw = frame.values
        if awaiting_standby:
            out = loop.resume(frame)
            if out.step.gesture == "standby":
                awaiting_standby = False
                log.write({"event": "glove_resumed", "t": _t(t)})
                if notice is not None:
                    notice("standby shown: the master resumes")
            emit(t, out)
        else:
            emit(t, loop.process(frame))
    else:
        interrupted = stop.is_set()
    frames_seen = session.machine.frames
    if not interrupted and not faulty and last_raw is not None:
        for _ in range(tail):
            if stop.is_set():
                break
            if speed > 0:
                clk.sleep(1.0 / (rate * speed))
            t += 1.0 / rate
            emit(t, loop.hold(last_raw))
    m = session.machine
    status = session.status
    task = last_out.task if last_out is not None else TaskPosition.ZERO
    log.write(
        {
            "event": "final",
            "state": status.state.value,
            "mode": _mode(status.mode),
            "manipulation": _dof(status.manipulation),
            "task": _task(task),
            "stats": {
                "frames": frames_seen,
                "sent": loop.sent,
                "send_errors": loop.send_errors,
                "refused": loop.refused,
                "inadmissible": m.inadmissible_total,
                "glove_faults": glove_faults,
                "glove_mismatch": mismatch,
                "stuck_timeouts": 0 if guard is None else guard.stuck_timeouts,
                "deferred": 0 if guard is None else guard.deferred,
            },
        }
    )
    return MasterSummary(
        frames=frames_seen,
        sent=loop.sent,
        send_errors=loop.send_errors,
        inadmissible=m.inadmissible_total,
        no_gesture=m.no_gesture,
        status=status,
        task=task,
        interrupted=interrupted,
        glove_faults=glove_faults,
        refused=loop.refused,
        glove_mismatch=mismatch,
        stuck_timeouts=0 if guard is None else guard.stuck_timeouts,
        armed=session.armed,
        deferred=0 if guard is None else guard.deferred,
    )
