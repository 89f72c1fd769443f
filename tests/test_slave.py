"""The slave state machine: its table, confirmation, values, watchdog, peers, bad input."""

import re
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from handyman.link.codec import StateWord, ValueWord, encode
from handyman.master import MasterState, MasterStatus
from handyman.slave import (
    TRANSITIONS,
    SlaveConfig,
    SlaveMachine,
    SlaveState,
    SlaveStats,
    SlaveStatus,
    TaskTarget,
)
from handyman.taskspace import Dof, Mode, TaskPosition

M = MasterState
T = SlaveState
MASTER = ("127.0.0.1", 40001)
STRANGER = ("127.0.0.1", 40002)
DT = 1 / 90  # one glove frame
STATE_MACHINES_MD = Path(__file__).parent.parent / "docs" / "state-machines.md"


def sw(state, dof=None) -> bytes:
    return bytes((encode(StateWord(MasterStatus(state, dof))),))


def vw(dof, level) -> bytes:
    return bytes((encode(ValueWord(dof, level)),))


def target(
    state=T.STANDBY,
    mode=None,
    manipulation=None,
    task=TaskPosition.ZERO,
    holding=False,
    link_lost=False,
) -> TaskTarget:
    return TaskTarget(
        state, mode, manipulation, state in (T.GRASP, T.MANIPULATION), task, holding, link_lost
    )


class Feed:
    """Feeds datagrams one frame apart and checks the whole state after each."""

    def __init__(self, **config):
        self.t = 0.0
        self.slave = SlaveMachine(SlaveConfig(**config), start=0.0)

    def __call__(self, data: bytes, source=MASTER, dt=DT):
        self.t += dt
        return self.slave.receive(data, source, self.t)


# -- the table ---------------------------------------------------------------------------


def test_table_has_a_row_for_every_case_that_can_arise():
    kinds = ("standby", "formation", "grasp", "manipulation")
    expected = {(s, k) for s in SlaveState for k in kinds}
    expected |= {(s, "other_mode") for s in (T.GRASP, T.MANIPULATION)}
    assert set(TRANSITIONS) == expected


def test_no_formation_state_and_release_only_after_holding():
    assert {s.value for s in SlaveState} == {"standby", "grasp", "manipulation", "release"}
    for (state, _kind), new in TRANSITIONS.items():
        if new is T.RELEASE and state is not T.RELEASE:
            assert state in (T.GRASP, T.MANIPULATION)
        if new is T.MANIPULATION:
            assert state in (T.GRASP, T.MANIPULATION)  # never manipulate without a grasp


def test_docs_table_and_diagram_match_code():
    text = STATE_MACHINES_MD.read_text()
    section = text.split("## Slave", 1)[1].split("\n## ", 1)[0]
    rows = re.findall(r"^\| (\w+) \| (\w+) \| (\w+) \|$", section, re.M)
    table = {(T(a), k): T(b) for a, k, b in rows if a != "state"}
    assert table == dict(TRANSITIONS)
    edges = set(re.findall(r"^\s+(\w+) --> (\w+) : (.+)$", section, re.M))
    expected: dict[tuple[str, str], set[str]] = {}
    for (a, k), b in TRANSITIONS.items():
        if a is not b:
            expected.setdefault((a.value, b.value), set()).add(k)
    assert {(a, b): set(label.split(", ")) for a, b, label in edges} == expected


# -- state words -------------------------------------------------------------------------


def test_start_up_holds_until_a_confirmed_state_word():
    f = Feed()
    assert f.slave.target == target(holding=True, link_lost=True)
    assert f(sw(M.GRASP3)) == target(holding=True)  # heard once: pending
    assert f(sw(M.GRASP3)) == target(T.GRASP, Mode.THREE)
    assert f.slave.stats == SlaveStats(received=2)


