"""Link faults: the fault channel itself, every single-bit flip, and sessions under faults.

The sessions are the virtual operator's whole session (``sim://session``, mode 3) through
the master once (module fixture), then the master's bytes through a seeded fault model
into the slave, next to a reference slave that hears everything
(:func:`handyman.apps.reliability.run_link`). ``scripts/link_faults.py`` prints the same
measurements over more runs.
"""

import itertools
import random
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from handyman.apps.experiments import trace_master
from handyman.apps.reliability import run_link
from handyman.cli import main
from handyman.core.link.codec import InvalidWord, StateWord, ValueWord, decode, encode
from handyman.core.link.faults import FaultModel, FaultyChannel
from handyman.core.master.machine import MasterState, MasterStatus
from handyman.core.master.session import LinkConfig, MasterSession
from handyman.core.recognizers import make_recognizer
from handyman.core.slave import SlaveMachine, SlaveState
from handyman.core.vocabulary import MODE_DOFS, Dof, Mode
from handyman.edges.library import load_library
from handyman.sim.operator import simulate
from handyman.sim.scenarios import resolve_scenario

sys.path.insert(0, str(Path(__file__).parent.parent / "scripts"))
from link_faults import MedianRule, PreviousRule  # the comparison rules, with the script

from link_script import INDEX, full_session

BOUND = LinkConfig().resync_frames
MASTER = ("127.0.0.1", 40001)
DT = 1 / 90
# The watchdog (0.1 s) holds after 9 silent frames: from the 10th at the latest (the 9th is
# exactly 0.1 s, on either side of it by rounding), never before the 9th.
WATCHDOG_FRAMES = 10


# -- the channel -------------------------------------------------------------------------


def play(model, n=5000, size=1):
    ch = FaultyChannel(model)
    for i in range(n):
        ch.push(i * DT, bytes([i % 256]) * size)
    return ch, ch.flush()


@pytest.mark.parametrize(
    "kwargs",
    [
        {"loss": 1.5},
        {"corrupt": -0.1},
        {"jitter": float("nan")},
        {"reorder_depth": 0},
        {"first": 5, "stop": 4},
        {"outages": ((0, 0),)},
        {"burst_enter": 0.1, "burst_exit": 0.0},
    ],
)
def test_fault_model_validation(kwargs):
    with pytest.raises(ValueError):
        FaultModel(**kwargs)


def test_a_clean_channel_delivers_everything_in_order_at_once():
    ch = FaultyChannel(FaultModel())
    for i in range(100):
        ch.push(i * DT, bytes([i]))
        assert [(d.t, d.data, d.index) for d in ch.due(i * DT)] == [(i * DT, bytes([i]), i)]
    assert ch.stats.as_dict() == {
        "seen": 100,
        "lost": 0,
        "corrupted": 0,
        "duplicated": 0,
        "reordered": 0,
        "delivered": 100,
        "last_fault": -1,
    }


@pytest.mark.parametrize("p", [0.1, 0.3, 0.5])
def test_loss_rate_and_seed_determinism(p):
    ch, out = play(FaultModel(loss=p, seed=3))
    # 5000 Bernoulli trials: 4 standard deviations is at most 0.029.
    assert abs(ch.stats.lost / 5000 - p) < 4 * (p * (1 - p) / 5000) ** 0.5
    assert len(out) == 5000 - ch.stats.lost
    _, again = play(FaultModel(loss=p, seed=3))
    _, other = play(FaultModel(loss=p, seed=4))
    assert [d.index for d in again] == [d.index for d in out]
    assert [d.index for d in other] != [d.index for d in out]


def test_outage_loses_exactly_its_datagrams():
    _, out = play(FaultModel(outages=((100, 90), (1000, 1))))
    got = {d.index for d in out}
    assert got == set(range(5000)) - set(range(100, 190)) - {1000}


