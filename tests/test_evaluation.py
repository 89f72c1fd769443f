"""Every metric of handyman.apps.evaluation on hand-made sequences with known answers."""

import numpy as np
import pytest

from handyman.apps import evaluation as ev

EXACT = 1e-12  # metrics are sums and ratios of small exact numbers
RATE = 90.0


def task(**columns):
    """(n, 7) task array with the named DoF columns set."""
    n = len(next(iter(columns.values())))
    out = np.zeros((n, 7))
    for name, values in columns.items():
        out[:, ev.DOFS.index(name)] = values
    return out


def test_runs():
    assert ev.runs([0, 1, 1, 0, 1]) == [(1, 3), (4, 5)]
    assert ev.runs([1, 1]) == [(0, 2)]
    assert ev.runs([]) == []


def test_drift_none_when_only_the_intended_dof_moves():
    d = ev.drift(task(XT=[0, 1, 2, 3, 2, 1]), "XT")
    assert d.total == dict.fromkeys(("XR", "YR", "YT", "ZR", "ZT", "PG"), 0.0)
    assert d.peak_max == 0.0 and d.fraction == 0.0 and not d.any and d.frames == 6


def test_drift_total_peak_fraction():
    # YR goes 0 → 2 → 4 → 2 (travel 6, peak 4); ZT jumps to -1 on the last frame.
    t = task(XT=[0, 5, 5, 5, 5], YR=[0, 2, 4, 2, 2], ZT=[0, 0, 0, 0, -1])
    d = ev.drift(t, "XT")
    assert d.total["YR"] == 6.0 and d.peak["YR"] == 4.0
    assert d.total["ZT"] == 1.0 and d.peak["ZT"] == 1.0
    assert d.total_sum == 7.0 and d.peak_max == 4.0
    assert d.fraction == pytest.approx(4 / 5, abs=EXACT)  # frames 1..4 have YR ≠ 0


def test_drift_counted_and_frames_masks():
    # A release on the last frame returns YR to zero: not counted as travel.
    t = task(YR=[0, 3, 3, 0])
    d = ev.drift(t, "XT", counted=[True, True, True, False], frames=[False, True, False, True])
    assert d.total["YR"] == 3.0 and d.peak["YR"] == 3.0
    assert d.fraction == 0.5 and d.frames == 2
    assert ev.drift(t, "XT").total["YR"] == 6.0


def test_drift_rejects_bad_input():
    with pytest.raises(ValueError, match="shape"):
        ev.drift(np.zeros((3, 6)), "XT")
    with pytest.raises(ValueError, match="not one of"):
        ev.drift(np.zeros((3, 7)), "QQ")
    with pytest.raises(ValueError, match="frames"):
        ev.drift(np.zeros((3, 7)), "XT", frames=[True])


def test_steady_motion_runs_threshold_and_active():
    rate = np.array([0, 60, 60, 60, 60, 60, 60, 40, -70, -70, -70, -70, -70, -70, -70, 80])
    s = ev.steady_motion(rate, threshold=50.0, min_frames=6)
    assert s.tolist() == [0] + [1] * 6 + [0] + [-1] * 7 + [0]  # the lone 80 is too short
    active = np.ones(len(rate), dtype=bool)
    active[3] = False  # breaks the positive run into 2 + 3 frames: both too short
    s = ev.steady_motion(rate, threshold=50.0, active=active, min_frames=6)
    assert s.tolist() == [0] * 8 + [-1] * 7 + [0]


def test_jitter_counts_reversals_within_steady_runs():
    values = np.array([0, 1, 2, 1, 2, 3, 3, 4, 9, 0])
    steady = np.array([1, 1, 1, 1, 1, 1, 1, 1, 0, 0])
    # increments in the run: + + - + + 0 +  → reversals: +→- and -→+ (the 0 is skipped)
    j = ev.jitter(values, steady, RATE)
    assert j.sign_changes == 2
    assert j.seconds == pytest.approx(8 / RATE, abs=EXACT)
    assert j.per_second == pytest.approx(2 / (8 / RATE), abs=EXACT)


def test_jitter_zero_for_monotone_command_and_across_runs():
    values = np.array([0, 1, 2, 3, 2, 1, 0])
    steady = np.array([1, 1, 1, 1, -1, -1, -1])  # out then back: two runs, no reversal in each
    assert ev.jitter(values, steady, RATE).sign_changes == 0
    assert ev.jitter(values, np.zeros(7), RATE).per_second == 0.0


