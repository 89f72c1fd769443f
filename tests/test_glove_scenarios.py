"""Scenario files: parsing, errors with file/line/key, the built-ins against the library."""

import pytest

from handyman.edges.library import load_library
from handyman.errors import ScenarioError, SourceURLError
from handyman.sim.operator import simulate
from handyman.sim.scenarios import (
    EVERYDAY,
    MODES,
    Step,
    builtin_scenarios,
    load_scenario,
    loads_scenario,
    resolve_gesture,
    resolve_scenario,
)


def test_steps_and_defaults():
    sc = loads_scenario(
        'description = "d"\n\n[[steps]]\ngesture = "standby"\n\n'
        '[[steps]]\ngesture = "XT"\nhold = 0.5\namplitude = -20\nspeed = 120\n'
        "repetitions = 4\npause = 0.1\nmodes = [3]\ntransition = 0.4\n",
        name="s",
        source="s.toml",
    )
    assert sc.description == "d" and sc.modes == MODES
    assert sc.steps[0] == Step("standby", line=3)
    assert sc.steps[1] == Step("XT", 0.5, -20.0, 120.0, 4, 0.1, (3,), 0.4, line=6)


def test_activity_steps():
    sc = loads_scenario(
        '[[steps]]\ngesture = "standby"\n\n[[steps]]\nactivity = "everyday"\n'
        "duration = 90\nmodes = [2, 3]\n",
        name="s",
        source="s.toml",
    )
    assert sc.steps[1] == Step("", 0.0, modes=(2, 3), line=4, activity=EVERYDAY, duration=90.0)
    assert sc.steps[0].activity is None and sc.steps[0].duration == 0.0


def test_mode_placeholders():
    assert [resolve_gesture("@formation", m) for m in MODES] == [
        "formation2",
        "formation3",
        "standby",
    ]
    assert [resolve_gesture("@grasp", m) for m in MODES] == ["grasp2", "grasp3", "grasp5"]
    assert resolve_gesture("PG", 2) == "PG"


@pytest.mark.parametrize(
    ("text", "line", "column", "problem"),
    [
        ("[[steps]\n", 1, 8, "invalid TOML"),
        (
            'colour = "red"\n[[steps]]\ngesture = "standby"\n',
            None,
            "colour",
            "unknown key 'colour'",
        ),
        ('description = "x"\n', None, "steps", "no [[steps]]"),
        (
            '[[steps]]\ngesture = "standby"\n\n[[steps]]\ngestur = "XT"\n',
            4,
            "gestur",
            "step 2: unknown key",
        ),
        ("[[steps]]\nhold = 1.0\n", 1, "gesture", "'gesture' must be a name"),
        ('[[steps]]\ngesture = "XT"\nrepetitions = -1\n', 1, "repetitions", "integer >= 0"),
        ('[[steps]]\ngesture = "XT"\nrepetitions = true\n', 1, "repetitions", "integer >= 0"),
        ('[[steps]]\ngesture = "XT"\nhold = -1\n', 1, "hold", "'hold' must be >= 0"),
        ('[[steps]]\ngesture = "XT"\nhold = "long"\n', 1, "hold", "must be a number"),
        ('[[steps]]\ngesture = "XT"\nhold = nan\n', 1, "hold", "finite number, got nan"),
        (
            '[[steps]]\ngesture = "XT"\nhold = 1' + "0" * 400 + "\n",
            1,
            "hold",
            "'hold' must be a finite number, got an integer too large for a float",
        ),
        ('[[steps]]\ngesture = "XT"\nspeed = 0\n', 1, "speed", "'speed' must be > 0"),
        ('[[steps]]\ngesture = "XT"\nmodes = [4]\n', 1, "modes", "finger modes"),
        ('modes = []\n[[steps]]\ngesture = "XT"\n', None, "modes", "non-empty list"),
        ('description = 3\n[[steps]]\ngesture = "XT"\n', None, "description", "must be text"),
        ('[[steps]]\nactivity = "walk"\nduration = 1\n', 1, "activity", "unknown activity"),
        ('[[steps]]\nactivity = "everyday"\n', 1, "duration", "needs a 'duration'"),
        (
            '[[steps]]\nactivity = "everyday"\nduration = 0\n',
            1,
            "duration",
            "'duration' must be > 0",
        ),
        (
            '[[steps]]\nactivity = "everyday"\nduration = 5\nhold = 1\n',
            1,
            "hold",
            "an activity step takes no 'hold'",
        ),
        (
            '[[steps]]\nactivity = "everyday"\nduration = 5\ngesture = "XT"\n',
            1,
            "gesture",
            "takes no 'gesture'",
        ),
        (
            '[[steps]]\ngesture = "XT"\nduration = 5\n',
            1,
            "duration",
            "'duration' belongs to an activity step",
        ),
    ],
)
def test_bad_scenarios_name_line_and_key(text, line, column, problem):
    with pytest.raises(ScenarioError) as exc:
        loads_scenario(text, name="bad", source="bad.toml")
    err = exc.value
    assert (err.source, err.line, err.column) == ("bad.toml", line, column)
    assert problem in err.problem


def test_file_and_builtin_resolution(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text('[[steps]]\ngesture = "standby"\n')
    assert load_scenario(path).name == "mine"
    assert resolve_scenario(str(path)).source == str(path)
    assert resolve_scenario("XT").name == "XT"
    with pytest.raises(SourceURLError, match="built-in: PG, XR"):
        resolve_scenario("XX")
    with pytest.raises(FileNotFoundError):
        resolve_scenario(str(tmp_path / "none.toml"))


@pytest.mark.parametrize("name", ["session", "XR", "XT", "YR", "YT", "ZR", "ZT", "PG"])
def test_every_builtin_runs_in_every_mode_it_supports(name):
    lib = load_library()
    sc = resolve_scenario(name)
    assert sc.description
    assert set(sc.modes) == ({3, 5} if name == "ZR" else set(MODES))
    assert name in builtin_scenarios()
    for mode in sc.modes:
        rec = simulate(sc, mode=mode, library=lib)
        assert set(rec.labels.tolist()) - {"transition"} <= set(lib.gestures)


def test_everyday_builtin_runs_in_every_mode():
    sc = resolve_scenario("everyday")
    assert sc.description and set(sc.modes) == set(MODES)
    assert [s.activity for s in sc.steps] == [None, EVERYDAY, None]
    for mode in MODES:
        rec = simulate(sc, mode=mode, minutes=0.5)
        assert set(rec.labels.tolist()) == {"standby", "transition", EVERYDAY}
