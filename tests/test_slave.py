"""The slave state machine: its table, confirmation, values, watchdog, peers, bad input."""

import re
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from handyman.core.link.codec import StateWord, ValueWord, encode
from handyman.core.master.machine import MasterState, MasterStatus
from handyman.core.slave import (
    TRANSITIONS,
    SlaveConfig,
    SlaveMachine,
    SlaveState,
    SlaveStats,
    SlaveStatus,
    TaskTarget,
)
from handyman.core.vocabulary import Dof, Mode, TaskPosition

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
    assert f.slave.heard_state is None
    assert f(sw(M.GRASP3)) == target(holding=True)  # heard once: pending
    assert f.slave.heard_state == StateWord(MasterStatus(M.GRASP3))  # heard, not acted on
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
        (vw(Dof.XR, 1), target(T.MANIPULATION, three, Dof.XR)),  # a run of one: waits
        (vw(Dof.XR, 2), target(T.MANIPULATION, three, Dof.XR)),
        (vw(Dof.XR, 2), target(T.MANIPULATION, three, Dof.XR)),  # two: waits
        (vw(Dof.XR, 2), target(T.MANIPULATION, three, Dof.XR, TaskPosition(XR=4.0))),  # three
        (sw(M.MANIPULATION3, Dof.XT), target(T.MANIPULATION, three, Dof.XR, TaskPosition(XR=4.0))),
        (sw(M.MANIPULATION3, Dof.XT), target(T.MANIPULATION, three, Dof.XT, TaskPosition(XR=4.0))),
        # The previous type's final value after the change: acts when the pair has ended.
        (vw(Dof.XR, 3), target(T.MANIPULATION, three, Dof.XT, TaskPosition(XR=4.0))),
        (vw(Dof.XR, 3), target(T.MANIPULATION, three, Dof.XT, TaskPosition(XR=4.0))),
        (vw(Dof.XT, -3), target(T.MANIPULATION, three, Dof.XT, TaskPosition(XR=6.0))),
        (vw(Dof.XT, -3), target(T.MANIPULATION, three, Dof.XT, TaskPosition(XR=6.0))),
        (vw(Dof.XT, -3), target(T.MANIPULATION, three, Dof.XT, TaskPosition(XR=6.0, XT=-3.0))),
        (vw(Dof.XR, 2), target(T.MANIPULATION, three, Dof.XT, TaskPosition(XR=6.0, XT=-3.0))),
        (sw(M.FORMATION3), target(T.MANIPULATION, three, Dof.XT, TaskPosition(XR=6.0, XT=-3.0))),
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
    for data in (sw(M.GRASP2),) * 2 + (sw(M.MANIPULATION2, Dof.YT),) * 2 + (vw(Dof.YT, 4),) * 3:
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


def joined(f: Feed, state=M.MANIPULATION3, dof=Dof.XT):
    """A slave that joins a manipulation under way: it knows none of the values yet."""
    for _ in range(3):
        f(sw(state, dof))  # standby -> grasp -> manipulation, without a grasp word
    assert f.slave.status == SlaveStatus(T.MANIPULATION, state.mode, dof)


def test_held_dof_refresh_acts_only_where_the_schedule_puts_it():
    f = Feed()
    joined(f, dof=Dof.XT)
    steady = sw(M.MANIPULATION3, Dof.XT)
    for _ in range(3):
        f(vw(Dof.XT, 5))
    assert f.slave.target.task == TaskPosition(XT=5.0)
    # The steady cycle's "A R R S": the pair acts on the state word after it.
    assert f(vw(Dof.YR, 4)).task == TaskPosition(XT=5.0)
    assert f(vw(Dof.YR, 4)).task == TaskPosition(XT=5.0)
    assert f(steady).task == TaskPosition(XT=5.0, YR=8.0)
    # Anywhere else a pair does nothing: between two active values (a corrupted datagram
    # the network duplicated), next to the genuine pair's other half (A R R' R' S and
    # A R' R' R S), after a lone state word, or with anything but a valid byte next to it.
    for seq in (
        [vw(Dof.XT, 5), vw(Dof.YT, 2), vw(Dof.YT, 2), vw(Dof.XT, 5)],
        [vw(Dof.XT, 5), vw(Dof.YT, 1), vw(Dof.YT, 2), vw(Dof.YT, 2), steady],
        [vw(Dof.XT, 5), vw(Dof.YT, 2), vw(Dof.YT, 2), vw(Dof.YT, 1), steady],
        [steady, vw(Dof.YT, 2), vw(Dof.YT, 2), vw(Dof.XT, 5)],
        [vw(Dof.XT, 5), vw(Dof.YT, 2), vw(Dof.YT, 2), b"\x00", steady],
        [b"\x00", vw(Dof.YT, 2), vw(Dof.YT, 2), steady],
    ):
        for data in seq:
            assert f(data).task == TaskPosition(XT=5.0, YR=8.0), seq
    # A duplicated genuine refresh is a run of three: it still acts.
    for data in (vw(Dof.XT, 5), vw(Dof.YT, 2), vw(Dof.YT, 2), vw(Dof.YT, 2), steady):
        now = f(data)
    assert now.task == TaskPosition(XT=5.0, YR=8.0, YT=2.0)


