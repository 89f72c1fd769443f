"""The gesture coach's core: advice on constructed frames, practice and its summary."""

import numpy as np
import pytest

from handyman.apps.coach import (
    Coach,
    Practice,
    Task,
    check_gesture,
    describe_gesture,
    expected_gesture,
    practice_state,
    render,
    summary_lines,
)
from handyman.core.features import ANGLE_INPUTS, FEATURE_NAMES
from handyman.core.gestures import check_uniqueness, witness_frame
from handyman.edges.library import load_library
from handyman.errors import LibraryError

LIB = load_library()
COACH = Coach(LIB)


def frame(name, **values):
    """The prototype of ``name`` (rates 0), with features overridden by name."""
    p = LIB.prototype(name)
    x = np.zeros(len(FEATURE_NAMES))
    x[: len(ANGLE_INPUTS)] = [p[j] for j in ANGLE_INPUTS]
    for k, v in values.items():
        x[FEATURE_NAMES.index(k)] = v
    return x


def joint(advice, name):
    (j,) = [j for j in advice.joints if j.joint == name]
    return j


@pytest.mark.parametrize("name", [n for n in LIB.names if LIB.gestures[n].is_static])
def test_prototype_has_full_membership_and_is_recognised(name):
    a = COACH.advise(name, frame(name), practice_state(LIB, name))
    assert [j.joint for j in a.joints] == [
        j for j in ANGLE_INPUTS if j in LIB.gestures[name].posture
    ]
    for j in a.joints:
        assert (j.membership, j.inside, j.direction, j.to_support, j.to_core, j.goal) == (
            1.0, True, None, 0.0, 0.0, None,
        )  # fmt: skip
        assert j.hint() == "ok"
    assert a.strength == a.posture == 1.0
    assert a.rules_fired == a.rules_total == 1
    assert a.achieved and a.recognised == name and a.firing == {} and a.admissible
    assert a.hints() == [] and a.worst is None


def test_outside_above_the_support_says_extend_and_how_far():
    a = COACH.advise("grasp_pistol", frame("grasp_pistol", IProx=72.0), "standby")
    j = joint(a, "IProx")
    assert (j.label, j.inside, j.membership, j.direction) == ("5", False, 0.0, "extend")
    assert j.support == (10.0, 56.67) and j.core == (33.335, 33.335)
    assert j.to_support == pytest.approx(72.0 - 56.67, abs=1e-12)
    assert j.to_core == pytest.approx(72.0 - 33.335, abs=1e-12)
    assert j.goal == 56.0  # the nearest whole count with positive membership
    assert j.hint() == "extend index proximal by 16 counts (to 56 or less)"
    assert a.hints() == [
        "IProx 72 → needs 5 (10–57): extend index proximal by 16 counts (to 56 or less)"
    ]
    assert a.strength == 0.0 and a.posture == 0.0 and not a.achieved
    assert a.worst == "IProx" and a.rule.limiting == "IProx" and a.rule.limiting_degree == 0.0
    assert [x.joint for x in a.outside] == ["IProx"]


def test_outside_below_the_support_says_flex():
    a = COACH.advise("grasp_pistol", frame("grasp_pistol", TProx=100.0), "standby")
    j = joint(a, "TProx")  # "45" is [110.7, 160.35, 210]
    assert (j.direction, j.goal, j.inside) == ("flex", 111.0, False)
    assert j.hint() == "flex thumb proximal by 11 counts (to 111 or more)"


def test_inside_but_off_peak_gives_the_engine_degree_and_the_way_to_the_peak():
    x = frame("grasp_pistol", IProx=45.0)
    a = COACH.advise("grasp_pistol", x, "standby")
    j = joint(a, "IProx")
    full = LIB.fis().engine().explain(x)  # an independent trace: every gesture's rules
    assert (
        j.membership == full.degree("IProx", "5") == pytest.approx((56.67 - 45) / (56.67 - 33.335))
    )
    assert (j.inside, j.direction, j.goal) == (True, "extend", None)
    assert j.to_core == pytest.approx(45 - 33.335)
    assert j.hint() == "ok (extend 12 to its peak)"
    assert a.strength == pytest.approx(j.membership)  # the only term below 1 limits the rule
    assert a.worst == "IProx"


