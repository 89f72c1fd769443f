"""The authenticated link mode: sealed datagrams for networks the operator does not trust.

The plain link sends one bare byte per glove frame; anyone who can reach the slave's port
can send bytes too, and only pairing by address (which UDP does not protect) keeps them
out. In authenticated mode master and slave share a secret key and every datagram is
*sealed*: the command byte travels with a sequence number and a truncated HMAC-SHA256 tag,
and the slave hands a byte to its state machine only if the tag is right and the sequence
number is new. ``docs/protocol.md``, "Authenticated mode", has the format and the
reasoning. Pure: the first sequence number is given (the master takes it from the wall
clock, :func:`handyman.edges.net.auth.sequence_now`); keys, key files and the slave's
replay-state file are :mod:`handyman.edges.net.auth`'s.

Datagram, 17 bytes::

    offset  0          8       9              17
            sequence   byte    tag
            8 B, big-endian    8 B = HMAC-SHA256(key, CONTEXT ‖ sequence ‖ byte)[:8]

* **Tag, 64 bits**: a forgery is accepted with probability 2^-64 per try; at 10^6 tries
  per second that is one success in about 585 000 years on average.
* **Sequence, 64 bits**: the master starts at the wall clock in microseconds
  (:func:`handyman.edges.net.auth.sequence_now`) and adds one per datagram. It never
  wraps, and a restarted master starts above everything its earlier sessions sent (they
  sent far fewer than one datagram per microsecond), so a restart is never locked out and
  an old session's datagrams are left of the window.
* **Replay window** (:class:`Opener`): a sliding bitmap of the last ``window`` sequence
  numbers below the highest authentic one (RFC 4303, 3.4.3). Fresh datagrams arriving out
  of order inside the window are accepted exactly once; a copy of an accepted one is
  *replayed*, anything left of the window (or below the opener's ``floor``) is *stale*.
  The window moves only on an authentic datagram, so a forged sequence number can never
  push it forward and lock the master out.
* **Order of checks**: length, then tag, then window. The tag is checked first so that
  every rejection has one exact reason (a "replayed" datagram is a true copy); an open
  costs a few microseconds either way (``benchmarks/bench_auth.py``), so checking the
  window first would not help against a flood.
"""

from __future__ import annotations

import hashlib
import hmac
from collections.abc import Callable
from dataclasses import asdict, dataclass
from enum import Enum

from ...errors import LinkError
from .transport import Sender

__all__ = [
    "CHECKPOINT_EVERY",
    "CONTEXT",
    "DATAGRAM_SIZE",
    "DEFAULT_WINDOW",
    "MAX_KEY_BYTES",
    "MIN_KEY_BYTES",
    "SEQUENCE_BYTES",
    "TAG_BYTES",
    "AuthStats",
    "Opened",
    "Opener",
    "Rejected",
    "SealedSender",
    "Sealer",
]

SEQUENCE_BYTES = 8
TAG_BYTES = 8
DATAGRAM_SIZE = SEQUENCE_BYTES + 1 + TAG_BYTES  # 17
DEFAULT_WINDOW = 64  # RFC 4303's recommended size; 0.7 s of frames at 90 Hz
MIN_KEY_BYTES = 16  # 128 bits
MAX_KEY_BYTES = 1024  # larger is not a key file but the wrong file
#: Sequence numbers between two saves of the slave's replay state (:class:`ReplayState`):
#: one second of frames at 90 Hz, so a restarted slave is back in the session within 1 s.
CHECKPOINT_EVERY = 90
#: MAC'd before every sequence and byte (never sent): a key used elsewhere, or a later
#: datagram format, cannot yield tags this version accepts.
CONTEXT = b"handyman link v1\x00"
_MAX_SEQUENCE = (1 << (8 * SEQUENCE_BYTES)) - 1


def _tag(key: bytes, head: bytes) -> bytes:
    return hmac.digest(key, CONTEXT + head, hashlib.sha256)[:TAG_BYTES]


def _check_key(key: bytes) -> bytes:
    if not isinstance(key, bytes | bytearray) or not MIN_KEY_BYTES <= len(key) <= MAX_KEY_BYTES:
        size = len(key) if isinstance(key, bytes | bytearray) else type(key).__name__
        raise LinkError(f"a link key is {MIN_KEY_BYTES}..{MAX_KEY_BYTES} bytes, got {size}")
    return bytes(key)


class Sealer:
    """The master's side: one command byte in, one sealed datagram out.

    Args:
        key: the shared key (:data:`MIN_KEY_BYTES` or more).
        first_sequence: the first datagram's sequence number; a new master session starts
            at the wall clock in microseconds (:func:`handyman.edges.net.auth.sequence_now`).

    Raises:
        LinkError: a key of the wrong size, or a sequence outside 0..2^64-1.
    """

    def __init__(self, key: bytes, first_sequence: int) -> None:
        self._key = _check_key(key)
        first = first_sequence
        if not 0 <= first <= _MAX_SEQUENCE:
            raise LinkError(f"sequence {first} outside 0..2^64-1")
        self._next = first

    @property
    def next_sequence(self) -> int:
        """The sequence number the next datagram will carry."""
        return self._next

    def seal(self, byte: int) -> bytes:
        """The datagram for ``byte`` (0..255) with the next sequence number.

        Raises:
            LinkError: ``byte`` is not in 0..255, or the sequence space is used up.
        """
        if not isinstance(byte, int) or not 0 <= byte <= 255:
            raise LinkError(f"a link byte is an int in 0..255, got {byte!r}")
        if self._next > _MAX_SEQUENCE:
            raise LinkError("sequence numbers exhausted; start a new session")
        head = self._next.to_bytes(SEQUENCE_BYTES, "big") + bytes((byte,))
        self._next += 1
        return head + _tag(self._key, head)


