"""The master's guard: arming, dwell, entry, clutched following, stuck states, the clutch
button and the glove-mismatch report, as whole-state checks on the master session."""

import math

import numpy as np
import pytest

from handyman.core.features import RATE_WINDOW, rate_delay_frames
from handyman.core.master.guard import (
    FOLLOW_OTHERS,
    FOLLOW_WINDOW,
    Clutch,
    Guard,
    GuardConfig,
    GuardEvent,
)
from handyman.core.master.machine import MasterState
from handyman.core.master.session import MasterSession
from handyman.core.sensors import sensor_index
from handyman.core.vocabulary import Dof, TaskPosition
from handyman.edges.library import load_library

S = MasterState
LIB = load_library()
RATE = 90.0
CONFIG = GuardConfig()
_G = Guard(LIB, RATE, CONFIG)
DWELL, ARM, STUCK, MISMATCH = _G.dwell_frames, _G.arm_frames, _G.stuck_frames, _G.mismatch_frames
LOOKBACK = math.ceil(rate_delay_frames())
NOTHING = np.zeros(22, dtype=np.uint8)  # no angle set fires at 0: no posture at all


def posture(name: str, **counts: int) -> np.ndarray:
    """A 22-sensor frame holding gesture ``name``'s prototype, with joints overridden."""
    raw = np.full(22, 100, dtype=np.uint8)
    for joint, value in LIB.prototype(name).items():
        raw[sensor_index(joint, 22)] = round(value)
    for joint, value in counts.items():
        raw[sensor_index(joint, 22)] = value
    return raw


class Master:
    """A guarded master session with a record of its outputs."""

    def __init__(self, config: GuardConfig = CONFIG, library=LIB) -> None:
        self.session = MasterSession.for_library(library, rate=RATE, guard=config)
        self.outs = []

    def run(self, gesture, raw, n: int = 1, button=None):
        for _ in range(n):
            self.outs.append(self.session.step(gesture, raw, button))
        return self

    def whole(self) -> tuple:
        s = self.session
        return (s.status.state, s.status.manipulation, s.processor.task, s.armed)

    def states(self) -> set:
        return {o.step.status.state for o in self.outs}

    def events(self) -> list:
        return [(i, e) for i, o in enumerate(self.outs) for e in o.events]

    def arm(self):
        return self.run("standby", posture("standby"), ARM)


def grasped3(config: GuardConfig = CONFIG, library=LIB) -> Master:
    """Armed, then formation3 and grasp3 held past the dwell."""
    m = Master(config, library).arm()
    m.run("formation3", posture("formation3"), DWELL)
    m.run("grasp3", posture("grasp3"), DWELL)
    assert m.whole() == (S.GRASP3, None, TaskPosition.ZERO, True)
    return m


def xr(tprox: int) -> np.ndarray:
    return posture("XR", TProx=tprox)


def test_defaults_are_on_and_the_dwell_is_in_range():
    assert GuardConfig(0.25, 1.0, 3.0, 5.0, Clutch.NONE, 0.2) == CONFIG
    assert 0.2 * RATE <= DWELL <= 0.3 * RATE
    assert (ARM, STUCK, MISMATCH) == (90, 270, 450)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"dwell": 1.5}, r"dwell must be in 0\.\.1 s"),
        ({"arm": -1.0}, r"arm must be in 0\.\.10 s"),
        ({"stuck_timeout": 10.0}, r"stuck_timeout must be in 0\.\.9 s"),
        ({"mismatch": float("nan")}, "mismatch"),
        ({"clutch": "button"}, "clutch must be one of none, button"),
        ({"posture": 2.0}, "posture must be in 0..1"),
    ],
)
def test_config_is_validated(kwargs, match):
    with pytest.raises(ValueError, match=match):
        GuardConfig(**kwargs)


# -- arming -------------------------------------------------------------------------------


