"""Bind audit: every server handyman opens listens on 127.0.0.1 unless explicitly told.

Three layers: the source tree (which modules create sockets or servers at all, so a new
one cannot appear unreviewed), each server's defaults and refusals, and the sockets a
running ``handyman slave`` actually holds, read from ``/proc``.
"""

import ast
import importlib.util
import inspect
import subprocess
import sys
import time
from pathlib import Path

import pytest

import handyman
from handyman.cli import build_parser
from handyman.edges.net.udp import UdpReceiver, UdpSender
from handyman.errors import HandymanError, LinkError

SRC = Path(handyman.__file__).parent
WAIT = 60.0  # a slave with the simulated hand loads MuJoCo first

# Calls that create a socket or a server, by their last name.
_SOCKET_CALLS = {
    "socket",
    "create_server",
    "create_connection",
    "HTTPServer",
    "ThreadingHTTPServer",
    "_PooledHTTPServer",  # edges/live/server.py's HTTPServer on a pool of threads
    "TCPServer",
    "UDPServer",
    "ThreadingTCPServer",
    "ThreadingUDPServer",
    "start_server",
    "create_datagram_endpoint",
    "serve",
}
#: Every module that opens a socket, and what it is. Adding one means auditing it here.
REVIEWED = {
    "edges/net/udp.py": "slave UDP receiver (loopback unless allow_remote) and master sender",
    "edges/live/server.py": "the live page's HTTP server, slave's and master's (loopback "
    "unless allow_remote)",
    "edges/joints.py": "the joint-target stream's UDP sender: sends only, bound to "
    "127.0.0.1 for a loopback destination; another host only when the --joints-out URL "
    "names one",
}


#: The listening classes built on those, and every module that starts one.
SERVERS = {"UdpReceiver", "BrowserView", "LiveServer", "PageProcess", "UdpRelay", "open_view"}
SERVER_USERS = {
    "cli/slave.py": "the slave's receiver (--listen, --allow-remote) and live view",
    "apps/experiments/grid.py": "a receiver on 127.0.0.1:0",
    "edges/mujoco/viewer.py": "open_view, and BrowserView's page (allow_remote passed through)",
    "edges/live/process.py": "the slave's live page served from a child process: its "
    "LiveServer (host, port and allow_remote passed through)",
    "cli/master.py": "the master's live page (--view browser, --view-port only)",
    "cli/viewer.py": "the scripted viewer's open_view (--port only)",
    "edges/net/relay.py": "the fault-injecting relay (allow_remote passed through)",
    "cli/relay.py": "handyman link relay (--listen, --allow-remote)",
}


def _calls(names: set[str]) -> dict[str, list[ast.Call]]:
    """Per module (relative to the package), the calls to any of ``names``."""
    found: dict[str, list[ast.Call]] = {}
    for path in SRC.rglob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.Call):
                f = node.func
                name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", None)
                if name in names:
                    found.setdefault(path.relative_to(SRC).as_posix(), []).append(node)
    return found


def test_only_reviewed_modules_open_sockets():
    assert set(_calls(_SOCKET_CALLS)) == set(REVIEWED)


def test_only_reviewed_modules_start_servers_and_none_forces_remote():
    users = _calls(SERVERS)
    assert set(users) == set(SERVER_USERS)
    for module, calls in users.items():
        for call in calls:
            for kw in call.keywords:
                # allow_remote only ever comes from an option, never a literal True.
                assert not (
                    kw.arg == "allow_remote"
                    and isinstance(kw.value, ast.Constant)
                    and kw.value.value
                ), (module, call.lineno)


def test_cli_defaults_are_loopback():
    parser = build_parser()
    # Addresses are parsed at argument time now (a bad one is exit 2), so they are tuples.
    assert parser.parse_args(["slave"]).listen == ("127.0.0.1", 50090)
    assert parser.parse_args(["master", "--glove", "sim://XT"]).slave == ("127.0.0.1", 50090)
    assert parser.parse_args(["slave"]).allow_remote is False


