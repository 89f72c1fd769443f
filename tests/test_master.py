"""The master state machine: the table's shape, whole-state asserts after every event."""

import re
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from handyman.core.master.machine import (
    GESTURES,
    MANIPULATION_GESTURES,
    TRANSITIONS,
    MasterMachine,
    MasterState,
    MasterStatus,
    transition,
)
from handyman.core.vocabulary import MODE_DOFS, Dof, Mode
from handyman.edges.library import load_library

S = MasterState
STATE_MACHINES_MD = Path(__file__).parent.parent / "docs" / "state-machines.md"


def whole(m: MasterMachine):
    """Everything the machine holds."""
    return (m.status, m.frames, m.no_gesture, m.inadmissible)


# -- the table ---------------------------------------------------------------------------


def test_table_uses_only_known_states_and_gestures():
    for (state, gesture), target in TRANSITIONS.items():
        assert isinstance(state, MasterState) and isinstance(target, MasterState)
        assert gesture in GESTURES


def test_standby_restarts_from_every_state():
    for state in MasterState:
        assert TRANSITIONS[(state, "standby")] is S.STANDBY


def test_holding_a_gesture_keeps_the_state():
    # A gesture held over many frames is reported on each: its own state must absorb it.
    for (state, gesture), target in TRANSITIONS.items():
        if gesture not in MANIPULATION_GESTURES:
            assert TRANSITIONS.get((target, gesture)) is target, (state, gesture)


def test_two_finger_mode_cannot_rotate_about_z():
    for state in (S.GRASP2, S.MANIPULATION2, S.FORMATION2):
        assert (state, "ZR") not in TRANSITIONS
    assert Dof.ZR not in MODE_DOFS[Mode.TWO]


def test_manipulations_stay_in_their_mode():
    for (state, gesture), target in TRANSITIONS.items():
        dof = MANIPULATION_GESTURES.get(gesture)
        if dof is not None:
            assert state.kind in ("grasp", "manipulation")
            assert target.kind == "manipulation" and target.mode is state.mode
            assert dof in MODE_DOFS[state.mode]
        if state.kind in ("grasp", "manipulation") and target.kind in ("grasp", "manipulation"):
            assert target.mode is state.mode, (state, gesture)  # a new mode needs a release


def test_release_goes_to_the_modes_formation():
    formation = {Mode.TWO: S.FORMATION2, Mode.THREE: S.FORMATION3}
    for (state, _gesture), target in TRANSITIONS.items():
        if state.kind in ("grasp", "manipulation") and target.kind in ("formation", "standby"):
            assert target in (formation.get(state.mode), S.STANDBY)


def test_table_agrees_with_the_gesture_library():
    lib = load_library()
    assert set(lib.gestures) == set(GESTURES)
    for name, gesture in lib.gestures.items():
        in_table = {s.value for (s, g) in TRANSITIONS if g == name}
        assert in_table == set(gesture.admissible), name
        if gesture.motion is not None:
            assert gesture.motion.dof == MANIPULATION_GESTURES[name].value


def test_docs_table_and_diagram_match_code():
    text = STATE_MACHINES_MD.read_text()
    section = text.split("## Master", 1)[1].split("\n## ", 1)[0]
    rows = re.findall(r"^\| (\w+) \| (\w+) \| (\w+) \|$", section, re.M)
    table = {(S(a), g): S(b) for a, g, b in rows if a != "state"}
    assert table == dict(TRANSITIONS)
    edges = set(re.findall(r"^\s+(\w+) --> (\w+) : (.+)$", section, re.M))
    expected: dict[tuple[str, str], set[str]] = {}
    for (a, g), b in TRANSITIONS.items():
        if a is not b:
            expected.setdefault((a.value, b.value), set()).add(g)
    assert {(a, b): set(label.split(", ")) for a, b, label in edges} == expected


# -- events ------------------------------------------------------------------------------


def st_(state, dof=None):
    return MasterStatus(state, dof)


# (gesture, expected status, expected inadmissible counts) after each event.
SESSION = [
    (None, st_(S.STANDBY), {}),
    ("standby", st_(S.STANDBY), {}),
    ("XR", st_(S.STANDBY), {(S.STANDBY, "XR"): 1}),
    ("formation3", st_(S.FORMATION3), {(S.STANDBY, "XR"): 1}),
    ("formation3", st_(S.FORMATION3), {(S.STANDBY, "XR"): 1}),
    ("grasp2", st_(S.FORMATION3), {(S.STANDBY, "XR"): 1, (S.FORMATION3, "grasp2"): 1}),
    ("grasp3", st_(S.GRASP3), {(S.STANDBY, "XR"): 1, (S.FORMATION3, "grasp2"): 1}),
    (None, st_(S.GRASP3), {(S.STANDBY, "XR"): 1, (S.FORMATION3, "grasp2"): 1}),
    ("XT", st_(S.MANIPULATION3, Dof.XT), {(S.STANDBY, "XR"): 1, (S.FORMATION3, "grasp2"): 1}),
    ("grasp3", st_(S.MANIPULATION3, Dof.XT), {(S.STANDBY, "XR"): 1, (S.FORMATION3, "grasp2"): 1}),
    ("ZR", st_(S.MANIPULATION3, Dof.ZR), {(S.STANDBY, "XR"): 1, (S.FORMATION3, "grasp2"): 1}),
    (
        "PG",
        st_(S.MANIPULATION3, Dof.ZR),
        {(S.STANDBY, "XR"): 1, (S.FORMATION3, "grasp2"): 1, (S.MANIPULATION3, "PG"): 1},
    ),
    (
        "formation2",
        st_(S.MANIPULATION3, Dof.ZR),
        {
            (S.STANDBY, "XR"): 1,
            (S.FORMATION3, "grasp2"): 1,
            (S.MANIPULATION3, "PG"): 1,
            (S.MANIPULATION3, "formation2"): 1,
        },
    ),
    (
        "formation3",
        st_(S.FORMATION3),
        {
            (S.STANDBY, "XR"): 1,
            (S.FORMATION3, "grasp2"): 1,
            (S.MANIPULATION3, "PG"): 1,
            (S.MANIPULATION3, "formation2"): 1,
        },
    ),
]


