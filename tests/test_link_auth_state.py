"""The slave's persistent replay state: a restarted slave rejoins the running master and
still refuses everything its previous run accepted."""

from __future__ import annotations

import os
import stat

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from handyman.cli import main
from handyman.edges.net.auth import CHECKPOINT_EVERY, Opened, Opener, Rejected, ReplayState, Sealer
from handyman.errors import DataFileError, LinkError

KEY = bytes(range(32))


@settings(max_examples=60, deadline=None)
@given(
    start=st.integers(0, 2**40),
    sent=st.integers(1, 400),
    lost=st.sets(st.integers(0, 399), max_size=200),
    crash_after=st.integers(0, 399),
    every=st.integers(1, 120),
)
def test_restart_from_the_state_refuses_every_accepted_datagram(
    tmp_path_factory, start, sent, lost, crash_after, every
):
    """Whatever was lost and wherever the slave crashed, nothing the first run accepted
    opens in the second, and the running master is back within ``every`` datagrams."""
    path = tmp_path_factory.mktemp("state") / "replay"
    state = ReplayState(path, every)
    sealer = Sealer(KEY, first_sequence=start)
    datagrams = [sealer.seal(i % 256) for i in range(sent)]
    first = state.opener(KEY, default_floor=0)
    accepted = []
    for i, d in enumerate(datagrams[: min(crash_after, sent - 1) + 1]):
        if i not in lost and isinstance(first.open(d), Opened):
            accepted.append(d)
    second = state.opener(KEY, default_floor=0)
    for d in accepted:
        assert second.open(d) in (Rejected.STALE, Rejected.REPLAYED)
    # The master keeps sending: within `every` new datagrams one opens.
    fresh = [sealer.seal(7) for _ in range(every + 1)]
    assert any(isinstance(second.open(d), Opened) for d in fresh)


def test_without_a_file_the_default_floor_applies_and_the_first_accept_saves(tmp_path):
    state = ReplayState(tmp_path / "replay")
    assert state.load() is None
    assert state.floor(default=1234) == 1234
    opener = state.opener(KEY, default_floor=0)
    sealer = Sealer(KEY, first_sequence=5000)
    assert isinstance(opener.open(sealer.seal(1)), Opened)
    assert state.load() == 5000
    for _ in range(CHECKPOINT_EVERY - 1):
        opener.open(sealer.seal(1))
    assert state.load() == 5000  # highest is 5089 < 5000 + 90: no save yet
    opener.open(sealer.seal(1))
    assert state.load() == 5000 + CHECKPOINT_EVERY
    assert state.floor(default=0) == 5000 + 2 * CHECKPOINT_EVERY


def test_a_failing_checkpoint_accepts_nothing():
    calls = []

    def fail(seq: int) -> None:
        calls.append(seq)
        raise LinkError("disk full")

    opener = Opener(KEY, checkpoint=fail)
    with pytest.raises(LinkError, match="disk full"):
        opener.open(Sealer(KEY, first_sequence=10).seal(3))
    assert calls == [10]
    assert opener.highest is None
    assert opener.stats.accepted == 0


@pytest.mark.parametrize(
    ("content", "match"),
    [("", "one sequence number"), ("12x\n", "one sequence number"), ("-5", "one sequence number"),
     (str(2**64), "one sequence number"), (b"\xff\xfe", "not ASCII")],
)  # fmt: skip
def test_broken_state_files_name_the_file(tmp_path, content, match):
    path = tmp_path / "replay"
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    with pytest.raises(DataFileError, match=match) as info:
        ReplayState(path).load()
    assert str(path) in str(info.value)


def test_save_is_atomic_and_unwritable_is_a_link_error(tmp_path):
    state = ReplayState(tmp_path / "replay")
    state.save(42)
    assert (tmp_path / "replay").read_text() == "42\n"
    assert not (tmp_path / "replay.tmp").exists()
    with pytest.raises(LinkError, match="cannot save the replay state"):
        ReplayState(tmp_path / "missing-dir" / "replay").save(1)


def test_save_fsyncs_the_file_and_then_its_directory(tmp_path, monkeypatch):
    synced = []
    fsync = os.fsync

    def spy(fd: int) -> None:
        synced.append(stat.S_ISDIR(os.fstat(fd).st_mode))
        fsync(fd)

    monkeypatch.setattr(os, "fsync", spy)
    ReplayState(tmp_path / "replay").save(7)
    assert synced == [False, True]  # the new file's data, then the rename in the directory


def test_cli_checks_the_state_option(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:  # an argument mistake: exit 2 (it was 1)
        main(["slave", "--auth-state", str(tmp_path / "s"), "--idle-exit", "0.1"])
    assert exc.value.code == 2
    assert "--auth-state needs --auth" in capsys.readouterr().err
    key = tmp_path / "key"
    assert main(["link", "keygen", "--out", str(key)]) == 0
    bad = tmp_path / "state"
    bad.write_text("garbage")
    capsys.readouterr()
    code = main(["slave", "--auth", str(key), "--auth-state", str(bad), "--idle-exit", "0.1"])
    assert code == 1
    err = capsys.readouterr().err
    assert str(bad) in err and "one sequence number" in err
