"""A byte-level CyberGlove on a pseudo-terminal, replaying any glove source.

:class:`EmulatorCore` is the glove's logic without I/O: command bytes in, reply bytes out,
one data frame per sample. :class:`GloveEmulator` runs it in a thread on the master side of
a ``pty.openpty()`` pair; drivers open the slave path (:attr:`GloveEmulator.port`) as if it
were ``/dev/ttyUSB0``. ``handyman glove emulate`` is the command-line front end.

Implemented commands (``docs/glove.md`` has the table): ``G``, ``S``, ``^c`` and 0x03,
``^I``/``^R``, ``?S ?N ?U ?D ?F ?G ?T``, ``N n``, ``U b``, ``D b``, ``F b``, ``T w1 w2``; the
set commands ``B L J W Q`` (one byte) and ``K M P`` (three bytes) are acknowledged and have
no effect. Any other byte is ignored, as is a query for another letter.

Faults (:class:`Faults`) are drawn per frame from a seeded generator, and every injected
fault is logged in :attr:`EmulatorCore.log` so tests know which frames were broken. A
glove pulled from its interface unit or switched off and back on is played from outside,
at any moment, with :meth:`GloveEmulator.unplug`/:meth:`~GloveEmulator.replug` and
:meth:`~GloveEmulator.mute`/:meth:`~GloveEmulator.unmute`.
"""

from __future__ import annotations

import array
import contextlib
import fcntl
import os
import pty
import select
import termios
import threading
import time
import tty
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, fields
from types import TracebackType

import numpy as np

from ...core.frame import PLUGGED_BIT, GloveFrame
from ...core.sensors import RAW_MAX, RAW_MIN, SENSORS_22
from ...errors import GloveError
from .protocol import (
    ERROR_GLOVE_UNPLUGGED,
    ERROR_SAMPLE,
    FrameLayout,
    Mode,
    decode_sample_period,
    encode_frame,
    encode_sample_period,
)

__all__ = ["EmulatorCore", "Faults", "GloveEmulator"]

# Argument bytes after each command letter the emulator understands.
_ARGS: dict[int, int] = {
    **{ord(c): 0 for c in "GS"},
    0x03: 0,
    ord("^"): 1,
    ord("?"): 1,
    **{ord(c): 1 for c in "NUDFBLJWQ"},
    **{ord(c): 3 for c in "KMP"},
    ord("T"): 4,
}
_ACK_ONLY = frozenset(b"BLJWQKMP")
GARBAGE_MAX = 8  # bytes in one garbage burst
# s the slave's input queue must stay empty before the port closes: bytes still in the
# kernel's flip buffer are not counted, and a host descheduled on a loaded machine leaves
# them there for a while.
DRAIN_QUIET = 0.25
DRAIN_LIMIT = 3.0  # s, longest wait for the host to read before closing anyway


