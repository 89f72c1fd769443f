"""Master session → codec → slave in process: the schedule, loss, and the resync bound."""

import copy
import itertools

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from handyman.core.link.codec import StateWord, ValueWord
from handyman.core.master.displacement import DisplacementConfig, DofSettings
from handyman.core.master.machine import GESTURES, MasterState, MasterStatus
from handyman.core.master.session import LinkConfig, LinkScheduler, MasterSession, Quantizer
from handyman.core.slave import SlaveMachine, SlaveState, TaskTarget
from handyman.core.vocabulary import MODE_DOFS, Dof, Mode, TaskPosition
from link_script import INDEX, LossyRelay, Script, full_session, three_finger_manipulation

M = MasterState
MASTER = ("127.0.0.1", 40001)
DT = 1 / 90
K = LinkConfig().state_period
BOUND = LinkConfig().resync_frames  # the documented worst case, in frames
SEEDS = range(12)


class Link:
    """A master session wired to a slave through an optional lossy relay; records all."""

    def __init__(
        self, relay: LossyRelay | None = None, slave: SlaveMachine | None = None, t: float = 0.0
    ):
        self.session = MasterSession(INDEX)
        self.slave = slave or SlaveMachine(start=t)
        self.relay = relay
        self.t = t
        self.outs = []
        self.targets: list[TaskTarget] = []
        self.sent_values: dict[Dof, set[float]] = {d: {0.0} for d in Dof}
        self.master_moved: set[Dof] = set()
        self.unintended: list[str] = []

    def frame(self, gesture, raw):
        self._raw = raw
        out = self.session.step(gesture, raw)
        self.outs.append(out)
        self.master_moved |= set(out.task.moved())
        if isinstance(out.word, ValueWord):
            self.sent_values[out.word.dof].add(out.word.value)
        data = bytes((out.byte,))
        self.t += DT
        for d in self.relay.feed(data) if self.relay else [data]:
            target = self.slave.receive(d, MASTER, self.t)
            self.targets.append(target)
            for dof in Dof:
                v = target.task[dof]
                if dof not in self.master_moved and v != 0.0:
                    self.unintended.append(f"{dof.value} moved to {v} (never moved by master)")
                if v not in self.sent_values[dof]:
                    self.unintended.append(f"{dof.value} = {v}, a value never sent")
        return out

    def run(self, frames):
        for g, raw in frames:
            self.frame(g, raw)
        return self

    def hold(self, n):
        """``n`` frames without a gesture, in the last posture."""
        for _ in range(n):
            self.frame(None, self._raw)
        return self

    def expected(self) -> tuple:
        """The slave state the master's final status implies, with the task as sent."""
        s = self.session.status
        task = self.outs[-1].task
        kind = s.kind
        if kind == "manipulation":
            return (SlaveState.MANIPULATION, s.mode, s.manipulation, task, False)
        if kind == "grasp":
            return (SlaveState.GRASP, s.mode, None, TaskPosition.ZERO, False)
        return None  # standby / formation: depends on history

    def slave_now(self) -> tuple:
        t = self.slave.target
        return (t.state, t.mode, t.manipulation, t.task, t.holding)


def words(outs):
    return [o.word for o in outs]


# -- configuration -----------------------------------------------------------------------


def test_link_config_defaults_and_validation():
    c = LinkConfig()
    assert (c.state_period, c.change_repeats, c.hysteresis, c.resync_frames) == (9, 2, 0.25, 92)
    for kwargs in ({"state_period": 3}, {"change_repeats": 0}, {"hysteresis": 0.5}):
        with pytest.raises(ValueError):
            LinkConfig(**kwargs)


@pytest.mark.parametrize(("k", "frames"), [(4, 42), (9, 92), (20, 202)])
def test_resync_bound_is_the_lost_held_values_path(k, frames):
    # Five-finger mode holds H = 5 DoFs: two refresh rounds and the acting datagram,
    # 2·H·K + 2, exceed four state words and one round, (4 + H)·K = 36, 81, 180.
    assert LinkConfig(state_period=k).resync_frames == frames


def test_saturation_beyond_the_link_range_is_refused():
    wide = DisplacementConfig({Dof.XT: DofSettings(gain=1, dead_band=0, lower=-20, upper=20)})
    with pytest.raises(ValueError, match=r"XT: saturation .* exceeds the link's range"):
        MasterSession(INDEX, wide)


# -- the schedule ------------------------------------------------------------------------


