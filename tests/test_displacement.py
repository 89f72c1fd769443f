"""The displacement processor: clutched eq. (3.1), dead band, saturation, offsets hold."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from handyman.core.master.displacement import (
    DEFAULT_DOF_SETTINGS,
    DisplacementConfig,
    DisplacementProcessor,
    DofSettings,
    shrink,
)
from handyman.core.master.machine import MasterState, MasterStatus
from handyman.core.vocabulary import Dof, TaskPosition

S = MasterState
ATOL = 1e-12  # the arithmetic is a handful of float operations on small integers

# Joint positions in a 22-sensor frame (ThumbMCP, MiddlePIP, IndexPIP, WristPitch, WristYaw),
# as the shipped library assigns them.
INDEX = {Dof.XR: 1, Dof.XT: 8, Dof.YR: 8, Dof.YT: 21, Dof.ZR: 8, Dof.ZT: 20, Dof.PG: 5}
BASE = 100


def frame(**joints: int) -> np.ndarray:
    raw = np.full(22, BASE, dtype=np.uint8)
    for name, value in joints.items():
        raw[{"tprox": 1, "mprox": 8, "iprox": 5, "p2": 20, "p3": 21}[name]] = value
    return raw


def manip(dof: Dof, state: MasterState = S.MANIPULATION3) -> MasterStatus:
    return MasterStatus(state, dof)


def test_still_joint_gives_zero():
    p = DisplacementProcessor(INDEX)
    for _ in range(10):
        assert p.step(manip(Dof.XR), Dof.XR, frame()) == TaskPosition.ZERO


def test_engaged_frames_follow_the_joint_with_the_dead_band_at_the_segment_start():
    p = DisplacementProcessor(INDEX)
    s = DEFAULT_DOF_SETTINGS[Dof.XR]
    p.step(manip(Dof.XR), Dof.XR, frame(tprox=100))  # the segment starts here
    for count in (101, 102, 103, 110, 95, 90):
        task = p.step(manip(Dof.XR), Dof.XR, frame(tprox=count))
        expected = s.gain * shrink(count - 100, s.dead_band)
        assert task[Dof.XR] == pytest.approx(expected, abs=ATOL)
        assert task.moved() in ((), (Dof.XR,))


def test_dead_band_is_continuous_at_its_edge():
    s = DEFAULT_DOF_SETTINGS[Dof.XT]
    assert shrink(s.dead_band, s.dead_band) == 0.0
    assert shrink(s.dead_band + 1, s.dead_band) == pytest.approx(1.0, abs=ATOL)
    assert shrink(-s.dead_band - 1, s.dead_band) == pytest.approx(-1.0, abs=ATOL)


@given(st.floats(-300, 300), st.floats(0, 20), st.floats(0, 1))
def test_shrink_is_odd_monotone_and_1_lipschitz(d, band, eps):
    assert shrink(-d, band) == -shrink(d, band)
    assert shrink(d + eps, band) >= shrink(d, band)
    assert abs(shrink(d + eps, band) - shrink(d, band)) <= eps + ATOL
    assert abs(shrink(d, band)) <= abs(d)


def test_saturation_has_no_wind_up():
    p = DisplacementProcessor(INDEX)
    xt = manip(Dof.XT)
    p.step(xt, Dof.XT, frame(mprox=100))
    assert p.step(xt, Dof.XT, frame(mprox=250))[Dof.XT] == 15.0
    # The joint turns: the command leaves the limit at once (no wind-up to unwind).
    assert p.step(xt, Dof.XT, frame(mprox=248))[Dof.XT] == pytest.approx(14.0, abs=ATOL)
    assert p.step(xt, Dof.XT, frame(mprox=1))[Dof.XT] == -15.0


def test_the_trigger_is_never_pushed_and_follows_pull_and_release_from_where_it_is():
    q = DisplacementProcessor(INDEX)
    pg = manip(Dof.PG, S.MANIPULATION_PISTOL)
    q.step(pg, Dof.PG, frame(iprox=100))
    assert q.step(pg, Dof.PG, frame(iprox=60))[Dof.PG] == 0.0  # never below 0
    assert q.step(pg, Dof.PG, frame(iprox=72))[Dof.PG] == pytest.approx(6.0, abs=ATOL)  # pull
    assert q.step(pg, Dof.PG, frame(iprox=68))[Dof.PG] == pytest.approx(4.0, abs=ATOL)  # release


def test_offsets_hold_and_a_dof_continues_where_it_was():
    p = DisplacementProcessor(INDEX)
    p.step(manip(Dof.XR), Dof.XR, frame(tprox=100))
    xr = p.step(manip(Dof.XR), Dof.XR, frame(tprox=112))[Dof.XR]  # 11 deg
    assert xr == pytest.approx(11.0, abs=ATOL)
    # XT from its own segment; XR holds although the thumb keeps moving.
    p.step(manip(Dof.XT), Dof.XT, frame(tprox=130, mprox=100))
    task = p.step(manip(Dof.XT), Dof.XT, frame(tprox=140, mprox=90))
    assert task == TaskPosition(XR=xr, XT=-4.5)
    # Back to XR: a new segment at the thumb's current count, continuing from 11 deg.
    task = p.step(manip(Dof.XR), Dof.XR, frame(tprox=140, mprox=50))
    assert task == TaskPosition(XR=xr, XT=-4.5)
    task = p.step(manip(Dof.XR), Dof.XR, frame(tprox=145, mprox=50))
    assert task == TaskPosition(XR=xr + 4.0, XT=-4.5)


def test_motion_while_not_performed_is_never_counted():
    p = DisplacementProcessor(INDEX)
    zt = manip(Dof.ZT)
    p.step(zt, Dof.ZT, frame(p2=100))
    held = p.step(zt, Dof.ZT, frame(p2=110))
    assert held[Dof.ZT] == pytest.approx(4.5, abs=ATOL)
    for count in (120, 130, 5):  # the clutch is out: the joint's motion moves nothing
        assert p.step(zt, None, frame(p2=count)) == held
    # Engaged again at 120: the segment continues from there, nothing of 110 → 120 counts.
    assert p.step(zt, Dof.ZT, frame(p2=120)) == held
    assert p.step(zt, Dof.ZT, frame(p2=124))[Dof.ZT] == pytest.approx(6.5, abs=ATOL)


def test_since_counts_the_stroke_from_the_frame_it_started():
    p = DisplacementProcessor(INDEX)
    zt = manip(Dof.ZT)
    p.step(zt, Dof.ZT, frame(p2=100))
    p.step(zt, Dof.ZT, frame(p2=110))  # 4.5 mm
    p.step(zt, None, frame(p2=116))
    # Engaging at 120 with the stroke's start at 116: those 4 counts count too.
    got = p.step(zt, Dof.ZT, frame(p2=120), since=frame(p2=116))
    assert got[Dof.ZT] == pytest.approx(6.5, abs=ATOL)
    # While engaged, since is ignored: the count change since the last frame counts.
    got = p.step(zt, Dof.ZT, frame(p2=121), since=frame(p2=0))
    assert got[Dof.ZT] == pytest.approx(7.0, abs=ATOL)


@pytest.mark.parametrize("state", [S.STANDBY, S.FORMATION3, S.GRASP3])
def test_leaving_manipulation_returns_to_zero(state):
    p = DisplacementProcessor(INDEX)
    p.step(manip(Dof.YT), Dof.YT, frame(p3=100))
    assert p.step(manip(Dof.YT), Dof.YT, frame(p3=120))[Dof.YT] != 0.0
    assert p.step(MasterStatus(state), None, frame(p3=120)) == TaskPosition.ZERO
    # A new manipulation starts from zero at a new baseline.
    assert p.step(manip(Dof.YT), Dof.YT, frame(p3=140)) == TaskPosition.ZERO


@given(
    st.sampled_from([d for d in Dof if d is not Dof.PG]),
    st.lists(
        st.tuples(st.booleans(), st.lists(st.integers(1, 254), min_size=22, max_size=22)),
        min_size=1,
        max_size=30,
    ),
)
def test_only_the_performed_dof_ever_moves(dof, frames):
    p = DisplacementProcessor(INDEX)
    for engaged, raw in frames:
        task = p.step(manip(dof), dof if engaged else None, np.array(raw, dtype=np.uint8))
        assert set(task.moved()) <= {dof}
        s = DEFAULT_DOF_SETTINGS[dof]
        assert s.lower <= task[dof] <= s.upper


@given(
    st.lists(st.tuples(st.booleans(), st.integers(0, 255)), min_size=1, max_size=40),
    st.integers(0, 255),
)
def test_the_command_is_the_gain_times_the_engaged_motion(frames, start):
    """Without dead band and limits, the command is gain × the joint's motion summed over
    the engaged frames only (each from the previous frame, or from where it was when the
    clutch engaged)."""
    wide = DofSettings(gain=0.5, dead_band=0.0, lower=-1e4, upper=1e4)  # out of reach
    p = DisplacementProcessor(INDEX, DisplacementConfig({Dof.ZT: wide}))
    zt = manip(Dof.ZT)
    previous, engaged_before, counted = start, False, 0
    for engaged, count in frames:
        task = p.step(zt, Dof.ZT if engaged else None, frame(p2=count))
        if engaged:
            counted += count - previous if engaged_before else 0
        engaged_before = engaged
        previous = count
        assert task[Dof.ZT] == pytest.approx(0.5 * counted, abs=1e-9)


def test_gains_come_from_configuration():
    xr = DofSettings(gain=-0.5, dead_band=0.0, lower=-30, upper=30)
    config = DisplacementConfig({Dof.XR: xr})
    assert config[Dof.XT] == DEFAULT_DOF_SETTINGS[Dof.XT]
    p = DisplacementProcessor(INDEX, config)
    p.step(manip(Dof.XR), Dof.XR, frame(tprox=100))
    assert p.step(manip(Dof.XR), Dof.XR, frame(tprox=110))[Dof.XR] == pytest.approx(-5.0, abs=ATOL)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"gain": 0.0, "dead_band": 1, "lower": -1, "upper": 1}, "gain"),
        ({"gain": float("nan"), "dead_band": 1, "lower": -1, "upper": 1}, "gain"),
        ({"gain": 1, "dead_band": -1, "lower": -1, "upper": 1}, "dead_band"),
        ({"gain": 1, "dead_band": 1, "lower": 1, "upper": 2}, "contain 0"),
        ({"gain": 1, "dead_band": 1, "lower": -1, "upper": float("inf")}, "finite"),
    ],
)
def test_settings_are_validated(kwargs, match):
    with pytest.raises(ValueError, match=match):
        DofSettings(**kwargs)


def test_bad_frames_and_missing_sensors_are_errors():
    p = DisplacementProcessor({Dof.XR: 1})
    with pytest.raises(ValueError, match="one frame"):
        p.step(manip(Dof.XR), Dof.XR, np.zeros((2, 22)))
    with pytest.raises(ValueError, match="no sensor is assigned to XT"):
        p.step(manip(Dof.XT), Dof.XT, frame())
    with pytest.raises(ValueError, match="has 1 sensors"):
        p.step(manip(Dof.XR), Dof.XR, np.zeros(1))
    with pytest.raises(ValueError, match="sensor index"):
        DisplacementProcessor({Dof.XR: -1})
