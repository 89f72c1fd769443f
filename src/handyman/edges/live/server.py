"""The live page's server: a sampler thread and the standard library's HTTP server, its
requests answered on a few long-lived threads.

:class:`LiveServer` calls ``sample()`` ``rate`` times a second on a thread of its own (the
side's loop is never called into: ``sample`` reads a few attributes, as
:class:`handyman.edges.loops.status.SlaveWatch` does), keeps the last snapshot and a
:class:`~handyman.edges.live.state.History`, and serves ``/`` (the page),
``/state.json[?since=N]`` (the snapshot and the history samples numbered N or later) and,
given a frame source, ``/frame.png``. It binds loopback addresses only unless told
otherwise.

Its Python work is time a loop in the same interpreter may wait for the interpreter lock
(the slave's page therefore runs in a process of its own,
:mod:`handyman.edges.live.process`). The standard ``ThreadingHTTPServer`` starts a thread
per request, about a third of an answer's cost (``benchmarks/bench_live_view.py``'s last
line, the page in-process: 0.76–1.10 ms of the process's CPU an answer with it, 0.62–0.75
ms on a pool of threads).
"""

from __future__ import annotations

import errno
import json
import queue
import socket
import threading
import time
from collections.abc import Callable, Iterator
from http.server import BaseHTTPRequestHandler, HTTPServer
from typing import Any
from urllib.parse import parse_qs, urlsplit

from ...errors import HandymanError
from .page import page_html
from .state import History, LiveState, state_json

__all__ = ["LOOPBACK", "LiveServer", "check_host", "sampling"]

#: The addresses the page may bind without ``allow_remote``.
LOOPBACK = ("127.0.0.1", "localhost", "::1")


def check_host(host: str, allow_remote: bool) -> None:
    """Raise :class:`HandymanError` for a non-loopback ``host`` unless ``allow_remote``."""
    if not allow_remote and host not in LOOPBACK:
        raise HandymanError(f"the live view binds loopback only, not {host!r}")


#: Threads answering requests: a page asks for two things at a time (its state and its
#: picture), a second browser tab or a preconnected idle socket takes one more.
WORKERS = 4

#: Seconds a connection may keep a worker without completing its request.
REQUEST_TIMEOUT = 5.0


def sampling(
    period: float, stop: threading.Event, clock: Callable[[], float] = time.monotonic
) -> Iterator[float]:
    """Clock readings every ``period`` seconds until ``stop`` is set; after a stall the
    next comes a period later, not in a burst."""
    due = clock()
    while True:
        due += period
        if stop.wait(max(0.0, due - clock())):
            return
        yield clock()
        due = max(due, clock() - period)


class _PooledHTTPServer(HTTPServer):
    """An HTTP server answering requests on :data:`WORKERS` long-lived daemon threads."""

    def __init__(self, address: tuple[str, int], handler: type[BaseHTTPRequestHandler]) -> None:
        self._requests: queue.SimpleQueue[tuple[socket.socket, Any] | None] = queue.SimpleQueue()
        self._workers: list[threading.Thread] = []  # none yet if the bind fails
        super().__init__(address, handler)
        self._workers = [
            threading.Thread(target=self._work, name=f"live-http-{i}", daemon=True)
            for i in range(WORKERS)
        ]
        for worker in self._workers:
            worker.start()

    def process_request(self, request: Any, client_address: Any) -> None:
        self._requests.put((request, client_address))

    def _work(self) -> None:
        while (job := self._requests.get()) is not None:
            request, address = job
            try:
                self.finish_request(request, address)
            except Exception:
                self.handle_error(request, address)
            finally:
                self.shutdown_request(request)

    def server_close(self) -> None:
        super().server_close()
        for _ in self._workers:
            self._requests.put(None)


