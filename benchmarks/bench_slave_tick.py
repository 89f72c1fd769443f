"""The real slave's 1 ms tick with and without its live page, on the real processes.

Run: ``python benchmarks/bench_slave_tick.py [--rounds N]`` (default 2; about 3 minutes).
Per run it starts a real ``handyman slave --robot sim`` on a free loopback port and, at
the same moment, a real ``handyman master`` fed by the virtual operator
(``sim://benchmarks/slave_tick.toml?mode=3`` at the glove's real rate: grasp, every DoF
of mode 3 once, release; in a grasp or manipulation for about 17 of its 22 s). When the
master has sent its last datagram the slave is stopped (SIGTERM) and the tick figures
are read from its log's ``final`` line (``stats.tick``: the simulated hand's own timing
of every ``SimRobot.step``, controller, command, ``mj_step`` and observers, since the
slave's first tick). Both keep their default status line (every 2 s on standard error).
The master runs in one of two places (``--master``, default both):

* ``here``: on this machine, as ``handyman demo`` runs it, so the slave shares the two
  cores with the master's recogniser;
* ``elsewhere``: as deployed, the operator's station on another computer: the master's
  datagrams are captured once (the same scenario, in real time) and a small process
  sends them to the slave one a glove frame (1/90 s), so this machine carries the slave
  alone (and the sender, a few µs a datagram).

Three ways take turns run by run (and the places with them), so that a change of the
shared machine's load falls on all alike:

* ``no view``: the slave alone;
* ``page open``: ``--view browser``, with a poller (``benchmarks/poller.py``, a process of
  its own) asking for ``state.json`` every 50 ms and ``frame.png`` 4 times a second, as
  the page in a browser does;
* ``no pictures``: ``--view browser`` polled for ``state.json`` only. The CLI has no
  option to turn the page's pictures off, but the slave draws them only while a page asks
  for them (``PICTURES_IDLE``), so this is the page without pictures (after the one drawn
  when the view opens).

``--view-fps HZ`` passes the slave's option of that name to the page's ways (pictures a
second; the page asks for them at that rate too).

``--priority auto|realtime|normal`` passes the slave's option of that name to every run
(default ``auto``, the slave's: its loop at ``SCHED_FIFO`` where the system allows it;
``normal`` for the ordinary priority).

``--browser`` opens the page in a real headless Chromium on this machine instead of the
poller (the page binds 127.0.0.1, so a browser that shows it runs beside the slave unless
the slave listens remotely): the page's own script polls and draws, and the browser's
CPU (its whole process group, per second of the run) is printed with the run. The ways
are then no view and page open only (the page always asks for its pictures).

Prints each run, then per way the medians over the rounds of the runs' tick p50 and p99
and the largest max (µs), the ratios of the page's p50 and p99 to no view's, the page's
achieved poll and picture rates, and what the tick histogram itself costs per tick (the
``add`` each tick makes, timed here in a loop). ``docs/performance.md`` ("The slave's
tick, on the real processes") quotes a run.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import re
import shutil
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path
from typing import TextIO

import poller as page_poller
from handyman.edges.loops.priority import PRIORITIES

HERE = Path(__file__).resolve().parent
GLOVE = f"sim://{HERE / 'slave_tick.toml'}?mode=3"
TIMEOUT = 120.0  # s: the longest one process may take
WAYS = ("no view", "page open", "no pictures")
PLACES = ("here", "elsewhere")
VIEW_FPS: list[str] = []  # --view-fps for the page's ways (main sets it)
PRIORITY: list[str] = []  # --priority for every slave (main sets it)
FRAME = 1 / 90  # s: one glove frame, one datagram
BROWSER: list[str] = []  # --browser: the headless browser to open the page in (main sets it)
SENDER = r"""
import socket, sys, time
port, data = int(sys.argv[1]), bytes.fromhex(sys.stdin.read())
with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
    start = time.monotonic()
    for i, byte in enumerate(data):
        time.sleep(max(0.0, start + i * (1 / 90) - time.monotonic()))
        s.sendto(bytes((byte,)), ("127.0.0.1", port))
"""


def free_port() -> int:
    """A UDP port free on 127.0.0.1 now (the slave and the master are given it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def handyman(*args: str, stderr: int | TextIO | None = subprocess.PIPE) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "handyman", *args],
        stdout=subprocess.DEVNULL,
        stderr=stderr,
        text=True,
        env=os.environ | {"MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")},
    )


