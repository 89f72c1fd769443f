"""Reading a session file: messages per channel, metadata and attachments.

:func:`read_session` loads the whole file (a session is minutes, a few MB); JSON channels
decode to ``dict``, ROS 2 channels to ``dict`` too (via ``mcap-ros2-support``'s decoder,
then flattened), so the apps see one kind of value.
"""

from __future__ import annotations

import json
import os
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ...errors import HandymanError

__all__ = ["Message", "Session", "read_session"]

_MAGIC = b"\x89MCAP0\r\n"


@dataclass(frozen=True)
class Message:
    """One message: log time (ns, session base), sequence, decoded value."""

    log_time: int
    sequence: int
    data: dict[str, Any]


@dataclass
class Session:
    """A session file's contents.

    Attributes:
        path: the file.
        channels: topic → its messages in file order.
        schemas: topic → (schema name, schema encoding, message encoding).
        metadata: record name → its values (parsed from JSON).
        attachments: name → bytes.
        raw: topic → (log time, sequence, bytes) as stored (merging copies them).
        schema_data: topic → the schema's bytes.
    """

    path: Path
    channels: dict[str, list[Message]] = field(default_factory=dict)
    schemas: dict[str, tuple[str, str, str]] = field(default_factory=dict)
    metadata: dict[str, dict[str, Any]] = field(default_factory=dict)
    attachments: dict[str, bytes] = field(default_factory=dict)
    raw: dict[str, list[tuple[int, int, bytes]]] = field(default_factory=dict)
    schema_data: dict[str, bytes] = field(default_factory=dict)

    def messages(self, topic: str) -> list[Message]:
        """The messages on ``topic`` (empty when the channel is absent)."""
        return self.channels.get(topic, [])

    @property
    def info(self) -> dict[str, Any]:
        """The ``handyman.session`` metadata.

        Raises:
            HandymanError: the file has none (not a handyman session file).
        """
        meta = self.metadata.get("handyman.session")
        if meta is None:
            raise HandymanError(f"{self.path}: no handyman.session metadata: not a session file")
        return meta


def _ros(msg: Any) -> Any:
    """A decoded ROS 2 message as plain values."""
    if isinstance(msg, list | tuple):
        return [_ros(v) for v in msg]
    slots = getattr(msg, "__slots__", None)
    if slots:
        return {k: _ros(getattr(msg, k)) for k in slots}
    return msg


def read_session(path: str | os.PathLike[str]) -> Session:
    """Read a session file.

    Raises:
        HandymanError: the file is missing, not MCAP, or a message does not decode (one
            line naming the file and channel).
    """
    from mcap.exceptions import McapError
    from mcap.reader import make_reader
    from mcap_ros2._dynamic import generate_dynamic

    p = Path(path)
    session = Session(p)
    decoders: dict[int, Any] = {}
    try:
        with p.open("rb") as f:
            if f.read(len(_MAGIC)) != _MAGIC:
                raise HandymanError(f"{p}: not an MCAP file (no MCAP magic at the start)")
            f.seek(0)
            reader = make_reader(f)
            for schema, ch, msg in reader.iter_messages(log_time_order=False):
                topic = ch.topic
                if topic not in session.schemas:
                    name = schema.name if schema is not None else ""
                    enc = schema.encoding if schema is not None else ""
                    session.schemas[topic] = (name, enc, ch.message_encoding)
                    session.schema_data[topic] = schema.data if schema is not None else b""
                    session.channels[topic] = []
                    session.raw[topic] = []
                session.raw[topic].append((msg.log_time, msg.sequence, msg.data))
                try:
                    if ch.message_encoding == "json":
                        value = json.loads(msg.data)
                    elif ch.message_encoding == "cdr" and schema is not None:
                        dec = decoders.get(schema.id)
                        if dec is None:
                            dec = generate_dynamic(schema.name, schema.data.decode())[schema.name]
                            decoders[schema.id] = dec
                        value = _ros(dec(msg.data))
                    else:
                        value = {}
                except Exception as exc:
                    raise HandymanError(
                        f"{p}: channel {topic}: message at {msg.log_time} ns does not decode "
                        f"({type(exc).__name__}: {exc})"
                    ) from None
                session.channels[topic].append(Message(msg.log_time, msg.sequence, value))
            for meta in reader.iter_metadata():
                try:
                    session.metadata[meta.name] = {
                        k: json.loads(v) for k, v in meta.metadata.items()
                    }
                except json.JSONDecodeError:
                    raise HandymanError(f"{p}: metadata {meta.name}: not JSON values") from None
            for att in reader.iter_attachments():
                session.attachments[att.name] = bytes(att.data)
    except FileNotFoundError:
        raise HandymanError(f"{p}: no such session file") from None
    except IsADirectoryError:
        raise HandymanError(f"{p}: a folder, not a session file") from None
    except (McapError, ValueError, EOFError, struct.error) as exc:
        raise HandymanError(f"{p}: not a readable MCAP session file ({exc})") from None
    return session