def test_gilbert_elliott_bursts_have_the_configured_mean_length():
    ch, out = play(FaultModel(burst_enter=0.01, burst_exit=0.2, seed=1), n=50_000)
    got = sorted(d.index for d in out)
    gaps = [b - a - 1 for a, b in itertools.pairwise(got) if b - a > 1]
    # Geometric bursts, mean 1 / 0.2 = 5; the mean of ~500 bursts is within ±1.
    assert 4.0 < np.mean(gaps) < 6.0
    assert ch.stats.lost == sum(gaps) + (49_999 - got[-1])


def test_duplicates_follow_and_corruption_flips_exactly_one_bit():
    ch, out = play(FaultModel(duplicate=0.2, corrupt=0.2, seed=2), size=17)
    assert ch.stats.duplicated == sum(d.duplicate for d in out)
    assert abs(ch.stats.duplicated / 5000 - 0.2) < 0.03
    for d in out:
        sent = bytes([d.index % 256]) * 17
        flips = sum(bin(a ^ b).count("1") for a, b in zip(sent, d.data, strict=True))
        assert flips == (1 if d.corrupted else 0)
    bits = {
        i * 8 + (a ^ b).bit_length() - 1
        for d in out
        if d.corrupted
        for i, (a, b) in enumerate(zip(bytes([d.index % 256]) * 17, d.data, strict=True))
        if a != b
    }
    assert len(bits) > 100  # flips land all over the 136 bits of a sealed datagram


@pytest.mark.parametrize("depth", [1, 2, 5])
def test_a_held_datagram_is_overtaken_by_at_most_depth_others(depth):
    ch, out = play(FaultModel(reorder=0.3, reorder_depth=depth, seed=depth))
    order = [d.index for d in out]
    assert sorted(order) == list(range(5000))
    held = {d.index for d in out if d.held}
    assert len(held) == ch.stats.reordered
    # Overtaken by 1..depth datagrams that went straight through (and by later held ones
    # released before it); a datagram that went straight through is never overtaken.
    straight = [
        sum(1 for j in order[:pos] if j > i and j not in held) for pos, i in enumerate(order)
    ]
    assert max(straight) == depth
    assert all(
        (1 <= n <= depth) == (i in held)
        for n, i in zip(straight, order, strict=True)
        if i < 5000 - depth  # the last held ones are flushed at the end
    )


def test_jitter_delays_within_bounds_and_reorders_only_close_datagrams():
    ch = FaultyChannel(FaultModel(jitter=0.03, seed=5))
    out = []
    for i in range(2000):
        ch.push(i * DT, bytes([i % 256]))
        out += ch.due(i * DT)
    out += ch.flush()
    assert all(0 <= d.t - d.sent <= 0.03 for d in out)
    assert [d.t for d in out] == sorted(d.t for d in out)
    order = [d.index for d in out]
    assert order != sorted(order)
    assert all(abs(pos - i) <= 3 for pos, i in enumerate(order))  # 30 ms < 3 frames


def test_faults_only_inside_the_window():
    _, out = play(FaultModel(loss=0.5, duplicate=0.5, corrupt=0.5, first=1000, stop=2000))
    touched = {d.index for d in out if d.corrupted or d.duplicate}
    missing = set(range(5000)) - {d.index for d in out}
    assert touched | missing <= set(range(1000, 2000)) and touched and missing


@settings(max_examples=100, deadline=None)
@given(
    st.lists(st.binary(min_size=0, max_size=20), max_size=60),
    st.integers(0, 2**16),
    st.floats(0, 1),
    st.floats(0, 1),
    st.floats(0, 1),
    st.floats(0, 1),
)
def test_datagrams_are_opaque(datagrams, seed, loss, dup, reorder, corrupt):
    model = FaultModel(
        loss=loss, duplicate=dup, reorder=reorder, reorder_depth=3, corrupt=corrupt, seed=seed
    )
    ch = FaultyChannel(model)
    for i, data in enumerate(datagrams):
        ch.push(i * DT, data)
    out = ch.flush()
    assert ch.in_flight == 0
    for d in out:  # every delivery is a sent datagram, unchanged or with one bit flipped
        sent = datagrams[d.index]
        assert len(d.data) == len(sent)
        diff = sum(bin(a ^ b).count("1") for a, b in zip(sent, d.data, strict=True))
        assert diff == int(d.corrupted)
    kept = {d.index for d in out}
    assert len(out) == len(kept) + ch.stats.duplicated
    assert len(kept) == len(datagrams) - ch.stats.lost


