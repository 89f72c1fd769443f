"""Hand files: the shipped ones parse, and a bad one is a one-line error naming the file,
the line and the field."""

import re
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from handyman.core.hand.model import DEFAULT_HAND, GRASPS, STANDBY_Q
from handyman.core.hand.spec import HandSpec, Role, loads_hand
from handyman.core.vocabulary import Mode
from handyman.edges.hands import load_hand, scene_path, shipped_hands
from handyman.errors import HandFileError

SHIPPED = Path(DEFAULT_HAND.source).parent.parent


def _text(name: str = "hand15") -> str:
    return (SHIPPED / name / "hand.toml").read_text(encoding="utf-8")


@pytest.mark.parametrize("name", shipped_hands())
def test_every_shipped_hand_parses_with_its_files(name):
    hand = load_hand(name)
    assert hand.name == name
    assert scene_path(hand).is_file()
    assert set(hand.grasps) == set(Mode)
    n = len(hand.fingers)
    assert hand.standby.shape == hand.lower.shape == hand.upper.shape == (n, 3)
    assert len(hand.joint_names) == len(set(hand.joint_names)) == 3 * n
    pistol = hand.grasps[Mode.PISTOL]
    assert pistol.trigger is not None
    assert hand.objects[pistol.object].trigger_joint is not None


def test_the_default_hand_is_the_shipped_hand15():
    assert DEFAULT_HAND.name == "hand15"
    assert [f.role for f in DEFAULT_HAND.fingers] == list(Role)
    assert GRASPS["pistol"].fingers[GRASPS["pistol"].trigger] == 1  # the index finger
    assert STANDBY_Q.shape == (5, 3)


def test_a_hand_loads_by_name_folder_or_file(tmp_path):
    by_name = load_hand("hand15")
    by_folder = load_hand(SHIPPED / "hand15")
    by_file = load_hand(SHIPPED / "hand15" / "hand.toml")
    assert by_name.source == by_folder.source == by_file.source
    with pytest.raises(HandFileError, match="no hand file here"):
        load_hand(tmp_path)
    with pytest.raises(HandFileError, match="no hand file here"):
        load_hand("no-such-hand")


def _edit(old: str, new: str, count: int = 1) -> str:
    text = _text()
    assert old in text, old
    return text.replace(old, new, count)


BAD = [
    # (edit, the field the message names, the problem)
    (("[hand]\n", "[hands]\n"), "hands", "unknown field"),
    (('palm = "palm"\n', ""), "hand.palm", "missing"),
    (("tip_radius = 0.008", "tip_radius = -1"), "hand.tip_radius", "positive number"),
    (("squeeze = 0.0002", "squeeze = 0.5"), "hand.squeeze", r"\[0, tip_radius\)"),
    (("linear_speed = 40.0", "linear_speed = nan"), "task.linear_speed", "positive number"),
    (('role = "little"', 'role = "pinky"'), "finger[4].role", "must be one of"),
    (('role = "little"', 'role = "ring"'), "finger.role", "'ring' is used twice"),
    (("links = [0.055, 0.025, 0.027]", "links = [0.055, 0.025]"), "finger[0].links", "3 finite"),
    (("links = [0.055, 0.025, 0.027]", "links = [0.055, 0, 0.027]"), "finger[0].links", "positive"),
    (
        ("lower = [-0.261799, 0.0, 0.0]", "lower = [0.3, 0.0, 0.0]"),
        "finger[0].lower",
        "above upper",
    ),
    (
        ("standby = [0.0, 0.0872665, 0.0872665]", "standby = [0.0, -0.1, 0.0872665]"),
        "finger[0].standby",
        "outside",
    ),
    (
        ('joints = ["thumb_abd", "thumb_mcp", "thumb_pip"]', 'joints = ["thumb_abd"]'),
        "finger[0].joints",
        "3 names",
    ),
    (('tip = "index_tip"', 'tip = "thumb_tip"'), "finger.tip", "used twice"),
    (("trigger_travel = 0.015\n", ""), "object.pistol.trigger_travel", "missing"),
    (("[grasp.3]", "[grasp.4]"), "grasp.4", "unknown mode"),
    (('object = "pistol"', 'object = "hammer"'), "grasp.pistol.object", "no \\[object.hammer\\]"),
    (
        ('{ finger = "index", angle = 1.920', '{ finger = "pinky", angle = 1.920'),
        "grasp.2.contacts[1].finger",
        "no finger 'pinky'",
    ),
    (
        ('{ finger = "index", angle = 1.920', '{ finger = "thumb", angle = 1.920'),
        "grasp.2.contacts[1].finger",
        "touches twice",
    ),
    (('trigger = "index"', 'trigger = "ring-finger"'), "grasp.pistol.trigger", "not a contact"),
    (('trigger = "index"\n', ""), "grasp.pistol.trigger", "needs a trigger finger"),
    (
        ('[grasp.3]\nobject = "rod"', '[grasp.3]\ntrigger = "index"\nobject = "rod"'),
        "grasp.3.trigger",
        "only the pistol grip",
    ),
    (
        ("angle = 0.337, along = 0.0225 }", "angle = 0.337 }"),
        "grasp.2.contacts[0].along",
        "missing",
    ),
    (("[task]", "[task\n"), None, "invalid TOML"),
]


@pytest.mark.parametrize(("edit", "field", "problem"), BAD, ids=[b[1] or "toml" for b in BAD])
def test_a_bad_hand_file_is_one_line_naming_file_line_and_field(edit, field, problem):
    text = _edit(*edit)
    with pytest.raises(HandFileError) as info:
        loads_hand(text, source="bad/hand.toml")
    message = str(info.value)
    assert "\n" not in message
    assert re.match(r"bad/hand\.toml:\d+", message), message  # the file and a line
    if field is not None:
        assert f": {field}: " in message, message
    assert re.search(problem, message), message


def test_the_line_points_at_the_table_of_the_field():
    text = _edit('role = "little"', 'role = "pinky"')
    with pytest.raises(HandFileError) as info:
        loads_hand(text, source="h.toml")
    line = info.value.line
    assert line is not None
    # the fifth [[finger]] header
    headers = [i for i, s in enumerate(text.split("\n"), 1) if s.strip() == "[[finger]]"]
    assert line == headers[4]


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=300))
def test_any_text_is_a_hand_or_a_hand_file_error(text):
    try:
        hand = loads_hand(text)
    except HandFileError as exc:
        assert "\n" not in str(exc)
    else:
        assert isinstance(hand, HandSpec)


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_a_field_replaced_by_any_value_is_a_hand_or_a_hand_file_error(data):
    lines = _text().split("\n")
    keyed = [i for i, s in enumerate(lines) if re.match(r"^[a-z_]+ = ", s)]
    i = data.draw(st.sampled_from(keyed))
    value = data.draw(
        st.sampled_from(['""', "0", "-1", "1e400", "[]", "[1, 2]", '"x"', "true", "{}", "[[]]"])
    )
    key = lines[i].split(" = ")[0]
    lines[i] = f"{key} = {value}"
    try:
        loads_hand("\n".join(lines), source="f.toml")
    except HandFileError as exc:
        assert "\n" not in str(exc) and str(exc).startswith("f.toml")
