"""The demo's animation: the simulated hand as the live slave moved it, pictured every
``1/fps`` s of glove time with what the master did on that frame drawn beside it.

The live slave keeps the scene's poses (``handyman slave --poses``,
:mod:`handyman.edges.mujoco.poses`) on its own clock. :func:`pose_glove_times` puts them
on the glove's clock through the master's send times (both processes read the same
monotonic clock), and :func:`animation_plan` picks, for every picture, the master's frame
and the hand's latest pose at that glove time: the picture shows the hand a person
watching the slave saw while the master sent that frame. :func:`render_animation` renders
the poses headless, draws the master's view beside each
(:func:`handyman.apps.report.animation.compose_frame`), writes the MP4 and a strip of key
moments and describes them in ``animation.json``.

Rendering (tens of milliseconds a picture on a CPU) runs in a process of its own
(:class:`AnimationProcess`, ``python -m handyman.apps.demo.animation``, niced) while the
demo replays the frames offline and draws the report, so it overlaps them instead of
adding to them.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ...errors import HandymanError
from ..report.animation import (
    PANEL_WIDTH,
    AnimationFrame,
    VideoWriter,
    compose_frame,
    frame_caption,
    write_strip,
)

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from ..experiments import Trace

__all__ = [
    "ANIMATION_FPS",
    "ANIMATION_SIZE",
    "AnimationProcess",
    "KeyFrames",
    "animation_plan",
    "pose_glove_times",
    "render_animation",
    "render_poses",
]

#: Pictures per second of glove time.
ANIMATION_FPS = 10.0
#: (width, height) of the hand's picture; with the panel the frame is 544×240 (16-aligned).
ANIMATION_SIZE = (320, 240)
#: A master state shorter than this (s) gets no picture in the strip (a passing state).
STRIP_MIN_S = 0.6
#: At most this many pictures in the strip.
STRIP_MAX = 12
#: The animation process's input, in the report folder (removed once rendered).
INPUT_NAME = "animation-input.npz"


def pose_glove_times(
    pose_t: NDArray[np.float64],
    slave_start: float,
    send_wall: NDArray[np.float64],
    glove_t: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Glove time of each pose: ``pose_t`` (k,) on the slave's clock (s since
    ``slave_start``, monotonic) placed between the master's send times ``send_wall`` (n,)
    of the frames at ``glove_t`` (n,), linearly; before the first frame and after the
    last it is clipped to them."""
    return np.interp(slave_start + np.asarray(pose_t), send_wall, glove_t)


def animation_plan(
    trace: Trace, pose_glove: NDArray[np.float64], fps: float = ANIMATION_FPS
) -> tuple[list[AnimationFrame], NDArray[np.intp]]:
    """One picture every ``1/fps`` s of the trace's glove time: the master's frame at that
    time (:class:`AnimationFrame`) and the index of the hand's latest pose by then
    (``pose_glove`` (k,) from :func:`pose_glove_times`; the first pose before any)."""
    if len(trace) == 0 or len(pose_glove) == 0:
        return [], np.zeros(0, dtype=np.intp)
    grid = np.arange(trace.t[0], trace.t[-1] + 1e-9, 1.0 / fps)  # (m,)
    at = np.clip(np.searchsorted(trace.t, grid + 1e-9, side="right") - 1, 0, len(trace) - 1)
    pose = np.clip(np.searchsorted(pose_glove, grid + 1e-9, side="right") - 1, 0, None)
    frames = [
        AnimationFrame(
            t=float(g),
            label=str(trace.labels[i]),
            gesture=trace.gestures[i],
            state=trace.states[i],
            manipulation=trace.manipulation[i],
            task=tuple(float(v) for v in trace.sent[i]),
        )
        for g, i in zip(grid.tolist(), at.tolist(), strict=True)
    ]
    return frames, pose.astype(np.intp)


