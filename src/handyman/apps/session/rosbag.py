"""``handyman session export --format rosbag2``: a session's ROS 2 channels as a ROS 2 bag.

A session file mixes JSON channels with the ROS 2 ones (``docs/sessions.md``), so its MCAP
profile is empty and ROS 2's bag tools do not take it as a bag. The export copies the
ROS 2 channels (task command, task target, joint targets, object pose; CDR bytes and
``ros2msg`` schemas exactly as recorded) into a rosbag2 folder: ``metadata.yaml`` and one
MCAP file with the ``ros2`` profile, the layout ``ros2 bag record -s mcap`` writes, so
``ros2 bag play DIR`` publishes them on a machine with ROS 2 (and
``rosbag2_storage_mcap``). Writing it needs neither ROS 2 nor a YAML library.

One session makes one bag; several sessions make one bag folder each, named after the
session file.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

from ...errors import HandymanError

if TYPE_CHECKING:
    from ...edges.session import Session

__all__ = ["BAG_VERSION", "write_rosbag2"]

#: The rosbag2 metadata version written (ROS 2 Humble's; later releases read it).
BAG_VERSION = 5


def _ros_topics(session: Session) -> list[str]:
    return [t for t, (_, _, enc) in session.schemas.items() if enc == "cdr" and session.raw[t]]


def _yaml_metadata(name: str, counts: dict[str, tuple[str, int]], start: int, end: int) -> str:
    """rosbag2's ``metadata.yaml`` (strings JSON-quoted: a JSON string is a YAML string)."""
    total = sum(n for _, n in counts.values())
    q = json.dumps
    lines = [
        "rosbag2_bagfile_information:",
        f"  version: {BAG_VERSION}",
        "  storage_identifier: mcap",
        "  duration:",
        f"    nanoseconds: {end - start}",
        "  starting_time:",
        f"    nanoseconds_since_epoch: {start}",
        f"  message_count: {total}",
        "  topics_with_message_count:",
    ]
    for topic, (kind, n) in counts.items():
        lines += [
            "    - topic_metadata:",
            f"        name: {q(topic)}",
            f"        type: {q(kind)}",
            "        serialization_format: cdr",
            '        offered_qos_profiles: ""',
            f"      message_count: {n}",
        ]
    lines += [
        '  compression_format: ""',
        '  compression_mode: ""',
        "  relative_file_paths:",
        f"    - {q(name)}",
        "  files:",
        f"    - path: {q(name)}",
        "      starting_time:",
        f"        nanoseconds_since_epoch: {start}",
        "      duration:",
        f"        nanoseconds: {end - start}",
        f"      message_count: {total}",
    ]
    return "\n".join(lines) + "\n"


def write_rosbag2(session: Session, out: Path) -> Path:
    """Write ``session``'s ROS 2 channels as a rosbag2 folder ``out``; returns it.

    Raises:
        HandymanError: the session has no ROS 2 channel with messages.
    """
    from mcap.writer import CompressionType
    from mcap.writer import Writer as McapWriter

    topics = _ros_topics(session)
    if not topics:
        raise HandymanError(f"{session.path}: no ROS 2 channel with messages to put in a bag")
    out.mkdir(parents=True, exist_ok=True)
    name = f"{out.name}_0.mcap"
    messages = sorted(
        (t, seq, topic, data) for topic in topics for t, seq, data in session.raw[topic]
    )  # rosbag2 plays in log-time order
    counts: dict[str, tuple[str, int]] = {}
    with (out / name).open("wb") as f:
        mcap = McapWriter(f, compression=CompressionType.ZSTD)
        mcap.start(profile="ros2", library="handyman session export")
        channels: dict[str, int] = {}
        for topic in topics:
            kind, schema_encoding, _ = session.schemas[topic]
            sid = mcap.register_schema(kind, schema_encoding, session.schema_data[topic])
            channels[topic] = mcap.register_channel(topic, "cdr", sid, {"offered_qos_profiles": ""})
            counts[topic] = (kind, len(session.raw[topic]))
        for t, seq, topic, data in messages:
            mcap.add_message(channels[topic], log_time=t, data=data, publish_time=t, sequence=seq)
        mcap.finish()
    start, end = messages[0][0], messages[-1][0]
    (out / "metadata.yaml").write_text(_yaml_metadata(name, counts, start, end), encoding="utf-8")
    return out
