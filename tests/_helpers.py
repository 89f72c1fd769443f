"""Helpers shared by several test files (fixtures are in ``conftest.py``; the link tests'
scripted sessions, relay and slave runners are in ``link_script.py``).

Waits: a test never sleeps for a guessed time. It waits for what it needs (a ready line,
an event, a counter, a file) with :func:`wait_until`, which polls the condition and gives
up after a liveness limit, so a loaded machine makes a test slower, not wrong.
"""

from __future__ import annotations

import dataclasses
import io
import json
import os
import re
import socket
import sys
import time
import urllib.error
import urllib.request
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

from handyman.cli import main
from handyman.errors import HandymanWarning

#: s: the default liveness limit of a wait; the conditions waited for come in milliseconds.
WAIT = 10.0


def wait_until(
    predicate: Callable[[], Any], timeout: float = WAIT, interval: float = 0.005
) -> bool:
    """Poll ``predicate`` until it is true or ``timeout`` seconds pass; whether it held.

    The predicate is tried first, so a condition already met costs no wait. It may raise
    (an ``assert`` that a process still runs) to end the wait with a failure at once.
    Callers that need the condition write ``assert wait_until(...)``; callers that only
    bound a wait whose outcome is checked afterwards use the result as they please.
    """
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() >= deadline:
            return bool(predicate())
        time.sleep(interval)
    return True


def fetch_when_ready(url: str, timeout: float = WAIT) -> bytes:
    """GET ``url``, repeated while the server answers 503 (nothing to serve yet) for up
    to ``timeout`` seconds."""
    got: list[bytes] = []

    def ready() -> bool:
        try:
            got.append(urllib.request.urlopen(url, timeout=10).read())
        except urllib.error.HTTPError as exc:
            assert exc.code == 503, exc
            return False
        return True

    assert wait_until(ready, timeout, interval=0.05), f"{url} still answers 503"
    return got[0]


def run_cli(
    capsys,
    *argv: str,
    stdin: bytes | None = None,
    monkeypatch=None,
    show_warnings: bool = True,
) -> tuple[int, str, str]:
    """Exit code, stdout and stderr of ``handyman ARGV`` run in process.

    ``show_warnings``: every warning the CLI prints is shown (each time it occurs), as a
    user sees them; without it, pytest's ``filterwarnings = error`` applies, so a warning
    fails the test. ``stdin`` (with ``monkeypatch``) is what the CLI reads from ``-``.
    """
    if stdin is not None:
        monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(stdin)))
    with warnings.catch_warnings():
        if show_warnings:
            warnings.simplefilter("always", HandymanWarning)
        code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(err: str, *fragments: str) -> None:
    """``err`` is the CLI's one-line error and contains every fragment."""
    assert "Traceback" not in err
    assert err.count("\n") == 1, err
    assert err.startswith("handyman: error: ")
    for fragment in fragments:
        assert fragment in err


def short_scenario(
    description: str,
    strokes: list[tuple[str, int]],
    *,
    pause: float | None = 0.3,
    release: bool = False,
) -> str:
    """A short scenario's TOML: standby, the formation, the grasp (1 s each), then each
    ``(manipulation, repetitions)`` (30 counts, 0.4 s holds), and with ``release`` the
    formation and standby again."""
    step = '[[steps]]\ngesture = "{}"\nhold = 1.0\n'
    text = f'description = "{description}"\n' + "".join(
        step.format(g) for g in ("standby", "@formation", "@grasp")
    )
    for gesture, repetitions in strokes:
        text += (
            f'[[steps]]\ngesture = "{gesture}"\nhold = 0.4\namplitude = 30.0\n'
            f"repetitions = {repetitions}\n" + ("" if pause is None else f"pause = {pause}\n")
        )
    if release:
        text += step.format("@formation") + step.format("standby")
    return text


def read_jsonl(path: Path) -> list[dict[str, Any]]:
    """The events of a JSON-lines log (the master's and the slave's ``--log``); of a log
    still being written, the complete lines so far."""
    lines = Path(path).read_text().split("\n")
    return [json.loads(line) for line in lines[:-1]]  # after the last "\n": "" or partial


def same_library(a, b) -> bool:
    """Gesture library equality on every field but where it was read from."""
    return dataclasses.replace(a, source="x") == dataclasses.replace(b, source="x")


def overlapping_library_text(text: str) -> str:
    """The library text ``text`` (the shipped one) with XT given XR's posture."""
    block = re.search(r"\[gestures\.XR\.posture\]\n(.*?)\n\n", text, re.S).group(1)
    start = text.index("[gestures.XT.posture]\n")
    end = text.index("\n\n", start)
    return text[:start] + "[gestures.XT.posture]\n" + block + text[end:]


def key_file(path: Path, content: str | bytes, mode: int = 0o600) -> Path:
    """A link key file at ``path`` holding ``content``, with permissions ``mode``."""
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    os.chmod(path, mode)
    return path


def closed_udp_port() -> int:
    """A UDP port on 127.0.0.1 that was free a moment ago and where nothing listens now."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]