def test_full_session_whole_state_after_every_word():
    f = Feed()
    three = Mode.THREE
    steps = [
        (sw(M.STANDBY), target(holding=True)),
        (sw(M.STANDBY), target()),
        (sw(M.FORMATION3), target()),
        (sw(M.FORMATION3), target()),  # no formation state on the slave
        (sw(M.GRASP3), target()),
        (sw(M.GRASP3), target(T.GRASP, three)),
        (vw(Dof.XR, 3), target(T.GRASP, three)),  # values need manipulation
        (sw(M.MANIPULATION3, Dof.XR), target(T.GRASP, three)),
        (sw(M.MANIPULATION3, Dof.XR), target(T.MANIPULATION, three, Dof.XR)),
        (vw(Dof.XR, 1), target(T.MANIPULATION, three, Dof.XR)),  # first of a run: waits
        (vw(Dof.XR, 2), target(T.MANIPULATION, three, Dof.XR, TaskPosition(XR=2.0))),  # median
        (vw(Dof.XR, 2), target(T.MANIPULATION, three, Dof.XR, TaskPosition(XR=4.0))),
        (sw(M.MANIPULATION3, Dof.XT), target(T.MANIPULATION, three, Dof.XR, TaskPosition(XR=4.0))),
        (sw(M.MANIPULATION3, Dof.XT), target(T.MANIPULATION, three, Dof.XT, TaskPosition(XR=4.0))),
        (vw(Dof.XT, -3), target(T.MANIPULATION, three, Dof.XT, TaskPosition(XR=4.0))),
        (vw(Dof.XT, -3), target(T.MANIPULATION, three, Dof.XT, TaskPosition(XR=4.0, XT=-3.0))),
        (vw(Dof.XR, 2), target(T.MANIPULATION, three, Dof.XT, TaskPosition(XR=4.0, XT=-3.0))),
        (sw(M.FORMATION3), target(T.MANIPULATION, three, Dof.XT, TaskPosition(XR=4.0, XT=-3.0))),
        (sw(M.FORMATION3), target(T.RELEASE, three)),
        (sw(M.FORMATION3), target(T.RELEASE, three)),
        (sw(M.STANDBY), target(T.RELEASE, three)),
        (sw(M.STANDBY), target()),
    ]
    for i, (data, expected) in enumerate(steps):
        assert f(data) == expected, i
    assert f.slave.stats == SlaveStats(received=len(steps), ignored=1)


def test_a_single_stale_word_never_acts():
    f = Feed()
    for data in (
        sw(M.GRASP3),
        sw(M.GRASP3),
        sw(M.MANIPULATION3, Dof.ZT),
        sw(M.MANIPULATION3, Dof.ZT),
    ):
        f(data)
    state = target(T.MANIPULATION, Mode.THREE, Dof.ZT)
    for stale in (sw(M.GRASP3), sw(M.FORMATION3), sw(M.STANDBY), sw(M.MANIPULATION5, Dof.ZT)):
        assert f(stale) == state
        assert f(sw(M.MANIPULATION3, Dof.ZT)) == state


def test_manipulation_word_with_nothing_held_grasps_first():
    f = Feed()
    f(sw(M.MANIPULATION5, Dof.YR))
    assert f(sw(M.MANIPULATION5, Dof.YR)) == target(T.GRASP, Mode.FIVE)
    assert f(sw(M.MANIPULATION5, Dof.YR)) == target(T.MANIPULATION, Mode.FIVE, Dof.YR)


def test_other_mode_lets_go_before_grasping_again():
    f = Feed()
    for data in (sw(M.GRASP2),) * 2 + (sw(M.MANIPULATION2, Dof.YT),) * 2 + (vw(Dof.YT, 4),) * 2:
        f(data)
    assert f.slave.target == target(T.MANIPULATION, Mode.TWO, Dof.YT, TaskPosition(YT=4.0))
    f(sw(M.MANIPULATION3, Dof.XR))
    assert f(sw(M.MANIPULATION3, Dof.XR)) == target(T.RELEASE, Mode.TWO)
    assert f(sw(M.MANIPULATION3, Dof.XR)) == target(T.GRASP, Mode.THREE)
    assert f(sw(M.MANIPULATION3, Dof.XR)) == target(T.MANIPULATION, Mode.THREE, Dof.XR)


def test_grasp_word_during_manipulation_means_a_missed_release():
    f = Feed()
    for data in (sw(M.GRASP3),) * 2 + (sw(M.MANIPULATION3, Dof.ZR),) * 2 + (vw(Dof.ZR, -2),):
        f(data)
    f(sw(M.GRASP3))
    assert f(sw(M.GRASP3)) == target(T.RELEASE, Mode.THREE)
    assert f(sw(M.GRASP3)) == target(T.GRASP, Mode.THREE)


# -- values ------------------------------------------------------------------------------


def manipulating(f: Feed, state=M.MANIPULATION3, dof=Dof.XR):
    grasp = {
        M.MANIPULATION2: M.GRASP2,
        M.MANIPULATION3: M.GRASP3,
        M.MANIPULATION_PISTOL: M.GRASP_PISTOL,
    }[state]
    for data in (sw(grasp), sw(grasp), sw(state, dof), sw(state, dof)):
        f(data)