@dataclass(frozen=True)
class Faults:
    """Faults to inject, per data frame.

    Attributes:
        garbage: probability of a burst of 1..8 random bytes before the frame.
        drop: probability that one byte of the frame is lost.
        zero: probability that one sensor byte is sent as 0x00.
        sample_error: probability that the frame carries ``e s``.
        from_frame: the four faults above hit frames from this one on ...
        to_frame: ... up to, not including, this one (None: to the end).
        unplug_after: from this frame on, every reply is ``e g`` (glove pulled out of the
            interface unit).
        mute_after: from this frame on, the glove sends nothing (a read timeout).
        hangup_after: after this many frames the port closes (the cable is pulled).
        freeze_after: from this frame on the glove repeats the values of the frame before
            (a stuck glove or driver), while the source moves on ...
        freeze_frames: ... for this many frames (None: to the end).
        rail_after: from this frame on, sensor ``rail_sensor`` (None: every sensor) reads
            ``rail_value`` (a saturated sensor) ...
        rail_frames: ... for this many frames (None: to the end).
        rail_value: the rail: 1 or 254 (the smallest and largest counts a glove sends).
        rail_sensor: 0-based wire position of the saturated sensor; None: all of them.
        seed: seed of the fault generator.
    """

    garbage: float = 0.0
    drop: float = 0.0
    zero: float = 0.0
    sample_error: float = 0.0
    from_frame: int = 0
    to_frame: int | None = None
    unplug_after: int | None = None
    mute_after: int | None = None
    hangup_after: int | None = None
    freeze_after: int | None = None
    freeze_frames: int | None = None
    rail_after: int | None = None
    rail_frames: int | None = None
    rail_value: int = RAW_MAX
    rail_sensor: int | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("garbage", "drop", "zero", "sample_error"):
            p = getattr(self, name)
            if not 0.0 <= p <= 1.0:
                raise ValueError(f"fault {name} is a probability in [0, 1], got {p}")
        for name in (
            "from_frame",
            "to_frame",
            "unplug_after",
            "mute_after",
            "hangup_after",
            "freeze_after",
            "freeze_frames",
            "rail_after",
            "rail_frames",
        ):
            n = getattr(self, name)
            if n is not None and n < 0:
                raise ValueError(f"fault {name} is a frame count >= 0, got {n}")
        if self.rail_sensor is not None and not 0 <= self.rail_sensor < len(SENSORS_22):
            raise ValueError(
                f"fault rail_sensor is a wire position in 0..{len(SENSORS_22) - 1}, "
                f"got {self.rail_sensor}"
            )
        if self.rail_value not in (RAW_MIN, RAW_MAX):
            raise ValueError(f"fault rail_value is {RAW_MIN} or {RAW_MAX}, got {self.rail_value}")

    def hits(self, k: int) -> bool:
        """Frame ``k`` lies in [from_frame, to_frame), where the random faults strike."""
        return k >= self.from_frame and (self.to_frame is None or k < self.to_frame)

    @staticmethod
    def _within(k: int, after: int | None, frames: int | None) -> bool:
        return after is not None and k >= after and (frames is None or k < after + frames)

    def frozen(self, k: int) -> bool:
        """Frame ``k`` repeats the values before the freeze."""
        return self._within(k, self.freeze_after, self.freeze_frames)

    def railed(self, k: int) -> bool:
        """Frame ``k`` has the saturated sensor(s) at the rail."""
        return self._within(k, self.rail_after, self.rail_frames)

    @classmethod
    def parse(cls, spec: str) -> Faults:
        """Faults from ``"garbage=0.05,drop=0.01,unplug-after=200,seed=3"`` (``-`` or ``_``).

        Raises:
            ValueError: an unknown fault name or a bad value.
        """
        known = {f.name: f for f in fields(cls)}
        values: dict[str, float | int] = {}
        for item in filter(None, (part.strip() for part in spec.split(","))):
            name, sep, text = item.partition("=")
            key = name.strip().replace("-", "_")
            if not sep or key not in known:
                names = ", ".join(k.replace("_", "-") for k in known)
                raise ValueError(f"bad fault {item!r}: expected NAME=VALUE with NAME in {names}")
            try:
                values[key] = float(text) if known[key].type == "float" else int(text)
            except ValueError:
                raise ValueError(f"bad value in fault {item!r}") from None
        return cls(**values)  # type: ignore[arg-type]


