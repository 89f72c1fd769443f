"""Headless snapshots of the simulated hand: MuJoCo's offscreen renderer → PNG files.

Rendering runs on the CPU through Mesa (``MUJOCO_GL=egl``, or ``osmesa``); a 480×360
frame costs tens of milliseconds and the first one (the GL context) more
(``docs/hand.md``), so this is for key frames and a low-rate live view, not video.
:class:`RenderWorker` renders on its own thread from a copy of the simulation state, so
a 1 kHz loop that asks for a picture only pays for the copy. PNGs are written with the
standard library (zlib), so no imaging package is needed.
"""

from __future__ import annotations

import contextlib
import os
import queue
import struct
import threading
import zlib
from concurrent.futures import Future
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ...errors import HandymanError
from .._closing import Closing

__all__ = ["Camera", "RenderWorker", "Snapshotter", "encode_png", "yield_to_the_robot"]

#: The cameras ``scene.xml`` defines.
Camera = str

#: A quick picture's multisamples and segments around and along a round shape (MuJoCo's
#: defaults are 4, 28 and 16): software rendering's cost is mostly antialiasing, shadows
#: and triangles, while a capsule still reads as one at 12 segments.
_QUICK_SHAPES = (0, 12, 8)


def encode_png(image: NDArray[np.uint8]) -> bytes:
    """PNG bytes of an RGB image ``(height, width, 3)`` (8-bit, no interlace)."""
    img = np.ascontiguousarray(image, dtype=np.uint8)
    if img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"expected an RGB image (height, width, 3), got shape {img.shape}")
    height, width = img.shape[:2]
    # Filter type 0 (none) in front of every row.
    raw = np.concatenate([np.zeros((height, 1), np.uint8), img.reshape(height, -1)], axis=1)

    def chunk(kind: bytes, body: bytes) -> bytes:
        crc = zlib.crc32(kind + body) & 0xFFFFFFFF
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", crc)

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw.tobytes(), 6))
        + chunk(b"IEND", b"")
    )


class Snapshotter(Closing):
    """Renders a model's scene offscreen; use it as a context manager (frees the GL context).

    Args:
        model: the ``mujoco.MjModel``.
        width, height: image size in pixels (at most the model's offscreen buffer,
            640×480 for ``scene.xml``).
        quick: draw without antialiasing, shadows and reflections, with coarser round
            shapes: about a fifth of the CPU of a full picture in software (``docs/hand.md``,
            "The live page"), for the live page, which shares the robot's cores, and for
            a whole session's video; the slave's key snapshots keep the full look.

    Raises:
        HandymanError: no OpenGL backend could be started (set ``MUJOCO_GL=egl`` or
            ``MUJOCO_GL=osmesa`` and install Mesa's EGL or OSMesa library).
    """

    def __init__(
        self, model: Any, width: int = 480, height: int = 360, quick: bool = False
    ) -> None:
        from .sim import import_mujoco

        mujoco = import_mujoco()
        self.width, self.height = width, height
        # The context reads the samples and the round shapes' segments when it is made.
        quality = model.vis.quality
        kept = quality.offsamples, quality.numslices, quality.numstacks
        if quick:
            quality.offsamples, quality.numslices, quality.numstacks = _QUICK_SHAPES
        try:
            self._renderer = mujoco.Renderer(model, height=height, width=width)
        except Exception as exc:  # GL backends fail with assorted exception types
            raise HandymanError(
                f"cannot start offscreen rendering ({exc}); set MUJOCO_GL=egl or "
                "MUJOCO_GL=osmesa (Debian packages libegl1 / libosmesa6)"
            ) from None
        finally:
            quality.offsamples, quality.numslices, quality.numstacks = kept
        if quick:
            for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
                self._renderer.scene.flags[flag] = False

    def render(self, data: Any, camera: Camera = "front") -> NDArray[np.uint8]:
        """The RGB image ``(height, width, 3)`` of ``data`` seen from ``camera``."""
        try:
            self._renderer.update_scene(data, camera=camera)
        except (ValueError, KeyError) as exc:
            raise HandymanError(f"no camera {camera!r} in the model ({exc})") from None
        image: NDArray[np.uint8] = self._renderer.render()
        return image

    def png(self, data: Any, camera: Camera = "front") -> bytes:
        """PNG bytes of :meth:`render`."""
        return encode_png(self.render(data, camera))

    def write(self, data: Any, path: str | Path, camera: Camera = "front") -> Path:
        """Render ``data`` from ``camera`` into the PNG file ``path``; returns the path."""
        out = Path(path)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_bytes(self.png(data, camera))
        return out

    def close(self) -> None:
        """Free the renderer's GL context."""
        self._renderer.close()


