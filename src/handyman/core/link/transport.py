"""The transport seam: one method to send a datagram, one to receive one.

The master and slave loops (:mod:`handyman.edges.loops.runner`) talk to a :class:`Sender` and a
:class:`Receiver` only. :mod:`handyman.edges.net.udp` implements them over UDP; :class:`Loopback`
implements both in process, for tests and for running master and slave in one program.
"""

from __future__ import annotations

import queue
from typing import Protocol

__all__ = ["Address", "Loopback", "Receiver", "Sender"]

Address = tuple[str, int]


class Sender(Protocol):
    """Sends datagrams to one fixed destination."""

    def send(self, data: bytes) -> None:
        """Send one datagram; raises :class:`~handyman.errors.LinkError` on failure."""
        ...


class Receiver(Protocol):
    """Receives datagrams with the address they came from."""

    def receive(self, timeout: float) -> tuple[bytes, Address] | None:
        """The next datagram and its source, or None when ``timeout`` seconds pass."""
        ...

    def close(self) -> None:
        """Release the receiver."""
        ...


class Loopback:
    """An in-process link: datagrams sent come out of :meth:`receive` in order.

    Thread-safe, so a master loop and a slave loop may run in different threads.

    Args:
        source: the address :meth:`receive` reports for datagrams from :meth:`send`.
    """

    def __init__(self, source: Address = ("loopback", 1)) -> None:
        self.source = source
        self._queue: queue.SimpleQueue[tuple[bytes, Address]] = queue.SimpleQueue()

    def send(self, data: bytes) -> None:
        """Queue one datagram from :attr:`source`."""
        self._queue.put((bytes(data), self.source))

    def send_from(self, data: bytes, source: Address) -> None:
        """Queue one datagram from another address (a stranger, in tests)."""
        self._queue.put((bytes(data), source))

    def receive(self, timeout: float) -> tuple[bytes, Address] | None:
        """The next datagram, waiting up to ``timeout`` seconds."""
        try:
            return self._queue.get(timeout=max(timeout, 0.0))
        except queue.Empty:
            return None

    def close(self) -> None:
        """Nothing to release."""
