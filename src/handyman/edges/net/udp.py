"""UDP transport for the link: a sender for the master, a receiver for the slave.

Addresses are written ``udp://HOST:PORT`` (IPv4). A receiver binds 127.0.0.1 unless told
otherwise, and binding any non-loopback address needs ``allow_remote=True`` (the CLI's
``--allow-remote``), so nothing is exposed to a network by accident. A sender to a
loopback slave sends from 127.0.0.1 too (its socket never reads, but it is still a bound
port). The sender's socket is connected to the slave, so that the host's ICMP "port
unreachable" answer (a loopback or LAN host with nothing listening on the port) reaches
the master as :class:`~handyman.errors.NoListenerError` on a later send; the master counts
it and says so. A slave that is not up yet, or restarts, costs datagrams but never stops
the master.
"""

from __future__ import annotations

import contextlib
import ipaddress
import select
import socket
from urllib.parse import urlsplit

from ...core.link.transport import Address
from ...errors import LinkError, NoListenerError
from .._closing import Closing

__all__ = ["DATAGRAM_BUFFER", "UdpReceiver", "UdpSender", "format_address", "parse_address"]

# Receive buffer: a datagram is 1 byte (plain) or 17 (authenticated mode); a larger one is
# truncated by the kernel and still counted as invalid or malformed (its length is wrong).
DATAGRAM_BUFFER = 64

# Kernel receive buffer asked for (the kernel caps it at net.core.rmem_max). A one-byte
# datagram costs about 1 KiB of buffer, so the common default (208 KiB) holds only ~270:
# a slave descheduled for 30 ms at full replay speed would drop datagrams.
RECEIVE_BUFFER = 4 * 1024 * 1024


def parse_address(text: str, *, what: str = "address", port_required: bool = True) -> Address:
    """``udp://HOST:PORT`` or ``HOST:PORT`` → ``(ipv4, port)``; the host is resolved.

    Args:
        text: the address.
        what: what the address is, for the error message (``"--slave"``, ``"--peer"``).
        port_required: when False, ``HOST`` alone is accepted and gives port 0.

    Raises:
        LinkError: malformed address, unknown host, or port outside 0..65535.
    """
    raw = text if "://" in text else f"udp://{text}"
    parts = urlsplit(raw)
    if parts.scheme != "udp" or parts.path not in ("", "/") or parts.query or parts.fragment:
        raise LinkError(f"{what} {text!r}: expected udp://HOST:PORT")
    try:
        port = parts.port
    except ValueError:
        raise LinkError(f"{what} {text!r}: port must be a number in 0..65535") from None
    host = parts.hostname
    if not host:
        raise LinkError(f"{what} {text!r}: no host (expected udp://HOST:PORT)")
    if port is None:
        if port_required:
            raise LinkError(f"{what} {text!r}: no port (expected udp://HOST:PORT)")
        port = 0
    try:
        ip = socket.gethostbyname(host)
    except OSError:
        raise LinkError(f"{what} {text!r}: unknown host {host!r}") from None
    return ip, port


def format_address(address: Address) -> str:
    """``(host, port)`` → ``udp://host:port``."""
    return f"udp://{address[0]}:{address[1]}"


def _is_loopback(host: str) -> bool:
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:  # a name, not an address: parse_address resolves names
        return False


class UdpSender(Closing):
    """Sends datagrams to ``destination``.

    Args:
        destination: the slave's address.
        bind: local address to send from (fixes the source port, to pair with a slave's
            ``--peer``); default: an ephemeral port, on 127.0.0.1 when the destination
            is a loopback address.

    Raises:
        LinkError: the socket cannot be created or bound.
    """

    def __init__(self, destination: Address, bind: Address | None = None) -> None:
        self.destination = destination
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        if bind is None and _is_loopback(destination[0]):
            bind = ("127.0.0.1", 0)
        if bind is not None:
            try:
                self._sock.bind(bind)
            except OSError as exc:
                self._sock.close()
                raise LinkError(f"cannot bind {format_address(bind)}: {exc.strerror}") from None
        try:
            self._sock.connect(destination)  # only so that ICMP errors are reported
        except OSError as exc:
            self._sock.close()
            raise LinkError(
                f"cannot send to {format_address(destination)}: {exc.strerror}"
            ) from None

    @property
    def local_address(self) -> Address:
        """The address datagrams are sent from."""
        host, port = self._sock.getsockname()[:2]
        return str(host), int(port)

    def send(self, data: bytes) -> None:
        """Send one datagram.

        Raises:
            NoListenerError: the destination host answered an earlier datagram with
                "port unreachable" (this one was not sent).
            LinkError: the operating system refused to send it.
        """
        try:
            self._sock.send(data)
        except ConnectionRefusedError:
            raise NoListenerError(
                f"nothing is listening at {format_address(self.destination)} "
                "(the host answers: port unreachable)"
            ) from None
        except OSError as exc:
            raise LinkError(
                f"send to {format_address(self.destination)} failed: {exc.strerror or exc}"
            ) from None

    def close(self) -> None:
        """Close the socket."""
        self._sock.close()


class UdpReceiver(Closing):
    """Receives datagrams on ``address``.

    Args:
        address: where to listen; port 0 picks a free port (see :attr:`address`).
        allow_remote: permit a non-loopback address.

    Raises:
        LinkError: a non-loopback address without ``allow_remote``, or bind failure.
    """

    def __init__(self, address: Address, *, allow_remote: bool = False) -> None:
        if not allow_remote and not _is_loopback(address[0]):
            raise LinkError(
                f"refusing to listen on {format_address(address)}: not a loopback address "
                "(pass --allow-remote to listen on a network interface)"
            )
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._sock.bind(address)
        except OSError as exc:
            self._sock.close()
            raise LinkError(f"cannot listen on {format_address(address)}: {exc.strerror}") from None
        self._sock.setblocking(False)
        with contextlib.suppress(OSError):  # best effort: the default still works
            self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER)

    @property
    def address(self) -> Address:
        """The bound address (with the real port when 0 was asked for)."""
        host, port = self._sock.getsockname()[:2]
        return str(host), int(port)

    def receive(self, timeout: float) -> tuple[bytes, Address] | None:
        """The next datagram and its source, or None after ``timeout`` seconds."""
        for waited in (False, True):
            try:
                data, source = self._sock.recvfrom(DATAGRAM_BUFFER)
            except (BlockingIOError, ConnectionRefusedError):
                # ConnectionRefused: a stale ICMP error queued on the socket; not data.
                if waited or not select.select([self._sock], [], [], max(timeout, 0.0))[0]:
                    return None
                continue
            return data, (str(source[0]), int(source[1]))
        return None

    def close(self) -> None:
        """Close the socket."""
        self._sock.close()