def capture() -> bytes:
    """The master's datagrams for the scenario, in order (one byte each, plain mode)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", 0))
        sock.settimeout(30.0)  # the master's start-up
        port = sock.getsockname()[1]
        master = handyman(
            "master", "--glove", GLOVE, "--slave", f"udp://127.0.0.1:{port}", "--speed", "1",
            "--status-every", "0",
        )  # fmt: skip
        got = bytearray()
        try:
            while True:
                try:
                    got += sock.recv(64)
                    sock.settimeout(0.5)  # one a frame from now on
                except TimeoutError:
                    if master.poll() is not None or not got:
                        break  # the master is done (or never started)
        finally:
            if master.poll() is None:
                master.kill()
            master.wait()
    if master.returncode != 0 or not got:
        raise SystemExit("could not capture the master's datagrams")
    return bytes(got)


def feed(place: str, port: int, datagrams: bytes, errors: TextIO) -> subprocess.Popen[str]:
    """The slave's master: the real one (``here``) or the captured datagrams' sender."""
    if place == "here":
        return handyman(
            "master", "--glove", GLOVE, "--slave", f"udp://127.0.0.1:{port}", stderr=errors
        )
    sender = subprocess.Popen(
        [sys.executable, "-c", SENDER, str(port)], stdin=subprocess.PIPE, stderr=errors, text=True
    )
    assert sender.stdin is not None
    sender.stdin.write(datagrams.hex())
    sender.stdin.close()
    return sender


def open_browser(url: str, profile: Path) -> subprocess.Popen[bytes]:
    """The page at ``url`` in a headless Chromium of its own (a session of its own, so
    that its helper processes are one group)."""
    return subprocess.Popen(
        [*BROWSER, "--headless", "--no-sandbox", "--disable-gpu", "--remote-debugging-port=0",
         f"--user-data-dir={profile}", "--window-size=1366,900", url],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        start_new_session=True,
    )  # fmt: skip


def group_cpu(group: int) -> float:
    """CPU seconds (user + system) of the live processes of process group ``group``."""
    total = 0
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            text = stat.read_text()
        except OSError:
            continue  # it ended meanwhile
        fields = text[text.rindex(")") + 2 :].split()
        if int(fields[2]) == group:  # pgrp; then utime and stime at 11 and 12
            total += int(fields[11]) + int(fields[12])
    return total / os.sysconf("SC_CLK_TCK")


def run(way: str, place: str, datagrams: bytes, work: Path) -> dict[str, float]:
    """One run of ``way`` with the master ``place``: the slave's tick figures (µs), its
    tick count and, with the page, the poller's rates."""
    port = free_port()
    log = work / "slave.jsonl"
    log.unlink(missing_ok=True)
    view = [] if way == "no view" else ["--view", "browser", "--view-port", "0", *VIEW_FPS]
    slave = handyman(
        "slave", "--robot", "sim", "--listen", f"udp://127.0.0.1:{port}",
        "--log", str(log), "--force", *view, *PRIORITY,
    )  # fmt: skip
    errors = (work / "master.err").open("w")
    master = feed(place, port, datagrams, errors)
    poller: subprocess.Popen[str] | None = None
    browser: subprocess.Popen[bytes] | None = None
    browser_cpu = 0.0
    try:
        assert slave.stderr is not None
        for line in slave.stderr:  # the view's URL comes before "listening on"
            m = re.search(r"live view at (http://\S+/)", line)
            if m and BROWSER:
                browser, opened = open_browser(m.group(1), work / "profile"), time.monotonic()
            elif m:
                poller = page_poller.start(m.group(1), pictures=way == "page open")
            if "listening on" in line:
                break
        else:
            raise SystemExit(f"the slave stopped before it listened ({way})")
        if master.wait(TIMEOUT) != 0:
            raise SystemExit(f"the master failed: {(work / 'master.err').read_text()}")
        polls, pictures = page_poller.rates(poller) if poller is not None else (0.0, 0.0)
        if browser is not None:
            browser_cpu = group_cpu(browser.pid) / (time.monotonic() - opened)
        slave.send_signal(signal.SIGTERM)
        slave.communicate(timeout=TIMEOUT)  # its status lines, to the end
        if slave.returncode != 0:
            raise SystemExit(f"the slave exited {slave.returncode} ({way})")
    finally:
        if browser is not None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(browser.pid, signal.SIGKILL)
            browser.wait()
        for p in (master, slave, poller):
            if p is not None and p.poll() is None:
                p.kill()
                p.wait()
        errors.close()
    events = [json.loads(x) for x in log.read_text().splitlines()]
    tick = events[-1]["stats"]["tick"]
    manipulated = {e["manipulation"] for e in events if e["event"] == "state"} - {None}
    if manipulated != {"XR", "XT", "YR", "YT", "ZR", "ZT"}:
        raise SystemExit(f"the run did not manipulate every DoF: {sorted(manipulated)}")
    return {
        "count": tick["count"],
        "p50": tick["p50_us"],
        "p99": tick["p99_us"],
        "max": tick["max_us"],
        "polls": polls,
        "pictures": pictures,
        "browser": browser_cpu,
    }


