"""The authenticated link mode: sealed datagrams for networks the operator does not trust.

The plain link sends one bare byte per glove frame; anyone who can reach the slave's port
can send bytes too, and only pairing by address (which UDP does not protect) keeps them
out. In authenticated mode master and slave share a secret key and every datagram is
*sealed*: the command byte travels with a sequence number and a truncated HMAC-SHA256 tag,
and the slave hands a byte to its state machine only if the tag is right and the sequence
number is new. ``docs/protocol.md``, "Authenticated mode", has the format and the
reasoning. Pure but for the key helpers at the end, which read and write key files.

Datagram, 17 bytes::

    offset  0          8       9              17
            sequence   byte    tag
            8 B, big-endian    8 B = HMAC-SHA256(key, CONTEXT ‖ sequence ‖ byte)[:8]

* **Tag, 64 bits**: a forgery is accepted with probability 2^-64 per try; at 10^6 tries
  per second that is one success in about 585 000 years on average.
* **Sequence, 64 bits**: the master starts at the wall clock in microseconds
  (:func:`sequence_now`) and adds one per datagram. It never wraps, and a restarted
  master starts above everything its earlier sessions sent (they sent far fewer than one
  datagram per microsecond), so a restart is never locked out and an old session's
  datagrams are left of the window.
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
import os
import stat
import time
import warnings
from collections.abc import Callable
from dataclasses import asdict, dataclass
from enum import Enum
from pathlib import Path

from ...core.link.transport import Sender
from ...errors import DataFileError, HandymanWarning, LinkError

__all__ = [
    "CHECKPOINT_EVERY",
    "CONTEXT",
    "DATAGRAM_SIZE",
    "DEFAULT_WINDOW",
    "KEY_ENV",
    "MAX_KEY_BYTES",
    "MIN_KEY_BYTES",
    "SEQUENCE_BYTES",
    "START_GRACE",
    "TAG_BYTES",
    "AuthStats",
    "Opened",
    "Opener",
    "Rejected",
    "ReplayState",
    "SealedSender",
    "Sealer",
    "generate_key",
    "load_key",
    "parse_key",
    "sequence_now",
    "session_floor",
    "write_key",
]

SEQUENCE_BYTES = 8
TAG_BYTES = 8
DATAGRAM_SIZE = SEQUENCE_BYTES + 1 + TAG_BYTES  # 17
DEFAULT_WINDOW = 64  # RFC 4303's recommended size; 0.7 s of frames at 90 Hz
MIN_KEY_BYTES = 16  # 128 bits
MAX_KEY_BYTES = 1024  # larger is not a key file but the wrong file
KEY_ENV = "HANDYMAN_LINK_KEY"
#: Seconds before its own start from which a slave still accepts a master session's start
#: (:func:`session_floor`): for clock offsets between machines (NTP keeps them to
#: milliseconds). Small, because a recording of a session that began within it could be
#: replayed into the slave before the real master speaks.
START_GRACE = 1.0
#: Sequence numbers between two saves of the slave's replay state (:class:`ReplayState`):
#: one second of frames at 90 Hz, so a restarted slave is back in the session within 1 s.
CHECKPOINT_EVERY = 90
#: MAC'd before every sequence and byte (never sent): a key used elsewhere, or a later
#: datagram format, cannot yield tags this version accepts.
CONTEXT = b"handyman link v1\x00"
_MAX_SEQUENCE = (1 << (8 * SEQUENCE_BYTES)) - 1


def sequence_now() -> int:
    """The wall clock in microseconds since 1970: where a new master session starts."""
    return time.time_ns() // 1000


def session_floor(grace: float = START_GRACE) -> int:
    """The :class:`Opener` floor for a slave starting now: sessions begun up to ``grace``
    seconds ago are accepted, any earlier one (or a recording of it) is stale."""
    return max(0, sequence_now() - round(grace * 1e6))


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
        first_sequence: the first datagram's sequence number (default: :func:`sequence_now`).

    Raises:
        LinkError: a key of the wrong size, or a sequence outside 0..2^64-1.
    """

    def __init__(self, key: bytes, first_sequence: int | None = None) -> None:
        self._key = _check_key(key)
        first = sequence_now() if first_sequence is None else first_sequence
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
            it to :func:`sequence_now` at its own start (less a clock allowance) accepts
            only master sessions that began after it, so a recording of an earlier
            session cannot be replayed into a restarted slave.
        checkpoint: called with a new highest sequence number before a datagram that
            carries it is accepted, whenever it has grown by ``checkpoint_every`` since
            the last call (:class:`ReplayState` saves it to a file). If it raises, the
            datagram is not accepted and the exception propagates.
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
    ``MasterLoop(recognize, session, SealedSender(udp_sender, Sealer(key)))``.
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