def test_a_known_dof_believes_a_surprising_refresh_only_when_the_next_one_agrees():
    f = Feed()
    manipulating(f, dof=Dof.XT)  # from a grasp it saw: every DoF is known to be 0
    steady = sw(M.MANIPULATION3, Dof.XT)
    refresh = [vw(Dof.XT, 0), vw(Dof.YR, 3), vw(Dof.YR, 3), steady]
    for data in [vw(Dof.XT, 0), vw(Dof.YR, 4), vw(Dof.YR, 4), steady]:
        assert f(data).task == TaskPosition.ZERO  # YR was never active: never heard 8 deg
    for data in refresh:  # the next refresh disagrees
        assert f(data).task == TaskPosition.ZERO
    for data in refresh[:-1]:
        assert f(data).task == TaskPosition.ZERO
    assert f(steady).task == TaskPosition(YR=6.0)  # two refreshes in a row agree
    # A value the slave heard for the DoF while it was active is believed at once.
    for data in [sw(M.MANIPULATION3, Dof.ZT)] * 2 + [vw(Dof.ZT, 3)] * 3 + [vw(Dof.ZT, 2)]:
        f(data)
    assert f.slave.target.task == TaskPosition(YR=6.0, ZT=3.0)
    for data in [sw(M.MANIPULATION3, Dof.XT)] * 2 + [vw(Dof.ZT, 2)] * 2 + [vw(Dof.XT, 0)]:
        f(data)  # after the change, the pair of the previous type's final value: believed
    assert f.slave.target.task == TaskPosition(YR=6.0, ZT=2.0)
    for data in [vw(Dof.XT, 0), vw(Dof.ZT, 3), vw(Dof.ZT, 3), sw(M.MANIPULATION3, Dof.XT)]:
        f(data)
    assert f.slave.target.task == TaskPosition(YR=6.0, ZT=3.0)  # heard while active


def test_active_dof_goes_only_to_a_value_heard_three_times_in_a_row():
    f = Feed()
    manipulating(f, dof=Dof.ZT)
    got = [f(vw(Dof.ZT, q)).task.ZT for q in (1, 2, 3, 4, 4, 4, 9, 9, 4, 4, 4, 3, 3, 3)]
    # It never passes through a value it did not hear three times: a moving master is
    # followed where it rests, and a duplicated corrupted byte (9, 9) never acts.
    assert got == [0.0, 0.0, 0.0, 0.0, 0.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0, 3.0]
    f(sw(M.MANIPULATION3, Dof.ZT))  # a state word ends the run: the next value waits
    assert f(vw(Dof.ZT, 5)).task.ZT == 3.0
    assert f(vw(Dof.ZT, 5)).task.ZT == 3.0
    assert f(vw(Dof.ZT, 5)).task.ZT == 5.0


@pytest.mark.parametrize("between", [b"", b"\xe0\xe0", b"\x00"])
def test_a_wrong_length_or_invalid_datagram_breaks_a_run(between):
    f = Feed()
    joined(f, dof=Dof.ZT)
    f(vw(Dof.ZT, 5))
    f(vw(Dof.ZT, 5))
    f(between)
    assert f(vw(Dof.ZT, 5)).task.ZT == 0.0  # a run of one again, not three
    f(vw(Dof.YT, 2))  # a held DoF
    f(between)
    f(vw(Dof.YT, 2))
    assert f(sw(M.MANIPULATION3, Dof.ZT)).task == TaskPosition.ZERO
    assert f.slave.stats == SlaveStats(received=11, invalid=2, gaps=2)  # around each invalid one


def test_values_for_dofs_the_mode_lacks_are_ignored():
    f = Feed()
    manipulating(f, M.MANIPULATION2, Dof.XT)
    for _ in range(3):
        assert f(vw(Dof.ZR, 5)).task == TaskPosition.ZERO
    manipulating(g := Feed(), M.MANIPULATION_PISTOL, Dof.PG)
    assert g(vw(Dof.XR, 1)).task == TaskPosition.ZERO
    g(vw(Dof.PG, 7))
    g(vw(Dof.PG, 7))
    assert g(vw(Dof.PG, 7)).task == TaskPosition(PG=7.0)
    assert (f.slave.stats.ignored, g.slave.stats.ignored) == (3, 1)


# -- watchdog ----------------------------------------------------------------------------


def test_watchdog_holds_and_resumes_on_a_confirmed_word():
    f = Feed(watchdog=0.1)
    manipulating(f, dof=Dof.YT)
    for _ in range(3):
        f(vw(Dof.YT, 6))
    moving = target(T.MANIPULATION, Mode.THREE, Dof.YT, TaskPosition(YT=6.0))
    assert f.slave.tick(f.t + 0.0999) == moving  # not yet: strictly more than 0.1 s
    lost = target(
        T.MANIPULATION, Mode.THREE, Dof.YT, TaskPosition(YT=6.0), holding=True, link_lost=True
    )
    assert f.slave.tick(f.t + 0.101) == lost
    assert f.slave.heard_state is None  # forgotten with the link
    f.t += 0.2
    # Bytes return: the link is back, but values wait for a confirmed state word.
    assert f(vw(Dof.YT, 9)) == target(
        T.MANIPULATION, Mode.THREE, Dof.YT, TaskPosition(YT=6.0), holding=True
    )
    f(sw(M.MANIPULATION3, Dof.YT))
    assert f(sw(M.MANIPULATION3, Dof.YT)) == moving
    f(vw(Dof.YT, 9))
    f(vw(Dof.YT, 9))
    assert f(vw(Dof.YT, 9)).task == TaskPosition(YT=9.0)
    assert f.slave.stats == SlaveStats(received=13, ignored=1, gaps=1, link_losses=1)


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
