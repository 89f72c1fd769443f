"""Joint targets for a real hand's driver: the record ``handyman slave --joints-out`` streams,
and its JSON text (one object per datagram or line; ``docs/joints-out.md``).

Pure: a record in, its text out, and back. The stream itself (rate limit, sockets, files)
is :mod:`handyman.edges.joints`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from enum import Enum
from typing import Any

from ..errors import CodecError
from .hand.controller import Phase
from .slave import SlaveState
from .vocabulary import Dof, Mode

__all__ = ["SCHEMA_VERSION", "JointTargets", "RecordKind", "decode_joints", "encode_joints"]

#: The schema's version, the ``v`` of every record. It changes when a field changes its
#: meaning or goes away; a field may be added without changing it (readers ignore fields
#: they do not know).
SCHEMA_VERSION = 1


class RecordKind(Enum):
    """What a record is; the value is its ``kind``."""

    TARGETS = "targets"  # the targets now, at the stream's rate
    FINAL = "final"  # the last record: the slave stopped, the targets it held


@dataclass(frozen=True)
class JointTargets:
    """One record of the joint-target stream.

    Attributes:
        kind: a periodic record or the final one.
        seq: the record's number, from 0, one more per record sent (a gap: records lost
            on the way).
        t: the slave's time of the targets (s since the slave started), increasing.
        state, mode, manipulation: the slave's task state (as in
            :class:`~handyman.core.slave.SlaveStatus`).
        phase: the controller's phase; None before its first tick.
        holding: the slave holds still: the targets are the previous record's, unchanged
            (link lost, not yet in step with the master, or stopped).
        link_lost: the slave's watchdog expired (no valid byte from the master).
        names: the joints' MJCF names.
        q: the joint targets (rad), one per name.
    """

    kind: RecordKind
    seq: int
    t: float
    state: SlaveState
    mode: Mode | None
    manipulation: Dof | None
    phase: Phase | None
    holding: bool
    link_lost: bool
    names: tuple[str, ...]
    q: tuple[float, ...]


def encode_joints(record: JointTargets) -> str:
    """The record as one line of JSON (no newline).

    Raises:
        CodecError: a joint target or the time is not finite, a name repeats, or names and
            targets differ in number.
    """
    if len(record.names) != len(record.q):
        raise CodecError(f"joint targets: {len(record.names)} names for {len(record.q)} targets")
    if len(set(record.names)) != len(record.names):
        raise CodecError(f"joint targets: a joint name repeats in {record.names}")
    obj = {
        "v": SCHEMA_VERSION,
        "kind": record.kind.value,
        "seq": record.seq,
        "t": record.t,
        "state": record.state.value,
        "mode": None if record.mode is None else record.mode.value,
        "manipulation": None if record.manipulation is None else record.manipulation.value,
        "phase": None if record.phase is None else record.phase.value,
        "holding": record.holding,
        "link_lost": record.link_lost,
        "joints": dict(zip(record.names, record.q, strict=True)),
    }
    try:
        return json.dumps(obj, allow_nan=False, separators=(",", ":"))
    except ValueError:
        raise CodecError(
            f"joint targets: record {record.seq} holds a value that is not finite"
        ) from None


def _field(obj: dict[str, Any], name: str, kind: tuple[type, ...], what: str) -> Any:
    if name not in obj:
        raise CodecError(f"joint targets: no field {name!r}")
    value = obj[name]
    # bool is an int in Python; JSON keeps them apart, and so does the schema.
    if not isinstance(value, kind) or (isinstance(value, bool) and bool not in kind):
        raise CodecError(f"joint targets: field {name!r}: expected {what}, got {value!r}")
    return value


def _enum(obj: dict[str, Any], name: str, enum: type[Enum], optional: bool) -> Any:
    value = obj.get(name, ...)
    if value is None and optional:
        return None
    try:
        return enum(value)
    except ValueError:
        names = ", ".join(repr(e.value) for e in enum)
        extra = " or null" if optional else ""
        raise CodecError(
            f"joint targets: field {name!r}: expected one of {names}{extra}, got "
            f"{'nothing' if value is ... else repr(value)}"
        ) from None


def decode_joints(text: str | bytes) -> JointTargets:
    """The record of one JSON text (a datagram or a line).

    Raises:
        CodecError: not JSON, not an object, another schema version, or a field missing
            or of the wrong type (the message names the field).
    """
    try:
        obj = json.loads(text)
    except (ValueError, UnicodeDecodeError) as exc:
        raise CodecError(f"joint targets: not JSON ({exc})") from None
    if not isinstance(obj, dict):
        raise CodecError(f"joint targets: expected a JSON object, got {type(obj).__name__}")
    version = _field(obj, "v", (int,), "an integer")
    if version != SCHEMA_VERSION:
        raise CodecError(
            f"joint targets: schema version {version}; this reader knows {SCHEMA_VERSION}"
        )
    seq = _field(obj, "seq", (int,), "an integer >= 0")
    if seq < 0:
        raise CodecError(f"joint targets: field 'seq': expected an integer >= 0, got {seq}")
    t = float(_field(obj, "t", (int, float), "a number of seconds"))
    joints = _field(obj, "joints", (dict,), "an object of joint name: radians")
    for name, value in joints.items():
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not math.isfinite(value)
        ):
            raise CodecError(
                f"joint targets: joint {name!r}: expected a finite number of radians, got {value!r}"
            )
    if not math.isfinite(t):
        raise CodecError(f"joint targets: field 't': expected a finite number, got {t}")
    return JointTargets(
        kind=_enum(obj, "kind", RecordKind, optional=False),
        seq=seq,
        t=t,
        state=_enum(obj, "state", SlaveState, optional=False),
        mode=_enum(obj, "mode", Mode, optional=True),
        manipulation=_enum(obj, "manipulation", Dof, optional=True),
        phase=_enum(obj, "phase", Phase, optional=True),
        holding=_field(obj, "holding", (bool,), "true or false"),
        link_lost=_field(obj, "link_lost", (bool,), "true or false"),
        names=tuple(joints),
        q=tuple(float(v) for v in joints.values()),
    )