def test_flicker_dropouts_and_recognised_fraction():
    gestures = ["XT", "XT", None, "XT", "YR", "XT", "XT", None]
    steady = [1, 1, 1, 1, 1, 1, 1, 0]
    f = ev.flicker(gestures, "XT", steady, RATE)
    assert f.dropouts == 2 and f.recognised == pytest.approx(5 / 7, abs=EXACT)
    assert f.per_second == pytest.approx(2 / (7 / RATE), abs=EXACT)


def test_strokes_and_range_of_motion():
    steady = np.array([0, 1, 1, 0, -1, -1, 0, 1, 1, -1, -1, 0, 0])
    spans = ev.strokes(steady, 1)
    assert spans == [(1, 7), (7, 11)]
    assert ev.strokes(steady, 1, end=13) == [(1, 7), (7, 13)]
    values = np.array([0, 3, 6, 6, 3, 0, 0, 4, 8, 4, 0, 0, 0])
    r = ev.range_of_motion(values, spans, limit=10.0)
    assert r.peaks == (6.0, 8.0) and r.peak == 8.0 and r.mean == 7.0
    assert r.excursions == (6.0, 8.0)
    assert r.reach == pytest.approx(0.7, abs=EXACT) and r.strokes == 2
    # motion that drives the command negative counts with direction -1
    assert ev.range_of_motion(-values, spans, limit=10.0, direction=-1).peaks == (6.0, 8.0)
    # an offset before the strokes: the excursion stays, the peak is what was reached
    shifted = ev.range_of_motion(values - 5.0, spans, limit=10.0)
    assert shifted.excursions == (6.0, 8.0) and shifted.peaks == (1.0, 3.0)
    # a stroke that never gets past zero in its direction reaches nothing
    assert ev.range_of_motion(values - 9.0, spans, limit=10.0).peaks == (0.0, 0.0)


def test_repeatability():
    r = ev.repeatability([[10.0, 12.0], [14.0, 14.0]])
    # within: sd(10, 12) = √2, sd(14, 14) = 0 → mean √2/2; trial means 11 and 14 → sd 3/√2
    assert r.stroke_sd == pytest.approx(np.sqrt(2) / 2, abs=EXACT)
    assert r.trial_sd == pytest.approx(3 / np.sqrt(2), abs=EXACT)
    assert r.mean == 12.5 and r.trials == 2
    assert r.cv == pytest.approx(np.sqrt(2) / 2 / 12.5, abs=EXACT)
    one = ev.repeatability([[5.0]])
    assert one.stroke_sd is None and one.trial_sd is None and one.cv is None


def test_confusion_precision_recall():
    labels = ["A", "A", "A", "B", "B", "transition", "C"]
    got = ["A", "B", None, "B", "B", "A", None]
    r = ev.confusion(labels, got, ["A", "B", "C"])
    assert r.predicted == ("A", "B", "C", "none")
    assert r.matrix.tolist() == [[1, 1, 0, 1], [0, 2, 0, 0], [0, 0, 0, 1]]
    assert r.frames == 6  # the transition frame is not counted
    assert r.recall == {"A": 1 / 3, "B": 1.0, "C": 0.0}
    assert r.precision == {"A": 1.0, "B": 2 / 3, "C": None}
    assert r.accuracy == pytest.approx(3 / 6, abs=EXACT)
    counted = [True, True, False, True, True, True, True]
    assert ev.confusion(labels, got, ["A", "B", "C"], counted=counted).recall["A"] == 0.5


def test_activations():
    states = [
        "standby",
        "formation3",
        "formation3",
        "grasp3",
        "manipulation3",
        "manipulation3",
        "manipulation3",
        "formation3",
        "standby",
    ]
    manip = [None, None, None, None, "XT", "XT", "YR", None, None]
    a = ev.activations(states, manip, rate_hz=1.0)  # 9 frames at 1 Hz = 0.15 min
    assert a.counts == {"formation": 2, "grasp": 1, "manipulation": 2}
    assert a.total == 5 and a.minutes == pytest.approx(0.15, abs=EXACT)
    assert a.per_minute["total"] == pytest.approx(5 / 0.15, abs=1e-9)
    assert ev.activations(["standby"] * 90, [None] * 90, 90.0).total == 0
    with pytest.raises(ValueError, match="not a master state"):
        ev.state_kind("dancing")