def test_of_several_labels_the_best_or_the_nearest_is_chosen():
    a = COACH.advise("XT", frame("XT", IProx=175.0), "grasp3")
    j = joint(a, "IProx")  # "45" ends at 170, "90" is [162, 178, 194]
    assert (j.label, j.labels, j.inside) == ("90", ("45", "90"), True)
    assert j.membership == pytest.approx((175 - 162) / 16)
    j = joint(COACH.advise("XT", frame("XT", IProx=30.0), "grasp3"), "IProx")
    assert (j.label, j.inside, j.direction, j.goal) == ("45", False, "flex", 49.0)


def test_rates_of_a_manipulation():
    still = COACH.advise("XT", frame("XT"), "grasp3")
    assert still.posture == 1.0 and still.strength == 0.0 and not still.achieved
    assert [(r.joint, r.sign, r.firing) for r in still.rates] == [
        ("TProx", 1, False),
        ("IBase", 1, False),
    ]
    assert still.rates[0].hint() == "move thumb proximal faster: at least 4 counts/s"
    assert still.worst == "D_TProx"
    for s in (1, -1):
        a = COACH.advise("XT", frame("XT", D_TProx=70.0 * s, D_IBase=70.0 * s), "grasp3")
        assert [(r.sign, r.membership, r.firing, r.low, r.high) for r in a.rates] == [
            (s, 1.0, True, 4.0, 1000.0)
        ] * 2
        assert a.strength == 1.0 and a.achieved and a.hints() == []
    a = COACH.advise("XT", frame("XT", D_TProx=120.0, D_IBase=-120.0), "grasp3")
    assert [r.firing for r in a.rates] == [True, False] and a.strength == 0.0
    assert a.rates[1].hint() == "move index base the other way (with TProx)"
    a = COACH.advise("XT", frame("XT", D_TProx=1200.0, D_IBase=120.0), "grasp3")
    assert a.rates[0].hint() == "move thumb proximal slower: at most 1000 counts/s"
    # YR: thumb base against index proximal
    a = COACH.advise("YR", frame("YR", D_TBase=-200.0, D_IProx=200.0), "grasp3")
    assert [(r.joint, r.sign, r.firing, r.same) for r in a.rates] == [
        ("TBase", -1, True, True),
        ("IProx", 1, True, False),
    ]
    assert a.achieved


def test_confusable_gestures_fire_with_the_strength_the_uniqueness_check_proves():
    report = check_uniqueness(LIB)
    a_name, b_name = report.worst()
    state = sorted(set(LIB.gestures[a_name].admissible) & set(LIB.gestures[b_name].admissible))[0]
    x = witness_frame(LIB, report, a_name, b_name)
    advice = COACH.advise(a_name, x, state)
    assert advice.firing[b_name] == pytest.approx(report.value(a_name, b_name), abs=1e-12)
    assert advice.ambiguous and advice.recognised is None
    assert f"also firing: {b_name} " in render(advice)


def test_admissibility_and_practice_states():
    assert practice_state(LIB, "XT", 2) == "grasp2"
    assert practice_state(LIB, "XT", 5) == "grasp5"
    assert practice_state(LIB, "ZR", 2) == "grasp3"  # no Z rotation in two-finger mode
    assert practice_state(LIB, "grasp2") == "formation2"
    assert practice_state(LIB, "formation2") == "standby"
    assert practice_state(LIB, "PG") == "grasp_pistol"
    a = COACH.advise("PG", frame("PG", D_IProx=70.0), "standby")
    assert not a.admissible and a.strength == 1.0 and not a.achieved
    assert "(not admissible there!)" in render(a)


def test_unknown_gesture_lists_the_names():
    with pytest.raises(LibraryError, match=r"no gesture 'XX' \(gestures: standby, .*, PG\)"):
        check_gesture(LIB, "XX")
    with pytest.raises(LibraryError):
        COACH.advise("XX", frame("XT"))