# -- every single-bit flip ---------------------------------------------------------------


def _flip_classes():
    classes = {}
    for byte in range(256):
        for bit in range(8):
            a, b = decode(byte), decode(byte ^ (1 << bit))
            kind_a = type(a).__name__
            kind_b = type(b).__name__
            if isinstance(a, ValueWord) and isinstance(b, ValueWord):
                kind_b += " same DoF" if a.dof is b.dof else " other DoF"
            classes[(kind_a, kind_b)] = classes.get((kind_a, kind_b), 0) + 1
    return classes


def test_what_a_flipped_bit_does_to_each_of_the_256_bytes():
    # The one-byte code has no redundancy to spare: of the 1816 flips of a valid word only
    # 132 give an invalid byte; the rest are other valid words. The slave's rules must
    # make those harmless.
    assert _flip_classes() == {
        ("ValueWord", "ValueWord same DoF"): 964,
        ("ValueWord", "ValueWord other DoF"): 498,
        ("ValueWord", "StateWord"): 57,
        ("ValueWord", "InvalidWord"): 97,
        ("StateWord", "StateWord"): 108,
        ("StateWord", "ValueWord"): 57,
        ("StateWord", "InvalidWord"): 35,
        ("InvalidWord", "ValueWord"): 97,
        ("InvalidWord", "StateWord"): 35,
        ("InvalidWord", "InvalidWord"): 100,
    }


def _contexts(byte):
    """Slave histories that leave it in step at ``byte``: (history, the byte, what follows
    a repeat of it in the master's schedule)."""
    word = decode(byte)
    if isinstance(word, StateWord):
        # repeated until the slave is there (grasp, then manipulate)
        yield [byte] * 6, byte, byte
        return
    assert isinstance(word, ValueWord)
    for mode, dofs in MODE_DOFS.items():
        if mode is Mode.FIVE or word.dof not in dofs:  # five-finger: the DoFs of three
            continue
        for active in dofs:
            kind = {Mode.TWO: 2, Mode.THREE: 3, Mode.FIVE: 5, Mode.PISTOL: "_pistol"}[mode]
            manip = encode(StateWord(MasterStatus(MasterState(f"manipulation{kind}"), active)))
            grasp = encode(StateWord(MasterStatus(MasterState(f"grasp{kind}"))))
            if active is word.dof:  # grasp, manipulate, then the value three times
                yield [grasp, grasp, manip, manip, byte, byte, byte], byte, manip
            else:  # joined a manipulation under way, then a refresh pair of the held DoF
                a0 = encode(ValueWord(active, 0))
                yield [manip, manip, manip, a0, a0, a0, byte, byte, manip], byte, manip


def test_no_single_bit_flip_of_any_byte_moves_the_slave_or_changes_its_state():
    checked = 0
    for byte in range(256):
        if isinstance(decode(byte), InvalidWord):
            continue  # the master never sends these
        for history, repeat, after in _contexts(byte):
            for bit in range(8):
                flipped = byte ^ (1 << bit)
                # The flip first or in the middle of what the master repeats, then what
                # follows it in the schedule (which ends a held DoF's pair).
                for seq in ([flipped, repeat, repeat, after], [repeat, flipped, repeat, after]):
                    slave = SlaveMachine(start=0.0)
                    t = 0.0
                    for b in history:
                        t += DT
                        slave.receive(bytes([b]), MASTER, t)
                    steady = slave.target
                    assert not steady.holding
                    for b in seq:
                        t += DT
                        now = slave.receive(bytes([b]), MASTER, t)
                        assert (now.status, now.task) == (steady.status, steady.task), (
                            f"byte {byte:#04x} bit {bit} -> {flipped:#04x} in {seq}"
                        )
                    checked += 1
    # Contexts: 25 state words; each value byte once per (mode with its DoF, active DoF of
    # that mode): 31 bytes x (5 + 6) for XR XT YR YT ZT, 31 x 6 for ZR, 16 for PG.
    assert checked == 2 * 8 * (25 + 5 * 31 * 11 + 31 * 6 + 16)