def test_bandwidth_one_byte_per_frame():
    b = ev.bandwidth(900, 10.0)
    assert b.payload_bps == 720.0  # 90 bytes/s
    assert b.wire_bps == 90 * 29 * 8  # with 28 bytes of IPv4 + UDP header
    raw = ev.bandwidth(900, 10.0, payload_bytes=22)
    assert raw.payload_bps == 90 * 22 * 8 and raw.wire_bps == 90 * 50 * 8
    with pytest.raises(ValueError):
        ev.bandwidth(1, 0.0)


def test_latency_percentiles():
    lat = ev.latency(np.arange(1, 101) * 1e-6)  # 1..100 µs
    assert lat.samples == 100 and lat.max_us == pytest.approx(100.0, abs=1e-9)
    assert lat.p50_us == pytest.approx(50.5, abs=1e-9)
    assert lat.p99_us == pytest.approx(99.01, abs=1e-9)
    with pytest.raises(ValueError):
        ev.latency([])


def test_results_are_json_ready():
    """Each result's dict survives JSON unchanged (plain types, no NaN) and holds the
    metric's values, worked out by hand."""
    import json

    zero = dict.fromkeys(("XR", "YR", "YT", "ZR", "ZT", "PG"), 0.0)
    cases = [
        (
            ev.drift(task(YR=[0, 1]), "XT").as_dict(),  # YR moves 1 on one frame of two
            {"intended": "XT", "total": {**zero, "YR": 1.0}, "peak": {**zero, "YR": 1.0},
             "fraction": 0.5, "frames": 2},
        ),
        (
            ev.range_of_motion(np.array([0.0, 1.0]), [(0, 2)], 2.0).as_dict(),
            {"peak": 1.0, "mean": 1.0, "limit": 2.0, "reach": 0.5, "strokes": 1,
             "peaks": [1.0], "excursions": [1.0]},
        ),
        (
            ev.repeatability([[1.0, 2.0]]).as_dict(),  # sd of (1, 2) with ddof=1: sqrt(1/2)
            {"stroke_sd": 0.5**0.5, "trial_sd": None, "mean": 1.5, "cv": 0.5**0.5 / 1.5,
             "trials": 1},
        ),
        (
            ev.latency([1e-6]).as_dict(),
            {"samples": 1, "p50_us": 1.0, "p99_us": 1.0, "max_us": 1.0},
        ),
    ]  # fmt: skip
    for got, want in cases:
        assert json.loads(json.dumps(got, allow_nan=False)) == got
        assert got.keys() == want.keys()
        for key, value in want.items():
            assert got[key] == (value if value is None else pytest.approx(value, abs=EXACT)), key


# -- against the operator's ground truth -------------------------------------------------

OUT, BACK = ev.PHASE_OUT, ev.PHASE_BACK


def test_moving_recall_per_direction():
    # an out stroke fully recognised, a back stroke not at all: "one direction only"
    labels = ["XT"] * 10
    phase = [0, OUT, OUT, OUT, OUT, 0, BACK, BACK, BACK, BACK]
    gestures = [None, "XT", "XT", "XT", "XT", None, None, "grasp3", None, None]
    r = ev.moving_recall(gestures, labels, phase, "XT")
    assert (r.frames, r.hits, r.frames_out, r.hits_out, r.frames_back, r.hits_back) == (
        8, 4, 4, 4, 4, 0,
    )  # fmt: skip
    assert r.recall == 0.5 and r.recall_out == 1.0 and r.recall_back == 0.0
    # frames of another label, or held frames, are not counted; sums pool frames
    r2 = ev.moving_recall(["XT", "XT"], ["YR", "XT"], [OUT, BACK], "XT")
    assert (r2.frames, r2.hits, r2.recall_out, r2.recall_back) == (1, 1, None, 1.0)
    total = r + r2
    assert total.frames == 9 and total.hits == 5 and total.as_dict()["recall"] == 5 / 9
    with pytest.raises(ValueError, match="must all be"):
        ev.moving_recall(["XT"], ["XT", "XT"], [OUT, OUT], "XT")


