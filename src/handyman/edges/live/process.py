"""The live page served from a process of its own, for a side with a hard real-time loop.

A page's HTTP service is Python work: parsing each request, building its JSON, answering
(0.6–0.75 ms of CPU an answer on the server's pool of threads, 20 answers a second,
``benchmarks/bench_live_view.py``). In the slave's process that work holds the interpreter lock the
1 kHz stepping thread needs back after every MuJoCo step, so ticks wait for it.
:class:`PageProcess` keeps only the sampler in the side's process: it reads the side
``rate`` times a second on a thread of its own, as :class:`~handyman.edges.live.server.
LiveServer` does, and sends the snapshot (and each new picture) down a pipe to a child
process that serves the page with an ordinary :class:`LiveServer` fed by
:meth:`LiveServer.put`. The pictures are drawn there too: the side sends the simulation's
pose (joint positions and the carriers' poses, a few hundred numbers) and the child
renders its own copy of the scene on a thread at the lowest priority, so neither the
drawing nor the PNG encoding nor a copy of the simulation state is the side's. The child
tells the side when a page asks for pictures, so poses are sent only while someone
watches.

The pipe carries length-prefixed pickles of ``("state", LiveState)`` and ``("pose",
(qpos, mocap_pos, mocap_quat))``; the child answers on its standard output with one
``ready PORT`` or ``error MESSAGE`` line, then ``drawn`` once the first picture is ready
and an ``asked`` line at most twice a second while pictures are asked for. The child
exits when the pipe closes (the side closed the page, or ended).
"""

from __future__ import annotations

import contextlib
import json
import math
import pickle
import signal
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from typing import IO, Any

from ...errors import HandymanError
from .server import LiveServer, check_host, sampling
from .state import LiveState

__all__ = ["PageProcess"]

_HEADER = struct.Struct("<I")  # the length of the pickle that follows
_ASKED_EVERY = 0.5  # s: how often the child says a page asked for pictures
_START = 30.0  # s: the longest the child may take to serve (a loaded machine)


class PageProcess:
    """Serve a side's live page from a child process; the side keeps only the sampler.

    Args:
        role, host, port, rate, frame_rate, size, window, allow_remote, fallback: as
            :class:`~handyman.edges.live.server.LiveServer`'s.
        sample: the side now (called on the sampler thread with its clock reading).
        scene: the MJCF scene to draw the pictures of (poses sent with :meth:`pose`);
            None: no pictures.
        camera: the scene's camera the pictures are drawn from.
        clock: monotonic seconds.

    Raises:
        HandymanError: a non-loopback address without ``allow_remote``, or the child
            cannot serve the address (its one-line reason).
    """

    def __init__(
        self,
        role: str,
        sample: Callable[[float], LiveState],
        *,
        scene: str | None = None,
        camera: str = "front",
        host: str = "127.0.0.1",
        port: int = 0,
        rate: float = 20.0,
        frame_rate: float = 4.0,
        size: tuple[int, int] = (480, 360),
        window: float = 10.0,
        allow_remote: bool = False,
        fallback: bool = False,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        check_host(host, allow_remote)
        served = {  # the child's LiveServer's keyword arguments, as they are
            "host": host,
            "port": port,
            "rate": rate,
            "frame_rate": frame_rate,
            "size": size,
            "window": window,
            "allow_remote": allow_remote,
            "fallback": fallback,
        }
        options = {"role": role, "scene": scene, "camera": camera, "served": served}
        self._clock = clock
        self._send_lock = threading.Lock()
        self._asked = -math.inf
        self._drawn = threading.Event()
        self.sampled = 0  # snapshots sent (the achieved sample rate, for benchmarks)
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "handyman.edges.live.process", json.dumps(options)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
        )
        assert self._proc.stdin is not None and self._proc.stdout is not None
        self._pipe: IO[bytes] = self._proc.stdin
        self._replies: IO[bytes] = self._proc.stdout
        first = _first_line(self._replies, _START).decode(errors="replace").strip()
        kind, _, rest = first.partition(" ")
        if kind != "ready":
            self._proc.kill()
            self._proc.wait()
            self._pipe.close()
            self._replies.close()
            raise HandymanError(
                rest if kind == "error" else f"the live page did not start: {first!r}"
            )
        self._port = int(rest)
        self._host = host
        self._stop = threading.Event()
        self._sample(sample, clock())  # the first snapshot before any request
        self._listener = threading.Thread(target=self._listen, name="live-replies", daemon=True)
        self._sampler = threading.Thread(
            target=self._run, args=(sample, 1.0 / rate), name="live-sampler", daemon=True
        )
        self._listener.start()
        self._sampler.start()

    @property
    def port(self) -> int:
        """The TCP port served."""
        return self._port

    @property
    def url(self) -> str:
        """Where to point a browser."""
        host = f"[{self._host}]" if ":" in self._host else self._host
        return f"http://{host}:{self._port}/"

    @property
    def asked(self) -> float:
        """When (on the clock) a page last asked for a picture, as far as known here."""
        return self._asked

    @property
    def drawn(self) -> bool:
        """The first picture is ready to be served."""
        return self._drawn.is_set()

    def pose(self, qpos: Any, mocap_pos: Any, mocap_quat: Any) -> None:
        """Draw the scene at this pose (MuJoCo's ``qpos``, ``mocap_pos``, ``mocap_quat``)
        as the next picture; a pose not drawn yet when the next comes is skipped."""
        self._send(("pose", (qpos, mocap_pos, mocap_quat)))

    def _send(self, message: tuple[str, Any]) -> None:
        body = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
        with self._send_lock:
            try:
                self._pipe.write(_HEADER.pack(len(body)) + body)
                self._pipe.flush()
            except (BrokenPipeError, ValueError):  # the child is gone (or closed): no page
                self._stop.set()

    def _sample(self, sample: Callable[[float], LiveState], now: float) -> None:
        self._send(("state", sample(now)))
        self.sampled += 1

    def _run(self, sample: Callable[[float], LiveState], period: float) -> None:
        for now in sampling(period, self._stop, self._clock):
            self._sample(sample, now)

    def _listen(self) -> None:
        for line in self._replies:
            word = line.strip()
            if word == b"asked":
                self._asked = self._clock()
            elif word == b"drawn":
                self._drawn.set()

    def close(self) -> None:
        """Stop sampling and serving (the child ends when its pipe closes)."""
        self._stop.set()
        if self._sampler.is_alive():
            self._sampler.join(timeout=5)
        with self._send_lock, contextlib.suppress(BrokenPipeError):
            self._pipe.close()
        try:
            self._proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()
        self._listener.join(timeout=5)
        self._replies.close()


