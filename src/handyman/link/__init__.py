"""The master → slave link: the one-byte codec, the master's schedule, and transports.

* :mod:`handyman.link.codec`: pure encode/decode of the link byte (bit layout there).
* :mod:`handyman.link.session`: the master pipeline after recognition and the byte
  schedule (pure).
* :mod:`handyman.link.transport`: the send/receive seam and an in-process loopback.
* :mod:`handyman.link.auth`: the optional authenticated mode: sealed datagrams (sequence
  number + truncated HMAC-SHA256) and the slave's replay window (pure but for key and
  replay-state files).
* :mod:`handyman.link.faults`: seeded link faults (loss, bursts, duplication, reordering,
  bit flips, delay jitter), pure.
* :mod:`handyman.link.udp`: UDP sockets (the only module here that imports ``socket``).
* :mod:`handyman.link.relay`: a UDP relay (on :mod:`~handyman.link.udp`) that applies the
  faults between the two ends.
* :mod:`handyman.link.runner`: the master and slave loops with logs, clock and stop.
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
