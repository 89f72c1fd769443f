"""Merging the master's and the slave's files into one session on one time base.

Each side stamps its records with its monotonic clock plus an anchor taken at its start
(``session ns = monotonic ns + offset``, :class:`~.writer.Clock`). The merge keeps the
master's base and shifts the slave's records by the estimated offset between the two:

* **same boot** (the two processes report the same kernel ``boot_id``): the hosts share
  one monotonic clock, so the shift is exactly the difference of the two anchors
  (``method: shared-monotonic``);
* otherwise the two wall clocks are trusted (``method: wall-clock``: NTP-synchronised
  hosts; the shift is 0), and the smallest link delay seen over sealed datagrams
  (received − sent, matched by sequence number) is recorded as a check: a value below
  minus a few microseconds (``sent`` is stamped when ``sendto`` returns, and on loopback
  the datagram may already be there) means the clocks disagree by at least that much.
"""

from __future__ import annotations

import os
from typing import Any

from .channels import FORMAT, FORMAT_VERSION
from .reader import Message, Session, read_session
from .writer import SessionWriter

__all__ = ["clock_shift", "merge_sessions", "min_link_delay"]


def clock_shift(master: dict[str, Any], slave: dict[str, Any]) -> tuple[int, str]:
    """(ns to add to the slave's log times, method) from the two clocks' metadata."""
    if master["boot_id"] and master["boot_id"] == slave["boot_id"]:
        return int(master["offset_ns"]) - int(slave["offset_ns"]), "shared-monotonic"
    return 0, "wall-clock"


def min_link_delay(sent: list[Message], received: list[Message], shift: int = 0) -> int | None:
    """The smallest received − sent (ns) over sealed datagrams matched by sequence number,
    the received times shifted by ``shift``; None without sealed datagrams (plain bytes
    repeat, so a receipt cannot be told which send it was)."""
    by_seq = {m.data["sequence"]: m.log_time for m in sent if m.data["sequence"] is not None}
    delays = [
        r.log_time + shift - by_seq[r.data["sequence"]]
        for r in received
        if r.data["sequence"] in by_seq
    ]
    return min(delays) if delays else None


def merge_sessions(
    master_path: str | os.PathLike[str],
    slave_path: str | os.PathLike[str],
    out: str | os.PathLike[str],
) -> dict[str, Any]:
    """Write ``out`` from the two side files; returns its ``handyman.session`` metadata.

    Raises:
        HandymanError: a side file cannot be read.
    """
    master, slave = read_session(master_path), read_session(slave_path)
    mi, si = master.info, slave.info
    shift, method = clock_shift(mi["clocks"]["master"], si["clocks"]["slave"])
    writer = SessionWriter(out)
    try:
        for name, data in master.attachments.items():
            writer.attach(name, "application/toml", data, int(mi["started_ns"]))
        records: list[tuple[int, str, int, bytes, Session]] = []
        for side, delta in ((master, 0), (slave, shift)):
            for topic, msgs in side.raw.items():
                for log_time, seq, data in msgs:
                    records.append((log_time + delta, topic, seq, data, side))
        records.sort(key=lambda r: r[0])
        for log_time, topic, seq, data, side in records:
            name, senc, menc = side.schemas[topic]
            writer.copy(topic, menc, (name, senc, side.schema_data[topic]), log_time, data, seq)
        delay = min_link_delay(
            master.messages("/link/sent"), slave.messages("/link/received"), shift
        )
        clocks = {
            "master": {**mi["clocks"]["master"], "method": "anchor", "shift_ns": 0},
            "slave": {
                **si["clocks"]["slave"],
                "method": method,
                "shift_ns": shift,
                "min_link_delay_ns": delay,
            },
        }
        info = {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "sides": ["master", "slave"],
            "clocks": clocks,
            "started_ns": min(int(mi["started_ns"]), int(si["started_ns"]) + shift),
            "ended_ns": max(int(mi["ended_ns"]), int(si["ended_ns"]) + shift),
            "master": mi["master"],
            "slave": si["slave"],
        }
        writer.metadata("handyman.session", info)
        for s in (master, slave):
            for name, meta in s.metadata.items():
                if name.startswith("handyman.recorder."):
                    writer.metadata(name, meta)
    finally:
        writer.close()
    return info