def test_nothing_is_commanded_until_standby_was_held_for_the_arming_time():
    m = Master()
    m.run("grasp5", posture("grasp5"), 200)  # a grasp before arming: nothing
    assert m.whole() == (S.STANDBY, None, TaskPosition.ZERO, False)
    m.run("standby", posture("standby"), ARM - 1)
    assert m.whole() == (S.STANDBY, None, TaskPosition.ZERO, False)
    m.run("standby", posture("standby"))
    assert m.whole() == (S.STANDBY, None, TaskPosition.ZERO, True)
    assert m.events() == [(200 + ARM - 1, GuardEvent.ARMED)]
    assert m.states() == {S.STANDBY}
    assert m.session.guard.deferred == 200


def test_a_dropout_inside_the_standby_hold_does_not_restart_it_but_another_gesture_does():
    m = Master()
    m.run("standby", posture("standby"), ARM // 2).run(None, NOTHING, 2)
    m.run("standby", posture("standby"), ARM // 2 - 2)
    assert m.whole()[3] is True  # the two-frame dropout counted as held
    m = Master()
    m.run("standby", posture("standby"), ARM - 1).run("grasp5", posture("grasp5"))
    m.run("standby", posture("standby"), ARM - 1)
    assert m.whole() == (S.STANDBY, None, TaskPosition.ZERO, False)


def test_after_a_reset_the_master_is_disarmed_again():
    m = grasped3()
    m.session.reset()
    assert m.whole() == (S.STANDBY, None, TaskPosition.ZERO, False)
    m.run("formation3", posture("formation3"), 2 * DWELL)
    assert m.whole() == (S.STANDBY, None, TaskPosition.ZERO, False)


# -- dwell --------------------------------------------------------------------------------


@pytest.mark.parametrize("glimpse", [1, 2])
def test_a_formation_glimpsed_on_the_way_to_a_grasp_commits_nothing(glimpse):
    m = Master().arm()
    m.run("formation3", posture("formation3"), glimpse)
    assert m.whole() == (S.STANDBY, None, TaskPosition.ZERO, True)
    m.run("grasp5", posture("grasp5"), DWELL - 1)
    assert m.whole() == (S.STANDBY, None, TaskPosition.ZERO, True)
    m.run("grasp5", posture("grasp5"))
    assert m.whole() == (S.GRASP5, None, TaskPosition.ZERO, True)
    assert S.FORMATION3 not in m.states()


def test_a_formation_held_for_the_dwell_commits_on_its_last_frame():
    m = Master().arm()
    m.run("formation3", posture("formation3"), DWELL - 1)
    assert m.whole() == (S.STANDBY, None, TaskPosition.ZERO, True)
    m.run("formation3", posture("formation3"))
    assert m.whole() == (S.FORMATION3, None, TaskPosition.ZERO, True)


def test_releases_need_the_dwell_too():
    m = grasped3()
    m.run("standby", posture("standby"), DWELL - 1)
    assert m.whole() == (S.GRASP3, None, TaskPosition.ZERO, True)
    m.run("standby", posture("standby"))
    assert m.whole() == (S.STANDBY, None, TaskPosition.ZERO, True)


# -- entry and clutched following ---------------------------------------------------------


def enter_xr(m: Master, start: int = 100) -> Master:
    """Approach the XR posture (the joint moving, recognised as XR), hold it still for the
    dwell, then start a stroke whose first two frames the recogniser misses."""
    for c in range(start - 20, start):  # the approach: XR is recognised, commits nothing
        m.run("XR", xr(c))
        assert m.whole() == (S.GRASP3, None, TaskPosition.ZERO, True)
    m.run(None, xr(start), DWELL)  # held still
    assert m.whole() == (S.GRASP3, None, TaskPosition.ZERO, True)
    m.run(None, xr(start + 1)).run(None, xr(start + 2))  # the estimator's lag
    m.run("XR", xr(start + 3))
    return m


def test_moving_into_a_manipulation_posture_commands_nothing_and_the_stroke_enters():
    m = enter_xr(grasped3())
    # Entered on the stroke's first recognised frame, counted from before the stroke
    # began (the lookback): 3 counts less the 1-count dead band.
    assert LOOKBACK >= 3
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=2.0), True)
    assert m.outs[-1].engaged is Dof.XR


