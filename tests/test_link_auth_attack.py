"""An attacker process against an authenticated session on 127.0.0.1: zero accepted.

A legitimate master → slave session runs over real UDP twice: once alone, once while an
attacker process floods the slave's port with random bytes, forged datagrams (random tags
on valid-looking sequence numbers), bit-altered and verbatim copies of the session's own
datagrams (the test mirrors every datagram to the attacker as it is sent, as a sniffer on
the path would see them) and replays of the first run's recording. Every count is
bounded, every wait has a deadline, and the attacker stops by itself.

Kernel drops on the slave's socket (read from ``/proc/net/udp``) are the only slack: the
assertions account for every datagram either as accepted, rejected by reason, or dropped.
"""

import contextlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

from _helpers import wait_until
from handyman.core.link.codec import ValueWord
from handyman.core.master.session import LinkConfig, MasterSession
from handyman.core.slave import SlaveState
from handyman.core.vocabulary import Dof
from handyman.edges.loops.runner import MasterLoop, run_master
from handyman.edges.net.auth import (
    Opener,
    SealedSender,
    Sealer,
    generate_key,
    sequence_now,
    session_floor,
)
from handyman.edges.net.udp import UdpSender
from handyman.errors import NoListenerError
from link_script import INDEX, SlaveThread, full_session, scripted

pytestmark = pytest.mark.skipif(
    not Path("/proc/net/udp").exists(), reason="reads socket drop counts from /proc/net/udp"
)

FRAME_DT = 0.004  # 348 scripted frames + the tail: about 1.7 s of session to attack
WAIT = 20.0
CALM = 5.0  # watchdog: a starved thread on a busy machine must not look like link loss
ATTACK_COUNT = 6000
ATTACK_SECONDS = 8.0

# argv: slave port, count, seed, seconds, old-session file. Prints its tap port, then (on
# exit) its counts by kind as JSON.
ATTACKER = r"""
import json, random, socket, sys, time
port, count, seed = (int(a) for a in sys.argv[1:4])
seconds, old_path = float(sys.argv[4]), sys.argv[5]
rng = random.Random(seed)
tap = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
tap.bind(("127.0.0.1", 0))
out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
out.bind(("127.0.0.1", 0))
print(tap.getsockname()[1], flush=True)
old = [bytes.fromhex(line) for line in open(old_path).read().split()]
tap.settimeout(seconds)
captured = [tap.recv(64)]  # the session has begun
tap.setblocking(False)
kinds = ["random", "random17", "forged", "altered", "replay", "old_replay"]
counts = dict.fromkeys(kinds, 0)
start = time.monotonic()
sent = 0
while sent < count and time.monotonic() - start < seconds:
    try:
        while True:
            captured.append(tap.recv(64))
    except BlockingIOError:
        pass
    kind = kinds[sent % len(kinds)]
    if kind == "random":
        n = rng.choice([n for n in range(64) if n != 17])
        data = rng.randbytes(n)
    elif kind == "random17":
        data = rng.randbytes(17)
    elif kind == "forged":
        seq = int.from_bytes(captured[-1][:8], "big") + rng.randint(-40, 40)
        data = seq.to_bytes(8, "big") + bytes((rng.randrange(256),)) + rng.randbytes(8)
    elif kind == "altered":
        d = bytearray(rng.choice(captured))
        bit = rng.randrange(8 * len(d))
        d[bit // 8] ^= 1 << (bit % 8)
        data = bytes(d)
    elif kind == "replay":
        data = rng.choice(captured[-80:])
    else:
        data = rng.choice(old)
    out.sendto(data, ("127.0.0.1", port))
    counts[kind] += 1
    sent += 1
    if sent % 25 == 0:
        time.sleep(0.005)  # the attack's rate (the scenario, not a wait): about 5000/s
counts["captured"] = len(captured)
counts["seconds"] = time.monotonic() - start
print(json.dumps(counts), flush=True)
"""


def _drops(port: int) -> int:
    """The kernel's drop count for the UDP socket bound to 127.0.0.1:port."""
    local = f"0100007F:{port:04X}"
    for line in Path("/proc/net/udp").read_text().splitlines()[1:]:
        fields = line.split()
        if fields[1] == local:
            return int(fields[-1])
    raise AssertionError(f"no socket on 127.0.0.1:{port}")


class Tee:
    """The master's sender: to the slave, then a copy to the attacker's tap (if any)."""

    def __init__(self, slave, tap=None):
        self.slave = slave
        self.tap = tap
        self.sent: list[bytes] = []

    def send(self, data):
        self.slave.send(data)
        self.sent.append(data)
        if self.tap is not None:
            # The attacker stops by itself, possibly before the session ends: its closed tap
            # answers "port unreachable", which must not count the slave's datagram unsent.
            with contextlib.suppress(NoListenerError):
                self.tap.send(data)