def test_a_flip_while_the_active_dof_catches_up_never_moves_it_elsewhere():
    # The slave is at level L and the master has jumped to M (3 levels away, e.g. after a
    # loss): with any bit of the first or second M flipped, and with the flipped datagram
    # duplicated where it is a value word, the slave is only ever at L or at M, and it
    # reaches M. (A duplicated flip that is a state word is a confirmed state word.)
    checked = duplicated = 0
    for dof in Dof:
        lo, hi = (0, 15) if dof is Dof.PG else (-15, 15)
        mode, kind = (Mode.PISTOL, "_pistol") if dof is Dof.PG else (Mode.THREE, 3)
        manip = encode(StateWord(MasterStatus(MasterState(f"manipulation{kind}"), dof)))
        grasp = encode(StateWord(MasterStatus(MasterState(f"grasp{kind}"))))
        for m in range(lo, hi + 1):
            start = m - 3 if m - 3 >= lo else m + 3
            a, b = encode(ValueWord(dof, start)), encode(ValueWord(dof, m))
            allowed = (ValueWord(dof, start).value, ValueWord(dof, m).value)
            for bit in range(8):
                f = b ^ (1 << bit)
                seqs = [[f, b, b, b], [b, f, b, b, b]]
                if isinstance(decode(f), ValueWord):
                    seqs.append([b, f, f, b, b, b])
                    duplicated += 1
                for seq in seqs:
                    slave = SlaveMachine(start=0.0)
                    for i, byte in enumerate([grasp, grasp, manip, manip, a, a, a, *seq]):
                        now = slave.receive(bytes([byte]), MASTER, (i + 1) * DT)
                        if i >= 6:
                            assert now.task[dof] in allowed, (dof, m, bit, seq)
                            assert now.status.manipulation is dof and mode is now.mode
                    assert now.task[dof] == ValueWord(dof, m).value
                    checked += 1
    # Every value byte's 8 flips, and the 964 + 498 of them that give a value word.
    assert (checked, duplicated) == (2 * 8 * (6 * 31 + 16) + 1462, 1462)


def test_what_two_adjacent_identical_flips_can_and_cannot_do():
    xt = encode(StateWord(MasterStatus(MasterState.MANIPULATION3, Dof.XT)))
    grasp = encode(StateWord(MasterStatus(MasterState.GRASP3)))
    x3, y2 = encode(ValueWord(Dof.XT, 3)), encode(ValueWord(Dof.YT, 2))

    def play(seq):
        slave = SlaveMachine(start=0.0)
        for i, b in enumerate(seq):
            slave.receive(bytes([b]), MASTER, (i + 1) * DT)
        return slave.target.task

    # The active DoF: a flipped datagram the network duplicated is two, never three.
    assert play([grasp, grasp, xt, xt, x3, x3, x3, x3 ^ 0x08, x3 ^ 0x08, x3]).XT == 3.0
    # The documented limit: a slave that joined a manipulation under way (it knows no
    # value yet) believes a refresh pair where the schedule puts one, and a flipped
    # refresh the network duplicated, its genuine partner lost, is such a pair (YT 2 mm
    # sent, 6 mm after bit 2).
    assert play([xt, xt, xt, x3, x3, x3, y2 ^ 0x04, y2 ^ 0x04, xt]).YT == 6.0
    # A slave that followed YT from the grasp pose doubts it: it never heard 6 mm for YT.
    assert play([grasp, grasp, xt, xt, x3, x3, x3, y2 ^ 0x04, y2 ^ 0x04, xt]).YT == 0.0


# -- sessions under faults ---------------------------------------------------------------