def test_a_stroke_before_the_posture_was_held_still_enters_nothing():
    m = grasped3()
    m.run(None, xr(100), DWELL - 1)
    for c in range(102, 112, 2):
        m.run("XR", xr(c))
    assert m.whole() == (S.GRASP3, None, TaskPosition.ZERO, True)


def test_a_one_count_toggle_of_a_held_joint_is_still():
    # Read-out hysteresis and tremor make a held joint toggle between two adjacent counts:
    # that is a still hold, and entering there commands nothing.
    m = grasped3()
    m.run(None, xr(100), RATE_WINDOW)
    for i in range(DWELL - RATE_WINDOW):
        m.run("XR", xr(101 - i % 2))
    assert m.whole() == (S.GRASP3, None, TaskPosition.ZERO, True)
    m.run("XR", xr(101))
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition.ZERO, True)


def test_the_estimators_lag_on_a_still_joint_is_part_of_the_still_hold():
    # After the move into the posture the rate estimator's longer windows still report XR
    # while the joint rests: with the count unchanged over the shortest window, that is
    # still, so the hold completes, and entering there commands nothing.
    m = grasped3()
    m.run(None, xr(100), DWELL - 1).run("XR", xr(100))
    assert m.whole() == (S.GRASP3, None, TaskPosition.ZERO, True)
    m.run("XR", xr(100))
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition.ZERO, True)
    for c in range(101, 111):
        m.run("XR", xr(c))
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=9.0), True)


def off_posture(tprox: int) -> np.ndarray:
    """The XR frame with the middle finger far from XR's posture: XR's posture not held."""
    raw = xr(tprox)
    raw[sensor_index("MBase", 22)] = 0 if raw[sensor_index("MBase", 22)] > 127 else 255
    return raw


def test_each_stroke_is_followed_both_ways_and_motion_off_the_posture_counts_nothing():
    m = enter_xr(grasped3())  # XR = 2 at count 103
    for c in range(104, 124):  # out: 20 more counts
        m.run("XR", xr(c))
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=22.0), True)
    m.run(None, xr(123), 30)  # a pause in the posture: nothing moves
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=22.0), True)
    # The hand leaves the posture while the joint moves 5 counts: none of it counts.
    m.run(None, off_posture(118), 10)
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=22.0), True)
    assert all(o.engaged is None for o in m.outs[-10:])
    # Back in the posture: having left it, nothing is followed until the recogniser sees
    # the manipulation again; its lookback then counts the stroke from where it began.
    m.run(None, xr(118), 30).run(None, xr(117)).run(None, xr(116))
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=22.0), True)
    assert all(o.engaged is None for o in m.outs[-32:])
    for c in range(115, 95, -1):
        m.run("XR", xr(c))
    # 22 counts back from where the joint rested (118) to 96.
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=0.0), True)


# -- follow: the displacement detector in a manipulation ----------------------------------


def rested_xr(rest: int = 110) -> Master:
    """In manipulation3 XR, the joint resting at ``rest`` long enough to be still."""
    m = enter_xr(grasped3())
    for c in range(104, rest + 1):
        m.run("XR", xr(c))
    m.run(None, xr(rest), FOLLOW_WINDOW + 1)
    assert m.outs[-1].engaged is None
    return m


def test_a_slow_stroke_the_recogniser_misses_is_followed_from_its_second_count():
    m = rested_xr(110)
    held = m.whole()
    assert held == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=9.0), True)
    m.run(None, xr(111), 5)  # one count: the glove's noise could do that
    assert m.whole() == held
    m.run(None, xr(112))  # two: a stroke, counted from where the joint rested
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=11.0), True)
    for c in (112, 112, 113, 113, 113, 114):  # a count every few frames: still followed
        m.run(None, xr(c))
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=13.0), True)
    assert all(o.engaged is Dof.XR for o in m.outs[-7:])
    m.run(None, xr(114), FOLLOW_WINDOW)  # still again: disengaged, the position holds
    assert m.outs[-1].engaged is None
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=13.0), True)


