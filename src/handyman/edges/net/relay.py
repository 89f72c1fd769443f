"""A UDP relay on 127.0.0.1 that applies a :class:`~handyman.core.link.faults.FaultModel`.

Put it between a master and a slave (``master → relay → slave``) to run a real session
through loss, bursts, duplication, reordering, bit flips and delay jitter. Datagrams are
opaque bytes (plain one-byte words and sealed datagrams of the authenticated mode alike);
the relay forwards them from its own port, so the slave pairs with the relay. Decisions
depend only on each datagram's index and the seed, so a relay and an in-process
:class:`~handyman.core.link.faults.FaultyChannel` with the same model do the same thing to the
same stream; only the arrival times of delayed datagrams follow the real clock.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from ...core.link.faults import Delivery, FaultModel, FaultStats, FaultyChannel
from ...core.link.transport import Address
from ...errors import LinkError
from .._closing import Closing
from .udp import UdpReceiver, UdpSender

__all__ = ["UdpRelay"]


class UdpRelay(Closing):
    """Receives on ``listen``, forwards what the fault model lets through to ``destination``.

    Args:
        listen: where the master sends to (port 0: a free port, see :attr:`address`).
        destination: the slave's address.
        model: the faults.
        clock: monotonic seconds (arrival times of delayed datagrams).
        allow_remote: permit a non-loopback ``listen`` address.
        record: keep every :class:`Delivery` in :attr:`log` (tests; memory grows).

    Raises:
        LinkError: a socket cannot be bound.
    """

    def __init__(
        self,
        listen: Address,
        destination: Address,
        model: FaultModel,
        *,
        clock: Callable[[], float] = time.monotonic,
        allow_remote: bool = False,
        record: bool = False,
    ) -> None:
        self.channel = FaultyChannel(model)
        self.clock = clock
        self.forwarded = 0
        self.send_errors = 0
        self.log: list[Delivery] | None = [] if record else None
        self._inbox = UdpReceiver(listen, allow_remote=allow_remote)
        try:
            self._out = UdpSender(destination)
        except BaseException:
            self._inbox.close()
            raise

    @property
    def address(self) -> Address:
        """Where the relay listens."""
        return self._inbox.address

    @property
    def stats(self) -> FaultStats:
        """What the faults did so far."""
        return self.channel.stats

    def run(
        self, stop: threading.Event, *, poll: float = 0.01, idle_exit: float | None = None
    ) -> str:
        """Relay until ``stop`` is set, or ``idle_exit`` seconds pass without a datagram;
        then forward what is still in flight. Returns ``"stopped"`` or ``"idle"``."""
        channel = self.channel
        last = self.clock()
        while not stop.is_set():
            now = self.clock()
            if idle_exit is not None and now - last > idle_exit:
                self._forward(channel.flush())
                return "idle"
            due = channel.next_due
            wait = poll if due is None else min(poll, max(0.0, due - now))
            got = self._inbox.receive(wait)
            now = self.clock()
            if got is not None:
                channel.push(now, got[0])
                last = now
            self._forward(channel.due(now))
        self._forward(channel.flush())
        return "stopped"

    def _forward(self, deliveries: list[Delivery]) -> None:
        for d in deliveries:
            try:
                self._out.send(d.data)
                self.forwarded += 1
            except LinkError:  # the slave is not up (yet): UDP loses it, so do we
                self.send_errors += 1
            if self.log is not None:
                self.log.append(d)

    def close(self) -> None:
        """Close both sockets."""
        self._inbox.close()
        self._out.close()
