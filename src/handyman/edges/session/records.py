"""Per-record conversion: the loops' values → the session file's messages (pure).

Every function takes values and returns a JSON-ready ``dict`` (or a ROS 2 message as a
``dict``); the writer (:mod:`.writer`) serialises and writes them. Times are integers in
nanoseconds on the session time base (``docs/sessions.md``, "Clocks").
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.vocabulary import Dof, TaskPosition

if TYPE_CHECKING:
    from ...core.frame import GloveFrame
    from ...core.master.session import MasterFrame
    from ...core.slave import TaskTarget

__all__ = [
    "SEALED_SIZE",
    "GloveValues",
    "MasterValues",
    "RecognitionValues",
    "TargetValues",
    "datagram_sequence",
    "features_record",
    "glove_record",
    "glove_values",
    "link_received_record",
    "link_sent_record",
    "master_state_record",
    "master_values",
    "recognition_record",
    "recognition_values",
    "slave_state_record",
    "target_values",
    "task_message",
    "timing_record",
]

#: A sealed datagram: 8-byte sequence, command byte, 8-byte tag (``docs/protocol.md``).
SEALED_SIZE = 17
_DOFS = tuple(d.value for d in Dof)


def datagram_sequence(data: bytes) -> int | None:
    """The sequence number of a sealed datagram, None for a plain (1-byte) one."""
    return int.from_bytes(data[:8], "big") if len(data) == SEALED_SIZE else None


#: A frame's glove values as they cross to the recorder: (raw counts as bytes, status,
#: button).
GloveValues = tuple[bytes, "int | None", "bool | None"]
#: A recognition as it crosses: (gesture, candidate, output, ambiguous, strengths).
RecognitionValues = tuple["str | None", "str | None", float, bool, dict[str, float]]
#: The master after a frame as it crosses (:func:`master_values`).
MasterValues = tuple[Any, ...]


def glove_values(frame: GloveFrame) -> GloveValues:
    """``frame`` as plain values (cheap to pickle: the recorder runs in another process)."""
    return frame.values.tobytes(), frame.status, frame.button


def glove_record(n: int, t: float, glove: GloveValues) -> dict[str, Any]:
    """Frame ``n`` (glove time ``t``) as received."""
    raw, status, button = glove
    return {"frame": n, "t": t, "values": list(raw), "status": status, "button": button}


def features_record(n: int, features: bytes) -> dict[str, Any]:
    """The features (22 float64, as bytes) of frame ``n``."""
    return {"frame": n, "values": np.frombuffer(features, dtype=np.float64).tolist()}


def recognition_values(result: Any) -> RecognitionValues:
    """A recogniser's :class:`~handyman.core.recognizers.fuzzy.Recognition` as plain values."""
    return (
        result.gesture,
        result.candidate,
        float(result.output),
        bool(result.ambiguous),
        dict(result.strengths),
    )


def recognition_record(n: int, state: str | None, result: RecognitionValues) -> dict[str, Any]:
    """Frame ``n``'s recognition in master state ``state``."""
    gesture, candidate, output, ambiguous, strengths = result
    return {
        "frame": n,
        "state": state,
        "gesture": gesture,
        "candidate": candidate,
        "output": output,
        "ambiguous": ambiguous,
        "strengths": {k: float(v) for k, v in strengths.items()},
    }


def _value(x: Any) -> str | None:
    return None if x is None else str(x.value)


def master_values(out: MasterFrame) -> MasterValues:
    """The master after a frame as plain values: (state, mode, manipulation, gesture,
    applied, admissible, deferred, armed, engaged, events, task as a tuple XR..PG)."""
    s = out.step.status
    task = out.task
    return (
        s.state.value,
        _value(s.state.mode),
        _value(s.manipulation),
        out.gesture,
        out.step.gesture,
        out.step.admissible,
        out.deferred,
        out.armed,
        _value(out.engaged),
        tuple(e.value for e in out.events),
        tuple(getattr(task, d) for d in _DOFS),
    )


def master_state_record(n: int, t: float, values: MasterValues, *, tail: bool) -> dict[str, Any]:
    """The master after frame ``n`` (glove time ``t``); ``tail``: a frame of the tail sent
    after the source ended."""
    state, _, manipulation, gesture, applied, admissible, deferred, armed, engaged = values[:9]
    return {
        "frame": n,
        "t": t,
        "state": state,
        "manipulation": manipulation,
        "gesture": gesture,
        "applied": applied,
        "admissible": admissible,
        "deferred": deferred,
        "armed": armed,
        "engaged": engaged,
        "events": list(values[9]),
        "task": dict(zip(_DOFS, values[10], strict=True)),
        "tail": tail,
    }


def link_sent_record(n: int, byte: int, data: bytes | None) -> dict[str, Any]:
    """The datagram frame ``n``'s ``byte`` went out in (None: the send failed)."""
    return {
        "frame": n,
        "byte": byte,
        "data": "" if data is None else data.hex(),
        "sequence": None if data is None else datagram_sequence(data),
        "ok": data is not None,
    }


def timing_record(n: int, read: int, recognised: int, sent: int, backlog: int) -> dict[str, Any]:
    """Frame ``n``'s stage times (ns, session base) and the recorder's backlog then."""
    return {
        "frame": n,
        "glove_read": read,
        "recognised": recognised,
        "sent": sent,
        "backlog": backlog,
    }


def _stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def task_message(
    ns: int,
    state: str,
    mode: str | None,
    manipulation: str | None,
    task: TaskPosition | tuple[float, ...],
    *,
    holding: bool = False,
) -> dict[str, Any]:
    """A ``handyman_msgs/msg/TaskCommand`` stamped ``ns``; ``task`` as a position or as
    its values XR..PG."""
    values = (
        task.as_dict() if isinstance(task, TaskPosition) else dict(zip(_DOFS, task, strict=True))
    )
    return {
        "header": {"stamp": _stamp(ns), "frame_id": "task"},
        "state": state,
        "mode": mode or "",
        "manipulation": manipulation or "",
        "holding": holding,
        "dof": list(_DOFS),
        "value": [float(values[d]) for d in _DOFS],
    }


def link_received_record(data: bytes, source: str, slave_clock: int) -> dict[str, Any]:
    """A datagram as the slave received it, with its own clock (ns)."""
    return {
        "data": data.hex(),
        "source": source,
        "sequence": datagram_sequence(data),
        "slave_clock": slave_clock,
    }


#: The slave's target as it crosses to the recorder (:func:`target_values`).
TargetValues = tuple[Any, ...]


def target_values(target: TaskTarget) -> TargetValues:
    """The slave's ``target`` as plain values: (state, mode, manipulation, grasped,
    holding, link_lost, task as a tuple XR..PG)."""
    task = target.task
    return (
        target.state.value,
        _value(target.mode),
        _value(target.manipulation),
        target.grasped,
        target.holding,
        target.link_lost,
        tuple(getattr(task, d) for d in _DOFS),
    )


def slave_state_record(target: TargetValues, *, received: bool, commanded: int) -> dict[str, Any]:
    """The slave's target (:func:`target_values`); ``received``: right after a datagram;
    ``commanded``: when the robot was given it (ns, session base)."""
    state, mode, manipulation, grasped, holding, link_lost, task = target
    return {
        "state": state,
        "mode": mode,
        "manipulation": manipulation,
        "grasped": grasped,
        "holding": holding,
        "link_lost": link_lost,
        "task": dict(zip(_DOFS, task, strict=True)),
        "received": received,
        "commanded": commanded,
    }