def test_expected_gesture_needs_motion_for_a_manipulation():
    assert expected_gesture(LIB, "standby", frame("standby")) == "standby"
    assert expected_gesture(LIB, "transition", frame("standby")) is None
    assert expected_gesture(LIB, None, frame("standby")) is None
    assert expected_gesture(LIB, "XT", frame("XT", D_TProx=60.0, D_IBase=3.0)) is None
    assert expected_gesture(LIB, "XT", frame("XT", D_TProx=60.0, D_IBase=-50.0)) == "XT"


def test_describe_gesture_in_words():
    lines = describe_gesture(LIB, "XT")
    assert lines[1] == (
        "  posture: TBase 45|90 (91–255), IProx 45|90 (48–255), MBase 45|90 (83–255), "
        "PProx 45 (80–174); other joints free"
    )
    assert lines[2] == (
        "  motion: move TProx (thumb proximal), IBase (index base) the same way, "
        "either direction, 4–1000 counts/s"
    )
    assert "IProx 5 (10–57)" in describe_gesture(LIB, "grasp_pistol")[1]


def test_as_dict_is_json_ready_and_complete():
    import json

    a = COACH.advise("grasp_pistol", frame("grasp_pistol", IProx=72.0), "standby")
    d = json.loads(json.dumps(a.as_dict(), allow_nan=False))
    assert d["target"] == "grasp_pistol" and d["state"] == "standby" and d["worst"] == "IProx"
    assert d["rules"]["total"] == 1 and d["rules"]["closest"]["limiting"] == "IProx"
    (ip,) = [j for j in d["joints"] if j["joint"] == "IProx"]
    assert ip["goal"] == 56.0 and ip["direction"] == "extend" and ip["support"] == [10.0, 56.67]


def test_practice_achieves_holds_and_moves_on():
    rate = 90.0
    tasks = [Task("standby", "standby", 2.0), Task("grasp5", "standby", 1.0)]
    p = Practice(Coach(LIB), tasks, rate=rate, hold=0.5)
    assert p.hold_frames == 45
    t = 0.0
    for _ in range(44):  # 44 frames of standby: not yet
        p.push(t, frame("standby"))
        t += 1 / rate
    assert p.index == 0 and p.achieved_after is None
    p.push(t, frame("standby"))  # the 45th
    assert p.index == 1 and p.results[0].achieved_after == pytest.approx(44 / rate)
    bad = frame("grasp5", IProx=20.0)
    start = t + 1 / rate
    while not p.done:  # grasp5 never reached: the 1 s limit moves on
        t += 1 / rate
        p.push(t, bad)
        if not p.done:
            p.advise(bad)
    r0, r1 = p.finish()
    assert (r0.frames, r0.held, r0.held_fraction) == (45, 45, 1.0)
    assert r1.achieved_after is None and r1.held == 0 and r1.seconds >= 1.0
    assert r1.start == pytest.approx(start) and dict(r1.worst) == {"IProx": r1.frames - 1}
    lines = summary_lines([r0, r1], total=3)
    assert lines[0].split()[:2] == ["gesture", "achieved"]
    assert lines[1].split()[:4] == ["standby", "1/1", "0.49", "s"]
    assert lines[2].split()[:3] == ["grasp5", "0/1", "-"] and "IProx (100% of" in lines[2]
    assert lines[-1] == "achieved 1 of 2 tasks (1 not reached)"


def test_a_static_hold_needs_no_break_a_manipulation_counts_in_total():
    p = Practice(Coach(LIB), [Task("standby", "standby")], rate=10.0, hold=0.3, advance=False)
    for i, x in enumerate([frame("standby")] * 2 + [frame("grasp5")] + [frame("standby")] * 3):
        p.push(i / 10, x)
    assert p.achieved_after == pytest.approx(0.5)  # frames 3..5, after the break
    p = Practice(Coach(LIB), [Task("XT", "grasp3")], rate=10.0, hold=0.3, advance=False)
    moving = frame("XT", D_TProx=120.0, D_IBase=120.0)
    for i, x in enumerate([moving, frame("XT"), moving, frame("XT"), moving]):
        p.push(i / 10, x)
    assert p.achieved_after == pytest.approx(0.4)
    (r,) = p.finish()
    assert (r.frames, r.held) == (5, 3)