def _first_line(stream: IO[bytes], timeout: float) -> bytes:
    """The stream's first line, or b"" if none comes within ``timeout`` seconds."""
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(stream.readline()), daemon=True)
    reader.start()
    reader.join(timeout)
    return got[0] if got else b""


def _read(stream: IO[bytes]) -> tuple[str, Any] | None:
    """The next message on ``stream``, or None at its end."""
    header = stream.read(_HEADER.size)
    if len(header) < _HEADER.size:
        return None
    (size,) = _HEADER.unpack(header)
    body = stream.read(size)
    if len(body) < size:
        return None
    message: tuple[str, Any] = pickle.loads(body)  # from the parent process only
    return message


class _Latest:
    """The newest pose to draw: a slot the reader fills and the drawing thread empties."""

    def __init__(self) -> None:
        self._cond = threading.Condition()
        self._pose: Any = None
        self._closed = False

    def put(self, pose: Any) -> None:
        with self._cond:
            self._pose = pose
            self._cond.notify()

    def close(self) -> None:
        with self._cond:
            self._closed = True
            self._cond.notify()

    def take(self) -> Any:
        """The newest pose not drawn yet (waits for one); None once closed."""
        with self._cond:
            while self._pose is None and not self._closed:
                self._cond.wait()
            pose, self._pose = self._pose, None
            return None if self._closed else pose


def _draw(
    scene: str, camera: str, size: tuple[int, int], poses: _Latest, show: Callable[[bytes], None]
) -> None:
    """Draw each pose ``poses`` hands over and ``show`` it (the child's drawing thread)."""
    from ..mujoco.render import Snapshotter, yield_to_the_robot
    from ..mujoco.sim import import_mujoco

    yield_to_the_robot()  # the side's loop shares these cores
    try:
        mj = import_mujoco()
        model = mj.MjModel.from_xml_path(scene)
        data = mj.MjData(model)
        with Snapshotter(model, *size, quick=True) as snap:
            while (pose := poses.take()) is not None:
                data.qpos[:], data.mocap_pos[:], data.mocap_quat[:] = pose
                mj.mj_forward(model, data)
                show(snap.png(data, camera))
    except (HandymanError, ValueError) as exc:  # no GL here, or the scene will not load
        print(f"handyman: live view: no pictures: {exc}", file=sys.stderr, flush=True)


def main(argv: list[str]) -> int:
    """The child: serve the page, fed from standard input, until it closes."""
    # A Ctrl-C at the terminal reaches the whole process group: the side stops, and its
    # closing the pipe is what ends this process.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    options = json.loads(argv[0])
    out = sys.stdout
    tell = threading.Lock()  # the HTTP and drawing threads both write to the side
    latest = b""
    told = -math.inf

    def say(word: str) -> None:
        with tell:
            out.write(word + "\n")
            out.flush()

    def show(png: bytes) -> None:  # on the drawing thread
        nonlocal latest
        if not latest:
            say("drawn")
        latest = png

    def frame() -> bytes:  # on an HTTP thread: a page wants pictures
        nonlocal told
        now = time.monotonic()
        if now - told >= _ASKED_EVERY:
            told = now
            say("asked")
        return latest

    served = options["served"]
    size = (int(served["size"][0]), int(served["size"][1]))  # a JSON list
    try:
        server = LiveServer(
            options["role"],
            None,
            frame if options["scene"] else None,
            **(served | {"size": size}),
        )
    except HandymanError as exc:
        out.write(f"error {exc}\n")
        out.flush()
        return 2
    say(f"ready {server.port}")
    poses = _Latest()
    drawing = None
    if options["scene"]:
        drawing = threading.Thread(
            target=_draw,
            args=(options["scene"], options["camera"], size, poses, show),
            name="live-draw",
            daemon=True,
        )
        drawing.start()
    try:
        while (message := _read(sys.stdin.buffer)) is not None:
            kind, value = message
            if kind == "state":
                server.put(value)
            elif kind == "pose":
                poses.put(value)
    finally:
        poses.close()
        server.close()
        if drawing is not None:
            drawing.join(timeout=5)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
