"""Per-record conversion: the loops' values → the session file's messages (pure).

Every function takes values and returns a JSON-ready ``dict`` (or a ROS 2 message as a
``dict``); the writer (:mod:`.writer`) serialises and writes them. Times are integers in
nanoseconds on the session time base (``docs/sessions.md``, "Clocks").
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ...core.taskspace import Dof, TaskPosition

if TYPE_CHECKING:
    from ...core.frame import GloveFrame
    from ...core.master.session import MasterFrame
    from ...core.slave import TaskTarget

__all__ = [
    "SEALED_SIZE",
    "datagram_sequence",
    "features_record",
    "glove_record",
    "link_received_record",
    "link_sent_record",
    "master_state_record",
    "recognition_record",
    "slave_state_record",
    "task_message",
    "timing_record",
]

#: A sealed datagram: 8-byte sequence, command byte, 8-byte tag (``docs/protocol.md``).
SEALED_SIZE = 17
_DOFS = tuple(d.value for d in Dof)


def datagram_sequence(data: bytes) -> int | None:
    """The sequence number of a sealed datagram, None for a plain (1-byte) one."""
    return int.from_bytes(data[:8], "big") if len(data) == SEALED_SIZE else None


def glove_record(n: int, frame: GloveFrame) -> dict[str, Any]:
    """Frame ``n`` as received."""
    return {
        "frame": n,
        "t": frame.t,
        "values": frame.values.tolist(),
        "status": frame.status,
        "button": frame.button,
    }


def features_record(n: int, features: Any) -> dict[str, Any]:
    """The features (22,) of frame ``n``."""
    return {"frame": n, "values": [float(v) for v in features]}


def recognition_record(n: int, state: str | None, result: Any) -> dict[str, Any]:
    """A recogniser's :class:`~handyman.core.recognizers.fuzzy.Recognition` of frame ``n``
    in master state ``state``."""
    return {
        "frame": n,
        "state": state,
        "gesture": result.gesture,
        "candidate": result.candidate,
        "output": float(result.output),
        "ambiguous": bool(result.ambiguous),
        "strengths": {k: float(v) for k, v in result.strengths.items()},
    }


def _value(x: Any) -> str | None:
    return None if x is None else str(x.value)


def master_state_record(n: int, t: float, out: MasterFrame, *, tail: bool) -> dict[str, Any]:
    """The master after frame ``n`` (glove time ``t``); ``tail``: a frame of the tail sent
    after the source ended."""
    s = out.step.status
    return {
        "frame": n,
        "t": t,
        "state": s.state.value,
        "manipulation": _value(s.manipulation),
        "gesture": out.gesture,
        "applied": out.step.gesture,
        "admissible": out.step.admissible,
        "deferred": out.deferred,
        "armed": out.armed,
        "engaged": _value(out.engaged),
        "events": [e.value for e in out.events],
        "task": out.task.as_dict(),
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
    task: TaskPosition,
    *,
    holding: bool = False,
) -> dict[str, Any]:
    """A ``handyman_msgs/msg/TaskCommand`` stamped ``ns``."""
    values = task.as_dict()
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


def slave_state_record(target: TaskTarget, *, received: bool, commanded: int) -> dict[str, Any]:
    """The slave's ``target``; ``received``: right after a datagram; ``commanded``: when
    the robot was given it (ns, session base)."""
    return {
        "state": target.state.value,
        "mode": _value(target.mode),
        "manipulation": _value(target.manipulation),
        "grasped": target.grasped,
        "holding": target.holding,
        "link_lost": target.link_lost,
        "task": target.task.as_dict(),
        "received": received,
        "commanded": commanded,
    }