def session(key, old_path=None):
    """One authenticated session over UDP, with an attacker if ``old_path`` is given."""
    opener = Opener(key, floor=session_floor())
    # A host-only peer: the attacker's own port passes the address check, as a sender
    # forging the master's source address would, so every attack datagram meets the
    # opener (from an address the slave does not accept, it would not even be opened).
    slave = SlaveThread(watchdog=CALM, peer=("127.0.0.1", 0), opener=opener)
    port = slave.address[1]
    attacker = None
    tap = None
    try:
        if old_path is not None:
            attacker = subprocess.Popen(
                [
                    *(sys.executable, "-c", ATTACKER, str(port), str(ATTACK_COUNT), "7"),
                    *(str(ATTACK_SECONDS), str(old_path)),
                ],
                stdout=subprocess.PIPE,
                text=True,
            )
            tap = UdpSender(("127.0.0.1", int(attacker.stdout.readline())))
        gloves, recognize = scripted(full_session().frames, FRAME_DT)
        sent_values = {d: {0.0} for d in Dof}
        moved = set()
        with UdpSender(slave.address) as udp:
            tee = Tee(udp, tap)
            loop = MasterLoop(
                recognize, MasterSession(INDEX), SealedSender(tee, Sealer(key, sequence_now()))
            )
            plain_send = loop.send

            def watch(out):
                moved.update(out.task.moved())
                if isinstance(out.word, ValueWord):
                    sent_values[out.word.dof].add(out.word.value)
                return plain_send(out)

            loop.send = watch
            master = run_master(
                gloves, loop, speed=1.0, rate=1 / FRAME_DT, tail=LinkConfig().resync_frames
            )
        assert loop.send_errors == 0 and loop.sent == len(tee.sent)
        attack = {}
        if attacker is not None:
            attack = json.loads(attacker.stdout.readline())
            assert attacker.wait(WAIT) == 0
        total = loop.sent + sum(v for k, v in attack.items() if k not in ("captured", "seconds"))
        # Until every datagram is accounted for (the assertions check the sum).
        wait_until(
            lambda: opener.stats.accepted + opener.stats.rejected + _drops(port) >= total, WAIT
        )
        drops = _drops(port)
    finally:
        slave.close()
        if tap is not None:
            tap.close()
        if attacker is not None:
            if attacker.poll() is None:
                attacker.kill()
            attacker.wait(WAIT)
            attacker.stdout.close()
    assert not slave.thread.is_alive()
    return {
        "master": master,
        "loop": loop,
        "slave": slave.summary,
        "targets": slave.robot.changes,
        "sent": tee.sent,
        "attack": attack,
        "drops": drops,
        "total": total,
        "values": sent_values,
        "moved": moved,
    }


def test_attacker_process_gets_nothing_accepted(tmp_path):
    key = generate_key()
    clean = session(key)
    old = tmp_path / "old-session.hex"
    old.write_text("\n".join(d.hex() for d in clean["sent"]))
    hit = session(key, old)

    for run in (clean, hit):
        s, a = run["slave"].stats, run["slave"].auth
        # Nothing but the master's own datagrams got through, each once.
        assert a.accepted == s.received and s.unknown_peer == 0 and s.invalid == 0
        assert run["loop"].sent - a.accepted <= run["drops"]
        # Every datagram is accounted for: accepted, rejected by reason, or dropped.
        assert a.accepted + a.rejected + run["drops"] == run["total"]
        t, m = run["slave"].target, run["master"]
        assert (t.state, t.manipulation, t.task, t.holding) == (
            SlaveState.STANDBY,
            m.status.manipulation,
            m.task,
            False,
        )
        for target in run["targets"]:  # no unintended DoF, no invented value
            for dof in Dof:
                v = target.task[dof]
                assert v == 0.0 or dof in run["moved"], (dof, v)
                assert v in run["values"][dof], (dof, v)
    assert clean["slave"].auth.rejected == 0 and clean["drops"] == 0

    # The attack happened, at a high rate, during the session.
    k, a = hit["attack"], hit["slave"].auth
    sent = sum(k[x] for x in ("random", "random17", "forged", "altered", "replay", "old_replay"))
    assert sent >= 1000 and k["captured"] >= 50, k
    # Each kind is rejected for its reason, up to what the kernel dropped.
    expect = {
        "malformed": k["random"],
        "forged": k["random17"] + k["forged"] + k["altered"],
        "replayed_or_stale": k["replay"] + k["old_replay"],
    }
    got = {
        "malformed": a.malformed,
        "forged": a.forged,
        "replayed_or_stale": a.replayed + a.stale,
    }
    short = {r: expect[r] - got[r] for r in expect}
    assert all(v >= 0 for v in short.values()), (expect, got)
    assert sum(short.values()) + (hit["loop"].sent - a.accepted) == hit["drops"]
    assert a.stale >= k["old_replay"] - hit["drops"] and a.replayed > 0

    print(  # shown with pytest -s: the figures docs/reliability.md quotes
        f"\nattack: {sent} datagrams in {k['seconds']:.2f} s ({sent / k['seconds']:.0f}/s), "
        f"{k['captured']} legitimate datagrams seen; slave: {a.accepted} accepted (master "
        f"sent {hit['loop'].sent}), opener counts {a.as_dict()}, kernel drops {hit['drops']}"
    )
    # The session is unaffected: same end, and (when nothing was dropped and neither
    # slave's loop stalled past its watchdog, after which it rightly waits for a confirmed
    # state word and so skips values; a loaded machine can stall it) the very same
    # sequence of states and of values given to the robot as without the attacker.
    assert hit["slave"].target == clean["slave"].target
    stalled = hit["slave"].stats.link_losses + clean["slave"].stats.link_losses
    if a.accepted == hit["loop"].sent and not stalled:
        assert _steps(hit["targets"]) == _steps(clean["targets"])


def _steps(targets):
    """From the first datagram on (before it, how often the slave ticked depends on when
    the master started): each status the robot was given, with the task it ended on. The
    slave hands the robot every status, but datagrams waiting together reach it as one
    target (``edges.loops.slave``), so a value in between may be passed over in one run
    and not in another."""
    i = next(i for i, t in enumerate(targets) if not t.link_lost)
    out: list[tuple] = []
    for t in targets[i:]:
        if out and out[-1][0] == t.status:
            out[-1] = (t.status, t.task)
        else:
            out.append((t.status, t.task))
    return out
