"""The object-pose log: what the simulated hand did to the object, as JSON lines.

A :class:`PoseLog` is an observer of a :class:`~handyman.edges.mujoco.sim.SimRobot`
(:meth:`~handyman.edges.mujoco.sim.SimRobot.add_observer`): every ``1 / rate`` seconds of
simulated time (or every tick) it writes one ``pose`` record with the slave's commanded
task position, the controller's target, the held object's measured displacement from its
grasp pose and the fingertip positions. ``handyman slave --pose-log FILE.jsonl`` writes it
next to the event log; ``docs/protocol.md`` ("Logs", "The object-pose log") has the
schema.

It is a file of its own rather than records in the event log because of its rate: up to
1000 lines a second would bury the event log's few dozen lines, and readers that follow
the event log while the slave runs (the demo waits on its ``state`` lines) would re-read
them all; it is also written through a buffer, flushed once a second, where the event log
is flushed per line.
"""

from __future__ import annotations

import functools
import json
import math
import time
from collections.abc import Sequence
from operator import attrgetter
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ...core.hand.pose import DOFS
from ...core.vocabulary import Mode, TaskPosition
from ...errors import HandymanError

if TYPE_CHECKING:
    from ...core.hand.pose import Pose
    from .sim import SimRobot

__all__ = ["DEFAULT_RATE", "LATENCY_RATE", "SCHEMA", "PoseLog", "displacement", "pose_line"]

#: Records per second of simulated time unless asked otherwise.
DEFAULT_RATE = 30.0
#: Records per second where the stroke-to-object latency is measured from them (the
#: demo's pose log, the in-process replay, a session's ``/slave/motion``): a 4 ms grid.
LATENCY_RATE = 250.0
#: The schema version in the header line.
SCHEMA = 1
_FLUSH_S = 1.0  # seconds of simulated time between flushes
_VALUES = attrgetter(*(d.value for d in DOFS))  # TaskPosition → (7,) tuple in DOFS order


def _task_template() -> str:
    return "{" + ",".join(f'"{d.value}":%.4f' for d in DOFS) + "}"


# One record, formatted with % on the 1 kHz stepping thread (no dict is built, no encoder
# walks it); one template per number of fingertips, as hands differ.
@functools.cache
def _record(tips: int) -> str:
    return (
        '{"event":"pose","t":%.6f,"wall":%.6f,"sim_t":%.6f,"state":%s,"mode":%s,'
        '"manipulation":%s,"phase":%s,"object":%s,"held":%s,"command":'
        + _task_template()
        + ',"target":'
        + _task_template()
        + ',"pose":%s,"tips":['
        + ",".join(["[%.3f,%.3f,%.3f]"] * tips)
        + "]}\n"
    )


_POSE = _task_template()


@functools.cache
def _name(value: Any) -> str:
    """A JSON string or null of an enum (its value), a string or None."""
    if value is None:
        return "null"
    return json.dumps(getattr(value, "value", value))


def displacement(robot: SimRobot) -> tuple[float, ...] | None:
    """The held object's displacement from its grasp pose now, ``(7,)`` in
    :data:`~handyman.core.hand.pose.DOFS` order (deg, mm), or None when nothing is held.

    It is the displacement the controller composes its target from (about the grasp
    centre, in the grasp-time object axes: ``F⁻¹ G⁻¹ P F`` for the grasp frame F, the
    pose at grasp G and the pose now P), so a rotation is the rotation vector
    (XR, YR, ZR): about one task axis it is the plain roll, pitch or yaw about that axis.
    PG is the trigger's travel while the pistol-grip tool is held, else 0.
    """
    cmd = robot.command
    grasp, frame = robot.controller.grasp_pose, robot.controller.grasp_frame
    if cmd is None or not cmd.attached or cmd.object is None or grasp is None or frame is None:
        return None
    trigger = robot.trigger() * 1e3 if cmd.mode is Mode.PISTOL else 0.0
    return (*_relative(robot.object_pose(cmd.object), grasp, frame), trigger)