class ReplayState:
    """The slave's replay high-water mark in a file, so it survives a slave restart.

    Without it a restarted slave can only refuse every session begun before it started
    (:func:`session_floor`), which locks out the master still running. With it, the
    restarted slave's floor is the saved number plus ``every``: above everything the
    previous run accepted (:class:`Opener` saves before it accepts), yet reached by the
    running master within ``every`` datagrams. The file holds one decimal number and is
    replaced atomically (write, fsync, rename, fsync the directory), so a crash or power
    loss leaves the old or the new value, and the new one once :meth:`save` has returned.

    Use the same file for every run of one slave: a run without it does not advance it.
    """

    def __init__(self, path: str | os.PathLike[str], every: int = CHECKPOINT_EVERY) -> None:
        self.path = Path(path)
        self.every = every

    def load(self) -> int | None:
        """The saved sequence number, or None when the file does not exist yet.

        Raises:
            DataFileError: the file cannot be read or does not hold one number.
        """
        try:
            text = self.path.read_text(encoding="ascii")
        except FileNotFoundError:
            return None
        except (OSError, UnicodeDecodeError) as exc:
            why = exc.strerror if isinstance(exc, OSError) else "not ASCII text"
            raise DataFileError(
                f"cannot read the replay state: {why}", source=str(self.path)
            ) from None
        value = text.strip()
        if not value.isdigit() or int(value) > _MAX_SEQUENCE:
            raise DataFileError(
                f"the replay state must be one sequence number 0..{_MAX_SEQUENCE}, "
                f"got {value[:40]!r}",
                source=str(self.path),
                line=1,
            )
        return int(value)

    def floor(self, default: int) -> int:
        """The :class:`Opener` floor: past the saved value, else ``default``."""
        saved = self.load()
        return default if saved is None else saved + self.every

    def save(self, sequence: int) -> None:
        """Replace the file's value with ``sequence`` (the :class:`Opener` checkpoint).

        Raises:
            LinkError: the file cannot be written (the slave must stop: it could not
                refuse a replay after its next restart).
        """
        tmp = self.path.with_name(self.path.name + ".tmp")
        try:
            with open(tmp, "w", encoding="ascii") as f:
                f.write(f"{sequence}\n")
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, self.path)
            # The rename is durable only once the directory entry is on disk.
            directory = os.open(self.path.parent, os.O_RDONLY)
            try:
                os.fsync(directory)
            finally:
                os.close(directory)
        except OSError as exc:
            raise LinkError(f"{self.path}: cannot save the replay state: {exc.strerror}") from None

    def opener(self, key: bytes, default_floor: int, window: int = DEFAULT_WINDOW) -> Opener:
        """An :class:`Opener` whose floor comes from the file and which saves to it."""
        return Opener(
            key,
            window,
            self.floor(default_floor),
            checkpoint=self.save,
            checkpoint_every=self.every,
        )


# -- keys --------------------------------------------------------------------------------


def generate_key(size: int = 32) -> bytes:
    """A new random key of ``size`` bytes from the operating system's CSPRNG."""
    if not MIN_KEY_BYTES <= size <= MAX_KEY_BYTES:
        raise LinkError(f"a link key is {MIN_KEY_BYTES}..{MAX_KEY_BYTES} bytes, got {size}")
    return os.urandom(size)


def parse_key(data: bytes, *, source: str) -> bytes:
    """A key from a key file's or variable's content: hex text (whitespace ignored) or raw.

    Raises:
        DataFileError: shorter than :data:`MIN_KEY_BYTES` or longer than
            :data:`MAX_KEY_BYTES`; the message names ``source``.
    """
    text = b"".join(data.split())
    key = data
    if text and len(text) % 2 == 0:
        try:
            key = bytes.fromhex(text.decode("ascii"))
        except ValueError:
            key = data  # not hex: the raw bytes are the key
    if len(key) < MIN_KEY_BYTES:
        raise DataFileError(
            f"the key is {len(key)} bytes; at least {MIN_KEY_BYTES} are needed "
            f"(make one with `handyman link keygen --out FILE`)",
            source=source,
        )
    if len(key) > MAX_KEY_BYTES:
        raise DataFileError(
            f"{len(key)} bytes is not a key (at most {MAX_KEY_BYTES}); wrong file?",
            source=source,
        )
    return key


def load_key(spec: str, *, insecure_ok: bool = False) -> bytes:
    """The key named by ``spec``: a key file's path, or ``env:NAME`` for a variable (hex).

    A key file that group or others may read or write is refused, as ssh refuses such a
    private key: the key is the only thing keeping strangers from commanding the robot.
    With ``insecure_ok`` (the CLI's ``--insecure-key-ok``) it is accepted with a
    :class:`HandymanWarning`.

    Raises:
        DataFileError: the file cannot be read, is open to group or others (says how to
            fix it), or holds no valid key.
        LinkError: ``env:NAME`` names a variable that is not set.
    """
    if spec.startswith("env:"):
        name = spec[4:] or KEY_ENV
        value = os.environ.get(name)
        if value is None:
            raise LinkError(f"--auth {spec}: the environment variable {name} is not set")
        return parse_key(value.encode(), source=f"${name}")
    path = Path(spec)
    try:
        mode = path.stat().st_mode
        data = path.read_bytes()
    except OSError as exc:
        raise DataFileError(f"cannot read the key file: {exc.strerror}", source=spec) from None
    if mode & (stat.S_IRWXG | stat.S_IRWXO):
        problem = (
            f"the key file is open to group or others (mode {stat.S_IMODE(mode):03o}): "
            f"anyone who can read it can command the robot; run chmod 600 {spec}"
        )
        if not insecure_ok:
            raise DataFileError(f"{problem} (or pass --insecure-key-ok)", source=spec)
        warnings.warn(f"{spec}: {problem}", HandymanWarning, stacklevel=2)
    return parse_key(data, source=spec)


def write_key(path: str, key: bytes, *, overwrite: bool = False) -> None:
    """Write ``key`` as hex to a new file only its owner can read (mode 0600).

    Raises:
        DataFileError: the file exists (unless ``overwrite``) or cannot be written.
    """
    flags = os.O_WRONLY | os.O_CREAT | (os.O_TRUNC if overwrite else os.O_EXCL)
    try:
        fd = os.open(path, flags, 0o600)
    except FileExistsError:
        raise DataFileError("exists; pass --force to replace it", source=path) from None
    except OSError as exc:
        raise DataFileError(f"cannot write the key file: {exc.strerror}", source=path) from None
    with os.fdopen(fd, "w", encoding="ascii") as f:
        os.fchmod(f.fileno(), 0o600)  # O_TRUNC keeps an old file's mode
        f.write(key.hex() + "\n")
