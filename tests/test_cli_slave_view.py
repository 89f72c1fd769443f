"""``handyman slave --view browser``: a person can watch the simulated hand of a live slave."""

import importlib.util
import re
import subprocess
import sys
import threading
import time
import urllib.request

import pytest

from _helpers import fetch_when_ready
from handyman.cli import main
from handyman.core.link.codec import StateWord, encode
from handyman.core.master.machine import MasterStatus
from handyman.edges.net.udp import UdpSender, parse_address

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


def test_browser_view_of_a_running_slave():
    cmd = [
        sys.executable, "-m", "handyman", "slave", "--listen", "udp://127.0.0.1:0",
        "--robot", "sim", "--view", "browser", "--view-port", "0", "--idle-exit", "4",
    ]  # fmt: skip
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    seen = threading.Event()  # the test has the page and a frame: the master may stop
    heartbeat = None
    try:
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
        assert url is not None and address is not None, "".join(lines)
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