def test_schedule_in_manipulation_is_state_active_and_refresh_pairs():
    sched = LinkScheduler()
    levels = {d: 0 for d in Dof} | {Dof.XR: 3, Dof.XT: -2, Dof.YR: 1}
    xr = MasterStatus(M.MANIPULATION3, Dof.XR)
    got = [sched.next_word(xr, levels) for _ in range(2 + 2 * K)]
    s, a = StateWord(xr), ValueWord(Dof.XR, 3)
    held = [d for d in MODE_DOFS[Mode.THREE] if d is not Dof.XR]
    r = [ValueWord(d, levels[d]) for d in held]
    assert got == [s, s, a, a, a, a, a, a, r[0], r[0], s, a, a, a, a, a, a, r[1], r[1], s]
    # A change of type: the previous type's final value goes first, twice.
    xt = MasterStatus(M.MANIPULATION3, Dof.XT)
    got = [sched.next_word(xt, levels) for _ in range(K + 2)]
    s2, a2 = StateWord(xt), ValueWord(Dof.XT, -2)
    assert got == [s2, s2, a, a, a2, a2, a2, a2, ValueWord(Dof.YT, 0), ValueWord(Dof.YT, 0), s2]


def test_a_moving_active_value_goes_out_three_times_before_a_newer_one():
    """A level that changes on every frame: each value the master sends goes out on three
    adjacent frames, the newest level at the time, and none starts where its run would be
    cut by the refresh pair (slots 5 and 6 keep the value that went out on 2-4)."""
    sched = LinkScheduler()
    xr = MasterStatus(M.MANIPULATION3, Dof.XR)
    base = dict.fromkeys(Dof, 0)
    got = [sched.next_word(xr, base | {Dof.XR: f}) for f in range(2 + 2 * K)]
    held = [d for d in MODE_DOFS[Mode.THREE] if d is not Dof.XR]
    s, r = StateWord(xr), [ValueWord(d, 0) for d in held]

    def a(level):
        return ValueWord(Dof.XR, level)

    # Frames 0-1: the change; 2-7 the value slots (levels 2..7), 8-9 the refresh pair, 10
    # the state word, 11-16 the next value slots.
    assert got == [s, s, *[a(2)] * 3, *[a(5)] * 3, r[0], r[0], s, *[a(11)] * 3, *[a(14)] * 3,
                   r[1], r[1], s]  # fmt: skip
    # A level that changes on the fifth value slot waits for the next stretch.
    sched = LinkScheduler()
    levels = [0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 2, 2]  # per frame
    got = [sched.next_word(xr, base | {Dof.XR: v}) for v in levels]
    assert got == [s, s, *[a(1)] * 4, a(1), a(1), r[0], r[0], s, a(2)]
    # value_repeats=1 is the schedule before: the current level on every value slot.
    sched = LinkScheduler(LinkConfig(value_repeats=1))
    got = [sched.next_word(xr, base | {Dof.XR: f}) for f in range(2 + K)]
    assert got == [s, s, *[a(f) for f in range(2, 8)], r[0], r[0], s]


def test_the_slave_follows_a_fast_stroke_and_never_passes_the_master():
    """XR at 1 count a frame (a new 2-deg level every second frame, faster than the slave's
    run of three): the slave moves during the stroke, only ever to values the master has
    reached (never beyond the master's level on that frame), and ends where it rests."""
    script = Script().hold("formation3", 3).hold("grasp3", 3).ramp(Dof.XR, 28, 28)
    link = Link().run(script.frames)
    start = len(script.frames) - 28  # the stroke's first frame; 26 deg (short of 30) at its end
    slave = [t.task.XR for t in link.targets]
    master = [o.task.XR for o in link.outs]
    assert all(v <= m for v, m in zip(slave, master, strict=True))
    assert all(b >= a for a, b in itertools.pairwise(slave))  # no step back
    moved = [i - start for i, v in enumerate(slave) if v > 0]
    assert moved and moved[0] <= 12, moved[:1]  # within the stroke's first 12 frames
    assert len(set(slave[start:])) >= 4  # it followed in steps, not in one jump at the end
    link.hold(2 * K)
    assert link.slave_now()[3] == link.outs[-1].task and link.unintended == []
    # The schedule before: nothing acts until the stroke ends.
    old = Link()
    old.session = MasterSession(INDEX, link=LinkConfig(value_repeats=1))
    old.run(script.frames)
    assert {t.task.XR for t in old.targets[start:]} == {0.0}


