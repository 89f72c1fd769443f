"""Recording the slave: a receiver and a robot that hand what they see to the recorder.

The slave loop (:func:`~handyman.edges.loops.slave.run_slave`) is unchanged: it is given
a :class:`RecordingReceiver` around its receiver and a :class:`RecordingRobot` around its
robot. Every datagram is recorded with the slave's clock (``received``), and the target
the robot was given after it (``commanded``); the robot's joint targets and the object's
pose are recorded at ``observe_rate`` when the robot reports them (the MuJoCo hand does;
``--robot none`` has neither, and the file then has no such channel), and the held
object's displacement from its grasp pose at ``motion_rate`` (``/slave/motion``: the
first motion a command causes, ``session info``'s ``commanded → moved``), and the
simulated scene's pose (``/slave/scene``, MuJoCo's ``qpos``, at ``observe_rate``; the
hand is named in the slave's metadata, ``hand`` and ``hand_folder``) from which
``session export --video`` renders the hand's camera.

The hooks run on the slave loop's thread, inside the simulation's 1 kHz ticks: they only
copy values; the motion samples are sent to the recorder's process in one batch per
``observe_rate`` period, not one pipe write per sample.
"""

from __future__ import annotations

import contextlib
from operator import attrgetter
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.link.transport import Address, Receiver
from ...core.vocabulary import DOFS
from ...errors import HandymanError
from .._closing import Closing
from ..mujoco.pose_log import LATENCY_RATE
from .records import (
    TargetValues,
    link_received_record,
    slave_state_record,
    target_values,
    task_message,
)
from .writer import Record, Recorder, host_clock

if TYPE_CHECKING:
    from collections.abc import Callable

    from ...core.slave import TaskTarget
    from ..loops.slave import Robot

__all__ = ["RecordingReceiver", "RecordingRobot", "SlaveRecording", "quaternion"]

_TASK_VALUES = attrgetter(*DOFS)  # TaskPosition → (7,) in DOFS order
#: A motion sample as it crosses: (ns, sim_t, manipulation, command (7,), displacement (7,)).
MotionSample = tuple[int, float, "str | None", tuple[float, ...], tuple[float, ...]]


def quaternion(rot: Any) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a (3, 3) rotation matrix (pure)."""
    m = np.asarray(rot, dtype=np.float64)
    w = np.sqrt(max(0.0, 1.0 + m[0, 0] + m[1, 1] + m[2, 2])) / 2.0
    x = np.sqrt(max(0.0, 1.0 + m[0, 0] - m[1, 1] - m[2, 2])) / 2.0
    y = np.sqrt(max(0.0, 1.0 - m[0, 0] + m[1, 1] - m[2, 2])) / 2.0
    z = np.sqrt(max(0.0, 1.0 - m[0, 0] - m[1, 1] + m[2, 2])) / 2.0
    x = float(np.copysign(x, m[2, 1] - m[1, 2]))
    y = float(np.copysign(y, m[0, 2] - m[2, 0]))
    z = float(np.copysign(z, m[1, 0] - m[0, 1]))
    return x, y, z, float(w)


def _stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def _received(ns: int, data: bytes, source: str, raw: int) -> list[Record]:
    return [("/link/received", ns, link_received_record(data, source, raw), 0)]


def _target(ns: int, target: TargetValues, received: bool) -> list[Record]:
    state, mode, manipulation, _, holding, _, task = target
    return [
        ("/slave/state", ns, slave_state_record(target, received=received, commanded=ns), 0),
        (
            "/slave/task_target",
            ns,
            task_message(ns, state, mode, manipulation, task, holding=holding),
            0,
        ),
    ]


def _joints(ns: int, names: tuple[str, ...], q: tuple[float, ...]) -> list[Record]:
    msg = {
        "header": {"stamp": _stamp(ns), "frame_id": "hand"},
        "name": list(names),
        "position": list(q),
        "velocity": [],
        "effort": [],
    }
    return [("/slave/joint_targets", ns, msg, 0)]


def _scene(ns: int, qpos: tuple[float, ...]) -> list[Record]:
    return [("/slave/scene", ns, {"qpos": list(qpos)}, 0)]


def _pose(ns: int, name: str, pos: tuple[float, ...], rot: tuple[float, ...]) -> list[Record]:
    x, y, z, w = quaternion(np.reshape(rot, (3, 3)))
    msg = {
        "header": {"stamp": _stamp(ns), "frame_id": f"palm/{name}"},
        "pose": {
            "position": {"x": pos[0], "y": pos[1], "z": pos[2]},
            "orientation": {"x": x, "y": y, "z": z, "w": w},
        },
    }
    return [("/slave/object_pose", ns, msg, 0)]


def _motion(samples: list[MotionSample]) -> list[Record]:
    return [
        (
            "/slave/motion",
            ns,
            {
                "sim_t": sim_t,
                "manipulation": manipulation,
                "command": dict(zip(DOFS, command, strict=True)),
                "displacement": dict(zip(DOFS, moved, strict=True)),
            },
            0,
        )
        for ns, sim_t, manipulation, command, moved in samples
    ]


class RecordingReceiver:
    """The slave's receiver; every datagram is recorded as it arrives."""

    def __init__(self, receiver: Receiver, recording: SlaveRecording) -> None:
        self.receiver = receiver
        self.recording = recording
        self.fresh = False  # a datagram arrived since the robot's last update

    @property
    def address(self) -> Address:
        """The receiver's address."""
        address: Address = self.receiver.address  # type: ignore[attr-defined]
        return address

    def close(self) -> None:
        """Close the receiver."""
        self.receiver.close()

    def receive(self, timeout: float) -> tuple[bytes, Address] | None:
        """As the receiver's; the datagram is recorded."""
        got = self.receiver.receive(timeout)
        if got is not None:
            raw = self.recording.clock_raw()
            data, source = got
            self.recording.recorder.put(
                _received, raw + self.recording.clock.offset, data, f"{source[0]}:{source[1]}", raw
            )
            self.fresh = True
        return got


