"""Posture matching: the FIS's posture terms without the rates, batch and frame by frame."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from handyman.core.features import ANGLE_INPUTS
from handyman.core.gestures import MASTER_STATES, loads_library
from handyman.core.posture import HELD_STRENGTH, PostureMatcher
from handyman.edges.library import load_library

LIB = load_library()
PM = PostureMatcher(LIB)
ANY = PostureMatcher(LIB, 0.0)  # the FIS's own view: fires, and alone in its family


def prototype(name: str, **joints: float) -> list[float]:
    p = LIB.prototype(name) | joints
    return [p[j] for j in ANGLE_INPUTS]


def nested() -> set[tuple[str, str]]:
    """:attr:`PostureMatcher.nested` by name: (static, manipulation)."""
    return {(LIB.names[s], LIB.names[m]) for s, m in PM.nested}


def test_the_pistol_grip_is_the_one_manipulation_containing_a_static_posture():
    assert nested() == {("grasp_pistol", "PG")}
    # The pull starts from the grasp's straight index: PG's prototype is the grasp's.
    assert LIB.prototype("PG") == LIB.prototype("grasp_pistol")


@pytest.mark.parametrize("name", LIB.names)
def test_every_prototype_holds_its_own_posture_alone(name):
    """Alone in its family; in the other family only a posture nested with it holds."""
    s = PM.strengths_one(prototype(name))
    assert s[LIB.names.index(name)] == 1.0
    static, manipulation = PM.held_one(prototype(name))
    i = LIB.names.index(name)
    partner = [b if a == name else a for a, b in nested() if name in (a, b)]
    other = LIB.names.index(partner[0]) if partner else -1
    if LIB.gestures[name].motion is None:
        assert (static, manipulation) == (i, other)
    else:
        assert (static, manipulation) == (other, i)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0, 255), min_size=10, max_size=10))
def test_a_nested_manipulation_posture_fires_wherever_its_static_posture_does(angles):
    s = PM.strengths_one(angles)
    for a, b in nested():
        assert s[LIB.names.index(b)] >= s[LIB.names.index(a)]


def test_the_threshold_decides_a_weakly_held_posture():
    # TBase "5" is [55, 76.4, 97.8]: at 89.24 it has 0.4, so standby's strength is 0.4.
    angles = prototype("standby", TBase=89.24)
    strength = PM.strengths_one(angles)[LIB.names.index("standby")]
    assert strength == pytest.approx(0.4, abs=1e-9)
    assert HELD_STRENGTH == 0.5
    assert PM.held_one(angles)[0] == -1
    assert ANY.held_one(angles)[0] == LIB.names.index("standby")
    assert PostureMatcher(LIB, 0.4).held_one(angles)[0] == LIB.names.index("standby")


def test_candidates_are_the_gestures_admissible_in_the_state():
    angles = prototype("grasp5")
    assert PM.held_one(angles, "standby")[0] == LIB.names.index("grasp5")
    assert PM.held_one(angles, "formation3")[0] == -1  # grasp5 is not admissible there


def test_the_families_are_apart_a_manipulation_may_contain_a_static_posture():
    # PG's posture is the pistol grasp's with the index free: the pull starts from the
    # grasp's straight index, where both hold at once.
    held = PM.held_one(prototype("grasp_pistol"), "grasp_pistol")
    assert held == (LIB.names.index("grasp_pistol"), LIB.names.index("PG"))


def test_two_postures_of_a_family_holding_at_once_hold_neither():
    # XT takes TBase 45 or 90 and ZR TBase 45; give XT's IProx to ZR as well: both hold.
    with open(LIB.source, encoding="utf-8") as f:
        text = f.read()
    old = '[gestures.ZR.posture]\nTBase = "45"\nIProx = "5"'
    assert old in text
    lib = loads_library(text.replace(old, old.replace('IProx = "5"', 'IProx = ["5", "45"]')))
    pm = PostureMatcher(lib, 0.0)
    angles = prototype("XT")
    s = pm.strengths_one(angles)
    assert s[lib.names.index("XT")] > 0 and s[lib.names.index("ZR")] > 0
    assert pm.held_one(angles, "grasp3")[1] == -1


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.lists(
            st.one_of(st.integers(0, 255).map(float), st.floats(0, 255)),
            min_size=10,
            max_size=10,
        ),
        min_size=1,
        max_size=20,
    ),
    st.sampled_from([None, *MASTER_STATES]),
    st.sampled_from([0.0, 0.3, 0.5]),
)
def test_the_frame_path_equals_the_batch(frames, state, threshold):
    pm = PostureMatcher(LIB, threshold)
    x = np.array(frames)  # (n, 10)
    s = pm.strengths(x)
    assert np.array_equal(s, np.array([pm.strengths_one(f) for f in frames]))
    held = pm.held(s, state)
    one = np.array([pm.held_one(f, state) for f in frames])  # (n, 2)
    assert np.array_equal(held.static, one[:, 0])
    assert np.array_equal(held.manipulation, one[:, 1])


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="unknown master state"):
        PM.held_one(prototype("standby"), "nowhere")
    with pytest.raises(ValueError, match="shape"):
        PM.strengths(np.zeros(10))
    with pytest.raises(ValueError, match="threshold"):
        PostureMatcher(LIB, 1.5)


def test_a_held_posture_stays_held_while_it_fires_hysteresis():
    standby = LIB.names.index("standby")
    weak = prototype("standby", TBase=95.66)  # "5" at 0.1: fires, below the threshold
    assert 0 < PM.strengths_one(weak)[standby] < HELD_STRENGTH
    assert PM.held_one(weak) == (-1, -1)
    assert PM.held_one(weak, keep=(standby, -1)) == (standby, -1)
    gone = prototype("standby", TBase=150.0)  # no longer fires: let go
    assert PM.held_one(gone, keep=(standby, -1))[0] != standby
    # Another posture of the family reaching the threshold takes over.
    assert PM.held_one(prototype("grasp5"), keep=(standby, -1))[0] == LIB.names.index("grasp5")


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.integers(0, 255), min_size=10, max_size=10),
    st.sampled_from([None, *MASTER_STATES]),
    st.integers(-1, len(LIB.names) - 1),
)
def test_the_count_tables_give_the_formula_s_answer(counts, state, keep):
    for plan in ANY.plans(state):
        assert ANY.held_family(plan, counts, keep, counts=True) == ANY.held_family(
            plan, [float(c) for c in counts], keep
        )
    for plan in PM.plans(state):
        assert PM.held_family(plan, counts, keep, counts=True) == PM.held_family(plan, counts, keep)
