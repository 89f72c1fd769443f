"""The CyberGlove serial protocol, without I/O: frame layouts, a byte parser, encoders.

Nothing here touches a port. :class:`FrameParser` takes whatever bytes arrived and returns
the events they complete; the serial adapter (:mod:`handyman.edges.glove.serial`) and the
emulator (:mod:`handyman.edges.glove.emulator`) both build on these functions.

A data frame (8-bit values)::

    lead   sensors          [timestamp]  [status]  [2 bytes]        [e code]...  0x00
    'G'/'S' n bytes 1..254   5 bytes (D=1) 1 byte (U=1) stream+status   error pairs

``'G'`` leads a poll reply, ``'S'`` a streamed frame. The two bytes after the status byte
appear in stream mode only (as a CyberGlove II sends them); their meaning is not public
and they are skipped. Error pairs are ``e s`` (sample error) and ``e g`` (glove not plugged
into the interface unit); the short reply ``lead e code 0x00`` without sensor bytes is
understood too.

Framing invariants the parser relies on:

1. 0x00 never occurs in sensor bytes, so a 0x00 there means the frame is broken: the frame
   is dropped and the hunt for the next lead byte restarts *after* that 0x00.
2. Any other failure (wrong terminator, bad error code) drops only the lead byte and
   rescans the bytes after it, so a genuine frame hidden behind a false lead byte in
   garbage is still found.

Together they mean garbage between frames costs no frame, and a truncated or corrupted
frame costs that frame only (``tests/test_glove_protocol.py`` checks this on random
streams). The parser never raises on input bytes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from ...errors import GloveError

__all__ = [
    "BAUD",
    "ERROR_GLOVE_UNPLUGGED",
    "ERROR_SAMPLE",
    "POLL",
    "QUERY_LENGTHS",
    "STOP_STREAM",
    "STOP_STREAM_CTRL",
    "STREAM",
    "Event",
    "FrameLayout",
    "FrameParser",
    "GloveUnplugged",
    "Mode",
    "Sample",
    "SampleError",
    "decode_sample_period",
    "encode_frame",
    "encode_query",
    "encode_sample_period",
    "encode_set",
    "parse_query_reply",
    "parse_set_reply",
    "query_reply_length",
]

BAUD = 115200  # 8N1; the sample-period formula counts in units of 1/BAUD s
POLL = b"G"
STREAM = b"S"
STOP_STREAM = b"^c"  # '^' 'c', two ASCII characters
STOP_STREAM_CTRL = b"\x03"  # some hosts send the control byte instead
ERROR_SAMPLE = b"es"
ERROR_GLOVE_UNPLUGGED = b"eg"

Mode = Literal["stream", "poll"]

TIMESTAMP_BYTES = 5
STREAM_STATUS_EXTRA = 2  # unknown bytes after the status byte in stream mode
MAX_ERROR_PAIRS = 2

# Value bytes in the reply to '?x' (the reply is '?' x value 0x00).
QUERY_LENGTHS: dict[bytes, int] = {
    b"S": 1,  # sensors fitted
    b"N": 1,  # sensors sent
    b"U": 1,  # status byte on/off
    b"D": 1,  # timestamp on/off
    b"F": 1,  # digital filter on/off
    b"G": 1,  # connect status: bit 0 initialised, bit 1 glove plugged
    b"T": 4,  # sample period words w1, w2
}


@dataclass(frozen=True)
class FrameLayout:
    """What the bytes of one data frame are, given the glove's settings.

    Attributes:
        sensors: sensor bytes per frame (the ``N`` setting).
        mode: ``"stream"`` (frames lead with 'S') or ``"poll"`` (replies lead with 'G').
        status: the status byte is on (``U 1``).
        timestamp: the 5-byte timestamp is on (``D 1``).
    """

    sensors: int = 22
    mode: Mode = "stream"
    status: bool = False
    timestamp: bool = False

    def __post_init__(self) -> None:
        if not 1 <= self.sensors <= 254:
            raise ValueError(f"sensors must be in 1..254, got {self.sensors}")
        if self.mode not in ("stream", "poll"):
            raise ValueError(f"mode must be 'stream' or 'poll', got {self.mode!r}")

    @property
    def lead(self) -> int:
        """The lead byte: ord('S') or ord('G')."""
        return STREAM[0] if self.mode == "stream" else POLL[0]

    @property
    def tail(self) -> int:
        """Fixed bytes between the sensor bytes and the error pairs / terminator."""
        n = TIMESTAMP_BYTES if self.timestamp else 0
        if self.status:
            n += 1 + (STREAM_STATUS_EXTRA if self.mode == "stream" else 0)
        return n

    @property
    def size(self) -> int:
        """Bytes in a frame without error pairs."""
        return 1 + self.sensors + self.tail + 1


@dataclass(frozen=True)
class Sample:
    """A good frame: raw sensor bytes, status byte (or None), timestamp bytes (or None)."""

    values: bytes
    status: int | None = None
    timestamp: bytes | None = None


@dataclass(frozen=True)
class SampleError:
    """The glove flagged a frame with ``e s``; ``values`` (possibly empty) are unreliable."""

    values: bytes


@dataclass(frozen=True)
class GloveUnplugged:
    """The interface unit answered ``e g``: no glove is plugged into it."""


Event = Sample | SampleError | GloveUnplugged

_NEED_MORE = -1


class FrameParser:
    """Incremental parser of data frames in a byte stream.

    ``feed`` any chunk of bytes; it returns the events completed so far, keeping a partial
    frame for the next call. Counters (``frames``, ``resyncs``, ``bytes_discarded``,
    ``sample_errors``, ``unplugged``) accumulate from construction.
    """

    def __init__(self, layout: FrameLayout) -> None:
        self.layout = layout
        self._buf = bytearray()
        self.frames = 0
        self.resyncs = 0
        self.bytes_discarded = 0
        self.sample_errors = 0
        self.unplugged = 0
        self._in_sync = True

    @property
    def pending(self) -> int:
        """Bytes held back as the start of an incomplete frame."""
        return len(self._buf)

    def feed(self, data: bytes) -> list[Event]:
        """Parse ``data`` appended to what is pending; returns the completed events."""
        buf = self._buf
        buf += data
        lead = self.layout.lead
        events: list[Event] = []
        pos = 0
        while pos < len(buf):
            start = buf.find(lead, pos)
            if start < 0:
                self._discard(len(buf) - pos)
                pos = len(buf)
                break
            self._discard(start - pos)
            end, event = self._frame_at(start)
            if end == _NEED_MORE:
                pos = start
                break
            if event is None:  # broken frame: drop up to `end`, rescan from there
                self._discard(end - start)
                pos = end
                continue
            events.append(event)
            self._in_sync = True
            pos = end
        del buf[:pos]
        return events

    def _discard(self, n: int) -> None:
        if n <= 0:
            return
        self.bytes_discarded += n
        if self._in_sync:
            self.resyncs += 1
            self._in_sync = False

    def _frame_at(self, start: int) -> tuple[int, Event | None]:
        """Try a frame whose lead byte is at ``start``.

        Returns (_NEED_MORE, None) when more bytes are needed, (end, None) when the frame
        is broken (drop bytes up to ``end``), or (end, event) for a complete frame.
        """
        buf = self._buf
        n = self.layout.sensors
        data_end = start + 1 + n
        zero = buf.find(0, start + 1, data_end)
        if zero >= 0:
            if zero == start + 3 and buf[start + 1] == ord("e"):
                event = self._error_reply(buf[start + 2], b"")
                if event is not None:
                    return zero + 1, event
            return zero + 1, None  # invariant 1: restart after the 0x00
        if len(buf) < data_end:
            return _NEED_MORE, None
        pos = data_end + self.layout.tail
        if len(buf) < pos:
            return _NEED_MORE, None
        sample_error = unplugged = False
        pairs = 0
        while True:
            if len(buf) <= pos:
                return _NEED_MORE, None
            byte = buf[pos]
            if byte == 0:
                break
            if byte != ord("e") or pairs == MAX_ERROR_PAIRS:
                return start + 1, None  # invariant 2: drop the lead byte only
            if len(buf) <= pos + 1:
                return _NEED_MORE, None
            code = buf[pos + 1]
            if code == ERROR_SAMPLE[1]:
                sample_error = True
            elif code == ERROR_GLOVE_UNPLUGGED[1]:
                unplugged = True
            else:
                return start + 1, None
            pos += 2
            pairs += 1
        end = pos + 1
        values = bytes(buf[start + 1 : data_end])
        if unplugged:
            self.unplugged += 1
            return end, GloveUnplugged()
        if sample_error:
            self.sample_errors += 1
            return end, SampleError(values)
        tail = buf[data_end : data_end + self.layout.tail]
        timestamp = bytes(tail[:TIMESTAMP_BYTES]) if self.layout.timestamp else None
        status = (
            tail[TIMESTAMP_BYTES if self.layout.timestamp else 0] if self.layout.status else None
        )
        self.frames += 1
        return end, Sample(values, status, timestamp)

    def _error_reply(self, code: int, values: bytes) -> Event | None:
        if code == ERROR_SAMPLE[1]:
            self.sample_errors += 1
            return SampleError(values)
        if code == ERROR_GLOVE_UNPLUGGED[1]:
            self.unplugged += 1
            return GloveUnplugged()
        return None


def encode_frame(
    layout: FrameLayout,
    values: bytes,
    *,
    status: int = 0x01,
    timestamp: bytes = b"\x01" * TIMESTAMP_BYTES,
    errors: bytes = b"",
) -> bytes:
    """The bytes of one data frame (the glove's side; used by the emulator).

    Args:
        layout: frame layout; ``status`` and ``timestamp`` are sent only if it says so.
        values: ``layout.sensors`` sensor bytes (0 is allowed here, to inject faults).
        status: the status byte (default: glove plugged, button up, light off).
        timestamp: the 5 timestamp bytes.
        errors: error pairs to append, e.g. ``ERROR_SAMPLE``.
    """
    if len(values) != layout.sensors:
        raise ValueError(f"expected {layout.sensors} sensor bytes, got {len(values)}")
    out = bytearray([layout.lead])
    out += values
    if layout.timestamp:
        if len(timestamp) != TIMESTAMP_BYTES:
            raise ValueError(f"timestamp must be {TIMESTAMP_BYTES} bytes")
        out += timestamp
    if layout.status:
        out.append(status)
        if layout.mode == "stream":
            out += b"\x01" * STREAM_STATUS_EXTRA
    out += errors
    out.append(0)
    return bytes(out)


def encode_set(letter: bytes, value: int) -> bytes:
    """A one-byte set command such as ``N 22`` or ``U 1``."""
    if len(letter) != 1 or not 0 <= value <= 255:
        raise ValueError(f"bad set command {letter!r} {value}")
    return letter + bytes([value])


def encode_query(letter: bytes) -> bytes:
    """The query ``?x``."""
    if letter not in QUERY_LENGTHS:
        raise ValueError(f"unknown query {letter!r} (known: {sorted(QUERY_LENGTHS)})")
    return b"?" + letter


def query_reply_length(letter: bytes) -> int:
    """Bytes in the full reply to ``?x``: '?', x, value bytes, 0x00."""
    return 3 + QUERY_LENGTHS[letter]


def parse_set_reply(reply: bytes, letter: bytes) -> None:
    """Check the reply to a set command: the letter echoed, then 0x00.

    Raises:
        GloveError: the reply is anything else.
    """
    if reply != letter + b"\x00":
        raise GloveError(
            f"glove answered {reply!r} to {letter.decode()!r}, expected {letter!r}+0x00"
        )


def parse_query_reply(reply: bytes, letter: bytes) -> bytes:
    """The value bytes of the reply to ``?x``.

    Raises:
        GloveError: the reply does not have the form '?' x value 0x00.
    """
    n = QUERY_LENGTHS[letter]
    if len(reply) != 3 + n or reply[:2] != b"?" + letter or reply[-1] != 0:
        raise GloveError(f"glove answered {reply!r} to '?{letter.decode()}'")
    return reply[2:-1]


def encode_sample_period(rate_hz: float) -> bytes:
    """``T`` with words w1, w2 (big-endian) such that w1 · w2 / 115200 s ≈ 1 / rate_hz.

    The formula is the ASCII ``t a b`` command's (90 Hz → w1 = 1280, w2 = 1); the byte
    order of the binary words is not public, big-endian is our choice.
    """
    if not 0 < rate_hz <= BAUD:
        raise ValueError(f"rate must be in (0, {BAUD}] Hz, got {rate_hz}")
    ticks = max(1, round(BAUD / rate_hz))
    w2 = -(-ticks // 0xFFFF)  # smallest multiplier that lets w1 fit in 16 bits
    w1 = max(1, round(ticks / w2))
    return b"T" + w1.to_bytes(2, "big") + w2.to_bytes(2, "big")


def decode_sample_period(words: bytes) -> float:
    """Seconds from the 4 bytes after ``T`` (or in the ``?T`` reply); 0 means fastest."""
    if len(words) != 4:
        raise ValueError(f"a sample period is 4 bytes, got {len(words)}")
    w1 = int.from_bytes(words[:2], "big")
    w2 = int.from_bytes(words[2:], "big")
    return w1 * w2 / BAUD