def test_moving_frames_leave_out_a_stroke_s_still_ends():
    # a minimum-jerk stroke of 30 counts over 1 s at 90 Hz, held 5 frames each side
    n, hold = 91, 5
    s = np.linspace(0.0, 1.0, n)
    x = np.concatenate([np.zeros(hold), 30 * (10 * s**3 - 15 * s**4 + 6 * s**5), np.full(hold, 30)])
    phase = np.array([0] * hold + [OUT] * n + [0] * hold)
    moving = ev.moving_frames(phase, x[:, None], 90.0, 9.0)
    speed = np.abs(np.gradient(x)) * 90.0
    assert np.array_equal(moving, (phase == OUT) & (speed >= 9.0))
    # the counted frames are one run in the middle of the stroke; the still ends are out
    (run,) = ev.runs(moving)
    assert hold < run[0] and run[1] < hold + n
    assert 0.05 < (run[0] - hold) / n < 0.2 and x[run[0]] < 1.0  # less than a count moved
    # every joint must move: a second joint that is held counts no frame
    assert not ev.moving_frames(phase, np.stack([x, np.zeros_like(x)], axis=1), 90.0, 9.0).any()
    # recall over those frames only
    gestures = ["XT" if m else None for m in moving]
    r = ev.moving_recall(gestures, ["XT"] * len(x), phase, "XT", moving)
    assert (r.frames, r.hits, r.recall) == (int(moving.sum()), int(moving.sum()), 1.0)
    assert ev.moving_recall(gestures, ["XT"] * len(x), phase, "XT").recall < 0.9
    with pytest.raises(ValueError, match="positions"):
        ev.moving_frames(phase, x, 90.0, 9.0)


def _stroke_pair(amplitude, follow_out, follow_back, gain=0.5):
    """Held 3, out 4 frames, held 3, back 4 frames, held 3; the command follows each
    stroke by the given share of gain × the joint's change."""
    counts = np.r_[[100] * 3, np.linspace(100, 100 + amplitude, 4), [100 + amplitude] * 3,
                   np.linspace(100 + amplitude, 100, 4), [100] * 3]  # fmt: skip
    top = gain * amplitude * follow_out
    bottom = top - gain * amplitude * follow_back
    values = np.r_[[0] * 3, np.linspace(0, top, 4), [top] * 3, np.linspace(top, bottom, 4),
                   [bottom] * 3]  # fmt: skip
    stroke = np.r_[[-1] * 3, [0] * 4, [-1] * 3, [1] * 4, [-1] * 3]
    phase = np.r_[[0] * 3, [OUT] * 4, [0] * 3, [BACK] * 4, [0] * 3]
    return values, counts, stroke, phase


def test_follow_per_stroke_and_direction():
    values, counts, stroke, phase = _stroke_pair(20.0, 1.0, 0.5)
    f = ev.follow(values, counts, stroke, phase, gain=0.5, lower=-15, upper=15, settle=3,
                  min_change=1.0)  # fmt: skip
    assert f.direction == (1, -1)
    assert f.ideal == pytest.approx((10.0, -10.0), abs=EXACT)
    assert f.commanded == pytest.approx((10.0, -5.0), abs=EXACT)
    assert f.follow == pytest.approx((1.0, 0.5), abs=EXACT)
    assert (f.measured, f.followed, f.fraction, f.fraction_out, f.fraction_back) == (
        2, 1, 0.5, 1.0, 0.0,
    )  # fmt: skip
    assert f.saturated == 0 and not f.saturated_first and f.median == pytest.approx(0.75)
    d = f.as_dict()
    assert d["strokes"] == 2 and d["target"] == ev.FOLLOW_TARGET


def test_follow_waits_for_a_lagging_command_within_the_settle_window():
    values, counts, stroke, phase = _stroke_pair(20.0, 1.0, 1.0)
    lagged = np.r_[[0.0], values[:-1]]  # one frame late
    f = ev.follow(lagged, counts, stroke, phase, gain=0.5, lower=-15, upper=15, settle=3,
                  min_change=1.0)  # fmt: skip
    assert f.follow == pytest.approx((1.0, 1.0), abs=EXACT)
    # with no settle window the late frame is missed
    f0 = ev.follow(lagged, counts, stroke, phase, gain=0.5, lower=-15, upper=15, settle=0,
                   min_change=1.0)  # fmt: skip
    assert f0.follow[0] < 1.0


def test_follow_saturated_before_the_first_stroke():
    # a trigger already at its 15 mm limit: the pull has nothing to do, the release
    # commands nothing
    counts = np.r_[[100] * 3, np.linspace(100, 130, 4), [130] * 3, np.linspace(130, 100, 4),
                   [100] * 3]  # fmt: skip
    values = np.full(len(counts), 15.0)
    stroke = np.r_[[-1] * 3, [0] * 4, [-1] * 3, [1] * 4, [-1] * 3]
    phase = np.r_[[0] * 3, [OUT] * 4, [0] * 3, [BACK] * 4, [0] * 3]
    f = ev.follow(values, counts, stroke, phase, gain=0.5, lower=0, upper=15, settle=3,
                  min_change=1.0)  # fmt: skip
    assert f.follow == (None, 0.0)
    assert f.saturated == 1 and f.saturated_first
    assert f.fraction == 0.0 and f.fraction_out is None


