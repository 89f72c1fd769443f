"""The session file's ROS 2 channels read by an independent reader: ``rosbags`` (pure
Python, its own CDR deserialiser and its own copies of the ROS 2 message definitions), so
what ``ros2 bag play`` would publish is checked without ROS 2 (``docs/sessions.md``)."""

from __future__ import annotations

import numpy as np
import pytest

from handyman.core.hand.model import JOINT_NAMES
from handyman.core.hand.pose import rotvec_matrix
from handyman.core.vocabulary import DOFS
from handyman.edges.session import SessionWriter
from handyman.edges.session.channels import ROS2_SCHEMAS
from handyman.edges.session.records import task_message
from handyman.edges.session.slave import _joints, _pose, quaternion

typesys = pytest.importorskip("rosbags.typesys", reason="rosbags (the oracles extra)")


def _raw(path):
    """(topic, schema name, CDR bytes) of every message, read with the mcap package's
    raw reader (no decoding)."""
    from mcap.reader import make_reader

    with path.open("rb") as f:
        return [(c.topic, s.name, m.data) for s, c, m in make_reader(f).iter_messages()]


def test_rosbags_reads_the_ros2_channels_with_its_own_definitions(tmp_path):
    q = tuple(float(v) for v in np.linspace(-0.5, 1.2, len(JOINT_NAMES)))
    rot = rotvec_matrix(np.array([0.1, -0.2, 0.3]))
    pos = (0.01, -0.02, 0.15)
    task = (1.5, -2.25, 0.0, 3.0, -4.5, 6.0, 7.75)
    ns = 12 * 1_000_000_000 + 345
    w = SessionWriter(tmp_path / "ros.mcap")
    w.write("/master/task_command", ns, task_message(ns, "manipulation3", "3", "XT", task))
    w.write("/slave/task_target", ns, task_message(ns, "hold", None, None, task, holding=True))
    for topic, t, msg, seq in _joints(ns, JOINT_NAMES, q) + _pose(
        ns, "rod", pos, tuple(rot.ravel())
    ):
        w.write(topic, t, msg, seq)
    w.close()

    # sensor_msgs and geometry_msgs from rosbags' own ROS 2 (Humble) store; only the
    # task command, which is ours, from the definition stored in the file.
    store = typesys.get_typestore(typesys.Stores.ROS2_HUMBLE)
    name = "handyman_msgs/msg/TaskCommand"
    store.register(typesys.get_types_from_msg(ROS2_SCHEMAS[name], name))
    got = {}
    for topic, schema, data in _raw(tmp_path / "ros.mcap"):
        got[topic] = (schema, store.deserialize_cdr(data, schema))

    schema, cmd = got["/master/task_command"]
    assert schema == name
    assert (cmd.header.stamp.sec, cmd.header.stamp.nanosec) == (12, 345)
    assert (cmd.state, cmd.mode, cmd.manipulation) == ("manipulation3", "3", "XT")
    assert cmd.holding is False
    assert list(cmd.dof) == list(DOFS) and cmd.value.tolist() == list(task)
    _, target = got["/slave/task_target"]
    assert (target.state, target.mode, target.manipulation) == ("hold", "", "")
    assert target.holding is True

    schema, joints = got["/slave/joint_targets"]
    assert schema == "sensor_msgs/msg/JointState"
    assert list(joints.name) == list(JOINT_NAMES) and joints.position.tolist() == list(q)
    assert joints.velocity.size == 0 and joints.effort.size == 0
    assert joints.header.frame_id == "hand"

    schema, pose = got["/slave/object_pose"]
    assert schema == "geometry_msgs/msg/PoseStamped"
    assert pose.header.frame_id == "palm/rod"
    p, o = pose.pose.position, pose.pose.orientation
    assert (p.x, p.y, p.z) == pos
    assert (o.x, o.y, o.z, o.w) == quaternion(rot)


def test_the_stored_definitions_have_the_ros2_fields():
    """The JointState and PoseStamped definitions written into the file describe the same
    fields as ROS 2's (rosbags' copy), so a ROS 2 machine decodes them alike."""
    store = typesys.get_typestore(typesys.Stores.ROS2_HUMBLE)
    for name in ("sensor_msgs/msg/JointState", "geometry_msgs/msg/PoseStamped"):
        ours = typesys.get_types_from_msg(ROS2_SCHEMAS[name], name)
        assert [f[0] for f in ours[name][1]] == [f[0] for f in store.fielddefs[name][1]]


def test_export_rosbag2_is_a_bag_that_rosbags_opens(tmp_path):
    """``session export --format rosbag2``: a bag folder (metadata.yaml + an MCAP file with
    the ros2 profile) that rosbags' own bag reader opens, with every ROS 2 message of the
    session, in time order and byte for byte; the JSON channels stay out."""
    pytest.importorskip("mujoco", reason="the sim extra")
    from rosbags.rosbag2 import Reader

    from _sessions import record_sim_slave
    from handyman.cli import main
    from handyman.edges.session import read_session

    session = read_session(record_sim_slave(tmp_path / "slave.mcap"))
    assert main(["session", "export", str(session.path), "--format", "rosbag2",
                 "--out", str(tmp_path / "bag")]) == 0  # fmt: skip
    ros = {t: raw for t, raw in session.raw.items() if session.schemas[t][2] == "cdr"}
    assert {"/slave/joint_targets", "/slave/object_pose", "/slave/task_target"} <= set(ros)
    store = typesys.get_typestore(typesys.Stores.ROS2_HUMBLE)
    name = "handyman_msgs/msg/TaskCommand"
    store.register(typesys.get_types_from_msg(ROS2_SCHEMAS[name], name))
    with Reader(tmp_path / "bag") as bag:
        assert {c.topic: c.msgtype for c in bag.connections} == {
            t: session.schemas[t][0] for t in ros
        }
        got: dict[str, list] = {t: [] for t in ros}
        times = []
        for conn, t, data in bag.messages():
            store.deserialize_cdr(data, conn.msgtype)  # decodes with ROS 2's definitions
            got[conn.topic].append((t, data))
            times.append(t)
        assert bag.message_count == sum(len(r) for r in ros.values())
    assert times == sorted(times)
    for topic, raw in ros.items():
        assert got[topic] == [(t, data) for t, _, data in raw], topic


def test_export_rosbag2_refuses_a_rate(tmp_path, capsys):
    from handyman.cli import main

    path = tmp_path / "s.mcap"
    path.write_bytes(b"")
    with pytest.raises(SystemExit) as exc:
        main(["session", "export", str(path), "--format", "rosbag2", "--out",
              str(tmp_path / "bag"), "--rate", "30"])  # fmt: skip
    assert exc.value.code == 2
    assert "--rate and --resample do not go with --format rosbag2" in capsys.readouterr().err
    assert not (tmp_path / "bag").exists()  # refused before anything was written