def test_scripted_session_whole_state_after_every_event():
    m = MasterMachine()
    assert whole(m) == (st_(S.STANDBY), 0, 0, {})
    no_gesture = 0
    for frames, (gesture, status, inadmissible) in enumerate(SESSION, start=1):
        step = m.step(gesture)
        no_gesture += gesture is None
        assert whole(m) == (status, frames, no_gesture, inadmissible), gesture
        assert step.status == status
    assert m.inadmissible_total == 4


def test_two_finger_session_rejects_z_rotation():
    m = MasterMachine()
    for g in ("formation2", "grasp2", "YT"):
        m.step(g)
    assert whole(m) == (st_(S.MANIPULATION2, Dof.YT), 3, 0, {})
    m.step("ZR")
    assert whole(m) == (st_(S.MANIPULATION2, Dof.YT), 4, 0, {(S.MANIPULATION2, "ZR"): 1})
    m.step("formation2")
    assert whole(m) == (st_(S.FORMATION2), 5, 0, {(S.MANIPULATION2, "ZR"): 1})


def test_five_finger_and_pistol_release_through_standby():
    m = MasterMachine()
    for g, status in [
        ("grasp5", st_(S.GRASP5)),
        ("YR", st_(S.MANIPULATION5, Dof.YR)),
        ("standby", st_(S.STANDBY)),
        ("grasp_pistol", st_(S.GRASP_PISTOL)),
        ("XR", st_(S.GRASP_PISTOL)),
        ("PG", st_(S.MANIPULATION_PISTOL, Dof.PG)),
        ("grasp_pistol", st_(S.MANIPULATION_PISTOL, Dof.PG)),
        ("standby", st_(S.STANDBY)),
    ]:
        m.step(g)
        assert m.status == status, g
    assert m.inadmissible == {(S.GRASP_PISTOL, "XR"): 1}


def test_step_reports_what_happened():
    step = transition(st_(S.GRASP3), "XR")
    assert (step.previous, step.status, step.gesture, step.admissible, step.performing) == (
        st_(S.GRASP3),
        st_(S.MANIPULATION3, Dof.XR),
        "XR",
        True,
        Dof.XR,
    )
    assert step.changed
    pause = transition(st_(S.MANIPULATION3, Dof.XR), "grasp3")
    assert (pause.status, pause.admissible, pause.performing, pause.changed) == (
        st_(S.MANIPULATION3, Dof.XR),
        True,
        None,
        False,
    )
    none = transition(st_(S.MANIPULATION3, Dof.XR), None)
    assert (none.status, none.admissible, none.performing, none.changed) == (
        st_(S.MANIPULATION3, Dof.XR),
        True,
        None,
        False,
    )
    bad = transition(st_(S.GRASP2), "ZR")
    assert (bad.status, bad.admissible, bad.performing, bad.changed) == (
        st_(S.GRASP2),
        False,
        None,
        False,
    )


def test_unknown_gesture_is_an_error_and_changes_nothing():
    m = MasterMachine()
    m.step("formation2")
    with pytest.raises(ValueError, match="unknown gesture 'wave'"):
        m.step("wave")
    assert whole(m) == (st_(S.FORMATION2), 1, 0, {})


@pytest.mark.parametrize(
    "state, dof",
    [
        (S.GRASP3, Dof.XR),
        (S.MANIPULATION3, None),
        (S.MANIPULATION2, Dof.ZR),
        (S.MANIPULATION_PISTOL, Dof.XT),
    ],
)
def test_status_rejects_inconsistent_type(state, dof):
    with pytest.raises(ValueError):
        MasterStatus(state, dof)


@given(st.lists(st.one_of(st.none(), st.sampled_from(GESTURES)), max_size=200))
def test_any_gesture_sequence_keeps_the_invariants(gestures):
    m = MasterMachine()
    rejected = 0
    for g in gestures:
        before = m.status
        step = m.step(g)
        rejected += not step.admissible
        if not step.admissible or g is None:
            assert m.status == before
        if before.kind in ("grasp", "manipulation") and m.status.kind in ("grasp", "manipulation"):
            assert m.status.mode is before.mode
        if step.performing is not None:
            assert m.status.manipulation is step.performing
    assert m.inadmissible_total == rejected
    assert m.frames == len(gestures)