def render_poses(
    qpos: Iterable[NDArray[np.float64]],
    size: tuple[int, int] = ANIMATION_SIZE,
    camera: str = "front",
) -> Iterator[NDArray[np.uint8]]:
    """A picture ``(h, w, 3)`` of the shipped scene in each pose (``qpos`` rows).

    Raises:
        HandymanError: MuJoCo missing, no offscreen rendering, or a pose of another size.
    """
    from ...core.hand.model import scene_path
    from ...edges.mujoco.render import Snapshotter
    from ...edges.mujoco.sim import import_mujoco

    mujoco = import_mujoco()
    model = mujoco.MjModel.from_xml_path(str(scene_path()))
    data = mujoco.MjData(model)
    # The quick look: a whole session's pictures on a CPU; the slave's snapshots keep
    # the full one.
    with Snapshotter(model, *size, quick=True) as snap:
        for row in qpos:
            if row.shape != (model.nq,):
                raise HandymanError(f"a pose of {row.shape} values; the scene has {model.nq}")
            data.qpos[:] = row
            mujoco.mj_forward(model, data)
            yield snap.render(data, camera).copy()


@dataclass
class _Held:
    """The state being shown: its best picture so far, when it began, its last time."""

    frame: AnimationFrame
    picture: NDArray[np.uint8]
    start: float
    last: float
    score: float


@dataclass
class KeyFrames:
    """The strip's pictures, chosen as the animation goes: one per master state (with
    its manipulation type) held at least :data:`STRIP_MIN_S`: in a manipulation the
    picture where the commanded DoF is furthest from the grasp pose, else the state's
    last picture. At most :data:`STRIP_MAX`."""

    pictures: list[NDArray[np.uint8]]
    frames: list[AnimationFrame]
    _held: _Held | None = None

    @classmethod
    def empty(cls) -> KeyFrames:
        """No pictures yet."""
        return cls([], [])

    def add(self, frame: AnimationFrame, picture: NDArray[np.uint8]) -> None:
        """Take one rendered frame."""
        score = _displacement(frame)
        held = self._held
        if held is not None and held.frame.master == frame.master:
            held.last = frame.t
            if frame.manipulation is None or score > held.score:
                held.frame, held.picture, held.score = frame, picture, score
            return
        self.close()
        self._held = _Held(frame, picture, frame.t, frame.t, score)

    def close(self) -> None:
        """End the current state (at the end of the animation)."""
        held, self._held = self._held, None
        if held is None or len(self.frames) >= STRIP_MAX:
            return
        if held.last - held.start >= STRIP_MIN_S or not self.frames:
            self.frames.append(held.frame)
            self.pictures.append(held.picture)


def _displacement(frame: AnimationFrame) -> float:
    """|task position| of the frame's manipulation type (0 outside a manipulation)."""
    if frame.manipulation is None:
        return 0.0
    from ...core.vocabulary import Dof

    return abs(frame.task[list(Dof).index(Dof(frame.manipulation))])


def render_animation(
    frames: Sequence[AnimationFrame],
    qpos: NDArray[np.float64],
    out: Path,
    fps: float = ANIMATION_FPS,
    size: tuple[int, int] = ANIMATION_SIZE,
) -> dict[str, Any]:
    """Write ``animation.mp4`` (each of ``frames`` with its pose, ``qpos`` (m, nq)),
    ``animation-strip.png`` and ``animation.json`` into ``out``; returns what
    ``animation.json`` holds (files and their sizes, frames, fps, size, the strip's
    captions in glove time, the wall and CPU time spent).

    Raises:
        HandymanError: no frames, or rendering or encoding failed.
    """
    if not frames or len(frames) != len(qpos):
        raise HandymanError(
            f"the animation needs one pose per frame ({len(frames)} frames, {len(qpos)} poses)"
        )
    t0, cpu0 = time.monotonic(), time.process_time()
    video = out / "animation.mp4"
    keys = KeyFrames.empty()
    with VideoWriter(video, fps) as writer:
        for frame, picture in zip(frames, render_poses(qpos, size), strict=True):
            writer.append(compose_frame(picture, frame))
            keys.add(frame, picture)
        keys.close()
    strip = write_strip(
        out / "animation-strip.png", keys.pictures, [frame_caption(f) for f in keys.frames]
    )
    info = {
        "file": video.name,
        "bytes": video.stat().st_size,
        "frames": writer.frames,
        "fps": fps,
        "size": [size[0] + PANEL_WIDTH, size[1]],
        "glove_from": frames[0].t,
        "glove_to": frames[-1].t,
        "strip": {
            "file": strip.name,
            "bytes": strip.stat().st_size,
            "captions": [{"t": f.t, "caption": frame_caption(f)} for f in keys.frames],
        },
        "wall_s": time.monotonic() - t0,
        # CPU of this process's threads (Mesa renders on threads of its own; ffmpeg, a
        # process of its own, is not in it): what the animation costs on an idle machine.
        "cpu_s": time.process_time() - cpu0,
    }
    (out / "animation.json").write_text(json.dumps(info, indent=1) + "\n", encoding="utf-8")
    return info