def test_follow_splits_strokes_back_to_back_and_rejects_bad_shapes():
    counts = np.r_[[0] * 2, np.linspace(0, 10, 3), np.linspace(10, 0, 3), [0] * 2]
    values = counts * 1.0
    stroke = np.r_[[-1] * 2, [0] * 3, [1] * 3, [-1] * 2]
    phase = np.r_[[0] * 2, [OUT] * 3, [BACK] * 3, [0] * 2]
    f = ev.follow(values, counts, stroke, phase, gain=1.0, lower=-30, upper=30, settle=2,
                  min_change=2.0)  # fmt: skip
    assert f.direction == (1, -1) and len(f.follow) == 2
    assert f.follow == pytest.approx((1.0, 1.0), abs=EXACT)
    with pytest.raises(ValueError, match="must all be"):
        ev.follow(values[:-1], counts, stroke, phase, gain=1.0, lower=-1, upper=1, settle=0,
                  min_change=1.0)  # fmt: skip


def test_entry_offset_in_steps():
    values = [0, 0, 2, 4, 4, 10, 0]  # the first stroke starts on frame 5
    assert ev.entry_offset(values, 5, 2.0) == 2.0
    assert ev.entry_offset(values, 2, 2.0) == 0.0
    assert ev.entry_offset(values, 0, 1.0) == 0.0
    assert ev.entry_offset([-3, 0], 2, 1.0) == 3.0
    with pytest.raises(ValueError, match="step"):
        ev.entry_offset(values, 5, 0.0)


def test_false_onsets():
    n = 12
    states = ["standby"] * 2 + ["grasp3"] * 2 + ["manipulation3"] * 4 + ["grasp3"] * 2 + [
        "manipulation3"] * 2  # fmt: skip
    manip = [None] * 4 + ["XT"] * 2 + ["YR"] * 2 + [None] * 2 + ["XT"] * 2
    t = task(
        XT=[0, 0, 0, 0, 1, 2, 2, 2, 0, 0, 0, 0],
        YR=[0, 0, 0, 0, 0, 0, 0, 2, 0, 0, 0, 0],
        ZT=[0, 0, 0, 0, 0, 1, 1, 1, 0, 0, 0, 0],
    )
    labels = ["everyday"] * n
    o = ev.false_onsets(states, manip, t, labels, 60.0)
    # XT run: entry (counts its own XT changes too) + ZT change; YR run: entry; XT again:
    # entry. The return to zero at frame 8 (grasp3) is no command.
    assert (o.entries, o.changes, o.onsets) == (3, 1, 4)
    assert o.frames == (4, 5, 6, 10)
    assert o.minutes == pytest.approx(12 / 60 / 60) and o.per_minute == pytest.approx(4 / o.minutes)
    # performed as labelled: entering XT on an XT frame and moving XT is no onset; ZT is
    labels2 = ["g"] * 4 + ["XT"] * 2 + ["YR"] * 2 + ["g"] * 2 + ["XT"] * 2
    o2 = ev.false_onsets(states, manip, t, labels2, 60.0)
    assert (o2.entries, o2.changes, o2.frames) == (0, 1, (5,))
    assert ev.false_onsets(["standby"] * 3, [None] * 3, np.zeros((3, 7)), ["x"] * 3, 90).onsets == 0
    with pytest.raises(ValueError, match="disagree"):
        ev.false_onsets(states, manip, t[:-1], labels, 60.0)


def test_longest_unrecognised_hold():
    states = ["standby"] * 3 + ["grasp3"] * 5 + ["manipulation3"] * 3 + ["grasp3"] * 2
    gestures = [None] * 3 + [None, None, None, "grasp3", None] + [None] * 3 + [None, None]
    h = ev.longest_unrecognised_hold(states, gestures, 10.0)
    # standby never counts; grasp3 idle runs: 3 and 1 frames; manipulation3 3; last 2
    assert h.seconds == pytest.approx(0.3) and h.state == "grasp3" and h.start == 3
    h2 = ev.longest_unrecognised_hold(["grasp3"] * 4, [None] * 4, 2.0)
    assert h2.as_dict() == {"seconds": 2.0, "state": "grasp3", "start": 0}
    assert ev.longest_unrecognised_hold(["standby"] * 4, [None] * 4, 2.0).seconds == 0.0
    with pytest.raises(ValueError):
        ev.longest_unrecognised_hold(["standby"], [], 2.0)