def test_held_dof_values_need_an_adjacent_pair():
    f = Feed()
    manipulating(f, dof=Dof.XT)
    f(vw(Dof.XT, 5))
    assert f(vw(Dof.XT, 5)).task == TaskPosition(XT=5.0)
    assert f(vw(Dof.YR, 3)).task == TaskPosition(XT=5.0)  # a held DoF: pending
    assert f(vw(Dof.YR, 4)).task == TaskPosition(XT=5.0)  # differs: still pending
    assert f(vw(Dof.YR, 4)).task == TaskPosition(XT=5.0, YR=8.0)  # confirmed
    # Equal values with anything between them are not a pair (two corrupted bytes
    # rarely land next to each other).
    for between in (vw(Dof.XT, 5), sw(M.MANIPULATION3, Dof.XT), b"\x00"):
        f(between)
        f(vw(Dof.YT, 2))
        f(between)
        assert f(vw(Dof.YT, 2)).task == TaskPosition(XT=5.0, YR=8.0), between
    assert f.slave.stats == SlaveStats(received=21, invalid=2, gaps=2)  # around each 0x00


def test_active_dof_follows_the_median_of_adjacent_values():
    f = Feed()
    manipulating(f, dof=Dof.ZT)
    got = [f(vw(Dof.ZT, q)).task.ZT for q in (1, 2, 3, 4, 4, 9, 4, 4, 3, 0, 3, 2)]
    # One frame behind while moving; a lone outlier (9, 0) never moves it.
    assert got == [0.0, 1.0, 2.0, 3.0, 4.0, 4.0, 4.0, 4.0, 4.0, 3.0, 3.0, 3.0]
    f(sw(M.MANIPULATION3, Dof.ZT))  # a state word ends the run: the next value waits
    assert f(vw(Dof.ZT, 5)).task.ZT == 3.0
    assert f(vw(Dof.ZT, 5)).task.ZT == 5.0


@pytest.mark.parametrize("between", [b"", b"\xe0\xe0", b"\x00"])
def test_a_wrong_length_or_invalid_datagram_breaks_a_pair(between):
    f = Feed()
    manipulating(f, dof=Dof.ZT)
    f(vw(Dof.ZT, 5))
    f(between)
    assert f(vw(Dof.ZT, 5)).task.ZT == 0.0  # the first value of a new run: no median yet
    f(vw(Dof.YT, 2))  # a held DoF
    f(between)
    assert f(vw(Dof.YT, 2)).task == TaskPosition.ZERO
    assert f.slave.stats == SlaveStats(received=10, invalid=2, gaps=2)  # around each invalid one


def test_values_for_dofs_the_mode_lacks_are_ignored():
    f = Feed()
    manipulating(f, M.MANIPULATION2, Dof.XT)
    for _ in range(3):
        assert f(vw(Dof.ZR, 5)).task == TaskPosition.ZERO
    manipulating(g := Feed(), M.MANIPULATION_PISTOL, Dof.PG)
    assert g(vw(Dof.XR, 1)).task == TaskPosition.ZERO
    g(vw(Dof.PG, 7))
    assert g(vw(Dof.PG, 7)).task == TaskPosition(PG=7.0)
    assert (f.slave.stats.ignored, g.slave.stats.ignored) == (3, 1)


# -- watchdog ----------------------------------------------------------------------------


def test_watchdog_holds_and_resumes_on_a_confirmed_word():
    f = Feed(watchdog=0.1)
    manipulating(f, dof=Dof.YT)
    f(vw(Dof.YT, 6))
    f(vw(Dof.YT, 6))
    moving = target(T.MANIPULATION, Mode.THREE, Dof.YT, TaskPosition(YT=6.0))
    assert f.slave.tick(f.t + 0.0999) == moving  # not yet: strictly more than 0.1 s
    lost = target(
        T.MANIPULATION, Mode.THREE, Dof.YT, TaskPosition(YT=6.0), holding=True, link_lost=True
    )
    assert f.slave.tick(f.t + 0.101) == lost
    f.t += 0.2
    # Bytes return: the link is back, but values wait for a confirmed state word.
    assert f(vw(Dof.YT, 9)) == target(
        T.MANIPULATION, Mode.THREE, Dof.YT, TaskPosition(YT=6.0), holding=True
    )
    f(sw(M.MANIPULATION3, Dof.YT))
    assert f(sw(M.MANIPULATION3, Dof.YT)) == moving
    f(vw(Dof.YT, 9))
    assert f(vw(Dof.YT, 9)).task == TaskPosition(YT=9.0)
    assert f.slave.stats == SlaveStats(received=11, ignored=1, gaps=1, link_losses=1)


