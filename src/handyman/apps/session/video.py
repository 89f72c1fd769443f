"""``session export --video``: the hand's camera, rendered again from a session's scene
poses (``/slave/scene``), one MP4 per episode in the LeRobot v2 layout.

Each of the dataset's rows gets one video frame: the scene pose recorded latest at or
before the row's glove-read time (zero-order hold, as the export's other slave channels;
before the first pose, the first one). A pose is rendered once and its picture repeated
while it holds, so the cost follows the recorded poses (30 a second), not the rows.
Rendering is MuJoCo's offscreen renderer on the CPU (``MUJOCO_GL=egl`` or ``osmesa``), in
the demo animation's look (no shadows, reflections or multisampling).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ...errors import HandymanError

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from ...core.hand.spec import HandSpec
    from ...edges.session import Session

__all__ = ["CAMERA", "VIDEO_SIZE", "Video", "scene_hand", "video_feature", "write_video"]

#: The scene camera the video shows (``scene.xml``: front, side, top).
CAMERA = "front"
#: (width, height) in pixels: multiples of 16 (H.264 without rescaling), the animation's.
VIDEO_SIZE = (320, 240)
#: What the writer encodes (``VideoWriter``: H.264, yuv420p).
CODEC, PIX_FMT = "h264", "yuv420p"


@dataclass(frozen=True)
class Video:
    """One episode's video as written.

    Attributes:
        path: the MP4.
        frames: video frames (one per row).
        rendered: distinct poses rendered.
        fps: frames per second (the dataset's rate).
    """

    path: Path
    frames: int
    rendered: int
    fps: float


def scene_hand(session: Session) -> HandSpec:
    """The hand whose scene the session's poses are of (the slave's ``hand`` metadata).

    Raises:
        HandymanError: the session has no scene poses, or its hand cannot be found.
    """
    from ...edges.hands import load_hand, shipped_hands

    slave = session.info.get("slave", {})
    name = slave.get("hand")
    if not session.messages("/slave/scene") or name is None:
        raise HandymanError(
            f"{session.path}: no scene poses to render (recorded without the simulated hand, "
            "or before /slave/scene was recorded)"
        )
    where = name if name in shipped_hands() else slave.get("hand_folder")
    if where is None or (where != name and not Path(where).is_dir()):
        raise HandymanError(f"{session.path}: the hand {name!r} it was recorded with is not found")
    return load_hand(where)


def write_video(
    session: Session,
    at: NDArray[np.int64],
    path: Path,
    fps: float,
    *,
    camera: str = CAMERA,
    size: tuple[int, int] = VIDEO_SIZE,
) -> Video:
    """Render ``session``'s scene poses held at ``at (n,)`` (session ns, one per row)
    into the MP4 ``path`` at ``fps``.

    Raises:
        HandymanError: no scene poses, the hand not found, MuJoCo, offscreen rendering or
            imageio-ffmpeg missing, or a pose that does not fit the hand's scene.
    """
    from ...edges.hands import scene_path
    from ...edges.mujoco.render import Snapshotter
    from ...edges.mujoco.sim import import_mujoco
    from ..report.animation import VideoWriter

    hand = scene_hand(session)
    poses = session.messages("/slave/scene")
    times = np.array([m.log_time for m in poses], dtype=np.int64)  # (m,)
    order = np.argsort(times, kind="stable")
    which = np.searchsorted(times[order], at, side="right") - 1  # (n,)
    which = order[np.clip(which, 0, None)]  # the first pose before the first one
    mujoco = import_mujoco()
    model = mujoco.MjModel.from_xml_path(str(scene_path(hand)))
    data = mujoco.MjData(model)
    renderer = Snapshotter(model, *size, quick=True)
    path.parent.mkdir(parents=True, exist_ok=True)
    rendered = 0
    try:
        with VideoWriter(path, fps) as writer:
            last, picture = -1, None
            for i in which.tolist():
                if i != last:
                    qpos = poses[i].data["qpos"]
                    if len(qpos) != model.nq:
                        raise HandymanError(
                            f"{session.path}: a scene pose of {len(qpos)} values; the "
                            f"{hand.name} scene has {model.nq}"
                        )
                    data.qpos[:] = qpos
                    mujoco.mj_forward(model, data)
                    picture = renderer.render(data, camera)
                    rendered += 1
                    last = i
                assert picture is not None  # the first row renders
                writer.append(picture)
            frames = writer.frames
    finally:
        renderer.close()
    return Video(path, frames, rendered, fps)


def video_feature(fps: float, size: tuple[int, int] = VIDEO_SIZE) -> dict[str, Any]:
    """The video's entry in LeRobot's ``meta/info.json`` ``features``."""
    width, height = size
    return {
        "dtype": "video",
        "shape": [height, width, 3],
        "names": ["height", "width", "channel"],
        "info": {
            "video.fps": float(fps),
            "video.height": height,
            "video.width": width,
            "video.channels": 3,
            "video.codec": CODEC,
            "video.pix_fmt": PIX_FMT,
            "video.is_depth_map": False,
            "has_audio": False,
        },
    }
