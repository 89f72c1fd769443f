"""A live page's requests, from a process of its own, for the benchmarks that open one
(``bench_live_view.py``, ``bench_slave_tick.py``).

The poller asks for ``state.json`` as the page does (a request every 50 ms, or when the
last answer is in if that is later, with ``?since=`` the history's next sample) and, with
pictures, for ``frame.png`` 4 times a second. It runs for a number of seconds, or (0)
until its standard input closes, then prints its achieved rates: state answers and
pictures per second of its run.
"""

from __future__ import annotations

import subprocess
import sys

SCRIPT = r"""
import json, sys, threading, time, urllib.request
url, seconds, pictures = sys.argv[1], float(sys.argv[2]), sys.argv[3] == "1"
done = threading.Event()
if seconds <= 0:  # until standard input closes
    threading.Thread(target=lambda: (sys.stdin.read(), done.set()), daemon=True).start()
else:
    threading.Timer(seconds, done.set).start()
began = time.monotonic()
n, since, last_frame, frames = 0, None, 0.0, 0
while not done.is_set():
    sent = time.monotonic()
    q = "" if since is None else f"?since={since}"
    s = json.loads(urllib.request.urlopen(url + "state.json" + q, timeout=5).read())
    since, n = s["history"]["next"], n + 1
    if pictures and time.monotonic() - last_frame >= 0.25:
        try:
            urllib.request.urlopen(url + "frame.png", timeout=5).read()
            frames += 1
        except OSError:
            pass
        last_frame = time.monotonic()
    done.wait(max(0.0, 0.05 - (time.monotonic() - sent)))  # as the page: every 50 ms
took = time.monotonic() - began
print(n / took, frames / took)
"""


def start(url: str, seconds: float = 0.0, *, pictures: bool = True) -> subprocess.Popen[str]:
    """Poll the page at ``url`` (ending in ``/``) for ``seconds`` (0: until :func:`rates`)."""
    return subprocess.Popen(
        [sys.executable, "-c", SCRIPT, url, f"{seconds:.2f}", "1" if pictures else "0"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )


def rates(poller: subprocess.Popen[str], timeout: float = 60.0) -> tuple[float, float]:
    """Stop ``poller`` (if it runs until told) and return its (state answers, pictures)
    per second."""
    out, _ = poller.communicate(timeout=timeout)  # closes its standard input
    polls, pictures = (float(x) for x in out.split())
    return polls, pictures