def test_schedule_outside_manipulation_is_the_state_every_frame():
    sched = LinkScheduler()
    levels = dict.fromkeys(Dof, 0)
    for state in (M.STANDBY, M.FORMATION2, M.GRASP3, M.GRASP_PISTOL):
        assert {sched.next_word(MasterStatus(state), levels) for _ in range(20)} == {
            StateWord(MasterStatus(state))
        }


def test_pistol_mode_has_nothing_held_to_refresh():
    sched = LinkScheduler()
    pg = MasterStatus(M.MANIPULATION_PISTOL, Dof.PG)
    got = [sched.next_word(pg, dict.fromkeys(Dof, 0) | {Dof.PG: 7}) for _ in range(2 + K)]
    assert got == [StateWord(pg)] * 2 + [ValueWord(Dof.PG, 7)] * (K - 1) + [StateWord(pg)]


@settings(max_examples=60, deadline=None)
@given(st.lists(st.sampled_from([*GESTURES, None]), min_size=1, max_size=300))
def test_any_session_sends_a_state_word_in_every_window_of_k_frames(gestures):
    session = MasterSession(INDEX)
    raw = Script().raw
    kinds = []
    for g in gestures:
        out = session.step(g, raw)
        kinds.append(isinstance(out.word, StateWord))
        if out.step.changed:
            assert isinstance(out.word, StateWord)  # a change goes out at once
    assert kinds[0]
    for i in range(len(kinds) - K + 1):
        assert any(kinds[i : i + K]), i


def test_quantizer_hysteresis_stops_flicker_and_follows_motion():
    q = Quantizer(0.25)
    levels = [q.update(TaskPosition(XT=v))[Dof.XT] for v in (0.4, 0.6, 0.5, 0.7, 0.76, 0.6, 0.3)]
    assert levels == [0, 0, 0, 0, 1, 1, 1]  # 0.6 would flicker without hysteresis
    assert q.update(TaskPosition(XT=-0.3))[Dof.XT] == 0
    assert q.update(TaskPosition(XR=13.0))[Dof.XR] == 7  # 6.5 steps: halves away from zero
    q.reset()
    assert q.levels == dict.fromkeys(Dof, 0)


# -- scripted sessions -------------------------------------------------------------------


def test_golden_session_in_process():
    script = (
        Script()
        .hold("formation3", 3)
        .hold("grasp3", 3)
        .ramp(Dof.XR, 22, 22)  # +1 count per frame: 21 counts past the baseline
        .ramp(Dof.XT, -12, 12)  # -1 count per frame: -11 counts
        .hold(None, 3)
    )
    link = Link().run(script.frames)
    # XR: 1 deg/count * (21 - 1 dead band) = 20 deg = 10 steps, on a level. XT: 0.5
    # mm/count * -(11 - 1) = -5 mm, level -5 -> -5 mm.
    assert link.session.processor.task == TaskPosition(XR=20.0, XT=-5.0)
    assert link.outs[-1].task == TaskPosition(XR=20.0, XT=-5.0)
    assert link.slave_now() == (
        SlaveState.MANIPULATION,
        Mode.THREE,
        Dof.XT,
        TaskPosition(XR=20.0, XT=-5.0),
        False,
    )
    assert link.unintended == []


def test_full_session_lossless_passes_every_slave_state_in_order():
    link = Link().run(full_session().frames)
    changes = []
    for t in link.targets:
        st_ = (t.state, t.mode, t.manipulation)
        if not changes or changes[-1] != st_:
            changes.append(st_)
    S, three, two = SlaveState, Mode.THREE, Mode.TWO
    assert changes == [
        (S.STANDBY, None, None),
        (S.GRASP, three, None),
        (S.MANIPULATION, three, Dof.XR),
        (S.MANIPULATION, three, Dof.XT),
        (S.MANIPULATION, three, Dof.YT),
        (S.MANIPULATION, three, Dof.ZR),
        (S.MANIPULATION, three, Dof.XR),
        (S.MANIPULATION, three, Dof.ZT),
        (S.RELEASE, three, None),
        (S.GRASP, two, None),
        (S.MANIPULATION, two, Dof.YR),
        (S.MANIPULATION, two, Dof.ZT),
        (S.RELEASE, two, None),
        (S.STANDBY, None, None),
        (S.GRASP, Mode.PISTOL, None),
        (S.MANIPULATION, Mode.PISTOL, Dof.PG),
        (S.RELEASE, Mode.PISTOL, None),
        (S.STANDBY, None, None),
        (S.GRASP, Mode.FIVE, None),
        (S.MANIPULATION, Mode.FIVE, Dof.YR),
        (S.RELEASE, Mode.FIVE, None),
        (S.STANDBY, None, None),
    ]
    assert link.slave.stats.invalid == 0 and link.slave.stats.ignored == 0
    assert link.session.machine.inadmissible == {(M.MANIPULATION2, "ZR"): 3}
    assert link.unintended == []