@pytest.mark.parametrize("host", ["0.0.0.0", "192.0.2.1", "10.1.2.3"])
def test_udp_receiver_refuses_other_addresses_without_permission(host):
    with pytest.raises(LinkError, match="not a loopback address"):
        UdpReceiver((host, 0))


def test_udp_sender_to_loopback_sends_from_loopback():
    with UdpReceiver(("127.0.0.1", 0)) as rx, UdpSender(rx.address) as tx:
        assert tx.local_address[0] == "127.0.0.1" and tx.local_address[1] != 0


def test_browser_view_binds_loopback_unless_allowed():
    from handyman.edges.mujoco.viewer import BrowserView, open_view

    assert inspect.signature(BrowserView).parameters["host"].default == "127.0.0.1"
    assert inspect.signature(BrowserView).parameters["allow_remote"].default is False
    with pytest.raises(HandymanError, match="loopback only"):
        BrowserView(object(), host="0.0.0.0")  # refused before the robot is touched
    assert "host" not in inspect.signature(open_view).parameters  # only via **options


def test_the_live_page_server_binds_loopback_unless_allowed():
    from handyman.edges.live import LiveServer

    assert inspect.signature(LiveServer).parameters["host"].default == "127.0.0.1"
    assert inspect.signature(LiveServer).parameters["allow_remote"].default is False
    with pytest.raises(HandymanError, match="loopback only"):
        LiveServer("master", lambda now: None, host="0.0.0.0")  # type: ignore[arg-type]


def _tree(pid: int) -> list[int]:
    """``pid`` and its descendants (the slave serves its live page from a child)."""
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        for task in Path(f"/proc/{p}/task").iterdir():
            children = (task / "children").read_text().split()
            todo.extend(int(c) for c in children)
    return out


def _sockets_of(pid: int) -> list[tuple[str, str]]:
    """(protocol, local address hex) of every inet socket process ``pid`` and its
    descendants hold."""
    inodes = set()
    for p in _tree(pid):
        for fd in Path(f"/proc/{p}/fd").iterdir():
            try:
                target = fd.readlink().as_posix()
            except OSError:
                continue
            if target.startswith("socket:["):
                inodes.add(target[8:-1])
    out = []
    for proto in ("udp", "tcp", "udp6", "tcp6"):
        table = Path(f"/proc/net/{proto}")
        if not table.exists():
            continue
        for line in table.read_text().splitlines()[1:]:
            fields = line.split()
            if fields[9] in inodes:
                out.append((proto, fields[1]))
    return out


@pytest.mark.skipif(not Path("/proc/net/udp").exists(), reason="reads /proc/net")
@pytest.mark.parametrize("robot", ["none", "sim"])
def test_a_running_slave_holds_only_loopback_sockets(robot):
    if robot == "sim" and importlib.util.find_spec("mujoco") is None:
        pytest.skip("needs the sim extra (MuJoCo)")
    extra = ["--robot", "sim", "--view", "browser", "--view-port", "0"] if robot == "sim" else []
    proc = subprocess.Popen(
        [
            *(sys.executable, "-m", "handyman", "slave", "--listen", "udp://127.0.0.1:0"),
            *("--idle-exit", "30", *extra),
        ],
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + WAIT
        while time.monotonic() < deadline:
            line = proc.stderr.readline()
            assert line, "the slave exited early"
            if "listening on" in line:
                break
        sockets = _sockets_of(proc.pid)
    finally:
        proc.terminate()
        proc.wait(WAIT)
        proc.stderr.close()
    protocols = sorted(p for p, _ in sockets)
    assert protocols == (["tcp", "udp"] if robot == "sim" else ["udp"]), sockets
    assert all(local.startswith("0100007F:") for _, local in sockets), sockets
