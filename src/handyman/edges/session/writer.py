"""Writing a session file: one MCAP file, its channels (:mod:`.channels`), metadata and
attachments, written by a background thread so that the loop only hands values over.

:class:`SessionWriter` owns the MCAP writer (one thread only). :class:`Recorder` puts the
loop's values on a queue and converts and writes them on its own thread; when the queue
grows beyond ``behind`` items it says so (a ``/recorder/status`` message, a notice, and the
``handyman.recorder`` metadata at the end): a recorder never falls behind silently, and it
never drops a record.
"""

from __future__ import annotations

import hashlib
import json
import os
import queue
import socket
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ...errors import HandymanError
from .._closing import Closing
from .channels import FORMAT, FORMAT_VERSION, ROS2_SCHEMAS, channel

__all__ = ["Clock", "Recorder", "SessionWriter", "host_clock", "library_attachment"]

#: (topic, log time ns, message, sequence): one record for :meth:`SessionWriter.write`.
Record = tuple[str, int, Any, int]
#: The conversion a recorder runs on its thread: values → records.
Convert = Callable[..., Iterable[Record]]


def _boot_id() -> str:
    try:
        return Path("/proc/sys/kernel/random/boot_id").read_text().strip()
    except OSError:
        return ""


@dataclass(frozen=True)
class Clock:
    """A host's clock on the session time base.

    ``session ns = monotonic ns + offset``. At the start the offset maps the monotonic
    clock onto the host's wall clock (an anchor); merging (:mod:`.merge`) adds the
    estimated offset between the hosts.

    Attributes:
        host: host name.
        boot_id: the kernel's boot id: two processes with the same one share a monotonic
            clock.
        offset: ns added to ``time.monotonic_ns()``.
    """

    host: str
    boot_id: str
    offset: int

    def now(self) -> int:
        """Session time now, in ns."""
        return time.monotonic_ns() + self.offset

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {"host": self.host, "boot_id": self.boot_id, "offset_ns": self.offset}


