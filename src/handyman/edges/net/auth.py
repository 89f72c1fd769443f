"""The authenticated link mode's edges: the wall clock, keys and key files, and the slave's
replay-state file.

Sealing and opening datagrams is pure and lives in :mod:`handyman.core.link.seal` (the
datagram format and the reasoning are there and in ``docs/protocol.md``, "Authenticated
mode"); its names are re-exported here, the module the command line and the loops use,
with :class:`Sealer` taking its first sequence number from the wall clock by default.
"""

from __future__ import annotations

import os
import stat
import time
import warnings
from pathlib import Path

from ...core.link.seal import (
    CHECKPOINT_EVERY,
    CONTEXT,
    DATAGRAM_SIZE,
    DEFAULT_WINDOW,
    MAX_KEY_BYTES,
    MIN_KEY_BYTES,
    SEQUENCE_BYTES,
    TAG_BYTES,
    AuthStats,
    Opened,
    Opener,
    Rejected,
    SealedSender,
)
from ...core.link.seal import Sealer as _PureSealer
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

KEY_ENV = "HANDYMAN_LINK_KEY"
#: Seconds before its own start from which a slave still accepts a master session's start
#: (:func:`session_floor`): for clock offsets between machines (NTP keeps them to
#: milliseconds). Small, because a recording of a session that began within it could be
#: replayed into the slave before the real master speaks.
START_GRACE = 1.0
_MAX_SEQUENCE = (1 << (8 * SEQUENCE_BYTES)) - 1


def sequence_now() -> int:
    """The wall clock in microseconds since 1970: where a new master session starts."""
    return time.time_ns() // 1000


def session_floor(grace: float = START_GRACE) -> int:
    """The :class:`Opener` floor for a slave starting now: sessions begun up to ``grace``
    seconds ago are accepted, any earlier one (or a recording of it) is stale."""
    return max(0, sequence_now() - round(grace * 1e6))


class Sealer(_PureSealer):
    """:class:`handyman.core.link.seal.Sealer` whose first sequence number defaults to the
    wall clock (:func:`sequence_now`): what a new master session starts at."""

    def __init__(self, key: bytes, first_sequence: int | None = None) -> None:
        super().__init__(key, sequence_now() if first_sequence is None else first_sequence)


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