class RecordingRobot:
    """The slave's robot (or none); targets are recorded after every datagram and on
    every change."""

    def __init__(
        self, robot: Robot | None, recording: SlaveRecording, receiver: RecordingReceiver
    ) -> None:
        self.robot = robot
        self.recording = recording
        self.receiver = receiver
        self._last: TaskTarget | None = None

    def update(self, target: TaskTarget, t: float) -> None:
        """Record ``target`` (after a datagram, or when it changed), then pass it on."""
        fresh = self.receiver.fresh
        if fresh or target != self._last:
            now = self.recording.clock.now()
            self.recording.recorder.put(_target, now, target_values(target), fresh)
            self._last = target
            self.receiver.fresh = False
        if self.robot is not None:
            self.robot.update(target, t)


class SlaveRecording(Closing):
    """The slave's session file being recorded.

    Args:
        path: the ``.mcap`` file.
        info: what ran (listen address, robot, auth), stored as metadata.
        notice: told when the recorder falls behind and catches up.
        observe_rate: Hz of the joint-target and object-pose records (and of the
            batches of motion samples).
        motion_rate: Hz of simulated time of the motion samples.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        info: dict[str, Any],
        notice: Callable[[str], None] | None = None,
        observe_rate: float = 30.0,
        motion_rate: float = LATENCY_RATE,
    ) -> None:
        self.clock = host_clock()
        self.recorder = Recorder(
            path, side="slave", behind=1000, notice=notice, clock=self.clock.now
        )
        self.info = dict(info)
        self.observe_rate = observe_rate
        self.motion_rate = motion_rate
        self._samples: list[MotionSample] = []
        self.started = self.clock.now()

    def clock_raw(self) -> int:
        """The slave's own (monotonic) clock, ns."""
        return self.clock.now() - self.clock.offset

    def wrap(
        self, receiver: Receiver, robot: Robot | None
    ) -> tuple[RecordingReceiver, RecordingRobot]:
        """The receiver and robot to give the slave loop. A robot with ``command`` (joint
        targets, ``q``) and ``object_pose`` (the MuJoCo hand) is also observed."""
        rx = RecordingReceiver(receiver, self)
        hand = getattr(robot, "hand", None)
        if hand is not None:  # the simulated hand: its scene can be rendered again
            from ..hands import hand_folder

            self.info["hand"] = hand.name
            with contextlib.suppress(HandymanError):  # a hand not read from a file
                self.info["hand_folder"] = str(hand_folder(hand))
        if robot is not None and hasattr(robot, "add_observer"):
            robot.add_observer(self._observe, 1.0 / self.observe_rate)
            if hasattr(robot, "controller"):  # the MuJoCo hand: the object's displacement
                robot.add_observer(self._sample, 1.0 / self.motion_rate)
        return rx, RecordingRobot(robot, self, rx)

    def _sample(self, robot: Any) -> None:
        from ..mujoco.pose_log import displacement

        moved = displacement(robot)
        target = robot.target
        if moved is None or target is None:
            return
        manipulation = None if target.manipulation is None else target.manipulation.value
        self._samples.append(
            (self.clock.now(), robot.time, manipulation, _TASK_VALUES(target.task), moved)
        )

    def _flush(self) -> None:
        if self._samples:
            self.recorder.put(_motion, self._samples)
            self._samples = []

    def _observe(self, robot: Any) -> None:
        from ...core.hand.model import JOINT_NAMES

        self._flush()
        data = getattr(robot, "data", None)  # the MuJoCo hand's state
        if data is not None:
            self.recorder.put(_scene, self.clock.now(), tuple(data.qpos.tolist()))
        cmd = robot.command
        if cmd is None:
            return
        ns = self.clock.now()
        # Plain values (tuples of floats): they are pickled to the recorder's process.
        # The MuJoCo hand names its own joints (a hand other than the default one has
        # other joints); another robot's command is the default hand's.
        if hasattr(robot, "joint_names"):
            names, q = tuple(robot.joint_names), tuple(robot.joint_targets().tolist())
        else:
            names, q = JOINT_NAMES, tuple(np.asarray(cmd.q, dtype=np.float64).ravel().tolist())
        self.recorder.put(_joints, ns, names, q)
        if cmd.object is not None:
            pose = robot.object_pose(cmd.object)
            pos = tuple(np.asarray(pose.pos, dtype=np.float64).tolist())
            rot = tuple(np.asarray(pose.rot, dtype=np.float64).ravel().tolist())
            self.recorder.put(_pose, ns, cmd.object, pos, rot)

    def close(self) -> None:
        """Write what is queued, the metadata, and finish the file."""
        self._flush()
        self.recorder.finish(self.clock, self.started, self.info)
