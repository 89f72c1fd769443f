"""The authenticated link mode: Sealer/Opener properties, keys, the runners and the CLI.

The attacker process on real UDP is in ``test_link_auth_attack.py``.
"""

import os
import stat
import subprocess
import sys
import threading
import time
from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _helpers import key_file, read_jsonl, wait_until
from handyman.cli import main
from handyman.core.link.transport import Loopback
from handyman.core.master.session import MasterSession
from handyman.core.slave import SlaveConfig, SlaveMachine, SlaveState, SlaveStats
from handyman.edges.loops.runner import JsonLog, MasterLoop, run_master, run_slave
from handyman.edges.net.auth import (
    DATAGRAM_SIZE,
    MIN_KEY_BYTES,
    SEQUENCE_BYTES,
    TAG_BYTES,
    AuthStats,
    Opened,
    Opener,
    Rejected,
    SealedSender,
    Sealer,
    generate_key,
    load_key,
    parse_key,
    sequence_now,
    session_floor,
    write_key,
)
from handyman.errors import DataFileError, HandymanWarning, LinkError
from link_script import INDEX, Robot, scripted, three_finger_manipulation

KEY = bytes(range(32))
OTHER_KEY = bytes(range(1, 33))
WINDOW = 64
WAIT = 10.0

keys = st.binary(min_size=MIN_KEY_BYTES, max_size=64)
starts = st.integers(0, 2**63)
commands = st.integers(0, 255)


def test_datagram_layout():
    d = Sealer(KEY, first_sequence=0x0102030405060708).seal(0xE4)
    assert len(d) == DATAGRAM_SIZE == SEQUENCE_BYTES + 1 + TAG_BYTES == 17
    assert d[:8] == bytes.fromhex("0102030405060708") and d[8] == 0xE4
    # The tag is HMAC-SHA256 over the context, the sequence and the byte, truncated.
    import hashlib
    import hmac

    full = hmac.new(KEY, b"handyman link v1\x00" + d[:9], hashlib.sha256).digest()
    assert d[9:] == full[:8]


# -- properties --------------------------------------------------------------------------


@given(keys, starts, st.lists(commands, min_size=1, max_size=80))
def test_every_sealed_datagram_opens_once(key, start, data):
    sealer, opener = Sealer(key, start), Opener(key)
    sealed = [sealer.seal(b) for b in data]
    assert [opener.open(d) for d in sealed] == [Opened(start + i, b) for i, b in enumerate(data)]
    again = [opener.open(d) for d in sealed]
    assert all(r in (Rejected.REPLAYED, Rejected.STALE) for r in again)
    n = len(data)
    assert opener.stats == AuthStats(accepted=n, replayed=min(n, WINDOW), stale=max(0, n - WINDOW))