def test_lossless_slave_ends_exactly_where_the_master_is():
    link = Link().run(three_finger_manipulation().frames)
    expected = link.expected()
    assert expected[0] is SlaveState.MANIPULATION
    assert set(expected[3].moved()) == {Dof.XR, Dof.XT, Dof.YT, Dof.ZR, Dof.ZT}
    assert link.slave_now() == expected
    assert link.unintended == []


@pytest.mark.parametrize("seed", SEEDS)
def test_lossy_link_never_moves_an_unintended_dof_and_resyncs_within_the_bound(seed):
    script = three_finger_manipulation().frames
    relay = LossyRelay(seed, lossless_after=len(script))
    link = Link(relay).run(script)
    lost = sum(1 for what, _ in relay.log if what == "lost")
    assert lost > 0.1 * len(link.outs)  # the relay really was lossy
    link.hold(BOUND)
    assert link.slave_now() == link.expected()
    assert link.unintended == []


@pytest.mark.parametrize("seed", SEEDS)
def test_lossy_full_session_ends_in_standby(seed):
    script = full_session().frames
    relay = LossyRelay(seed, lossless_after=len(script))
    link = Link(relay).run(script)
    link.hold(BOUND)
    assert link.slave_now() == (SlaveState.STANDBY, None, None, TaskPosition.ZERO, False)
    assert link.unintended == []


# -- the resync bound, exhaustively over the schedule's phase ------------------------------


def _steady_master():
    """A master that ran the session and now holds still, and the slave state it implies."""
    link = Link().run(three_finger_manipulation().frames)
    return link.session, link._raw, link.expected()


def _histories():
    """Slaves left wrong by different disturbances: (slave, time of its last datagram)."""
    script = three_finger_manipulation().frames
    out = {"fresh": (SlaveMachine(start=0.0), 0.0)}
    # Heard a two-finger session only: wrong mode, wrong values.
    two = Link().run(Script().hold("formation2", 3).hold("grasp2", 3).ramp(Dof.YT, 12, 10).frames)
    out["other mode"] = (two.slave, two.t)
    # Heard the right session but lost most value words: active and held DoFs wrong.
    link = Link()
    for i, (g, raw) in enumerate(script):
        o = link.session.step(g, raw)
        link.t += DT
        if not (isinstance(o.word, ValueWord) and i % 7 < 5):
            link.slave.receive(bytes((o.byte,)), MASTER, link.t)
    out["lost values"] = (link.slave, link.t)
    # Heard everything, then the link was lost.
    lost = Link().run(script)
    lost.slave.tick(lost.t + 1.0)
    out["link lost"] = (lost.slave, lost.t + 1.0)
    return out


HISTORIES = _histories()


@pytest.mark.parametrize("history", list(HISTORIES))
def test_resync_bound_holds_for_every_phase_of_the_schedule(history):
    _, raw, expected = _steady_master()
    assert expected[0] is SlaveState.MANIPULATION
    cycle = (len(MODE_DOFS[Mode.THREE]) - 1) * K  # the refresh round-robin's period
    worst = 0
    for phase in range(cycle + K):
        master, _, _ = _steady_master()
        for _ in range(phase):
            master.step(None, raw)  # the slave hears none of these
        slave, t = copy.deepcopy(HISTORIES[history])
        last_wrong = 0
        for n in range(1, BOUND + cycle + 1):
            out = master.step(None, raw)
            t += DT
            target = slave.receive(bytes((out.byte,)), MASTER, t)
            now = (target.state, target.mode, target.manipulation, target.task, target.holding)
            if now != expected:
                last_wrong = n
        worst = max(worst, last_wrong + 1)
    # A slave that kept the link and its state but missed every copy of the held DoFs'
    # last values knows those DoFs, so it believes a contradicting refresh only when the
    # next round agrees (docs/protocol.md, "Resync bound"): two rounds of the rotation,
    # 2·H·K, and the datagram after the pair, on which it acts.
    bound = 2 * cycle + 2 if history == "lost values" else BOUND
    assert worst <= bound, f"{history}: needed {worst} frames, bound {bound}"
