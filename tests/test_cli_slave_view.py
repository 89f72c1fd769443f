"""``handyman slave --view browser``: a person can watch the simulated hand of a live slave."""

import importlib.util
import json
import re
import subprocess
import sys
import threading
import time
import urllib.request

import pytest

from _helpers import WAIT, fetch_when_ready, wait_until
from handyman.cli import main
from handyman.core.link.codec import StateWord, encode
from handyman.core.master.machine import MasterStatus
from handyman.edges.net.udp import UdpReceiver, UdpSender, format_address, parse_address

# Not importorskip: importing mujoco here, before handyman.edges.mujoco.sim picks the headless GL
# backend, would bind it to a display this machine does not have.
pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("mujoco") is None, reason="needs the sim extra (MuJoCo)"
)

TIMEOUT = 60.0  # seconds for the whole slave process, start-up included


def test_view_needs_the_simulated_robot(capsys):
    # An argument mistake: exit 2, like every other (it was 1 before the CLI convention).
    with pytest.raises(SystemExit) as exc:
        main(["slave", "--robot", "none", "--view", "browser", "--idle-exit", "0.1"])
    assert exc.value.code == 2
    assert "--view needs --robot sim" in capsys.readouterr().err


def _start_slave(*extra):
    """A slave with the browser view: (process, page URL, UDP address), once it has printed
    both (or the test's bound passes)."""
    cmd = [
        sys.executable, "-m", "handyman", "slave", "--listen", "udp://127.0.0.1:0",
        "--robot", "sim", "--view", "browser", "--view-port", "0", "--status-every", "0",
        *extra,
    ]  # fmt: skip
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + TIMEOUT
    url = address = None
    lines = []
    while address is None and time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line:
            break
        lines.append(line)
        m = re.search(r"live view at (http://127\.0\.0\.1:\d+/?)", line)
        url = m.group(1) if m else url
        m = re.search(r"listening on (udp://\S+)", line)
        address = parse_address(m.group(1)) if m else None
    if url is None or address is None:
        proc.kill()
        proc.wait()
        proc.stderr.close()
        raise AssertionError("".join(lines))
    return proc, url.rstrip("/") + "/", address


def test_browser_view_of_a_running_slave():
    proc, url, address = _start_slave("--idle-exit", "4")
    seen = threading.Event()  # the test has the page and a frame: the master may stop
    heartbeat = None
    deadline = time.monotonic() + TIMEOUT
    try:
        # A master in standby keeps the slave from idling out while a loaded machine draws
        # the first frame (that alone can take longer than --idle-exit); then it goes quiet.
        heartbeat = threading.Thread(target=_standby_master, args=(address, seen), daemon=True)
        heartbeat.start()
        page = urllib.request.urlopen(url, timeout=10).read().decode()
        assert "frame.png" in page
        # 503 until the first frame is drawn
        png = fetch_when_ready(url.rstrip("/") + "/frame.png", max(deadline - time.monotonic(), 1))
        assert png[:8] == b"\x89PNG\r\n\x1a\n"
        seen.set()
        assert proc.wait(timeout=TIMEOUT) == 0  # idles out by itself
    finally:
        seen.set()
        if heartbeat is not None:
            heartbeat.join(TIMEOUT)
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stderr.close()


def _standby_master(address, stop):
    """Send the standby state word at 10 Hz until ``stop`` is set."""
    with UdpSender(address) as udp:
        while not stop.wait(0.1):
            udp.send(bytes((encode(StateWord(MasterStatus())),)))