def write_input(path: Path, frames: Sequence[AnimationFrame], qpos: NDArray[np.float64]) -> Path:
    """The animation process's input: the frames (JSON lines) and their poses (m, nq)."""
    lines = np.array("\n".join(f.to_json() for f in frames))
    with path.open("wb") as f:
        np.savez(f, frames=lines, qpos=np.asarray(qpos, dtype=np.float64))
    return path


def read_input(path: Path) -> tuple[list[AnimationFrame], NDArray[np.float64]]:
    """What :func:`write_input` wrote.

    Raises:
        HandymanError: not such a file.
    """
    try:
        with np.load(path) as z:
            text, qpos = str(z["frames"]), np.asarray(z["qpos"], dtype=np.float64)
    except (OSError, ValueError, KeyError) as exc:
        raise HandymanError(f"{path}: not an animation input ({exc})") from None
    return [AnimationFrame.from_json(line) for line in text.splitlines() if line], qpos


class AnimationProcess:
    """:func:`render_animation` in a process of its own (niced), on the input of
    :func:`write_input` in ``out``.

    Args:
        out: the report folder (holding :data:`INPUT_NAME`).
        fps: pictures per second of glove time.
    """

    def __init__(self, out: Path, fps: float = ANIMATION_FPS) -> None:
        self.out = out
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "handyman.apps.demo.animation", str(out), "--fps", f"{fps:g}"],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )

    def finish(self, timeout: float) -> dict[str, Any]:
        """Wait for the files; what ``animation.json`` holds.

        Raises:
            HandymanError: the process failed or did not finish within ``timeout`` s.
        """
        try:
            _, err = self.proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.kill()
            raise HandymanError(f"the animation did not finish within {timeout:g} s") from None
        if self.proc.returncode != 0:
            lines = [ln for ln in err.splitlines() if ln.strip()]
            raise HandymanError(
                f"the animation failed: {lines[-1] if lines else f'code {self.proc.returncode}'}"
            )
        info: dict[str, Any] = json.loads((self.out / "animation.json").read_text(encoding="utf-8"))
        return info

    def kill(self) -> None:
        """Stop the process (when the demo fails)."""
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


def main(argv: list[str] | None = None) -> int:
    """``python -m handyman.apps.demo.animation OUT [--fps F]``: the input of
    :func:`write_input` in ``OUT`` → the files of :func:`render_animation`."""
    parser = argparse.ArgumentParser(prog="handyman.apps.demo.animation")
    parser.add_argument("out", type=Path)
    parser.add_argument("--fps", type=float, default=ANIMATION_FPS)
    args = parser.parse_args(argv)
    if hasattr(os, "nice"):
        os.nice(5)  # the demo's own work comes first
    try:
        source = args.out / INPUT_NAME
        frames, qpos = read_input(source)
        render_animation(frames, qpos, args.out, args.fps)
        source.unlink()
    except HandymanError as exc:
        print(f"handyman: animation: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