def test_a_one_count_toggle_in_a_pause_commands_nothing():
    m = rested_xr(110)
    for i in range(4 * FOLLOW_WINDOW):
        m.run(None, xr(110 - i % 2))
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=9.0), True)
    assert all(o.engaged is None for o in m.outs[-4 * FOLLOW_WINDOW :])


def test_the_joint_moving_with_other_fingers_is_a_transition_not_a_stroke():
    m = rested_xr(110)
    moved = xr(113)
    moved[sensor_index("IBase", 22)] += 2 * FOLLOW_OTHERS + 1
    m.run(None, moved, 5)
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=9.0), True)
    assert all(o.engaged is None for o in m.outs[-5:])


def test_follow_needs_the_button_under_the_button_clutch():
    m = grasped3(GuardConfig(clutch=Clutch.BUTTON))
    m.run(None, xr(100), DWELL, button=True)
    m.run("XR", xr(103), button=True)
    m.run(None, xr(103), FOLLOW_WINDOW + 1, button=True)
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=2.0), True)
    m.run(None, xr(106), 3, button=False)
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=2.0), True)


def test_the_pistol_grasp_recognised_in_a_pause_lets_the_trigger_follow():
    # With the index still the recogniser reports the pistol grasp, not PG: the start of
    # the next pull is followed all the same, and the grasp's dwell never completes.
    m = Master().arm()
    grasp = posture("grasp_pistol")
    straight = int(grasp[sensor_index("IProx", 22)])
    m.run("grasp_pistol", grasp, DWELL)
    for c in range(straight + 1, straight + 11):
        m.run("PG", posture("grasp_pistol", IProx=c))
    pulled = m.whole()
    assert pulled[:2] == (S.MANIPULATION_PISTOL, Dof.PG)
    m.run("grasp_pistol", posture("grasp_pistol", IProx=straight + 10), FOLLOW_WINDOW + 1)
    assert m.whole() == pulled
    m.run("grasp_pistol", posture("grasp_pistol", IProx=straight + 12))
    assert m.outs[-1].engaged is Dof.PG
    assert m.whole()[2].PG == pulled[2].PG + 1.0  # 2 counts at 0.5 mm


def test_a_short_dropout_mid_stroke_is_bridged_without_double_counting():
    m = enter_xr(grasped3())
    m.run("XR", xr(104)).run(None, xr(105)).run("XR", xr(106))
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=5.0), True)


def test_switching_type_needs_the_new_posture_held_still():
    m = enter_xr(grasped3())
    zt = posture("ZT", P2=100)
    m.run("ZT", posture("ZT", P2=101), 5)  # straight into a ZT stroke: not taken
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=2.0), True)
    m.run(None, zt, DWELL).run("ZT", posture("ZT", P2=104))
    # Counted from the lookback's frame (P2 at 100): 4 counts - 1 dead band, 0.5 mm each.
    assert m.whole() == (S.MANIPULATION3, Dof.ZT, TaskPosition(XR=2.0, ZT=1.5), True)


# -- the pistol grip from the straight index ----------------------------------------------


def test_the_trigger_starts_at_zero_from_the_straight_index_and_follows_pull_and_release():
    m = Master().arm()
    grasp = posture("grasp_pistol")
    straight = int(grasp[sensor_index("IProx", 22)])
    m.run("grasp_pistol", grasp, DWELL)  # the grasp's dwell is PG's posture hold too
    assert m.whole() == (S.GRASP_PISTOL, None, TaskPosition.ZERO, True)
    m.run(None, posture("grasp_pistol", IProx=straight + 1)).run(
        None, posture("grasp_pistol", IProx=straight + 2)
    )
    for c in range(straight + 3, straight + 21):  # the pull
        m.run("PG", posture("grasp_pistol", IProx=c))
    assert m.whole() == (S.MANIPULATION_PISTOL, Dof.PG, TaskPosition(PG=9.5), True)
    assert max(o.task[Dof.PG] for o in m.outs) <= 10.0  # never at its limit before the pull
    for c in range(straight + 19, straight + 9, -1):  # the release
        m.run("PG", posture("grasp_pistol", IProx=c))
    assert m.whole() == (S.MANIPULATION_PISTOL, Dof.PG, TaskPosition(PG=4.5), True)