def test_a_late_datagram_first_registers_the_loss():
    f = Feed(watchdog=0.1)
    manipulating(f)
    assert f(sw(M.MANIPULATION3, Dof.XR), dt=0.5).holding  # the previous word is forgotten
    assert f.slave.stats.link_losses == 1


def test_gaps_count_pauses_longer_than_the_threshold():
    f = Feed(gap=0.015)
    f(sw(M.STANDBY))
    f(sw(M.STANDBY), dt=0.012)
    f(sw(M.STANDBY), dt=0.03)
    f(sw(M.STANDBY), dt=0.05)
    assert f.slave.stats.gaps == 2


# -- peers and bad input -----------------------------------------------------------------


def test_pairs_with_the_first_valid_state_word_sender():
    f = Feed()
    f(vw(Dof.XR, 1), STRANGER)  # not a state word: cannot pair
    f(b"\x00", STRANGER)
    f(sw(M.GRASP3), MASTER)
    f(sw(M.GRASP3), STRANGER)  # the master is paired now
    f(sw(M.GRASP3), MASTER)
    assert f.slave.peer == MASTER
    assert f.slave.target == target(T.GRASP, Mode.THREE)
    assert f.slave.stats == SlaveStats(received=2, unknown_peer=3, gaps=1)  # 2 frames apart


def test_re_pairs_only_after_the_link_is_lost():
    f = Feed(watchdog=0.1)
    f(sw(M.STANDBY), MASTER)
    f(sw(M.STANDBY), STRANGER)
    assert f.slave.peer == MASTER
    f(sw(M.STANDBY), STRANGER, dt=0.2)  # the master went silent: a restarted master pairs
    f(sw(M.STANDBY), MASTER)
    assert f.slave.peer == STRANGER
    assert f.slave.stats.unknown_peer == 2


def test_accepts_is_the_address_half_of_pairing():
    f = Feed(watchdog=0.1)
    assert f.slave.accepts(MASTER) and f.slave.accepts(STRANGER)  # unpaired: anyone may pair
    f(vw(Dof.XR, 1), STRANGER)  # a value cannot pair, so accepts does not change
    assert f.slave.peer is None and f.slave.accepts(MASTER)
    f(sw(M.STANDBY), MASTER)
    assert (f.slave.accepts(MASTER), f.slave.accepts(STRANGER)) == (True, False)
    f.slave.tick(f.t + 0.2)  # link lost: a restarted master may pair again
    assert (f.slave.accepts(MASTER), f.slave.accepts(STRANGER)) == (True, True)
    g = Feed(peer=("127.0.0.1", 0))
    assert g.slave.accepts(STRANGER) and not g.slave.accepts(("10.0.0.1", 40001))
    g.slave.tick(1.0)
    assert not g.slave.accepts(("10.0.0.1", 40001))  # a configured peer never changes


@pytest.mark.parametrize(
    "peer, accepted", [(MASTER, 1), (("127.0.0.1", 0), 2), (("10.0.0.1", 0), 0)]
)
def test_configured_peer(peer, accepted):
    f = Feed(peer=peer)
    f(sw(M.STANDBY), MASTER)
    f(sw(M.STANDBY), STRANGER)
    assert (f.slave.stats.received, f.slave.stats.unknown_peer) == (accepted, 2 - accepted)


def test_wrong_sizes_and_undefined_bytes_are_counted_invalid():
    f = Feed()
    f(sw(M.STANDBY))
    for data in (b"", b"\xe0\xe0", bytes(100), b"\xff", b"\x00", b"\xc0"):
        assert f(data) == target(holding=True)
    assert f.slave.stats == SlaveStats(received=7, invalid=6)


@given(
    st.lists(
        st.tuples(st.binary(max_size=3), st.sampled_from([MASTER, STRANGER]), st.floats(0, 0.2)),
        max_size=60,
    )
)
def test_nothing_a_sender_does_crashes_it(datagrams):
    f = Feed()
    for data, source, dt in datagrams:
        out = f(data, source, dt)
        assert out.grasped == (out.state in (T.GRASP, T.MANIPULATION))
        assert (out.manipulation is not None) == (out.state is T.MANIPULATION)
        if out.state is not T.MANIPULATION:
            assert out.task == TaskPosition.ZERO
    s = f.slave.stats
    assert s.received + s.unknown_peer == len(datagrams)
    assert s.invalid <= s.received


def test_status_and_config_validation():
    assert SlaveMachine().status == SlaveStatus()
    with pytest.raises(ValueError, match="watchdog"):
        SlaveConfig(watchdog=0)
    with pytest.raises(ValueError, match="gap"):
        SlaveConfig(gap=float("nan"))
