"""The demo's animation as files: each rendered picture of the hand with what the master
did on that frame drawn beside it (:func:`compose_frame`), an MP4 writer
(:class:`VideoWriter`, H.264 through ``imageio-ffmpeg``) and a captioned frame strip
(:func:`write_strip`).

The pictures themselves come from :mod:`handyman.apps.demo.animation`; this module only
draws and encodes, so it runs (and is tested) without MuJoCo. Needs Pillow, imageio and
imageio-ffmpeg (extra ``video``), imported when used.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.vocabulary import Dof
from ...errors import HandymanError

if TYPE_CHECKING:
    from numpy.typing import NDArray
    from PIL import ImageFont

__all__ = [
    "PANEL_WIDTH",
    "AnimationFrame",
    "VideoWriter",
    "compose_frame",
    "frame_caption",
    "write_strip",
]

#: Width (px) of the text panel to the right of the hand's picture.
PANEL_WIDTH = 224
#: Full scale of the task-position bars: deg for rotations, mm for translations and PG.
_BAR_SCALE = {"deg": 40.0, "mm": 20.0}
_DOF_COLORS = {  # as handyman.apps.report.figures.DOF_COLORS (kept free of matplotlib)
    "XR": (31, 119, 180),
    "XT": (255, 127, 14),
    "YR": (44, 160, 44),
    "YT": (214, 39, 40),
    "ZR": (148, 103, 189),
    "ZT": (140, 86, 75),
    "PG": (227, 119, 194),
}


@dataclass(frozen=True)
class AnimationFrame:
    """What the master did on one glove frame, as the animation shows it (one JSON line
    between the demo and its animation process).

    Attributes:
        t: glove time (s).
        label: what the operator did, as the scenario says ("" between postures).
        gesture: the gesture recognised on the frame, or None.
        state: the master's state after the frame.
        manipulation: the master's manipulation type after the frame, or None.
        task: (7,) the task position sent, deg / mm, in :class:`~handyman.core.vocabulary.Dof`
            order.
    """

    t: float
    label: str
    gesture: str | None
    state: str
    manipulation: str | None
    task: tuple[float, ...]

    def to_json(self) -> str:
        """One line of JSON."""
        return json.dumps(asdict(self), separators=(",", ":"))

    @classmethod
    def from_json(cls, line: str) -> AnimationFrame:
        """The frame of :meth:`to_json`'s line.

        Raises:
            HandymanError: not such a line.
        """
        try:
            d = json.loads(line)
            return cls(
                t=float(d["t"]),
                label=str(d["label"]),
                gesture=None if d["gesture"] is None else str(d["gesture"]),
                state=str(d["state"]),
                manipulation=None if d["manipulation"] is None else str(d["manipulation"]),
                task=tuple(float(v) for v in d["task"]),
            )
        except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
            raise HandymanError(f"not an animation frame ({exc}): {line[:60]!r}") from None

    @property
    def master(self) -> str:
        """The master's state and manipulation type, e.g. ``manipulation3 XR``."""
        return self.state + (f" {self.manipulation}" if self.manipulation else "")


def frame_caption(frame: AnimationFrame) -> str:
    """A caption in glove time: ``t = 9.3 s · manipulation3 XR · XR -12 deg``."""
    text = f"t = {frame.t:.1f} s · {frame.master}"
    if frame.manipulation:
        d = Dof(frame.manipulation)
        text += f" · {d.value} {frame.task[list(Dof).index(d)]:+.0f} {d.unit}"
    return text