# -- stuck states -------------------------------------------------------------------------


def test_a_manipulation_with_nothing_recognised_holds_then_returns_to_standby_disarmed():
    m = enter_xr(grasped3())
    m.run("XR", xr(110))
    held = (S.MANIPULATION3, Dof.XR, TaskPosition(XR=9.0), True)
    assert m.whole() == held
    m.run(None, NOTHING, STUCK - 1)
    assert m.whole() == held  # the task position holds
    m.run(None, NOTHING)
    assert m.whole() == (S.STANDBY, None, TaskPosition.ZERO, False)
    assert m.events()[-1] == (len(m.outs) - 1, GuardEvent.STUCK_TIMEOUT)
    assert m.session.guard.stuck_timeouts == 1
    m.run("formation3", posture("formation3"), 2 * DWELL)  # disarmed: nothing
    assert m.whole() == (S.STANDBY, None, TaskPosition.ZERO, False)


def test_a_held_posture_keeps_a_grasp_alive():
    m = grasped3()
    m.run(None, posture("grasp3"), 2 * STUCK)  # still, posture held, no gesture
    assert m.whole() == (S.GRASP3, None, TaskPosition.ZERO, True)
    m.run(None, NOTHING, STUCK)
    assert m.whole() == (S.STANDBY, None, TaskPosition.ZERO, False)


# -- the clutch button --------------------------------------------------------------------


def test_the_wrist_button_is_a_dead_man_switch():
    m = grasped3(GuardConfig(clutch=Clutch.BUTTON))
    m.run(None, xr(100), DWELL, button=False)
    m.run("XR", xr(103), 3, button=False)  # a stroke without the button: nothing
    assert m.whole() == (S.GRASP3, None, TaskPosition.ZERO, True)
    m.run(None, xr(100), DWELL, button=True)
    m.run("XR", xr(103), button=True)
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=2.0), True)
    m.run("XR", xr(110), button=True)
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=9.0), True)
    m.run("XR", xr(115), button=False)  # released mid-stroke: the command holds
    m.run("XR", xr(120), button=False)
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=9.0), True)
    # Pressed again: only the motion from the press on counts.
    m.run("XR", xr(121), button=True).run("XR", xr(124), button=True)
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=12.0), True)


def test_without_the_clutch_the_button_is_ignored():
    m = grasped3()
    m.run(None, xr(100), DWELL, button=False).run("XR", xr(103), button=False)
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=2.0), True)


# -- a glove that does not match ----------------------------------------------------------


def test_no_standby_at_the_start_is_reported_once():
    m = Master()
    m.run("grasp5", posture("grasp5"), 3 * MISMATCH)
    assert m.events() == [(MISMATCH - 1, GuardEvent.GLOVE_MISMATCH)]
    assert m.whole() == (S.STANDBY, None, TaskPosition.ZERO, False)


def test_standby_seen_in_time_reports_nothing():
    m = Master()
    m.run("grasp5", posture("grasp5"), MISMATCH - 2).run("standby", posture("standby"))
    m.run(None, NOTHING, 2 * MISMATCH)
    assert m.events() == []


# -- the loop: log events, the summary and the notice -------------------------------------


class _Null:
    def send(self, data: bytes) -> None:
        pass