def histogram_cost() -> tuple[float, float]:
    """ns per ``add`` (a tick's cost) and µs per ``summary`` (a reader's), best of 5."""
    from handyman.core.histogram import DurationHistogram

    h = DurationHistogram()
    n = 200_000
    add = min(timeit.repeat(lambda: h.add(0.00043), number=n, repeat=5)) / n
    summary = min(timeit.repeat(h.summary, number=200, repeat=5)) / 200
    return add * 1e9, summary * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=2, help="runs per way (default 2)")
    parser.add_argument(
        "--master", choices=(*PLACES, "both"), default="both", help="where the master runs"
    )
    parser.add_argument(
        "--view-fps", type=float, default=None, help="the slave's --view-fps (default its own, 4)"
    )
    parser.add_argument(
        "--browser", action="store_true", help="open the page in headless Chromium, not the poller"
    )
    parser.add_argument(
        "--priority", choices=PRIORITIES, default="auto", help="the slave's (default auto)"
    )
    args = parser.parse_args()
    if args.view_fps is not None:
        VIEW_FPS[:] = ["--view-fps", f"{args.view_fps:g}"]
    PRIORITY[:] = ["--priority", args.priority]
    ways = WAYS
    if args.browser:
        found = next(
            (shutil.which(b) for b in ("chromium", "chromium-browser") if shutil.which(b)), None
        )
        if found is None:
            raise SystemExit("--browser: no chromium here (Debian package chromium)")
        BROWSER[:] = [found]
        ways = WAYS[:2]
    places = PLACES if args.master == "both" else (args.master,)
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    datagrams = capture() if "elsewhere" in places else b""
    if datagrams:
        print(f"captured {len(datagrams)} datagrams ({len(datagrams) * FRAME:.1f} s of glove time)")
    keys = [(p, w) for p in places for w in ways]
    got: dict[tuple[str, str], list[dict[str, float]]] = {k: [] for k in keys}
    began = time.monotonic()
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.rounds):
            for place, way in keys:
                x = run(way, place, datagrams, Path(tmp))
                got[place, way].append(x)
                rate = (
                    f"  browser {x['browser'] * 100:.0f} % of a core"
                    if x["browser"]
                    else f"  state.json {x['polls']:.1f}/s, frame.png {x['pictures']:.1f}/s"
                )
                print(
                    f"round {r + 1} master {place:9s} {way:11s} ticks {x['count']:6.0f}  "
                    f"p50 {x['p50']:6.0f}  p99 {x['p99']:6.0f}  max {x['max']:7.0f} µs"
                    + (rate if x["polls"] or x["browser"] else ""),
                    flush=True,
                )
    med = {
        k: {
            f: statistics.median(x[f] for x in got[k])
            for f in ("p50", "p99", "polls", "pictures", "browser")
        }
        for k in keys
    }
    head = f"{'':27s} {'p50':>7s} {'p99':>7s} {'max':>8s}"
    print(f"\n{head}   (µs; medians of {args.rounds} runs, the largest max)")
    for k in keys:
        top = max(x["max"] for x in got[k])
        print(f"master {k[0]:9s} {k[1]:11s} {med[k]['p50']:7.0f} {med[k]['p99']:7.0f} {top:8.0f}")
    for place in places:
        base = med[place, "no view"]
        for w in ways[1:]:
            m = med[place, w]
            load = (
                f"browser {m['browser'] * 100:.0f} % of a core"
                if BROWSER
                else f"state.json {m['polls']:.1f}/s, frame.png {m['pictures']:.1f}/s"
            )
            print(
                f"master {place:9s} ratio {w:11s} {m['p50'] / base['p50']:5.2f} "
                f"{m['p99'] / base['p99']:5.2f}   {load} (medians)"
            )
    add, summary = histogram_cost()
    p50 = med[places[0], "no view"]["p50"]
    print(
        f"tick histogram: add {add:.0f} ns a tick ({add / 10 / p50:.2f} % of the p50 tick), "
        f"summary {summary:.0f} µs a read"
    )
    print(
        f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}; "
        f"{time.monotonic() - began:.0f} s"
    )


if __name__ == "__main__":
    main()