def _font(size: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    from PIL import ImageFont

    return ImageFont.load_default(size=size)


def _pil() -> Any:
    try:
        from PIL import Image, ImageDraw
    except ImportError:
        raise HandymanError("the animation needs Pillow: pip install 'handyman[video]'") from None
    return Image, ImageDraw


def compose_frame(picture: NDArray[np.uint8], frame: AnimationFrame) -> NDArray[np.uint8]:
    """The hand's picture ``(h, w, 3)`` with a panel of :data:`PANEL_WIDTH` px to its
    right: glove time, what the operator did (scenario), the recognised gesture, the
    master's state and a bar per DoF of the task position sent (deg or mm, the commanded
    manipulation's bar outlined). Returns ``(h, w + PANEL_WIDTH, 3)``."""
    image_cls, draw_cls = _pil()
    h, w = picture.shape[:2]
    canvas = image_cls.new("RGB", (w + PANEL_WIDTH, h), (250, 250, 250))
    canvas.paste(image_cls.fromarray(np.ascontiguousarray(picture)), (0, 0))
    draw = draw_cls.Draw(canvas)
    big, small = _font(15), _font(12)
    x, y = w + 8, 6
    draw.text((x, y), f"glove t = {frame.t:5.1f} s", fill=(20, 20, 20), font=big)
    y += 22
    rows = (
        ("operator does", frame.label or "(between postures)"),
        ("recognised", frame.gesture or "none"),
        ("master", frame.master),
    )
    for name, value in rows:
        draw.text((x, y), name, fill=(110, 110, 110), font=small)
        draw.text((x + 88, y), value, fill=(20, 20, 20), font=small)
        y += 16
    y += 4
    draw.text((x, y), "task position sent", fill=(110, 110, 110), font=small)
    y += 16
    row_h = max(12, (h - y - 4) // len(Dof))
    bar_x0, bar_x1 = x + 96, w + PANEL_WIDTH - 8
    mid = (bar_x0 + bar_x1) // 2
    for i, d in enumerate(Dof):
        pos = frame.task[i]
        yy = y + i * row_h
        active = frame.manipulation == d.value
        draw.text((x, yy), f"{d.value} {pos:+5.0f} {d.unit}", fill=(20, 20, 20), font=small)
        scale = _BAR_SCALE[d.unit]
        end = mid + int(np.clip(pos / scale, -1.0, 1.0) * (bar_x1 - mid))
        top, bottom = yy + 2, yy + row_h - 3
        draw.rectangle((bar_x0, top, bar_x1, bottom), outline=(200, 200, 200))
        draw.line((mid, top, mid, bottom), fill=(150, 150, 150))
        if end != mid:
            draw.rectangle(
                (min(mid, end), top + 1, max(mid, end), bottom - 1), fill=_DOF_COLORS[d.value]
            )
        if active:
            draw.rectangle((bar_x0 - 1, top - 1, bar_x1 + 1, bottom + 1), outline=(20, 20, 20))
    return np.asarray(canvas, dtype=np.uint8)


class VideoWriter:
    """Frames ``(h, w, 3)`` → an MP4 (H.264, yuv420p, plays in every browser); use it
    as a context manager. ``h`` and ``w`` must be multiples of 16 (no rescaling).

    Raises:
        HandymanError: imageio-ffmpeg missing, a frame of another size, or ffmpeg failed.
    """

    def __init__(self, path: Path, fps: float, quality: float = 6.0) -> None:
        try:
            import imageio.v2 as imageio
        except ImportError:
            raise HandymanError(
                "the animation needs imageio: pip install 'handyman[video]'"
            ) from None
        self.path = path
        self.frames = 0
        self._size: tuple[int, int] | None = None
        self._writer = imageio.get_writer(
            str(path),
            format="FFMPEG",
            fps=fps,
            codec="libx264",
            quality=quality,
            pixelformat="yuv420p",
            macro_block_size=16,
            ffmpeg_log_level="error",
            output_params=["-movflags", "+faststart"],
        )

    def append(self, image: NDArray[np.uint8]) -> None:
        """Add one frame."""
        shape = (int(image.shape[0]), int(image.shape[1]))
        if shape[0] % 16 or shape[1] % 16:
            raise HandymanError(f"frame size {shape} is not a multiple of 16")
        if self._size is None:
            self._size = shape
        elif shape != self._size:
            raise HandymanError(f"frame size {shape} differs from the first {self._size}")
        self._writer.append_data(np.ascontiguousarray(image, dtype=np.uint8))
        self.frames += 1

    def close(self) -> None:
        """Finish the file."""
        try:
            self._writer.close()
        except (OSError, RuntimeError) as exc:
            raise HandymanError(f"cannot write {self.path}: {exc}") from None

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def write_strip(
    path: Path,
    pictures: Sequence[NDArray[np.uint8]],
    captions: Sequence[str],
    columns: int = 4,
) -> Path:
    """The pictures ``(h, w, 3)`` in a grid of ``columns``, each with its caption below,
    as one PNG; returns ``path``."""
    if not pictures or len(pictures) != len(captions):
        raise ValueError("need one caption per picture, and at least one picture")
    image_cls, draw_cls = _pil()
    h, w = pictures[0].shape[:2]
    cap_h, gap = 20, 6
    cols = min(columns, len(pictures))
    rows = -(-len(pictures) // cols)
    sheet = image_cls.new(
        "RGB", (cols * w + (cols - 1) * gap, rows * (h + cap_h) + (rows - 1) * gap), "white"
    )
    draw = draw_cls.Draw(sheet)
    font = _font(12)
    for k, (pic, cap) in enumerate(zip(pictures, captions, strict=True)):
        x, y = (k % cols) * (w + gap), (k // cols) * (h + cap_h + gap)
        sheet.paste(image_cls.fromarray(np.ascontiguousarray(pic)), (x, y))
        draw.text((x + 2, y + h + 3), cap, fill=(30, 30, 30), font=font)
    sheet.save(path, optimize=True)
    return path