@given(keys, starts, commands, st.data())
def test_any_single_bit_flip_is_rejected_as_forged(key, start, byte, data):
    d = bytearray(Sealer(key, start).seal(byte))
    bit = data.draw(st.integers(0, 8 * DATAGRAM_SIZE - 1))
    d[bit // 8] ^= 1 << (bit % 8)
    opener = Opener(key)
    assert opener.open(bytes(d)) is Rejected.FORGED
    assert opener.stats == AuthStats(forged=1) and opener.highest is None


@given(keys, starts, commands)
def test_wrong_key_is_rejected(key, start, byte):
    other = bytes(b ^ 0x5A for b in key)
    assert Opener(other).open(Sealer(key, start).seal(byte)) is Rejected.FORGED


@given(keys, starts, commands, st.binary(max_size=40))
def test_truncated_or_extended_is_malformed(key, start, byte, extra):
    d = Sealer(key, start).seal(byte)
    opener = Opener(key)
    for cut in range(DATAGRAM_SIZE):
        assert opener.open(d[:cut]) is Rejected.MALFORMED
    if extra:
        assert opener.open(d + extra) is Rejected.MALFORMED
    assert opener.stats.accepted == 0 and opener.highest is None


def _model(deliveries, window, floor=0):
    """What a set-based reference would decide for each delivered sequence number."""
    seen: set[int] = set()
    out = []
    for seq in deliveries:
        top = max(seen, default=None)
        if seq < floor or (top is not None and seq <= top - window):
            out.append(Rejected.STALE)
        elif seq in seen:
            out.append(Rejected.REPLAYED)
        else:
            seen.add(seq)
            out.append("ok")
    return out


@settings(max_examples=300)
@given(
    st.lists(st.integers(0, 200), max_size=150),
    st.sampled_from([1, 2, 8, 64, 100]),
    st.integers(0, 40),
)
def test_window_agrees_with_a_reference_model(offsets, window, floor):
    """Any delivery order, with duplicates and gaps, against the definition."""
    start = 1_000
    sealer = Sealer(KEY, start)
    sealed = [sealer.seal(i % 256) for i in range(201)]
    opener = Opener(KEY, window=window, floor=start + floor)
    got = [opener.open(sealed[k]) for k in offsets]
    want = _model([start + k for k in offsets], window, start + floor)
    assert [("ok" if isinstance(g, Opened) else g) for g in got] == want
    for g, k in zip(got, offsets, strict=True):
        if isinstance(g, Opened):
            assert g == Opened(start + k, k % 256)


@given(st.permutations(range(WINDOW)), starts)
def test_any_permutation_within_the_window_is_accepted_exactly_once(order, start):
    sealer = Sealer(KEY, start)
    sealed = [sealer.seal(i % 256) for i in range(WINDOW)]
    opener = Opener(KEY)
    assert all(isinstance(opener.open(sealed[i]), Opened) for i in order)
    assert all(opener.open(sealed[i]) is Rejected.REPLAYED for i in order)
    assert opener.stats == AuthStats(accepted=WINDOW, replayed=WINDOW)


@given(st.integers(0, 2**40), st.integers(WINDOW, 2**40))
def test_replays_within_and_left_of_the_window(back, jump):
    """After a jump ahead (even a huge one), older numbers are stale, and fast to judge."""
    sealer = Sealer(KEY, 10**12)
    first = sealer.seal(1)
    opener = Opener(KEY)
    assert isinstance(opener.open(first), Opened)
    far = Sealer(KEY, 10**12 + jump).seal(2)
    assert isinstance(opener.open(far), Opened)
    assert opener.open(first) is Rejected.STALE
    assert opener.open(far) is Rejected.REPLAYED
    older = Sealer(KEY, max(0, 10**12 + jump - back)).seal(3)
    got = opener.open(older)
    if back >= WINDOW:
        assert got is Rejected.STALE
    elif back == 0:
        assert got is Rejected.REPLAYED  # the sequence number counts, not the content
    else:
        assert got == Opened(10**12 + jump - back, 3)


def test_a_forged_sequence_cannot_move_the_window():
    sealer = Sealer(KEY, 500)
    opener = Opener(KEY)
    assert isinstance(opener.open(sealer.seal(0xE0)), Opened)
    ahead = bytearray(Sealer(OTHER_KEY, 500 + 10**9).seal(0xE0))  # valid-looking, wrong key
    assert opener.open(bytes(ahead)) is Rejected.FORGED
    assert opener.highest == 500
    assert opener.open(sealer.seal(0xE0)) == Opened(501, 0xE0)


def test_a_restarted_master_is_accepted_and_the_old_session_is_stale():
    old = Sealer(KEY, sequence_now())
    first_session = [old.seal(0xE0) for _ in range(200)]
    opener = Opener(KEY)
    assert all(isinstance(opener.open(d), Opened) for d in first_session)
    # A restart takes longer than 200 datagrams' worth of microseconds: the new session
    # starts once the clock has passed the old one's sequence numbers.
    assert wait_until(lambda: sequence_now() > old.next_sequence, WAIT)
    new = Sealer(KEY, sequence_now())
    assert new.next_sequence > old.next_sequence
    assert isinstance(opener.open(new.seal(0xE4)), Opened)
    assert all(opener.open(d) is Rejected.STALE for d in first_session)


def test_a_restarted_slave_refuses_sessions_older_than_itself():
    before = Sealer(KEY, sequence_now())
    recorded = [before.seal(0xE4) for _ in range(10)]
    # The slave starts more than START_GRACE (1 s) after that session began: its floor is
    # above the recording's sequence numbers.
    assert wait_until(lambda: session_floor() > before.next_sequence, WAIT, interval=0.02)
    opener = Opener(KEY, floor=session_floor())
    assert all(opener.open(d) is Rejected.STALE for d in recorded)
    assert isinstance(opener.open(Sealer(KEY, sequence_now()).seal(0xE4)), Opened)


def test_bad_arguments():
    with pytest.raises(LinkError, match=r"16\.\.1024 bytes, got 15"):
        Sealer(b"x" * 15, 0)
    with pytest.raises(LinkError, match=r"16\.\.1024 bytes"):
        Opener(b"x" * 2000)
    with pytest.raises(LinkError, match="window"):
        Opener(KEY, window=0)
    with pytest.raises(LinkError, match=r"0\.\.255"):
        Sealer(KEY, 0).seal(256)
    with pytest.raises(LinkError, match="outside"):
        Sealer(KEY, 2**64)
    last = Sealer(KEY, 2**64 - 1)
    last.seal(1)
    with pytest.raises(LinkError, match="exhausted"):
        last.seal(1)
    with pytest.raises(LinkError, match="one byte"):
        SealedSender(Loopback(), Sealer(KEY, sequence_now())).send(b"\xe0\xe0")


# -- keys --------------------------------------------------------------------------------


def test_key_files_hex_raw_and_env(tmp_path, monkeypatch):
    key = generate_key()
    assert len(key) == 32 and generate_key() != key
    hexfile, rawfile = tmp_path / "k.hex", tmp_path / "k.raw"
    write_key(str(hexfile), key)
    assert stat.S_IMODE(hexfile.stat().st_mode) == 0o600
    assert hexfile.read_text() == key.hex() + "\n"
    key_file(rawfile, key)
    assert load_key(str(hexfile)) == load_key(str(rawfile)) == key
    monkeypatch.setenv("HANDYMAN_LINK_KEY", " " + key.hex().upper() + "\n")
    assert load_key("env:HANDYMAN_LINK_KEY") == load_key("env:") == key
    with pytest.raises(DataFileError, match="exists; pass --force"):
        write_key(str(hexfile), key)
    write_key(str(hexfile), b"\x01" * 16, overwrite=True)
    assert load_key(str(hexfile)) == b"\x01" * 16


def test_key_problems_name_the_file(tmp_path, monkeypatch):
    short = key_file(tmp_path / "short.key", "00112233")
    with pytest.raises(DataFileError, match=r"short\.key: the key is 4 bytes; at least 16"):
        load_key(str(short))
    with pytest.raises(DataFileError, match=r"missing\.key: cannot read the key file"):
        load_key(str(tmp_path / "missing.key"))
    with pytest.raises(DataFileError, match="not a key"):
        parse_key(b"x" * 5000, source="big")
    monkeypatch.delenv("NO_SUCH_KEY_VAR", raising=False)
    with pytest.raises(LinkError, match="NO_SUCH_KEY_VAR is not set"):
        load_key("env:NO_SUCH_KEY_VAR")
    monkeypatch.setenv("SHORT_KEY", "abcd")
    with pytest.raises(DataFileError, match=r"\$SHORT_KEY: the key is 2 bytes"):
        load_key("env:SHORT_KEY")


@pytest.mark.parametrize("mode", [0o644, 0o640, 0o604, 0o620, 0o602, 0o660])
def test_a_key_file_others_can_read_or_write_is_refused(tmp_path, mode):
    path = key_file(tmp_path / "open.key", KEY.hex(), mode)
    with pytest.raises(DataFileError, match=rf"mode {mode:03o}\).*chmod 600 .*--insecure-key-ok"):
        load_key(str(path))
    with pytest.warns(HandymanWarning, match="chmod 600"):
        assert load_key(str(path), insecure_ok=True) == KEY
    path.chmod(0o600)
    assert load_key(str(path)) == KEY  # the fix the message gives works


# -- the runners -------------------------------------------------------------------------


def test_authenticated_session_in_process(tmp_path):
    link = Loopback()
    gloves, recognize = scripted(three_finger_manipulation().frames)
    opener = Opener(KEY, floor=session_floor())
    loop = MasterLoop(
        recognize, MasterSession(INDEX), SealedSender(link, Sealer(KEY, sequence_now()))
    )
    summary = run_master(gloves, loop, speed=0)
    machine = SlaveMachine(SlaveConfig(watchdog=WAIT), start=time.monotonic())
    log = JsonLog(str(tmp_path / "s.jsonl"))
    got = run_slave(link, machine, log=log, idle_exit=0.2, opener=opener)
    log.close()
    t = got.target
    assert (t.state, t.manipulation, t.task, t.holding) == (
        SlaveState.MANIPULATION,
        summary.status.manipulation,
        summary.task,
        False,
    )
    assert got.auth == AuthStats(accepted=loop.sent) == opener.stats
    final = read_jsonl(tmp_path / "s.jsonl")[-1]
    assert final["stats"] == {
        "received": loop.sent,
        "invalid": 0,
        "unknown_peer": 0,
        "auth": {"accepted": loop.sent, "malformed": 0, "forged": 0, "replayed": 0, "stale": 0},
    }


def test_rejected_datagrams_never_keep_a_lost_link_alive():
    """A forger flooding after the master went quiet: the watchdog still fires, idle exit too."""
    link = Loopback()
    sealer = Sealer(KEY, sequence_now())
    for _ in range(3):
        link.send(sealer.seal(0xE4))  # grasp3, confirmed
    machine = SlaveMachine(SlaveConfig(watchdog=0.05), start=time.monotonic())
    opener = Opener(KEY)
    done = threading.Event()
    sent = 0

    def forge():
        """Two forgeries at a time, the next as soon as the slave has rejected them: a
        flood as fast as the slave drains, however the threads are scheduled."""
        nonlocal sent
        fake = Sealer(OTHER_KEY, sealer.next_sequence)
        deadline = time.monotonic() + WAIT
        while not done.is_set() and time.monotonic() < deadline:
            link.send(fake.seal(0xE4))
            real = sealer.seal(0xE4)  # what the master would send next, then altered
            link.send(real[:-1] + bytes((real[-1] ^ 1,)))
            sent += 2
            wait_until(lambda n=sent: done.is_set() or opener.stats.forged >= n, WAIT, 0.0005)

    forger = threading.Thread(target=forge, daemon=True)
    forger.start()
    started = time.monotonic()
    try:
        summary = run_slave(link, machine, idle_exit=0.3, opener=opener)
    finally:
        done.set()
        forger.join(WAIT)
    assert summary.reason == "idle" and time.monotonic() - started < WAIT
    assert summary.target.link_lost and summary.target.holding
    assert summary.stats.link_losses == 1 and summary.stats.received == 3
    assert summary.auth.accepted == 3 and summary.auth.forged > 50
    assert summary.auth.forged <= sent


MASTER = ("127.0.0.1", 40001)
STRANGER = ("127.0.0.1", 40002)


def test_a_copy_from_another_sender_is_not_opened():
    """A sniffed datagram re-sent from elsewhere cannot use up the master's sequence number."""
    link = Loopback(MASTER)
    sealer = Sealer(KEY, sequence_now())
    link.send_from(Sealer(OTHER_KEY).seal(0xE4), STRANGER)  # forged: opened, cannot pair
    link.send_from(sealer.seal(0xE4)[:-1] + b"\x00", STRANGER)
    for _ in range(2):
        link.send(sealer.seal(0xE4))  # grasp3, confirmed: pairs the master
    for _ in range(3):
        copy = sealer.seal(0xE4)
        link.send_from(copy, STRANGER)  # arrives first
        link.send(copy)
    machine = SlaveMachine(SlaveConfig(watchdog=WAIT), start=time.monotonic())
    summary = run_slave(link, machine, idle_exit=0.1, opener=Opener(KEY))
    assert summary.auth == AuthStats(accepted=5, forged=2)  # the copies were never opened
    assert summary.stats == SlaveStats(received=5, unknown_peer=3)
    assert machine.peer == MASTER and summary.target.state is SlaveState.GRASP


def test_a_failing_checkpoint_holds_the_robot_and_writes_the_final_line(tmp_path):
    def checkpoint(seq: int) -> None:
        if seq >= 2:
            raise LinkError("disk full")

    link = Loopback()
    sealer = Sealer(KEY, first_sequence=0)
    for _ in range(3):
        link.send(sealer.seal(0xE4))  # grasp3, confirmed; the third needs a checkpoint
    opener = Opener(KEY, checkpoint=checkpoint, checkpoint_every=2)
    robot = Robot()
    log = JsonLog(str(tmp_path / "s.jsonl"))
    machine = SlaveMachine(SlaveConfig(watchdog=WAIT), start=time.monotonic())
    with pytest.raises(LinkError, match="disk full"):
        run_slave(link, machine, log=log, idle_exit=WAIT, opener=opener, robot=robot)
    log.close()
    grasping = machine.target
    assert grasping.state is SlaveState.GRASP and not grasping.holding
    assert robot.targets[-2:] == [grasping, replace(grasping, holding=True)]
    final = read_jsonl(tmp_path / "s.jsonl")[-1]
    assert final["event"] == "final" and final["state"] == "grasp"
    assert final["stats"] == {
        "received": 2,
        "invalid": 0,
        "unknown_peer": 0,
        "auth": {"accepted": 2, "malformed": 0, "forged": 0, "replayed": 0, "stale": 0},
    }


def test_mismatched_modes_are_explained(tmp_path):
    link = Loopback()
    link.send(b"\xe4")  # a plain master talking to an authenticated slave
    link.send(Sealer(OTHER_KEY).seal(0xE4))  # a master with another key
    link.send(b"\xe4")
    notes = []
    log = JsonLog(str(tmp_path / "a.jsonl"))
    s = run_slave(
        link,
        SlaveMachine(start=time.monotonic()),
        log=log,
        idle_exit=0.1,
        opener=Opener(KEY),
        notice=notes.append,
    )
    log.close()
    assert s.auth == AuthStats(malformed=2, forged=1) and s.stats.received == 0
    assert len(notes) == 2  # once per reason
    assert "1-byte" in notes[0] and "without --auth" in notes[0]
    assert "wrong tag" in notes[1] and "another key" in notes[1]
    events = read_jsonl(tmp_path / "a.jsonl")
    auth = [e for e in events if e["event"] == "auth"]
    assert [(e["rejected"], e["length"], e["source"]) for e in auth] == [
        ("malformed", 1, "loopback:1"),
        ("forged", 17, "loopback:1"),
    ]
    # And the other way round: a plain slave hearing sealed datagrams.
    link.send(Sealer(KEY, sequence_now()).seal(0xE4))
    notes.clear()
    s = run_slave(link, SlaveMachine(start=time.monotonic()), idle_exit=0.1, notice=notes.append)
    assert s.auth is None and s.stats.unknown_peer == 1  # not a state word: cannot pair
    assert len(notes) == 1 and "running with --auth?" in notes[0]


# -- the CLI -----------------------------------------------------------------------------


def test_keygen_cli(tmp_path, capsys):
    out = tmp_path / "link.key"
    assert main(["link", "keygen", "--out", str(out)]) == 0
    assert "32-byte key" in capsys.readouterr().err
    assert stat.S_IMODE(out.stat().st_mode) == 0o600 and len(load_key(str(out))) == 32
    assert main(["link", "keygen", "--out", str(out)]) == 1
    assert "exists; pass --force" in capsys.readouterr().err
    assert main(["link", "keygen", "--out", str(out), "--force", "--bytes", "16"]) == 0
    assert len(load_key(str(out))) == 16
    with pytest.raises(SystemExit):
        main(["link", "keygen", "--out", str(out), "--bytes", "8"])
    assert "must be in 16..1024" in capsys.readouterr().err


def test_cli_key_errors_are_one_line(tmp_path, capsys):
    bad = key_file(tmp_path / "bad.key", "abc")
    for verb in (["slave", "--idle-exit", "0.1"], ["master", "--glove", "sim://XT?mode=3"]):
        assert main([*verb, "--auth", str(bad)]) == 1
        err = capsys.readouterr().err
        assert err.startswith("handyman: error: ") and str(bad) in err and "Traceback" not in err


def test_master_and_slave_processes_with_auth(tmp_path):
    """The CLI verbs end to end with --auth: every datagram accepted, none rejected."""
    key = tmp_path / "link.key"
    assert main(["link", "keygen", "--out", str(key)]) == 0
    slave = subprocess.Popen(
        [
            *(sys.executable, "-m", "handyman", "slave", "--listen", "udp://127.0.0.1:0"),
            *("--auth", str(key), "--idle-exit", "30", "--log", str(tmp_path / "s.jsonl")),
        ],
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = slave.stderr.readline()
        assert line.startswith("handyman: slave: listening on udp://127.0.0.1:"), line
        address = line.rsplit(" ", 1)[1].strip()
        env = {**os.environ, "HANDYMAN_LINK_KEY": key.read_text()}
        master = subprocess.run(
            [
                *(sys.executable, "-m", "handyman", "master", "--glove", "sim://XT?mode=3"),
                *("--slave", address, "--speed", "16", "--tail", "20", "--auth", "env:"),
                *("--log", str(tmp_path / "m.jsonl")),
            ],
            capture_output=True,
            text=True,
            timeout=60,
            env=env,
        )
        assert master.returncode == 0, master.stderr
        assert "sealed datagrams" in master.stderr
        sent = read_jsonl(tmp_path / "m.jsonl")[-1]["stats"]["sent"]
        assert wait_until(  # a stats line within a second of the last datagram
            lambda: f'"received": {sent},' in (tmp_path / "s.jsonl").read_text(), WAIT, 0.1
        )
        slave.terminate()
        assert slave.wait(WAIT) == 0
        rest = slave.stderr.read()
    finally:
        if slave.poll() is None:
            slave.kill()
            slave.wait(WAIT)
        slave.stderr.close()
    final = read_jsonl(tmp_path / "s.jsonl")[-1]
    assert final["stats"]["received"] == sent
    assert final["stats"]["auth"] == {
        "accepted": sent,
        "malformed": 0,
        "forged": 0,
        "replayed": 0,
        "stale": 0,
    }
    assert "0 rejected" in rest