class LiveServer:
    """Serve the live page of one side on ``host:port`` (port 0: any free one).

    Args:
        role: ``"slave"`` or ``"master"`` (the page's title).
        sample: the side now, read off its hot path; called on the sampler thread with
            the sampler's clock reading (s). None: no sampler thread; the snapshots come
            from :meth:`put` (a page served from another process,
            :mod:`handyman.edges.live.process`).
        frame: the latest PNG of the hand (empty before the first), or None (no hand).
        host: the address to bind; loopback only unless ``allow_remote``.
        port: the TCP port; 0 for any free one.
        rate: snapshots a second (the history's resolution and the page's poll rate).
        frame_rate: pictures a second the page asks for (the rate they are drawn at).
        size: the pictures' (width, height).
        window: seconds of history kept and plotted.
        allow_remote: permit a non-loopback address.
        fallback: serve on a free port when ``port`` is taken.
        clock: monotonic seconds.

    Raises:
        HandymanError: a non-loopback address without ``allow_remote``, or the address
            cannot be served.
    """

    def __init__(
        self,
        role: str,
        sample: Callable[[float], LiveState] | None,
        frame: Callable[[], bytes] | None = None,
        *,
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
        self._clock = clock
        self._period = 1.0 / rate
        # Twice the samples the window needs: a slow sampler still fills the plot.
        self.history = History(window, maxlen=int(2 * window * rate) + 1)
        self._lock = threading.Lock()
        self._state: LiveState | None = None
        self.requests = 0  # state.json answers (the achieved poll rate, for benchmarks)
        page = page_html(
            role, poll=rate, frame=None if frame is None else frame_rate, size=size
        ).encode()
        server = self

        class Handler(BaseHTTPRequestHandler):
            timeout = REQUEST_TIMEOUT

            def do_GET(self) -> None:
                url = urlsplit(self.path)
                if url.path == "/":
                    self._send(page, "text/html; charset=utf-8")
                elif url.path == "/state.json":
                    since = parse_qs(url.query).get("since", [None])[0]
                    try:
                        n = None if since is None else int(since)
                    except ValueError:
                        self.send_error(400, "since: a sample number")
                        return
                    body = server.state_body(n)
                    if body is None:
                        self.send_error(503, "no snapshot taken yet")
                        return
                    self._send(body, "application/json")
                elif url.path == "/frame.png" and frame is not None:
                    png = frame()
                    if not png:  # the first picture is still being drawn
                        self.send_error(503, "no frame rendered yet")
                        return
                    self._send(png, "image/png")
                else:
                    self.send_error(404)

            def _send(self, body: bytes, kind: str) -> None:
                self.send_response(200)
                self.send_header("Content-Type", kind)
                self.send_header("Content-Length", str(len(body)))
                self.send_header("Cache-Control", "no-store")
                self.end_headers()
                self.wfile.write(body)

            def log_message(self, format: str, *args: Any) -> None:
                return  # keep the terminal for the side's own messages

        try:
            self._server = _PooledHTTPServer((host, port), Handler)
        except OSError as exc:
            if not (fallback and port != 0 and exc.errno == errno.EADDRINUSE):
                raise HandymanError(
                    f"cannot serve the live view on {host}:{port}: {exc.strerror or exc}"
                    + (" (give another --view-port, or 0 for any free one)" if port else "")
                ) from None
            self._server = _PooledHTTPServer((host, 0), Handler)  # taken: any free one
        self._stop = threading.Event()
        self._sampler: threading.Thread | None = None
        if sample is not None:
            self.put(sample(clock()))  # the first snapshot before the first request can come
            self._sampler = threading.Thread(
                target=self._run, args=(sample,), name="live-sampler", daemon=True
            )
            self._sampler.start()
        self._http = threading.Thread(
            target=self._server.serve_forever, name="live-http", daemon=True
        )
        self._http.start()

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

    def state_body(self, since: int | None) -> bytes | None:
        """``state.json``'s body: the last snapshot with the history from sample
        ``since`` (None: all); None before the first snapshot."""
        with self._lock:
            state = self._state
            if state is None:
                return None
            history = self.history.since(since, state.t)
            self.requests += 1
        out = state_json(state)
        out["history"] = history
        return json.dumps(out, ensure_ascii=False).encode()

    def put(self, state: LiveState) -> None:
        """Take ``state`` as the side now (the sampler's, or one sent from elsewhere)."""
        with self._lock:
            self._state = state
            self.history.add(state)

    def _run(self, sample: Callable[[float], LiveState]) -> None:
        for now in sampling(self._period, self._stop, self._clock):
            self.put(sample(now))

    def close(self) -> None:
        """Stop sampling and serving."""
        self._stop.set()
        if self._sampler is not None:
            self._sampler.join(timeout=5)
        self._server.shutdown()
        self._server.server_close()
        self._http.join(timeout=5)
