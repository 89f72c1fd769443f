"""A real CyberGlove over a serial port (pyserial; the package's only ``import serial``).

Opening configures the glove with the binary commands: stop any stream (``^c``) and drain
the line, ask the sensors fitted (``?S``) and whether a glove is plugged into the interface
unit (``?G``), then set the sensors sent (``N``), status byte (``U``), timestamp (``D``),
optionally the filter (``F``), and the sample period (``T``). In stream mode it then sends
``S``; in poll mode every frame is one ``G`` request, sent at ``rate``.

Every wait is bounded by ``timeout``: no frame (or no reply) within it, an ``e g`` reply, or
a port that closes or vanishes raises :class:`~handyman.errors.GloveDisconnected`. Broken
frames are skipped by the parser (:mod:`handyman.edges.glove.protocol`) and counted in
:attr:`SerialGlove.stats`; so are frames the glove flags with ``e s``.
"""

from __future__ import annotations

import time
from collections import deque
from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.frame import GloveFrame
from ...errors import GloveDisconnected, GloveError, HandymanError
from .protocol import (
    BAUD,
    POLL,
    STOP_STREAM,
    STREAM,
    Event,
    FrameLayout,
    FrameParser,
    GloveUnplugged,
    Mode,
    Sample,
    SampleError,
    decode_sample_period,
    encode_query,
    encode_sample_period,
    encode_set,
    parse_query_reply,
    parse_set_reply,
    query_reply_length,
)
from .source import GloveSource, GloveStats

if TYPE_CHECKING:
    from types import ModuleType

__all__ = ["SerialGlove"]

READ_SLICE = 0.02  # s, longest single blocking read: keeps deadlines responsive
DRAIN_QUIET = 0.05  # s of silence that ends the drain after '^c'
DRAIN_LIMIT = 1.0  # s; still receiving after this means the glove ignores '^c'
PLUGGED = 0x02  # '?G' reply bit: a glove is plugged into the interface unit


def _import_serial() -> ModuleType:
    try:
        import serial
    except ImportError:
        raise HandymanError("serial:// needs pyserial: pip install 'handyman[serial]'") from None
    if not hasattr(serial, "Serial"):
        raise HandymanError(
            "the installed 'serial' module is not pyserial: pip install 'handyman[serial]'"
        )
    return serial


