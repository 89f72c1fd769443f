"""A live view of the simulated hand for a person watching.

Two kinds, both fed from the simulation's own stepping thread through
:meth:`SimRobot.add_observer <handyman.edges.mujoco.sim.SimRobot.add_observer>`:

* ``native``: MuJoCo's passive viewer window (needs a display).
* ``browser``: a small page served by the standard library's HTTP server, bound to
  127.0.0.1, showing a PNG frame rendered offscreen a few times a second, with the
  controller's phase and task displacement beside it. Open the printed URL.

``auto`` picks ``native`` when a display exists, else ``browser``.

``python -m handyman.cli.viewer`` watches a scripted session (grasp in three-finger mode,
every DoF in turn, release) at real time; ``docs/hand.md`` shows how.
"""

from __future__ import annotations

import errno
import json
import os
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any, Protocol

from ...errors import HandymanError
from .sim import SimRobot

__all__ = ["BrowserView", "LiveView", "NativeView", "has_display", "open_view"]

_PAGE = """<!doctype html>
<html><head><meta charset="utf-8"><title>handyman: simulated hand</title>
<style>body{{font:14px sans-serif;margin:1em;background:#222;color:#ddd}}
img{{border:1px solid #555}}pre{{display:inline-block;vertical-align:top;margin-left:1em}}</style>
</head><body><h3>handyman: simulated hand</h3>
<img id="f" src="frame.png" width="{w}" height="{h}" alt="the hand"><pre id="s"></pre>
<script>
const period = {period};
function tick() {{
  const img = new Image();
  img.onload = () => {{ document.getElementById("f").src = img.src; setTimeout(tick, period); }};
  img.onerror = () => setTimeout(tick, 1000);
  img.src = "frame.png?t=" + Date.now();
  fetch("state.json").then(r => r.json())
    .then(s => document.getElementById("s").textContent = JSON.stringify(s, null, 1))
    .catch(() => {{}});
}}
tick();
</script></body></html>
"""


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
    """Frames of ``robot`` served over HTTP on ``host:port`` (port 0: a free one).

    Args:
        robot: the simulation to show.
        host: the address to bind; only loopback addresses unless ``allow_remote``.
        port: the TCP port, 0 for any free one (see :attr:`url`).
        fps: frames rendered per simulated second (at the robot's snapshot size).
        camera: the scene camera to show.
        allow_remote: permit binding a non-loopback address.
        fallback: when ``port`` is taken, serve on a free one instead (see :attr:`port`).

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
    ) -> None:
        if not allow_remote and host not in ("127.0.0.1", "localhost", "::1"):
            raise HandymanError(f"the live view binds loopback only, not {host!r}")
        self._lock = threading.Lock()
        self._png = b""
        self._state: dict[str, Any] = {}
        self._camera = camera
        self._robot = robot
        self._render(robot)
        view = self

        class Handler(BaseHTTPRequestHandler):
            def do_GET(self) -> None:
                path = self.path.split("?", 1)[0]
                if path == "/":
                    w, h = robot.snapshot_size
                    body = _PAGE.format(w=w, h=h, period=int(1000 / fps)).encode()
                    kind = "text/html; charset=utf-8"
                elif path == "/frame.png":
                    with view._lock:
                        body = view._png
                    if not body:  # the first frame is still on the render thread
                        self.send_error(503, "no frame rendered yet")
                        return
                    kind = "image/png"
                elif path == "/state.json":
                    with view._lock:
                        body = json.dumps(view._state).encode()
                    kind = "application/json"
                else:
                    self.send_error(404)
                    return
                self.send_response(200)
                self.send_header("Content-Type", kind)
                self.send_header("Content-Length", str(len(body)))
                self.send_header("Cache-Control", "no-store")
                self.end_headers()
                self.wfile.write(body)

            def log_message(self, format: str, *args: Any) -> None:
                return  # keep the terminal for the slave's own messages

        try:
            self._server = ThreadingHTTPServer((host, port), Handler)
        except OSError as exc:
            if not (fallback and port != 0 and exc.errno == errno.EADDRINUSE):
                raise HandymanError(
                    f"cannot serve the live view on {host}:{port}: {exc.strerror or exc}"
                    + (" (give another --view-port, or 0 for any free one)" if port else "")
                ) from None
            self._server = ThreadingHTTPServer((host, 0), Handler)  # taken: any free one
        self._thread = threading.Thread(target=self._server.serve_forever, daemon=True)
        self._thread.start()
        robot.add_observer(self._render, 1.0 / fps)

    @property
    def port(self) -> int:
        """The TCP port served."""
        return int(self._server.server_address[1])

    @property
    def url(self) -> str:
        """Where to point a browser."""
        host, port = self._server.server_address[:2]
        name = host.decode() if isinstance(host, bytes) else host
        return f"http://{name}:{port}/"

    def _render(self, robot: SimRobot) -> None:
        robot.render_async(self._store, self._camera)
        cmd = robot.command
        state: dict[str, Any] = {"t": round(robot.time, 3)}
        if cmd is not None:
            state.update(
                phase=cmd.phase.value,
                mode=None if cmd.mode is None else cmd.mode.value,
                holding=cmd.holding,
                task={k: round(v, 2) for k, v in cmd.task.as_dict().items()},
            )
        with self._lock:
            self._state = state

    def _store(self, png: bytes) -> None:  # on the render thread
        with self._lock:
            self._png = png

    def close(self) -> None:
        """Stop serving."""
        self._server.shutdown()
        self._server.server_close()
        self._thread.join(timeout=5)


def has_display() -> bool:
    """Whether a window can be opened here (an X11 or Wayland display is set)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def open_view(robot: SimRobot, kind: str = "auto", **options: Any) -> NativeView | BrowserView:
    """Start a live view of ``robot``: ``native``, ``browser`` or ``auto``.

    ``options`` go to :class:`BrowserView` (host, port, fps, camera, allow_remote,
    fallback).
    """
    if kind not in ("auto", "native", "browser"):
        raise HandymanError(f"unknown view {kind!r}: use auto, native or browser")
    if kind == "native" or (kind == "auto" and has_display()):
        return NativeView(robot)
    return BrowserView(robot, **options)
