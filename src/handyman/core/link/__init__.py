"""The master → slave link, pure: the one-byte codec, the transport seam, the fault model.

* :mod:`handyman.core.link.codec`: encode/decode of the link byte (bit layout there).
* :mod:`handyman.core.link.transport`: the send/receive seam and an in-process loopback.
* :mod:`handyman.core.link.faults`: seeded link faults (loss, bursts, duplication,
  reordering, bit flips, delay jitter).

The master's byte schedule is :mod:`handyman.core.master.session`. UDP, the fault relay
and sealed datagrams (key and replay-state files) are :mod:`handyman.edges.net`; the
master and slave loops :mod:`handyman.edges.loops.runner`.
"""

from __future__ import annotations

from .codec import InvalidWord, StateWord, ValueWord, decode, encode
from .transport import Loopback, Receiver, Sender

__all__ = [
    "InvalidWord",
    "Loopback",
    "Receiver",
    "Sender",
    "StateWord",
    "ValueWord",
    "decode",
    "encode",
]