class SerialGlove(GloveSource):
    """A CyberGlove on a serial port.

    Args:
        url: the URL it was opened from (for messages).
        port: device path, e.g. ``/dev/ttyUSB0``.
        baud: line speed (the glove's default is 115200).
        sensors: 22 or 18; None takes the glove's ``?S`` answer. A mismatch is an error.
        mode: ``"stream"`` or ``"poll"``.
        rate: frames per second (sets the glove's sample period; the poll rate).
        status: ask for the status byte (wrist button).
        timestamp: ask for the 5-byte glove timestamp (parsed, not decoded).
        filter: switch the glove's digital filter on/off; None leaves it as it is.
        timeout: seconds without a frame or reply before GloveDisconnected.

    Raises:
        GloveDisconnected: the port cannot be opened or the glove does not answer.
        GloveError: the glove answers, but not as a CyberGlove should.
    """

    def __init__(
        self,
        url: str,
        port: str,
        *,
        baud: int = BAUD,
        sensors: int | None = None,
        mode: Mode = "stream",
        rate: float = 90.0,
        status: bool = False,
        timestamp: bool = False,
        filter: bool | None = None,
        timeout: float = 1.0,
    ) -> None:
        serial = _import_serial()
        super().__init__(url, sensors or 22, rate)
        self._serial_error: tuple[type[BaseException], ...] = (serial.SerialException, OSError)
        self.port = port
        self.mode = mode
        self.timeout = timeout
        try:
            self._port: Any = serial.Serial(
                port,
                baudrate=baud,
                bytesize=serial.EIGHTBITS,
                parity=serial.PARITY_NONE,
                stopbits=serial.STOPBITS_ONE,
                timeout=READ_SLICE,
                write_timeout=timeout,
                xonxoff=False,
                rtscts=False,
                dsrdtr=False,
                exclusive=True,
            )
        except self._serial_error as exc:
            raise GloveDisconnected(f"cannot open {port}: {exc}") from exc
        self._pending: deque[Event] = deque()
        self._t0 = time.monotonic()
        self._last_t = 0.0
        self._next_poll = 0.0
        try:
            self._setup(sensors, mode, rate, status, timestamp, filter)
        except BaseException:
            self._port.close()
            raise

    # -- setup ---------------------------------------------------------------------------

    def _setup(
        self,
        sensors: int | None,
        mode: Mode,
        rate: float,
        status: bool,
        timestamp: bool,
        filter: bool | None,
    ) -> None:
        self._write(STOP_STREAM)
        self._drain()
        fitted = self._query(b"S")[0]
        self.fitted = fitted
        if fitted not in (18, 22):
            raise GloveError(f"glove on {self.port} reports {fitted} sensors; expected 18 or 22")
        if sensors is not None and sensors != fitted:
            raise GloveError(
                f"{self.url} asks for sensors={sensors}, the glove on {self.port} has {fitted}"
            )
        connect = self._query(b"G")[0]
        if not connect & PLUGGED:
            raise GloveDisconnected(
                f"the interface unit on {self.port} reports no glove plugged in "
                f"('?G' = 0x{connect:02x})"
            )
        self._set(b"N", fitted)
        self._set(b"U", int(status))
        self._set(b"D", int(timestamp))
        if filter is not None:
            self._set(b"F", int(filter))
        period_cmd = encode_sample_period(rate)
        self._command(period_cmd, b"T\x00")
        self.sensors = fitted
        self.rate = 1.0 / decode_sample_period(period_cmd[1:])
        self.layout = FrameLayout(fitted, mode, status, timestamp)
        self._parser = FrameParser(self.layout)
        self._t0 = time.monotonic()
        if mode == "stream":
            self._write(STREAM)

    def _write(self, data: bytes) -> None:
        try:
            self._port.write(data)
        except self._serial_error as exc:
            raise GloveDisconnected(f"{self.port}: write failed, port closed? ({exc})") from exc

    def _read_some(self) -> bytes:
        """Whatever arrives within READ_SLICE (possibly nothing)."""
        try:
            return bytes(self._port.read(max(1, self._port.in_waiting)))
        except self._serial_error as exc:
            raise GloveDisconnected(f"{self.port}: port closed or unplugged ({exc})") from exc

    def _read_exact(self, n: int, what: str) -> bytes:
        deadline = time.monotonic() + self.timeout
        got = bytearray()
        while len(got) < n:
            if time.monotonic() > deadline:
                raise GloveDisconnected(
                    f"no answer to {what} from {self.port} within {self.timeout:g} s "
                    f"(got {bytes(got)!r}): is the glove powered, and at {self.port}?"
                )
            try:
                got += self._port.read(n - len(got))
            except self._serial_error as exc:
                raise GloveDisconnected(f"{self.port}: port closed or unplugged ({exc})") from exc
        return bytes(got)

    def _drain(self) -> None:
        start = quiet_since = time.monotonic()
        while True:
            now = time.monotonic()
            if self._read_some():
                quiet_since = now
            elif now - quiet_since >= DRAIN_QUIET:
                return
            if now - start > DRAIN_LIMIT:
                raise GloveError(f"glove on {self.port} keeps sending after '^c'")

    def _query(self, letter: bytes) -> bytes:
        self._write(encode_query(letter))
        reply = self._read_exact(query_reply_length(letter), f"'?{letter.decode()}'")
        return parse_query_reply(reply, letter)

    def _set(self, letter: bytes, value: int) -> None:
        self._command(encode_set(letter, value), letter + b"\x00")

    def _command(self, command: bytes, expect: bytes) -> None:
        self._write(command)
        reply = self._read_exact(len(expect), repr(command[:1].decode()))
        parse_set_reply(reply, expect[:1])

    # -- frames --------------------------------------------------------------------------

    @property
    def stats(self) -> GloveStats:
        """Frames delivered and the parser's counters."""
        p = self._parser
        return GloveStats(self._delivered, p.resyncs, p.bytes_discarded, p.sample_errors)

    def _receive(self) -> None:
        data = self._read_some()
        if not data:
            return
        # Sample errors are counted by the parser; their values are not delivered.
        self._pending.extend(e for e in self._parser.feed(data) if not isinstance(e, SampleError))

    def _read(self) -> GloveFrame:
        if self.mode == "poll" and not self._pending:
            self._poll()
        deadline = time.monotonic() + self.timeout
        while not self._pending:
            if time.monotonic() > deadline:
                raise GloveDisconnected(self._silence_message())
            self._receive()
        return self._frame(self._pending.popleft())

    def _poll(self) -> None:
        """Send 'G' at the poll rate; re-send when the reply was lost, until timeout."""
        now = time.monotonic()
        if now < self._next_poll:
            time.sleep(self._next_poll - now)
        self._next_poll = max(time.monotonic(), self._next_poll) + 1.0 / self.rate
        deadline = time.monotonic() + self.timeout
        reply_wait = min(self.timeout, max(0.05, 3.0 / self.rate))
        while not self._pending:
            if time.monotonic() > deadline:
                raise GloveDisconnected(self._silence_message())
            p = self._parser
            discarded, flagged = p.bytes_discarded, p.sample_errors
            self._write(POLL)
            sent = time.monotonic()
            while not self._pending and time.monotonic() - sent < reply_wait:
                self._receive()
                broken = p.bytes_discarded > discarded and p.pending == 0
                if (broken or p.sample_errors > flagged) and not self._pending:
                    break  # the reply was broken or flagged: ask again at once

    def _silence_message(self) -> str:
        p = self._parser
        hint = ""
        if p.bytes_discarded:
            hint = (
                f"; {p.bytes_discarded} bytes arrived but formed no frame: check sensors=, "
                f"status= and timestamp= against the glove"
            )
        return f"no frame from {self.port} within {self.timeout:g} s{hint}"

    def _frame(self, event: Event) -> GloveFrame:
        if isinstance(event, GloveUnplugged):
            raise GloveDisconnected(
                f"glove on {self.port} is unplugged from its interface unit ('e g' reply)"
            )
        if not isinstance(event, Sample):
            raise GloveError(f"unexpected event {event!r}")
        now = time.monotonic() - self._t0
        # Frames read together arrived one sample period apart: back-date all but the last.
        behind = sum(isinstance(e, Sample) for e in self._pending)
        t = max(self._last_t, now - behind / self.rate)
        self._last_t = t
        values = np.frombuffer(event.values, dtype=np.uint8)
        return GloveFrame(t, values, status=event.status)

    def close(self) -> None:
        """Stop streaming (best effort) and close the port."""
        if self._closed:
            return
        super().close()
        try:
            if self.mode == "stream" and self._port.is_open:
                self._port.write(STOP_STREAM)
                self._port.flush()
        except self._serial_error:
            pass  # the port is gone already; nothing to stop
        finally:
            self._port.close()