class Rejected(Enum):
    """Why the slave dropped a datagram; the value is the name in logs and stats."""

    MALFORMED = "malformed"  # not DATAGRAM_SIZE bytes (a plain-mode byte is one)
    FORGED = "forged"  # the tag is wrong: another key, or altered on the way
    REPLAYED = "replayed"  # authentic, but its sequence number was already accepted
    STALE = "stale"  # authentic, but left of the window or below the floor


@dataclass(frozen=True)
class Opened:
    """An authentic, fresh datagram."""

    sequence: int
    byte: int


@dataclass(frozen=True)
class AuthStats:
    """The opener's counters since start: accepted datagrams and rejections by reason."""

    accepted: int = 0
    malformed: int = 0
    forged: int = 0
    replayed: int = 0
    stale: int = 0

    @property
    def rejected(self) -> int:
        """All rejections."""
        return self.malformed + self.forged + self.replayed + self.stale

    def as_dict(self) -> dict[str, int]:
        """The counters by name, for logs."""
        return asdict(self)


class Opener:
    """The slave's side: verifies datagrams and keeps the replay window.

    Args:
        key: the shared key.
        window: how far below the highest accepted sequence number a fresh datagram may
            still arrive (reordering tolerance), 1..1024.
        floor: sequence numbers below this are stale from the start. A slave that sets
            it to the wall clock at its own start (less a clock allowance) accepts
            only master sessions that began after it, so a recording of an earlier
            session cannot be replayed into a restarted slave.
        checkpoint: called with a new highest sequence number before a datagram that
            carries it is accepted, whenever it has grown by ``checkpoint_every`` since
            the last call (:class:`handyman.edges.net.auth.ReplayState` saves it to a
            file). If it raises, the datagram is not accepted and the exception
            propagates.
        checkpoint_every: sequence numbers between checkpoints.

    Raises:
        LinkError: a key of the wrong size or a window outside 1..1024.
    """

    def __init__(
        self,
        key: bytes,
        window: int = DEFAULT_WINDOW,
        floor: int = 0,
        *,
        checkpoint: Callable[[int], None] | None = None,
        checkpoint_every: int = CHECKPOINT_EVERY,
    ) -> None:
        self._key = _check_key(key)
        if not 1 <= window <= 1024:
            raise LinkError(f"the replay window is 1..1024 datagrams, got {window}")
        if checkpoint_every < 1:
            raise LinkError(f"checkpoint_every must be >= 1, got {checkpoint_every}")
        self.window = window
        self.floor = floor
        self._checkpoint = checkpoint
        self._every = checkpoint_every
        self._saved: int | None = None  # last sequence number handed to checkpoint
        self._top: int | None = None  # highest accepted sequence number
        self._seen = 0  # bit i: top - i was accepted
        self._counts = dict.fromkeys(AuthStats.__dataclass_fields__, 0)

    @property
    def stats(self) -> AuthStats:
        """Counters since start."""
        return AuthStats(**self._counts)

    @property
    def highest(self) -> int | None:
        """The highest sequence number accepted so far, or None."""
        return self._top

    def open(self, data: bytes) -> Opened | Rejected:
        """Verify one datagram; an :class:`Opened` is counted accepted and never again."""
        verdict = self._verdict(data)
        self._counts["accepted" if isinstance(verdict, Opened) else verdict.value] += 1
        return verdict

    def _verdict(self, data: bytes) -> Opened | Rejected:
        if len(data) != DATAGRAM_SIZE:
            return Rejected.MALFORMED
        head, tag = data[: SEQUENCE_BYTES + 1], data[SEQUENCE_BYTES + 1 :]
        if not hmac.compare_digest(tag, _tag(self._key, head)):
            return Rejected.FORGED
        seq = int.from_bytes(head[:SEQUENCE_BYTES], "big")
        if seq < self.floor:
            return Rejected.STALE
        top = self._top
        if top is None or seq > top:
            if self._checkpoint is not None and (
                self._saved is None or seq >= self._saved + self._every
            ):
                # Saved before the byte acts: every accepted number stays below
                # saved + every, so a restart from the saved value refuses them all.
                self._checkpoint(seq)
                self._saved = seq
            shift = self.window if top is None else seq - top
            # A jump past the window forgets it whole (and never shifts by a huge count).
            kept = (self._seen << shift) & ((1 << self.window) - 1) if shift < self.window else 0
            self._seen = kept | 1
            self._top = seq
        elif top - seq >= self.window:
            return Rejected.STALE
        else:
            bit = 1 << (top - seq)
            if self._seen & bit:
                return Rejected.REPLAYED
            self._seen |= bit
        return Opened(seq, head[SEQUENCE_BYTES])


class SealedSender:
    """A :class:`~handyman.core.link.transport.Sender` that seals each one-byte datagram.

    Wrap the master's sender with it and nothing else changes:
    ``MasterLoop(recognize, session, SealedSender(udp_sender, Sealer(key, sequence_now())))``.
    """

    def __init__(self, sender: Sender, sealer: Sealer) -> None:
        self.sender = sender
        self.sealer = sealer

    def send(self, data: bytes) -> None:
        """Seal ``data`` (exactly one byte) and send it.

        Raises:
            LinkError: ``data`` is not one byte, or the inner sender failed.
        """
        if len(data) != 1:
            raise LinkError(f"the link sends one byte per datagram, got {len(data)}")
        self.sender.send(self.sealer.seal(data[0]))