def _relative(pose: Pose, grasp: Pose, frame: Pose) -> tuple[float, ...]:
    """(XR, XT, YR, YT, ZR, ZT) of ``F⁻¹ G⁻¹ P F``: rotation ``A P_r F_r`` and translation
    ``A (P_r f + p − g) − F_rᵀ f`` with ``A = F_rᵀ G_rᵀ``."""
    a = frame.rot.T @ grasp.rot.T
    rot = a @ pose.rot @ frame.rot
    pos = a @ (pose.rot @ frame.pos + pose.pos - grasp.pos) - frame.rot.T @ frame.pos
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rot.tolist()
    cos = min(1.0, max(-1.0, (r00 + r11 + r22 - 1.0) / 2.0))
    angle = math.acos(cos)
    scale = 0.5 if angle < 1e-9 else angle / (2.0 * math.sin(angle))
    scale = math.degrees(scale)
    x, y, z = (pos * 1e3).tolist()
    return ((r21 - r12) * scale, x, (r02 - r20) * scale, y, (r10 - r01) * scale, z)


def pose_line(robot: SimRobot, wall: float) -> str:
    """One ``pose`` record of ``robot`` now, a JSON line (the schema of
    ``docs/protocol.md``, "The object-pose log"); ``wall`` is the time of writing on the
    clock of the robot's :attr:`~handyman.edges.mujoco.sim.SimRobot.caller_time`."""
    target, cmd = robot.target, robot.command
    measured = displacement(robot)
    points = robot.fingertips()  # (fingers, 3) m
    tips = (points * 1e3).ravel().tolist()  # (fingers * 3,) mm
    command = _VALUES(TaskPosition.ZERO if target is None else target.task)
    given = _VALUES(TaskPosition.ZERO if cmd is None else cmd.task)
    return _record(len(points)) % (
        robot.caller_time,
        wall,
        robot.time,
        _name(None if target is None else target.state),
        _name(None if target is None else target.mode),
        _name(None if target is None else target.manipulation),
        _name(None if cmd is None else cmd.phase),
        _name(None if cmd is None else cmd.object),
        "true" if cmd is not None and cmd.attached else "false",
        *command,
        *given,
        "null" if measured is None else _POSE % measured,
        *tips,
    )


class PoseLog:
    """Writes ``pose`` records of a robot to a JSON-lines file.

    Args:
        path: the file (replaced).
        rate: records per second of simulated time; None: every tick.
        start: the monotonic time (s) of the slave's ``t = 0`` (default: now), written in
            the header so that another process on the same machine can put the records
            on its clock; each record's ``wall`` is the monotonic time of writing minus
            it.
        fingers: the hand's finger names in fingertip order, written in the header (the
            records' ``tips`` follow it; hands differ in their fingers).

    Raises:
        HandymanError: the file cannot be written, or ``rate`` is not positive.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        rate: float | None = DEFAULT_RATE,
        start: float | None = None,
        fingers: Sequence[str] = (),
    ) -> None:
        if rate is not None and not rate > 0:
            raise HandymanError(f"pose log rate must be positive, got {rate}")
        self.rate = rate
        self.start = time.monotonic() if start is None else start
        self.path = Path(path)
        try:
            self._file = self.path.open("w", encoding="utf-8")
        except OSError as exc:
            raise HandymanError(f"{path}: cannot write the pose log: {exc.strerror}") from None
        self.records = 0
        self._flushed = 0.0
        header = {
            "event": "pose_log",
            "schema": SCHEMA,
            "rate": rate,
            "start": self.start,
            "dofs": [d.value for d in DOFS],
            "fingers": list(fingers),
        }
        self._file.write(json.dumps(header, separators=(",", ":")) + "\n")

    def attach(self, robot: SimRobot) -> None:
        """Start logging ``robot`` (from its stepping thread)."""
        period = 0.0 if self.rate is None else 1.0 / self.rate
        robot.add_observer(self, period)

    def __call__(self, robot: SimRobot) -> None:
        """Write one record of ``robot`` now (the observer's hook)."""
        if self._file.closed:
            return
        self._file.write(pose_line(robot, time.monotonic() - self.start))
        self.records += 1
        if robot.time - self._flushed >= _FLUSH_S:
            self._file.flush()
            self._flushed = robot.time

    def close(self) -> None:
        """Flush and close the file."""
        self._file.close()