def yield_to_the_robot() -> None:
    """Run the calling thread (and the threads it starts) only on a core nobody else wants.

    Pictures are for a person, the stepping thread is for the robot. On Linux a thread has
    its own scheduling policy, and the offscreen renderer's worker threads (Mesa's, started
    with the GL context from this thread) inherit it. ``SCHED_IDLE`` lets a waking stepping
    thread take the core at once and leaves the renderer the cores' idle time; a nice value
    (+10, where ``SCHED_IDLE`` is not offered) only lowers its share, so a render still held
    a core for whole time slices and the tick's p99 doubled with the pictures on
    (``docs/hand.md``, "The live page").
    """
    try:
        os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
    except (AttributeError, OSError):
        with contextlib.suppress(OSError, AttributeError):
            os.setpriority(os.PRIO_PROCESS, 0, min(19, os.getpriority(os.PRIO_PROCESS, 0) + 10))


def _threads() -> set[int]:
    """This process's thread ids (Linux), or none where ``/proc`` does not list them."""
    try:
        return {int(t) for t in os.listdir("/proc/self/task")}
    except OSError:
        return set()


def _back_to_normal(threads: set[int]) -> None:
    """Give the ``SCHED_IDLE`` threads among ``threads`` the ordinary policy again.

    Idle scheduling is for pictures taken while the robot runs; once it has stopped, the
    pictures still queued must finish, and on a busy machine an idle thread may not run at
    all (a render stuck starting its GL context held a slave's exit past the demo's
    limit). Going back to ``SCHED_OTHER`` needs no privilege.
    """
    idle = getattr(os, "SCHED_IDLE", None)
    if idle is None:
        return
    for tid in threads:
        with contextlib.suppress(OSError):
            if os.sched_getscheduler(tid) == idle:
                os.sched_setscheduler(tid, os.SCHED_OTHER, os.sched_param(0))


class RenderWorker:
    """Renders PNGs on a thread of its own (which owns the GL context).

    :meth:`submit` copies the simulation state (``mj_copyData``) and returns at once; the
    thread renders it and optionally writes the file. MuJoCo releases the GIL
    while it renders, so the caller keeps stepping meanwhile.

    Args:
        model: the ``mujoco.MjModel``.
        width, height: image size in pixels.

    Raises:
        HandymanError: (from :meth:`submit` and :meth:`close`) the renderer could not
            start or a render failed.
    """

    def __init__(self, model: Any, width: int = 480, height: int = 360) -> None:
        from .sim import import_mujoco

        self._mj = import_mujoco()
        self._model = model
        self._size = (width, height)
        self._jobs: queue.Queue[tuple[Any, Camera, Path | None, Future[bytes]] | None] = (
            queue.Queue()
        )
        self._free: list[Any] = []  # MjData buffers to copy into (allocating one costs ~1 ms)
        self._lock = threading.Lock()
        self._error: HandymanError | None = None
        self._older = _threads()  # the render thread and its GL threads are the newer ones
        self._thread = threading.Thread(target=self._run, name="handyman-render", daemon=True)
        self._thread.start()

    def submit(
        self,
        data: Any,
        camera: Camera = "front",
        path: str | Path | None = None,
    ) -> Future[bytes]:
        """Queue a picture of ``data`` as it is now; the future holds the PNG bytes."""
        if self._error is not None:
            raise self._error
        with self._lock:
            copy = self._free.pop() if self._free else None
        if copy is None:
            copy = self._mj.MjData(self._model)
        self._mj.mj_copyData(copy, self._model, data)
        done: Future[bytes] = Future()
        self._jobs.put((copy, camera, None if path is None else Path(path), done))
        return done

    def _run(self) -> None:
        yield_to_the_robot()
        try:
            snap = Snapshotter(self._model, *self._size)
        except HandymanError as exc:
            self._error = exc
            snap = None
        while True:
            job = self._jobs.get()
            if job is None:
                break
            data, camera, path, done = job
            try:
                if snap is None:
                    assert self._error is not None
                    raise self._error
                png = snap.png(data, camera)
                if path is not None:
                    path.parent.mkdir(parents=True, exist_ok=True)
                    path.write_bytes(png)
                done.set_result(png)
            except HandymanError as exc:
                self._error = exc
                done.set_exception(exc)
            except OSError as exc:
                self._error = HandymanError(f"cannot write {path}: {exc.strerror}")
                done.set_exception(self._error)
            finally:
                with self._lock:
                    self._free.append(data)
        if snap is not None:
            snap.close()

    def close(self) -> None:
        """Finish the queued pictures at ordinary priority, then stop the thread and free
        the GL context.

        Raises:
            HandymanError: a picture failed.
        """
        if self._thread.is_alive():
            _back_to_normal(_threads() - self._older)
            self._jobs.put(None)
            self._thread.join()
        if self._error is not None:
            raise self._error