def host_clock() -> Clock:
    """This host's clock, anchored on its wall clock now."""
    mono = time.monotonic_ns()
    wall = time.time_ns()
    after = time.monotonic_ns()
    return Clock(socket.gethostname(), _boot_id(), wall - (mono + after) // 2)


def library_attachment(text: str) -> tuple[str, str]:
    """(sha256 hex, text) of a gesture library's TOML text, as stored in the file."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest(), text


class SessionWriter(Closing):
    """An MCAP session file being written (one thread only).

    Args:
        path: the file (created or replaced).

    Raises:
        HandymanError: the file cannot be created (one line naming it).
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        from mcap.writer import CompressionType
        from mcap.writer import Writer as McapWriter

        self.path = Path(path)
        try:
            self._file = self.path.open("wb")
        except OSError as exc:
            raise HandymanError(
                f"{self.path}: cannot write the session file ({exc.strerror})"
            ) from None
        self._mcap = McapWriter(self._file, compression=CompressionType.ZSTD)
        self._mcap.start(profile="", library=f"handyman {FORMAT}/{FORMAT_VERSION}")
        self._channels: dict[str, int] = {}
        self._encoders: dict[str, Callable[[Any], bytes]] = {}
        self._schemas: dict[str, int] = {}
        self.counts: dict[str, int] = {}
        self._closed = False

    def _channel_id(self, topic: str) -> int:
        ch = channel(topic)
        if ch.schema not in self._schemas:
            if ch.encoding == "json":
                data = json.dumps(ch.json_schema).encode()
                self._schemas[ch.schema] = self._mcap.register_schema(ch.schema, "jsonschema", data)
            else:
                from mcap_ros2._dynamic import serialize_dynamic

                text = ROS2_SCHEMAS[ch.schema]
                self._schemas[ch.schema] = self._mcap.register_schema(
                    ch.schema, "ros2msg", text.encode()
                )
                self._encoders[ch.schema] = serialize_dynamic(ch.schema, text)[ch.schema]
        cid = self._mcap.register_channel(
            topic, ch.encoding, self._schemas[ch.schema], {"side": ch.side}
        )
        self._channels[topic] = cid
        return cid

    def write(self, topic: str, log_time: int, message: Any, sequence: int = 0) -> None:
        """One message on ``topic`` at ``log_time`` (ns, session base)."""
        cid = self._channels.get(topic)
        if cid is None:
            cid = self._channel_id(topic)
        ch = channel(topic)
        if ch.encoding == "json":
            data = json.dumps(message, separators=(",", ":")).encode()
        else:
            data = self._encoders[ch.schema](message)
        self._mcap.add_message(cid, log_time, data, log_time, sequence)
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def copy(
        self,
        topic: str,
        encoding: str,
        schema: tuple[str, str, bytes],
        log_time: int,
        data: bytes,
        sequence: int,
    ) -> None:
        """Copy a message as read from another session file (merging)."""
        cid = self._channels.get(topic)
        if cid is None:
            name, senc, sdata = schema
            if name not in self._schemas:
                self._schemas[name] = self._mcap.register_schema(name, senc, sdata)
            cid = self._mcap.register_channel(topic, encoding, self._schemas[name], {})
            self._channels[topic] = cid
        self._mcap.add_message(cid, log_time, data, log_time, sequence)
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def metadata(self, name: str, data: dict[str, Any]) -> None:
        """A metadata record; values are stored as JSON text (MCAP keeps strings)."""
        self._mcap.add_metadata(name, {k: json.dumps(v) for k, v in data.items()})

    def attach(self, name: str, media_type: str, data: bytes, log_time: int) -> None:
        """An attachment (the gesture library, for example)."""
        self._mcap.add_attachment(log_time, log_time, name, media_type, data)

    def close(self) -> None:
        """Finish the file (summary and index)."""
        if not self._closed:
            self._closed = True
            self._mcap.finish()
            self._file.close()


_STOP = None  # end of the queue (a picklable sentinel)
_START_TIMEOUT = 30.0  # s for the recorder process to import and open the file


def _serve(writer: SessionWriter, item: tuple[Any, ...]) -> None:
    """One queued item: ``("records", convert, args)`` or ``("call", method, args)``."""
    kind, fn, args = item
    if kind == "records":
        for topic, t, msg, seq in fn(*args):
            writer.write(topic, t, msg, seq)
    else:
        getattr(writer, fn)(*args)


def _child(path: str, conn: Any, done: Any) -> None:
    """The recorder process: write what comes through ``conn`` until the sentinel."""
    writer = SessionWriter(path)
    conn.send("ready")
    error = ""
    try:
        while True:
            item = conn.recv()
            if item is _STOP:
                break
            if not error:
                try:
                    _serve(writer, item)
                except Exception as exc:  # reported to the parent at the end
                    error = f"{type(exc).__name__}: {exc}"
            done.value += 1
    finally:
        writer.close()
        conn.send(error)


class Recorder(Closing):
    """Writes a session file off the loop's thread: the loop only queues values.

    By default the file is written by a process of its own (``process=True``): it has its
    own interpreter, so encoding and compressing never hold up the loop (a thread would
    share the interpreter lock, and a writer thread preempted while holding it stalls the
    loop for a scheduler slice). The loop's cost is pickling the values and a pipe write.

    Args:
        path: the file.
        side: ``"master"`` or ``"slave"`` (in the status messages).
        behind: queued items beyond which the recorder reports it is behind.
        notice: told, in one line, when the recorder falls behind and catches up.
        clock: session time (for the status messages).
        process: write in a process of its own (else a thread of this one).

    Raises:
        HandymanError: the file cannot be created.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        side: str,
        behind: int = 90,
        notice: Callable[[str], None] | None = None,
        clock: Callable[[], int] = time.monotonic_ns,
        process: bool = True,
    ) -> None:
        self.path = Path(path)
        self.side = side
        self.behind = behind
        self.notice = notice
        self.clock = clock
        self.max_backlog = 0
        self.behind_events = 0
        self._is_behind = False
        self._puts = 0
        self._closed = False
        self.error: str | None = None
        if process:
            import multiprocessing as mp

            try:
                self.path.open("wb").close()  # fails here, in one line, if it cannot
            except OSError as exc:
                raise HandymanError(
                    f"{self.path}: cannot write the session file ({exc.strerror})"
                ) from None
            ctx = mp.get_context("spawn")
            self._done = ctx.Value("q", 0, lock=False)
            ours, theirs = ctx.Pipe(duplex=True)
            self._conn = ours
            self._proc = ctx.Process(
                target=_child,
                args=(str(self.path), theirs, self._done),
                daemon=True,
                name=f"handyman-{side}-recorder",
            )
            self._proc.start()
            theirs.close()
            # Started before the loop's first frame: a pipe filled while the process is
            # still importing would block the loop.
            try:
                ready = ours.poll(_START_TIMEOUT) and ours.recv() == "ready"
            except (EOFError, OSError):  # it died while starting
                ready = False
            if not ready:
                self._proc.kill()
                raise HandymanError(
                    f"{self.path}: the recorder process did not start (exit code "
                    f"{self._proc.exitcode}); a program read from standard input cannot "
                    "start it: run it from a file"
                )
            self._send: Callable[[Any], None] = ours.send
            self._thread = None
        else:
            self.writer = SessionWriter(self.path)
            self._queue: queue.SimpleQueue[Any] = queue.SimpleQueue()
            self._done = None
            self._send = self._queue.put
            self._thread = threading.Thread(target=self._run, name="session-recorder", daemon=True)
            self._thread.start()

    @property
    def backlog(self) -> int:
        """Items queued and not yet written."""
        if self._thread is not None:
            return self._queue.qsize()
        return self._puts - int(self._done.value)

    def put(self, convert: Convert, *args: Any) -> int:
        """Queue ``convert(*args)``, run where the file is written; the backlog before.
        ``convert`` and ``args`` must pickle (a module-level function, plain values)."""
        n = self.backlog
        self._queue_item(("records", convert, args))
        if n > self.max_backlog:
            self.max_backlog = n
        if n > self.behind and not self._is_behind:
            self._is_behind = True
            self.behind_events += 1
            self._status("behind", n, f"the {self.side} recorder is {n} records behind")
        elif self._is_behind and n < self.behind // 4:
            self._is_behind = False
            self._status("caught_up", n, f"the {self.side} recorder caught up")
        return n

    def call(self, method: str, *args: Any) -> None:
        """Call the :class:`SessionWriter`'s ``method`` (``metadata``, ``attach``) in order."""
        self._queue_item(("call", method, args))

    def _queue_item(self, item: tuple[Any, ...]) -> None:
        self._puts += 1
        self._send(item)

    def _status(self, event: str, n: int, text: str) -> None:
        msg = {"side": self.side, "event": event, "backlog": n, "message": text}
        self._queue_item(("records", _one, ("/recorder/status", self.clock(), msg)))
        if self.notice is not None:
            self.notice(text)

    def _run(self) -> None:
        while True:
            item = self._queue.get()
            if item is _STOP:
                return
            if self.error is None:
                try:
                    _serve(self.writer, item)
                except Exception as exc:  # reported by close(); the loop must not die here
                    self.error = f"{type(exc).__name__}: {exc}"

    def close(self) -> None:
        """Write everything queued and finish the file.

        Raises:
            HandymanError: a record could not be converted or written.
        """
        if self._closed:
            return
        self._closed = True
        if self._thread is not None:
            self._queue.put(_STOP)
            self._thread.join()
            self.writer.close()
        else:
            self._conn.send(_STOP)
            self.error = self._conn.recv() or None
            self._proc.join()
            self._conn.close()
        if self.error is not None:
            raise HandymanError(f"{self.path}: recording failed: {self.error}")

    def summary(self) -> dict[str, Any]:
        """The ``handyman.recorder.SIDE`` metadata."""
        return {
            "side": self.side,
            "max_backlog": self.max_backlog,
            "behind_threshold": self.behind,
            "behind_events": self.behind_events,
            "dropped": 0,
        }

    def finish(self, clock: Clock, started: int, info: dict[str, Any]) -> None:
        """Write the one-side session metadata and the recorder's, and close the file.

        Args:
            clock: the side's clock (its anchor goes into the file).
            started: when the side began recording (the clock's ns).
            info: what the side says about itself (``handyman.session``'s ``SIDE`` key).
        """
        self.call(
            "metadata",
            "handyman.session",
            {
                "format": FORMAT,
                "version": FORMAT_VERSION,
                "sides": [self.side],
                "clocks": {self.side: {**clock.as_dict(), "method": "anchor"}},
                "started_ns": started,
                "ended_ns": clock.now(),
                self.side: info,
            },
        )
        self.call("metadata", f"handyman.recorder.{self.side}", self.summary())
        self.close()


def _one(topic: str, t: int, msg: Any) -> list[Record]:
    return [(topic, t, msg, 0)]