@pytest.fixture(scope="module")
def session():
    """The master's bytes, sent task (n, 7) and active DoF over sim://session (mode 3)."""
    lib = load_library()
    rec = simulate(resolve_scenario("session"), subject=0, seed=0, mode=3, rate=90.0)
    tr = trace_master(rec, make_recognizer("fuzzy", lib), lib)
    active = [None if m is None else Dof(m) for m in tr.manipulation]
    manip = [i for i, a in enumerate(active) if a is not None and i < len(active) - 2 * BOUND]
    ends = [manip[round(p)] for p in np.linspace(0, len(manip) - 1, 5)[1:-1]]
    return [int(b) for b in tr.bytes], tr.sent, active, ends


def run(session, model, **kw):
    stream, sent, active, _ = session
    return run_link(stream, sent, active, model, **kw)


def assert_safe(r, resync=BOUND):
    assert r.unintended == 0, r.violations
    assert r.over == 0, r.violations
    assert r.invented == 0, r.violations
    assert r.resync is not None and r.resync <= resync, r.resync
    assert r.in_step[-1]


@pytest.mark.parametrize("p", [0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
def test_random_loss(session, p):
    for seed, end in enumerate(session[3]):
        r = run(session, FaultModel(loss=p, stop=end, seed=seed))
        assert_safe(r)
        assert r.faults.lost == pytest.approx(p * end, abs=4 * (end * p * (1 - p)) ** 0.5 + 1)


def test_one_second_burst(session):
    for end in session[3]:
        r = run(session, FaultModel(outages=((end - 90, 90),)))
        assert_safe(r)
        # Silent for 90 frames: the watchdog holds from the 10th frame of the burst.
        assert r.holding[end - 90 + WATCHDOG_FRAMES - 1 : end].all()
        assert not r.holding[end - 90 : end - 90 + WATCHDOG_FRAMES - 2].any()


def test_gilbert_elliott_bursts(session):
    for seed, end in enumerate(session[3]):
        r = run(session, FaultModel(burst_enter=0.02, burst_exit=0.1, stop=end, seed=seed))
        assert r.faults.lost > 0.05 * end
        assert_safe(r)


@pytest.mark.parametrize(
    "model",
    [
        FaultModel(duplicate=0.3),
        FaultModel(reorder=0.3),
        FaultModel(reorder=0.3, reorder_depth=4),
        FaultModel(duplicate=0.2, reorder=0.2, reorder_depth=3),
    ],
)
def test_duplication_and_reordering(session, model):
    for seed, end in enumerate(session[3]):
        assert_safe(run(session, replace(model, stop=end, seed=seed)))


@pytest.mark.parametrize("jitter", [0.03, 0.08])
def test_delay_jitter(session, jitter):
    for seed, end in enumerate(session[3]):
        assert_safe(run(session, FaultModel(jitter=jitter, stop=end, seed=seed)))


@pytest.mark.parametrize("p", [0.01, 0.05])
def test_random_bit_flips(session, p):
    for seed, end in enumerate(session[3]):
        r = run(session, FaultModel(corrupt=p, stop=end, seed=seed))
        assert r.faults.corrupted > 0
        assert r.lone == 0, r.violations  # one flipped bit never acts
        assert r.resync is not None and r.resync <= BOUND


def test_everything_at_once(session):
    model = FaultModel(loss=0.2, duplicate=0.1, reorder=0.1, reorder_depth=3, jitter=0.03)
    for seed, end in enumerate(session[3]):
        assert_safe(run(session, replace(model, stop=end, seed=seed)))


def test_master_killed(session):
    stream = session[0]
    for k in session[3]:
        r = run(session, FaultModel(outages=((k, len(stream)),)))
        assert r.unintended == 0 and r.over == 0
        assert r.holding[k + WATCHDOG_FRAMES - 1 :].all()
        assert not r.holding[k : k + WATCHDOG_FRAMES - 2].any()


def test_master_killed_slave_never_moves_after(session):
    stream = session[0]
    k = session[3][1]
    slave = SlaveMachine(start=0.0)
    for i in range(k):
        slave.receive(bytes([stream[i]]), MASTER, (i + 1) * DT)
    at_kill = slave.target
    assert at_kill.state is SlaveState.MANIPULATION and at_kill.task.moved()
    for i in range(k, k + 300):
        now = slave.tick((i + 1) * DT)
        assert now.task == at_kill.task and now.status == at_kill.status
    assert now.holding and now.link_lost


def test_slave_restarted(session):
    for k in session[3]:
        r = run(session, FaultModel(), restart=k)
        assert r.fault_end == k
        assert_safe(r)


def test_the_checks_catch_the_previous_rule(session):
    """The checks can fail: under 5 % flips the previous rule overshot and invented values
    on single flipped bits."""
    stream, sent, active, ends = session
    model = FaultModel(corrupt=0.05, stop=ends[-1], seed=1)
    r = run_link(stream, sent, active, model, slave_type=PreviousRule)
    assert r.over >= 4 and r.lone > 0 and r.invented > 0
    now = run_link(stream, sent, active, model)
    assert now.lone == 0 and now.over < r.over


def test_relay_cli_rejects_stop_before_first(capsys):
    with pytest.raises(SystemExit) as exc:  # an argument mistake: exit 2 (it was 1)
        main(["link", "relay", "--first", "5", "--stop", "3"])
    assert exc.value.code == 2
    assert capsys.readouterr().err == (
        "handyman link relay: error: --stop 3 is before --first 5"
        " (see `handyman link relay --help`)\n"
    )


# -- the no-overshoot invariant over seeded fault schedules ------------------------------


@pytest.fixture(scope="module")
def scripted():
    """A scripted master (every mode, changes of type) twice over: bytes, sent task, type."""
    session = MasterSession(INDEX)
    stream, sent, active = [], [], []
    for gesture, raw in full_session().frames * 2:
        out = session.step(gesture, raw)
        stream.append(out.byte)
        sent.append([out.task[d] for d in Dof])
        active.append(session.status.manipulation)
    return stream, np.array(sent), active


def schedule(seed, n):
    """Seeded faults in the first ``n - 2 * BOUND`` datagrams: loss 0-50 %, a burst of up to
    2 s, duplication, reordering, bit flips and jitter, each drawn at random."""
    rng = random.Random(seed)
    stop = n - 2 * BOUND
    burst = rng.randint(0, 180)
    return FaultModel(
        loss=rng.uniform(0.0, 0.5),
        outages=((rng.randrange(stop - burst), burst),) if burst else (),
        burst_enter=rng.choice((0.0, 0.02)),
        burst_exit=0.1,
        duplicate=rng.uniform(0.0, 0.3),
        reorder=rng.uniform(0.0, 0.3),
        reorder_depth=rng.randint(1, 4),
        corrupt=rng.uniform(0.0, 0.05),
        jitter=rng.choice((0.0, rng.uniform(0.0, 0.03))),
        stop=stop,
        seed=seed,
    )


SCHEDULES = 240


def test_the_slave_commands_only_values_the_master_sent_under_any_faults(scripted):
    stream, sent, active = scripted
    worst, flipped = 0.0, 0
    for seed in range(SCHEDULES):
        r = run_link(stream, sent, active, schedule(seed, len(stream)))
        # Whole run: every value the slave commanded for a DoF in a manipulation is one the
        # master sent for it in that manipulation (so never beyond their range), no DoF the
        # master left alone moved, and the slave ends in step.
        assert (r.unsent, r.outside, r.unintended) == (0, 0.0, 0), (seed, r.violations)
        assert r.in_step[-1], seed
        worst = max(worst, r.outside)
        flipped += r.faults.corrupted
    assert worst == 0.0 and flipped > 1000  # the schedules did flip bits


def test_the_invariant_check_catches_the_median_rule(scripted):
    """The check can fail: the rule before it (median of three, any adjacent pair for a
    held DoF) commands values the master never sent under the same schedules."""
    stream, sent, active = scripted
    runs = [
        run_link(stream, sent, active, schedule(seed, len(stream)), slave_type=MedianRule)
        for seed in range(20)
    ]
    assert sum(r.unsent for r in runs) > 0 and max(r.outside for r in runs) > 0