def test_run_master_logs_the_guard_events_and_reports_the_mismatch_once(tmp_path):
    import json

    from handyman.core.frame import GloveFrame
    from handyman.edges.loops.runner import JsonLog, MasterLoop, run_master

    script = [("grasp5", posture("grasp5"))] * (MISMATCH + 10)  # never standby: a misfit
    script += [("standby", posture("standby"))] * ARM  # then standby: armed
    script += [("formation3", posture("formation3"))] * DWELL
    script += [("grasp3", posture("grasp3"))] * DWELL
    script += [(None, NOTHING)] * STUCK  # nothing recognised in grasp3
    frames = [GloveFrame(i / RATE, raw, button=False) for i, (_, raw) in enumerate(script)]
    gestures = {f.t: g for f, (g, _) in zip(frames, script, strict=True)}
    loop = MasterLoop(
        lambda f, s: gestures[f.t], MasterSession.for_library(LIB, rate=RATE), _Null()
    )
    notices: list[str] = []
    log = JsonLog(str(tmp_path / "master.jsonl"))
    summary = run_master(frames, loop, log=log, speed=0, notice=notices.append)
    log.close()
    lines = [json.loads(x) for x in (tmp_path / "master.jsonl").read_text().splitlines()]
    guard = [x for x in lines if x["event"] in {e.value for e in GuardEvent}]
    assert [x["event"] for x in guard] == ["glove_mismatch", "armed", "stuck_timeout"]
    assert guard[0]["t"] == pytest.approx((MISMATCH - 1) / RATE, abs=1e-6)
    assert "handyman calibrate" in guard[0]["message"]
    assert (guard[2]["from"], guard[2]["state"]) == ("grasp3", "standby")
    assert len(notices) == 2 and "handyman calibrate" in notices[0]
    assert "back to standby" in notices[1]
    final = lines[-1]
    assert final["stats"]["glove_mismatch"] is True and final["stats"]["stuck_timeouts"] == 1
    assert (summary.glove_mismatch, summary.stuck_timeouts, summary.armed) == (True, 1, False)
    assert summary.status.state is S.STANDBY


def test_a_button_clutch_on_a_source_without_a_button_says_so_once():
    m = Master(GuardConfig(clutch=Clutch.BUTTON)).arm()
    assert m.events()[0] == (0, GuardEvent.NO_BUTTON)
    assert [e for _, e in m.events()].count(GuardEvent.NO_BUTTON) == 1


def test_with_every_timer_off_the_guard_passes_the_table_every_gesture():
    """GuardConfig(0, 0, 0, 0): the bare table (still clutched: motion between the
    manipulation's frames is not counted)."""
    off = GuardConfig(dwell=0, arm=0, stuck_timeout=0, mismatch=0)
    m = Master(off)
    # (no 100-count jumps into the stroke: the master despikes the counts it follows)
    m.run("formation3", xr(100)).run("grasp3", xr(100)).run("XR", xr(100)).run("XR", xr(105))
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=4.0), True)
    m.run(None, NOTHING, 2 * STUCK)
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=4.0), True)
    assert m.events() == []


# -- the command line ---------------------------------------------------------------------


def test_recognize_says_once_that_the_glove_does_not_match(tmp_path, capsys):
    from handyman.cli import main
    from handyman.core.frame import GloveFrame
    from handyman.edges.glove.recording import Recording, write_recording

    frames = [GloveFrame(i / RATE, posture("grasp5")) for i in range(MISMATCH + 90)]
    path = tmp_path / "misfit.csv"
    write_recording(path, Recording.from_frames(frames, rate=RATE))
    assert main(["recognize", str(path), "--out", str(tmp_path / "out.csv")]) == 0
    err = capsys.readouterr().err.splitlines()
    hints = [line for line in err if "handyman calibrate" in line]
    assert len(hints) == 1 and "no standby recognised within 5 s" in hints[0]
    rows = (tmp_path / "out.csv").read_text().splitlines()[1:]
    assert {r.split(",")[3] for r in rows} == {"standby"}  # never armed: nothing committed