def test_the_live_page_follows_a_real_master(tmp_path):
    # A real master on a simulated operator (XT in three-finger mode) drives a real slave;
    # the page's state.json shows the master's state word, the slave's state, the task,
    # the link's counters and the glove time, and they move.
    proc, url, address = _start_slave("--idle-exit", "120")
    master = None
    errors = (tmp_path / "master.err").open("w")
    try:
        page = urllib.request.urlopen(url, timeout=10).read().decode()
        for element in ('id="master"', 'id="gesture"', 'id="slave"', 'id="glove"',
                        'id="frame"', '<canvas id="plot"', 'id="link"'):  # fmt: skip
            assert element in page, element
        first = _get_state(url)
        assert first["master"] is None and first["link"]["datagrams"] == 0
        assert first["glove_time"]["seconds"] is None and first["link"]["lost"] is True
        master = subprocess.Popen(
            [sys.executable, "-m", "handyman", "master", "--glove", "sim://XT?mode=3",
             "--slave", format_address(address), "--status-every", "0"],
            stderr=errors, stdout=subprocess.DEVNULL,
        )  # fmt: skip
        seen = []

        def manipulating() -> bool:
            assert proc.poll() is None and master.poll() is None, [
                (x["master"] and x["master"]["short"], x["task"]["XT"], x["link"]["datagrams"])
                for x in seen[-3:]
            ] + [(tmp_path / "master.err").read_text()]
            s = _get_state(url)
            seen.append(s)
            return (
                s["master"] is not None
                and s["master"]["state"] == "manipulation3"
                and (s["task"]["XT"] != 0.0)
            )

        assert wait_until(manipulating, WAIT * 12, interval=0.1), seen[-1:]
        s = seen[-1]
        assert s["master"]["manipulation"] == "XT" and s["gesture"]["name"] == "XT"
        assert s["gesture"]["exact"] is False  # implied by the state word: the page says so
        assert s["slave"]["state"] == "manipulation" and s["slave"]["manipulation"] == "XT"
        assert s["slave"]["mode"] == "3"
        assert all(v == 0.0 for k, v in s["task"].items() if k != "XT")
        assert s["link"]["invalid"] == 0 and s["link"]["unknown_peer"] == 0
        assert s["link"]["last_seen_s"] is not None
        # The hand's tick times since start (read once a second), as the link panel shows.
        tick = s["tick"]
        assert tick["count"] > 0 and 0 < tick["p50_us"] <= tick["p99_us"] <= tick["max_us"]
        # Glove time is the datagram count at 90 frames/s, and both move on.
        assert s["glove_time"]["seconds"] == round(s["link"]["datagrams"] / 90, 2)
        n = s["link"]["datagrams"]
        assert wait_until(lambda: _get_state(url)["link"]["datagrams"] > n + 9, WAIT)
        later = _get_state(url)
        assert later["glove_time"]["seconds"] > s["glove_time"]["seconds"]
        # The history has the task's samples on the view's clock.
        h = later["history"]
        assert h["t"] and all(h["now"] - 10.0 - 1e-3 <= t <= h["now"] for t in h["t"])
        assert any(v != 0.0 for v in h["task"]["XT"])
        newer = _get_state(url, since=h["next"])["history"]  # only what came since
        assert all(t > h["t"][-1] for t in newer["t"]) and newer["next"] >= h["next"]
    finally:
        for p in (master, proc):
            if p is not None and p.poll() is None:
                p.kill()
                p.wait(TIMEOUT)
        proc.stderr.close()
        errors.close()


def test_the_masters_live_page(tmp_path):
    # The master's page: its own state, the gesture it recognised and the glove time, all
    # exact, while it sends to a socket the test holds (and never reads).
    with UdpReceiver(("127.0.0.1", 0)) as sink:
        master = subprocess.Popen(
            [sys.executable, "-m", "handyman", "master", "--glove", "sim://XT?mode=3",
             "--slave", format_address(sink.address), "--status-every", "0",
             "--view", "browser", "--view-port", "0"],
            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True,
        )  # fmt: skip
        try:
            line = master.stderr.readline()
            m = re.search(r"handyman: master: live view at (http://127\.0\.0\.1:\d+/)", line)
            assert m, line
            url = m.group(1)
            page = urllib.request.urlopen(url, timeout=10).read().decode()
            assert 'id="master"' in page and 'id="frame"' not in page  # no hand here
            seen = []

            def moving() -> bool:
                assert master.poll() is None, seen[-1:]
                seen.append(_get_state(url))
                return seen[-1]["glove_time"]["seconds"] is not None and (
                    seen[-1]["link"]["datagrams"] > 90
                )

            assert wait_until(moving, WAIT * 12, interval=0.1)
            s = seen[-1]
            assert s["role"] == "master" and s["slave"] is None and s["armed"] is not None
            assert s["gesture"]["exact"] is True and s["glove_time"]["exact"] is True
            assert s["master"]["how"] == "the master's own state"
            t = s["glove_time"]["seconds"]
            assert wait_until(lambda: _get_state(url)["glove_time"]["seconds"] > t, WAIT)
        finally:
            master.kill()
            master.wait(TIMEOUT)
            master.stderr.close()


def _get_state(url, since=None):
    query = "" if since is None else f"?since={since}"
    return json.loads(fetch_when_ready(f"{url}state.json{query}", WAIT))
