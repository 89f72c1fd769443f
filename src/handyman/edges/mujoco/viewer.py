"""A live view of the simulated hand for a person watching.

Two kinds:

* ``native``: MuJoCo's passive viewer window (needs a display), synced from the
  simulation's stepping thread through
  :meth:`SimRobot.add_observer <handyman.edges.mujoco.sim.SimRobot.add_observer>`.
* ``browser``: the live page (:mod:`handyman.edges.live`) on 127.0.0.1: the master's state
  and the gesture it implies, the slave's state, the glove time, the task position as a
  rolling plot, the link's health and the hand, rendered offscreen a few times a second.
  Open the printed URL; ``docs/hand.md`` ("The live page") describes it.

``auto`` picks ``native`` when a display exists, else ``browser``.

``python -m handyman.cli.viewer`` watches a scripted session (grasp in three-finger mode,
every DoF in turn, release) at real time; ``docs/hand.md`` shows how.
"""

from __future__ import annotations

import os
import time
from typing import TYPE_CHECKING, Any, Protocol

from ...errors import HandymanError
from ..live.process import PageProcess
from ..live.server import check_host
from ..live.sides import SlaveSide
from .sim import SimRobot

if TYPE_CHECKING:
    from ...core.slave import SlaveMachine
    from ..net.auth import Opener

__all__ = ["PICTURES_IDLE", "BrowserView", "LiveView", "NativeView", "has_display", "open_view"]

#: Seconds after a page's last request for a picture that pictures are still drawn.
PICTURES_IDLE = 2.0


class LiveView(Protocol):
    """A running live view."""

    def close(self) -> None:
        """Stop the view."""
        ...


class NativeView:
    """MuJoCo's passive viewer on ``robot``, synced ``fps`` times per simulated second."""

    def __init__(self, robot: SimRobot, fps: float = 30.0) -> None:
        from .sim import import_mujoco

        if not has_display():  # else GLFW prints its own errors before failing
            raise HandymanError("no display here; use --view browser")

        import_mujoco()
        import mujoco.viewer

        try:
            self._handle = mujoco.viewer.launch_passive(robot.model, robot.data)
        except Exception as exc:  # glfw reports a missing display in several ways
            raise HandymanError(
                f"cannot open MuJoCo's viewer ({exc}); use the browser view"
            ) from None
        robot.add_observer(self._sync, 1.0 / fps)

    def _sync(self, robot: SimRobot) -> None:
        if self._handle.is_running():
            self._handle.sync()

    def close(self) -> None:
        """Close the window."""
        self._handle.close()


class BrowserView:
    """The live page of ``robot`` (and, once :meth:`watch` is called, of the slave
    machine driving it) served over HTTP on ``host:port`` (port 0: a free one).

    The snapshot is read ``rate`` times a second on the page's own sampler thread and
    served from a process of its own (:class:`~handyman.edges.live.process.PageProcess`);
    the simulation's stepping thread only sends it the pose ``fps`` times a simulated
    second, for the child to draw, and only while a page asks for pictures (within
    :data:`PICTURES_IDLE` seconds of its last request).

    Args:
        robot: the simulation to show.
        host: the address to bind; only loopback addresses unless ``allow_remote``.
        port: the TCP port, 0 for any free one (see :attr:`url`).
        fps: pictures rendered per simulated second (at the robot's snapshot size); 0: no
            pictures, the page shows the state only.
        camera: the scene camera to show.
        allow_remote: permit binding a non-loopback address.
        fallback: when ``port`` is taken, serve on a free one instead (see :attr:`port`).
        rate: snapshots a second, and the page's polls of them.

    Raises:
        HandymanError: the address cannot be served (a taken port without ``fallback``).
    """

    def __init__(
        self,
        robot: SimRobot,
        host: str = "127.0.0.1",
        port: int = 0,
        *,
        fps: float = 4.0,
        camera: str = "front",
        allow_remote: bool = False,
        fallback: bool = False,
        rate: float = 20.0,
    ) -> None:
        check_host(host, allow_remote)  # before the robot is touched
        self.side = SlaveSide(robot)
        # Served and drawn in a process of its own: the page's HTTP, JSON and pictures
        # would otherwise hold the interpreter lock and the cores the stepping thread
        # needs (docs/hand.md, "The live page").
        self.server = PageProcess(
            "slave",
            self.side,
            scene=str(robot.scene_file) if fps > 0 else None,
            camera=camera,
            host=host,
            port=port,
            rate=rate,
            frame_rate=fps,
            size=robot.snapshot_size,
            allow_remote=allow_remote,
            fallback=fallback,
        )
        if fps > 0:
            self._send_pose(robot)  # the first picture, asked or not
            robot.add_observer(self._render, 1.0 / fps)

    def watch(self, machine: SlaveMachine, *, start: float, opener: Opener | None = None) -> None:
        """Show ``machine`` (the slave started at ``start``, monotonic seconds) too."""
        self.side.attach(machine, start=start, opener=opener)

    @property
    def port(self) -> int:
        """The TCP port served."""
        return self.server.port

    @property
    def url(self) -> str:
        """Where to point a browser."""
        return self.server.url

    def _render(self, robot: SimRobot) -> None:  # on the stepping thread
        # Drawn only while a page shows them: nobody watching costs the loop nothing.
        if time.monotonic() - self.server.asked <= PICTURES_IDLE:
            self._send_pose(robot)

    def _send_pose(self, robot: SimRobot) -> None:
        data = robot.data
        self.server.pose(data.qpos, data.mocap_pos, data.mocap_quat)

    @property
    def drawn(self) -> bool:
        """The first picture is ready to be served."""
        return self.server.drawn

    def close(self) -> None:
        """Stop serving."""
        self.server.close()


def has_display() -> bool:
    """Whether a window can be opened here (an X11 or Wayland display is set)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def open_view(robot: SimRobot, kind: str = "auto", **options: Any) -> NativeView | BrowserView:
    """Start a live view of ``robot``: ``native``, ``browser`` or ``auto``.

    ``options`` go to :class:`BrowserView` (host, port, fps, camera, allow_remote,
    fallback, rate).
    """
    if kind not in ("auto", "native", "browser"):
        raise HandymanError(f"unknown view {kind!r}: use auto, native or browser")
    if kind == "native" or (kind == "auto" and has_display()):
        return NativeView(robot)
    return BrowserView(robot, **options)