@pytest.mark.parametrize("verb", ["master", "recognize", "demo", "eval"])
@pytest.mark.parametrize(
    "option, value, match",
    [
        ("--dwell", "1.5", "--dwell: must be a duration in s >= 0 and <= 1, got 1.5"),
        ("--arm", "-1", "--arm: must be a duration in s >= 0 and <= 10, got -1"),
        ("--stuck-timeout", "10", "--stuck-timeout: must be a duration in s >= 0 and <= 9"),
        ("--mismatch", "x", "--mismatch: not a number: 'x'"),
        ("--clutch", "foot", "--clutch: invalid choice: 'foot'"),
    ],
)
def test_guard_options_are_range_checked(verb, option, value, match, capsys):
    from handyman.cli import main

    args = {"master": ["--glove", "sim://XT"], "recognize": ["sim://XT", "--out", "-"]}
    with pytest.raises(SystemExit) as exc:
        main([verb, *args.get(verb, []), option, value])
    assert exc.value.code == 2
    assert match in capsys.readouterr().err.splitlines()[-1]


def test_a_stroke_first_taken_for_another_type_still_enters_after_the_hold():
    m = grasped3()
    m.run(None, xr(100), DWELL)
    m.run("YR", xr(101))  # the stroke's first frame, read as another type: not taken
    assert m.whole() == (S.GRASP3, None, TaskPosition.ZERO, True)
    m.run("XR", xr(103))
    assert m.whole() == (S.MANIPULATION3, Dof.XR, TaskPosition(XR=2.0), True)


def test_motion_long_after_the_hold_enters_nothing():
    m = grasped3()
    m.run(None, xr(100), DWELL)
    m.run("YR", xr(101), 10)  # moving for longer than a dropout: the hold is over
    m.run("XR", xr(110), 3)
    assert m.whole() == (S.GRASP3, None, TaskPosition.ZERO, True)


# -- the whole path: the command algorithm's false type switches --------------------------


def test_the_entry_gate_stops_the_command_algorithm_s_drift():
    """The command algorithm's rate-only patterns take another type for a few frames while
    one is performed; the bare table switches to it and the other DoF moves. With the
    guard, a type switch needs that type's posture held still first: no other DoF moves."""
    from handyman.apps.experiments import trace_master
    from handyman.core.recognizers import make_recognizer
    from handyman.sim.operator import simulate
    from handyman.sim.scenarios import resolve_scenario

    rec = simulate(resolve_scenario("ZT"), subject=0, seed=7, mode=3)
    command = make_recognizer("command", LIB)
    off = GuardConfig(dwell=0, arm=0, stuck_timeout=0, mismatch=0)
    k = list(Dof).index(Dof.ZT)
    moved = {}
    for name, guard in (("off", off), ("on", CONFIG)):
        trace = trace_master(rec, command, LIB, guard=guard)
        others = np.delete(trace.sent, k, axis=1)  # (n, 6)
        moved[name] = float(np.abs(others).max())
        assert np.abs(trace.sent[:, k]).max() > 5.0  # ZT itself is performed either way
    assert moved["off"] > 0.0
    assert moved["on"] == 0.0


def test_replay_carries_the_button_column(tmp_path):
    from handyman.core.frame import GloveFrame
    from handyman.edges.glove import open_glove
    from handyman.edges.glove.recording import Recording, write_recording

    pressed = [False, True, True, False]
    frames = [GloveFrame(i / RATE, NOTHING, button=b) for i, b in enumerate(pressed)]
    path = tmp_path / "button.csv"
    write_recording(path, Recording.from_frames(frames, rate=RATE))
    with open_glove(f"replay://{path}", paced=False) as src:
        assert [f.button for f in src] == pressed


def test_a_one_sample_spike_in_a_pause_moves_nothing():
    m = rested_xr(110)
    held = m.whole()
    spike = xr(110)
    spike[sensor_index("TProx", 22)] = 60  # one sample, 50 counts off
    m.run(None, spike).run(None, xr(110), 5)
    assert m.whole() == held
    assert all(o.engaged is None for o in m.outs[-6:])