class EmulatorCore:
    """The glove's side of the protocol, without I/O.

    Args:
        frames: the samples to send, in order (values are clipped to 1..254: a glove
            never sends 0 or 255).
        sensors: sensors fitted (22 or 18); frames must have this many values.
        rate: initial sampling rate in Hz (until a ``T`` command sets another).
        faults: faults to inject.

    Raises:
        GloveError: ``faults.rail_sensor`` is not one of the ``sensors``.

    Attributes:
        streaming: ``S`` was received and no ``^c`` since.
        period: sample period in seconds (0 = as fast as possible).
        state: ``"ok"``, ``"mute"`` (sends nothing), ``"hangup"`` (the port must close) or
            ``"ended"`` (the source ran out; the port must close).
        unplugged: set from outside: the glove is out of its interface unit (frames are
            ``e g`` replies, ``?G`` says so) until it is cleared.
        muted: set from outside: the glove is off: it hears and sends nothing (and takes
            no samples from its source) until it is cleared.
        sent: data frames sent (including broken ones).
        log: (frame index, fault name) for every injected fault.
        ignored: command bytes ignored (unknown commands).
    """

    def __init__(
        self,
        frames: Iterable[GloveFrame],
        *,
        sensors: int = 22,
        rate: float = 90.0,
        faults: Faults | None = None,
    ) -> None:
        self._frames: Iterator[GloveFrame] = iter(frames)
        self.fitted = sensors
        self.faults = faults or Faults()
        if self.faults.rail_sensor is not None and self.faults.rail_sensor >= sensors:
            # Faults checks 0..21 alone; the sensor count is only known here.
            raise GloveError(
                f"fault rail-sensor={self.faults.rail_sensor} is past this glove's "
                f"{sensors} sensors"
            )
        self._rng = np.random.default_rng(self.faults.seed)
        self._cmd = bytearray()
        self._default_period = 1.0 / rate
        self.log: list[tuple[int, str]] = []
        self.sent = 0
        self.ignored = 0
        self.state = "ok"
        self.unplugged = False
        self.muted = False
        self._last = bytes([RAW_MIN]) * sensors
        self._reset()

    def _reset(self) -> None:
        self.sensors = self.fitted
        self.status_on = False
        self.timestamp_on = False
        self.filter_on = False
        self.period = self._default_period
        self._period_words = encode_sample_period(1.0 / self._default_period)[1:]
        self.streaming = False

    def layout(self, mode: Mode) -> FrameLayout:
        """The frame layout the current settings give in ``mode`` ("stream"/"poll")."""
        return FrameLayout(self.sensors, mode, self.status_on, self.timestamp_on)

    def receive(self, data: bytes) -> bytes:
        """Handle command bytes from the host; returns the bytes to send back."""
        if self.muted:
            return b""
        self._cmd += data
        out = bytearray()
        while self._cmd and self.state == "ok":
            letter = self._cmd[0]
            if letter not in _ARGS:
                del self._cmd[0]
                self.ignored += 1
                continue
            n = 1 + _ARGS[letter]
            if len(self._cmd) < n:
                break
            args = bytes(self._cmd[1:n])
            del self._cmd[:n]
            out += self._command(letter, args)
        return bytes(out) if self.state == "ok" else b""

    def _command(self, letter: int, args: bytes) -> bytes:
        c = bytes([letter])
        if c == b"G":
            return self.sample("poll")
        if c == b"S":
            self.streaming = True
            return b""
        if letter == 0x03 or (c == b"^" and args == b"c"):
            self.streaming = False
            return b""
        if c == b"^":
            if args in (b"I", b"R"):
                self._reset()
                return b"^" + args + b"\r\n\x00"
            return b""
        if c == b"?":
            return self._query(args)
        value = args[0] if args else 0
        if c == b"N":
            if not 1 <= value <= self.fitted:
                return b""  # a glove cannot send more sensors than it has
            self.sensors = value
        elif c == b"U":
            self.status_on = bool(value)
        elif c == b"D":
            self.timestamp_on = bool(value)
        elif c == b"F":
            self.filter_on = bool(value)
        elif c == b"T":
            self.period = decode_sample_period(args)
            self._period_words = args
        elif letter not in _ACK_ONLY:
            return b""
        return c + b"\x00"

    @property
    def pulled_out(self) -> bool:
        """The ``unplug_after`` fault has struck: the glove is out of its interface unit."""
        after = self.faults.unplug_after
        return after is not None and self.sent >= after

    def _query(self, args: bytes) -> bytes:
        x = args[:1]
        plugged = not (self.unplugged or self.pulled_out)
        value = {
            b"S": bytes([self.fitted]),
            b"N": bytes([self.sensors]),
            b"U": bytes([self.status_on]),
            b"D": bytes([self.timestamp_on]),
            b"F": bytes([self.filter_on]),
            b"G": bytes([0x03 if plugged else 0x01]),
            b"T": self._period_words,
        }.get(x)
        return b"" if value is None else b"?" + x + value + b"\x00"

    def _unplugged_reply(self, layout: FrameLayout) -> bytes:
        """The ``e g`` reply that takes the place of the next frame."""
        self.log.append((self.sent, "unplug"))
        self.sent += 1
        return encode_frame(layout, self._last[: layout.sensors], errors=ERROR_GLOVE_UNPLUGGED)

    def sample(self, mode: Mode) -> bytes:
        """The next data frame as bytes, with faults applied ("" once muted or ended)."""
        f = self.faults
        k = self.sent
        if f.hangup_after is not None and k >= f.hangup_after:
            self.state = "hangup"
        elif f.mute_after is not None and k >= f.mute_after:
            self.state = "mute"
        if self.state != "ok":
            return b""
        layout = self.layout(mode)
        if self.pulled_out:
            return self._unplugged_reply(layout)
        if self.muted:
            return b""  # switched off: no sample, and the source waits
        try:
            frame = next(self._frames)  # the operator moves on whatever the glove does
        except StopIteration:
            self.state = "ended"
            return b""
        if self.unplugged:
            return self._unplugged_reply(layout)
        values = np.clip(frame.values, RAW_MIN, RAW_MAX).astype(np.uint8).tobytes()
        if f.frozen(k):
            values = self._last
            self.log.append((k, "freeze"))
        elif f.railed(k):
            railed = bytearray(values)
            for i in range(len(railed)) if f.rail_sensor is None else (f.rail_sensor,):
                railed[i] = f.rail_value
            values = bytes(railed)
            self.log.append((k, "rail"))
        self._last = values
        status = PLUGGED_BIT | (frame.status or 0) | (0x02 if frame.button else 0)
        if not f.hits(k):
            self.sent += 1
            return encode_frame(layout, values[: layout.sensors], status=status)
        rng = self._rng
        errors = b""
        if rng.random() < f.sample_error:
            errors = ERROR_SAMPLE
            self.log.append((k, "sample_error"))
        data = bytearray(
            encode_frame(layout, values[: layout.sensors], status=status, errors=errors)
        )
        if rng.random() < f.zero:
            data[1 + int(rng.integers(layout.sensors))] = 0
            self.log.append((k, "zero"))
        if rng.random() < f.drop:
            del data[int(rng.integers(len(data)))]
            self.log.append((k, "drop"))
        if rng.random() < f.garbage:
            burst = rng.integers(0, 256, size=int(rng.integers(1, GARBAGE_MAX + 1)))
            data[:0] = burst.astype(np.uint8).tobytes()
            self.log.append((k, "garbage"))
        self.sent += 1
        return bytes(data)


