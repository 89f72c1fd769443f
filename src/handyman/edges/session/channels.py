"""The session file's channels and their schemas (``docs/sessions.md``).

Our own messages are JSON with a JSON schema (``jsonschema`` encoding, as Foxglove reads
them); the three channels a robot's driver may want (task commands, joint targets, object
pose) are ROS 2 messages in CDR, so ``ros2 bag play`` can publish them. Writing them needs
``mcap-ros2-support`` only, not ROS 2.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = [
    "CHANNELS",
    "FORMAT",
    "FORMAT_VERSION",
    "ROS2_SCHEMAS",
    "Channel",
    "channel",
]

#: The ``handyman.session`` metadata record's ``format`` value and version.
FORMAT = "handyman.session"
FORMAT_VERSION = "1"

_NUM = {"type": "number"}
_INT = {"type": "integer"}
_STR = {"type": "string"}
_NSTR = {"type": ["string", "null"]}
_BOOL = {"type": "boolean"}
_TASK = {
    "type": "object",
    "description": "task position in deg (XR, YR, ZR) and mm (XT, YT, ZT, PG)",
    "additionalProperties": _NUM,
}


def _object(description: str, **props: Any) -> dict[str, Any]:
    return {
        "type": "object",
        "description": description,
        "properties": props,
        "required": sorted(props),
    }


@dataclass(frozen=True)
class Channel:
    """One channel: its topic, who writes it, its schema name and encoding.

    Attributes:
        topic: the MCAP topic.
        side: ``"master"`` or ``"slave"``.
        schema: the schema name (a ROS 2 type for ``cdr`` channels).
        encoding: ``"json"`` or ``"cdr"``.
        json_schema: the JSON schema (JSON channels only).
        description: what one message holds.
    """

    topic: str
    side: str
    schema: str
    encoding: str
    description: str
    json_schema: dict[str, Any] | None = None


CHANNELS: tuple[Channel, ...] = (
    Channel(
        "/glove/raw",
        "master",
        "handyman/GloveFrame",
        "json",
        "one glove frame as received: raw counts in wire order and the device's status",
        _object(
            "raw glove frame",
            frame=_INT,
            t=_NUM,
            values={"type": "array", "items": _INT},
            status={"type": ["integer", "null"]},
            button={"type": ["boolean", "null"]},
        ),
    ),
    Channel(
        "/master/features",
        "master",
        "handyman/Features",
        "json",
        "the recogniser's feature vector of the frame (22 values)",
        _object("features", frame=_INT, values={"type": "array", "items": _NUM}),
    ),
    Channel(
        "/master/recognition",
        "master",
        "handyman/Recognition",
        "json",
        "the engine's crisp output, candidates and the recognised gesture",
        _object(
            "recognition",
            frame=_INT,
            state=_NSTR,
            gesture=_NSTR,
            candidate=_NSTR,
            output=_NUM,
            ambiguous=_BOOL,
            strengths={"type": "object", "additionalProperties": _NUM},
        ),
    ),
    Channel(
        "/master/state",
        "master",
        "handyman/MasterState",
        "json",
        "the master after the frame: state, manipulation, the guard's decision, task position",
        _object(
            "master state",
            frame=_INT,
            t=_NUM,
            state=_STR,
            manipulation=_NSTR,
            gesture=_NSTR,
            applied=_NSTR,
            admissible=_BOOL,
            deferred=_BOOL,
            armed=_BOOL,
            engaged=_NSTR,
            events={"type": "array", "items": _STR},
            task=_TASK,
            tail=_BOOL,
        ),
    ),
    Channel(
        "/link/sent",
        "master",
        "handyman/LinkSent",
        "json",
        "the datagram the master sent (hex), its command byte and sequence number (sealed)",
        _object(
            "sent datagram",
            frame=_INT,
            byte=_INT,
            data=_STR,
            sequence={"type": ["integer", "null"]},
            ok=_BOOL,
        ),
    ),
    Channel(
        "/master/timing",
        "master",
        "handyman/MasterTiming",
        "json",
        "per-stage times of the frame on the session time base (ns) and the recorder's backlog",
        _object(
            "stage times",
            frame=_INT,
            glove_read=_INT,
            recognised=_INT,
            sent=_INT,
            backlog=_INT,
        ),
    ),
    Channel(
        "/master/task_command",
        "master",
        "handyman_msgs/msg/TaskCommand",
        "cdr",
        "the task command sent (ROS 2 message, see ROS2_SCHEMAS)",
    ),
    Channel(
        "/recorder/status",
        "master",
        "handyman/RecorderStatus",
        "json",
        "the recorder falling behind its source (backlog in frames) or catching up again",
        _object(
            "recorder status",
            side=_STR,
            event=_STR,
            backlog=_INT,
            message=_STR,
        ),
    ),
    Channel(
        "/link/received",
        "slave",
        "handyman/LinkReceived",
        "json",
        "a datagram as received by the slave, on the slave's clock (log time: session base)",
        _object(
            "received datagram",
            data=_STR,
            source=_STR,
            sequence={"type": ["integer", "null"]},
            slave_clock=_INT,
        ),
    ),
    Channel(
        "/slave/state",
        "slave",
        "handyman/SlaveState",
        "json",
        "the slave's target after a datagram or a change: state, hold, link, task target",
        _object(
            "slave target",
            state=_STR,
            mode=_NSTR,
            manipulation=_NSTR,
            grasped=_BOOL,
            holding=_BOOL,
            link_lost=_BOOL,
            task=_TASK,
            received=_BOOL,
            commanded=_INT,
        ),
    ),
    Channel(
        "/slave/task_target",
        "slave",
        "handyman_msgs/msg/TaskCommand",
        "cdr",
        "the controller's task target (ROS 2 message, see ROS2_SCHEMAS)",
    ),
    Channel(
        "/slave/joint_targets",
        "slave",
        "sensor_msgs/msg/JointState",
        "cdr",
        "the controller's joint targets (rad); absent until the robot reports them",
    ),
    Channel(
        "/slave/motion",
        "slave",
        "handyman/ObjectMotion",
        "json",
        "the held object's displacement from its grasp pose and the command, at 250 Hz of "
        "simulated time while an object is held (the first motion a command causes)",
        _object(
            "held object's motion",
            sim_t=_NUM,
            manipulation=_NSTR,
            command=_TASK,
            displacement=_TASK,
        ),
    ),
    Channel(
        "/slave/scene",
        "slave",
        "handyman/ScenePose",
        "json",
        "the simulated scene's generalised positions (MuJoCo qpos of the hand's scene, "
        "named in the slave's metadata) at 30 Hz: the hand camera's video is rendered "
        "from them",
        _object("scene pose", qpos={"type": "array", "items": _NUM}),
    ),
    Channel(
        "/slave/object_pose",
        "slave",
        "geometry_msgs/msg/PoseStamped",
        "cdr",
        "the object's measured pose (m, quaternion); absent until the robot reports it",
    ),
)

_BY_TOPIC = {c.topic: c for c in CHANNELS}


def channel(topic: str) -> Channel:
    """The channel of ``topic``.

    Raises:
        KeyError: not a session channel.
    """
    return _BY_TOPIC[topic]


_TIME = "int32 sec\nuint32 nanosec\n"
_HEADER = "builtin_interfaces/Time stamp\nstring frame_id\n"
_SEP = "=" * 80

#: The documented task command (``handyman_msgs/msg/TaskCommand``): the master's state
#: and the task position, DoF names and values in deg (rotations) or mm (translations).
TASK_COMMAND = (
    "# A handyman task command: the task state and the task position.\n"
    "std_msgs/Header header\n"
    "string state          # master or slave state name (docs/state-machines.md)\n"
    "string mode           # finger mode: 2, 3, 5, pistol, or empty\n"
    "string manipulation   # active DoF (XR..PG) or empty\n"
    "bool holding          # slave only: hold the current pose, ignore the rest\n"
    "string[] dof          # XR, XT, YR, YT, ZR, ZT, PG\n"
    "float64[] value       # deg for XR, YR, ZR; mm for XT, YT, ZT, PG\n"
    f"{_SEP}\nMSG: std_msgs/Header\n{_HEADER}{_SEP}\nMSG: builtin_interfaces/Time\n{_TIME}"
)

JOINT_STATE = (
    "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\n"
    f"float64[] effort\n{_SEP}\nMSG: std_msgs/Header\n{_HEADER}"
    f"{_SEP}\nMSG: builtin_interfaces/Time\n{_TIME}"
)

POSE_STAMPED = (
    "std_msgs/Header header\ngeometry_msgs/Pose pose\n"
    f"{_SEP}\nMSG: std_msgs/Header\n{_HEADER}{_SEP}\nMSG: builtin_interfaces/Time\n{_TIME}"
    f"{_SEP}\nMSG: geometry_msgs/Pose\ngeometry_msgs/Point position\n"
    "geometry_msgs/Quaternion orientation\n"
    f"{_SEP}\nMSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n"
    f"{_SEP}\nMSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n"
)

#: ROS 2 message definitions by type name (the ``ros2msg`` schema encoding).
ROS2_SCHEMAS: dict[str, str] = {
    "handyman_msgs/msg/TaskCommand": TASK_COMMAND,
    "sensor_msgs/msg/JointState": JOINT_STATE,
    "geometry_msgs/msg/PoseStamped": POSE_STAMPED,
}
