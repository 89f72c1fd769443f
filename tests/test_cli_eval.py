"""``handyman eval``'s options: the subject set, the sweep, the everyday scenario.

The experiments themselves are tested in test_experiments.py; here the run is replaced by
one that records the configuration it was given and stops."""

import pytest

from handyman.apps import experiments
from handyman.cli import main
from handyman.sim import operator


class Stop(Exception):
    pass


@pytest.fixture
def seen(monkeypatch):
    configs = []

    def fake(config, **kwargs):
        configs.append(config)
        raise Stop

    monkeypatch.setattr(experiments, "run_experiments", fake)
    return configs


def test_default_is_held_out_and_says_when_it_falls_back(monkeypatch, seen, capsys, tmp_path):
    monkeypatch.setattr(operator, "HELD_OUT_SUBJECTS", ())
    with pytest.raises(Stop):
        main(["eval", "--out", str(tmp_path)])
    (config,) = seen
    assert config.subjects == tuple(operator.DESIGN_SUBJECTS)
    assert config.subject_set == "design" and "HELD_OUT_SUBJECTS is empty" in config.subject_note
    assert "HELD_OUT_SUBJECTS is empty" in capsys.readouterr().err
    assert config.sweep == "quick" and config.everyday == "everyday"
    assert config.everyday_minutes == 20.0


def test_held_out_when_defined(monkeypatch, seen, capsys, tmp_path):
    monkeypatch.setattr(operator, "HELD_OUT_SUBJECTS", (9, 10, 11))
    monkeypatch.setattr(operator, "DESIGN_SUBJECTS", tuple(range(9)))
    with pytest.raises(Stop):
        main(["eval", "--out", str(tmp_path), "--sweep", "full", "--everyday-minutes", "0"])
    (config,) = seen
    assert config.subjects == (9, 10, 11) and config.subject_set == "held-out"
    assert config.subject_note == "" and capsys.readouterr().err == ""
    assert config.sweep == "full" and config.everyday_minutes == 0.0


@pytest.mark.parametrize(
    ("args", "subjects", "name"),
    [
        (["--subjects", "design"], operator.DESIGN_SUBJECTS, "design"),
        (["--subjects", "all"], operator.DESIGN_SUBJECTS + operator.HELD_OUT_SUBJECTS, "all"),
        (["--subjects", "0,1"], (0, 1), "design"),
        (["--subject", "4"], (4,), "design"),
    ],
)
def test_subject_sets(seen, args, subjects, name, tmp_path):
    with pytest.raises(Stop):
        main(["eval", "--out", str(tmp_path), *args])
    assert seen[0].subjects == subjects and seen[0].subject_set == name


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--subjects", "some"], "held-out, design, all"),
        (["--subjects", "0,24"], "subject 24 is not built in"),
        (["--sweep", "slow"], "invalid choice"),
        (["--everyday-minutes", "-1"], "must be"),
        (["--hand", "allegro16"], "--hand goes with --hand-sessions"),
    ],
)
def test_bad_options_are_usage_errors(seen, capsys, args, message):
    with pytest.raises(SystemExit) as exc:
        main(["eval", *args])
    assert exc.value.code == 2
    assert message in capsys.readouterr().err
    assert seen == []


def test_a_bad_hand_is_a_one_line_error_before_the_run(seen, capsys, tmp_path):
    code = main(["eval", "--out", str(tmp_path / "r"), "--hand-sessions", "1", "--hand", "nohand"])
    err = capsys.readouterr().err
    assert code == 1 and seen == []
    assert len(err.strip().splitlines()) == 1 and "nohand" in err