class GloveEmulator:
    """:class:`EmulatorCore` serving a pseudo-terminal from a background thread.

    Use as a context manager (or ``start()``/``stop()``); open :attr:`port` with any serial
    driver. When the source ends, or a ``hangup_after`` fault fires, the emulator closes the
    pty master, which a driver sees as an unplugged cable.

    Args:
        frames: the samples to send.
        sensors: sensors fitted (22 or 18).
        rate: initial sampling rate, Hz.
        faults: faults to inject.
        link: optional path of a symlink to the pty (like ``socat``'s ``link=``).
    """

    def __init__(
        self,
        frames: Iterable[GloveFrame],
        *,
        sensors: int = 22,
        rate: float = 90.0,
        faults: Faults | None = None,
        link: str | None = None,
    ) -> None:
        self.core = EmulatorCore(frames, sensors=sensors, rate=rate, faults=faults)
        self.link = link
        self._master = self._slave = -1
        self.port = ""
        self._stop = threading.Event()
        self.finished = threading.Event()
        self.error: BaseException | None = None
        self._thread: threading.Thread | None = None
        self._fd_lock = threading.Lock()

    def start(self) -> GloveEmulator:
        """Open the pty and start serving; returns self."""
        self._master, self._slave = pty.openpty()
        tty.setraw(self._slave)  # no echo, no line editing, no signals from 0x03
        os.set_blocking(self._master, False)
        self.port = os.ttyname(self._slave)
        if self.link:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(self.link)
            os.symlink(self.port, self.link)
        self._thread = threading.Thread(target=self._serve, name="glove-emulator", daemon=True)
        self._thread.start()
        return self

    def _serve(self) -> None:
        core = self.core
        out = bytearray()
        next_tick: float | None = None
        try:
            while not self._stop.is_set():
                now = time.monotonic()
                wait = 0.02 if next_tick is None else min(0.02, max(0.0, next_tick - now))
                writers = [self._master] if out else []
                readable, _, _ = select.select([self._master], writers, [], wait)
                if readable:
                    with contextlib.suppress(BlockingIOError):
                        out += core.receive(os.read(self._master, 4096))
                now = time.monotonic()
                if core.streaming and core.state == "ok":
                    if next_tick is None or now - next_tick > 0.5:  # (re)start, or far behind
                        next_tick = now
                    while now >= next_tick and core.state == "ok":
                        out += core.sample("stream")
                        next_tick += core.period
                        if core.period <= 0:
                            break
                else:
                    next_tick = None
                if out:
                    with contextlib.suppress(BlockingIOError):
                        del out[: os.write(self._master, out)]
                if core.state in ("hangup", "ended") and not out:
                    self._let_host_read()
                    break
        except Exception as exc:  # the pty went away, or the source failed: report, stop
            self.error = exc
            with contextlib.suppress(OSError):  # frames made before a source failure go out
                self._flush(out)
                self._let_host_read()
        finally:
            self._close_master()
            self.finished.set()

    def _flush(self, out: bytearray) -> None:
        """Write what is queued (within DRAIN_LIMIT)."""
        deadline = time.monotonic() + DRAIN_LIMIT
        while out and not self._stop.is_set() and time.monotonic() < deadline:
            select.select([], [self._master], [], 0.02)
            with contextlib.suppress(BlockingIOError):
                del out[: os.write(self._master, out)]

    def _let_host_read(self) -> None:
        """Wait until the host has read what was sent: closing the master discards bytes
        still queued for the slave. The queue must stay empty for DRAIN_QUIET (bytes in
        the kernel's flip buffer are not counted yet); gives up after DRAIN_LIMIT."""
        start = quiet_since = time.monotonic()
        queued = array.array("i", [0])
        while not self._stop.is_set():
            now = time.monotonic()
            fcntl.ioctl(self._slave, termios.TIOCINQ, queued)
            if queued[0]:
                quiet_since = now
            elif now - quiet_since >= DRAIN_QUIET or now - start >= DRAIN_LIMIT:
                return
            time.sleep(0.005)

    def _close_master(self) -> None:
        with self._fd_lock:
            if self._master >= 0:
                os.close(self._master)
                self._master = -1

    def unplug(self) -> None:
        """Pull the glove out of its interface unit: frames become ``e g`` replies."""
        self.core.unplugged = True

    def replug(self) -> None:
        """Plug the glove back in."""
        self.core.unplugged = False

    def mute(self) -> None:
        """Switch the glove off: it answers nothing (the port stays open)."""
        self.core.muted = True

    def unmute(self) -> None:
        """Switch the glove back on (with the settings it had)."""
        self.core.muted = False

    def wait(self, timeout: float | None = None) -> bool:
        """Block until the emulator has finished (source end, hangup); False on timeout."""
        return self.finished.wait(timeout)

    def stop(self) -> None:
        """Stop serving and release the pty (and the link)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        self._close_master()
        if self._slave >= 0:
            os.close(self._slave)
            self._slave = -1
        if self.link:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(self.link)

    def __enter__(self) -> GloveEmulator:
        return self.start()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()
