"""``handyman calibrate``: the guided session on sim:// and recordings, files and errors."""

from __future__ import annotations

import contextlib
import dataclasses
import errno
import io
import os
import sys

import numpy as np
import pytest

from _helpers import run_cli, same_library
from handyman.apps.calibration import calibrate, load_user_library, plan, samples_from_recording
from handyman.cli import main
from handyman.edges.glove.recording import read_recording, write_recording
from handyman.edges.library import load_library
from handyman.sim.operator import simulate
from handyman.sim.scenarios import resolve_scenario

URL = "sim://calibration?subject=1&fit=3"


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    """One unattended mode-3 session on a misfitted virtual operator, 2 s per gesture:
    (folder, user library, saved recording, exit code, stdout, stderr)."""
    d = tmp_path_factory.mktemp("cal")
    out, rec = d / "user.toml", d / "calib.csv"
    args = ["calibrate", "--glove", URL, "--out", str(out), "--yes", "--mode", "3", "--speed", "0"]
    args += ["--seconds", "2", "--save-recording", str(rec)]
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = main(args)
    return d, out, rec, code, stdout.getvalue(), stderr.getvalue()


def test_unattended_session_writes_the_user_library_and_its_fis(session):
    d, out, rec, code, stdout, stderr = session
    assert code == 0, stderr
    base = load_library()
    names = plan(base, 3)
    assert stderr.startswith(f"handyman: calibrate: {len(names)} gestures (standby, formation3,")
    for k, name in enumerate(names, 1):
        assert f"[{k}/{len(names)}] " in stderr and name in stderr
    assert "move TProx back and forth" in stderr  # the manipulation's prompt
    lines = stdout.splitlines()
    assert lines[0].split() == ["gesture", "frames", "default", "%", "calibrated", "%"]
    assert [ln.split()[0] for ln in lines[1 : len(names) + 1]] == list(names)
    total = lines[len(names) + 1].split()
    assert total[0] == "all" and float(total[3]) > float(total[2]) + 30
    user = load_user_library(out, base)  # fits its base: gestures, labels, ranges
    assert (d / "user.fis").is_file()
    # The CLI's frames are the pure path's: the same scenario, the first 2 s of each.
    raw = simulate(resolve_scenario("calibration"), subject=1, fit=3.0)
    direct = calibrate(base, samples_from_recording(raw, names, seconds=2.0), who=URL)
    assert same_library(user, direct.library)
    # Every frame read was kept; each prompted gesture labels exactly its 2 s.
    kept = read_recording(rec)
    assert kept.meta["source"] == URL and kept.meta["calibration"] == "mode 3, 2 s each"
    for name in names:
        assert int(np.sum(kept.labels == name)) == 180, name
    assert set(kept.labels.tolist()) == {*names, "transition"}
    np.testing.assert_array_equal(kept.raw, raw.raw[: len(kept)])


def test_the_saved_recording_calibrates_again_to_the_same_library(session, capsys):
    d, out, rec, *_ = session
    again = d / "again.toml"
    args = ["calibrate", "--glove", f"replay://{rec}?speed=0", "--out", str(again), "--yes"]
    code, _, stderr = run_cli(capsys, *args, "--mode", "3", "--seconds", "2", show_warnings=False)
    assert code == 0, stderr
    a, b = load_library(again), load_library(out)
    assert a.description.endswith(f"calibrated for replay://{rec}?speed=0")
    assert same_library(dataclasses.replace(a, description=b.description), b)


def test_a_recording_without_a_gesture_is_a_clear_error_and_keeps_the_frames(session, capsys):
    d, _, rec, *_ = session
    kept = d / "kept.csv"
    args = ["calibrate", "--glove", f"replay://{rec}?speed=0", "--out", str(d / "x.toml")]
    code, _, stderr = run_cli(
        capsys, *args, "--yes", "--save-recording", str(kept), show_warnings=False
    )
    assert code == 1
    lines = stderr.splitlines()
    n = len(read_recording(kept))
    assert n > 180  # standby, then everything up to the end looking for formation2
    assert lines[-2:] == [
        f"handyman: calibrate: {n} frames kept in {kept}",
        f"handyman: error: {rec}: column label: the source ended before formation2: "
        "calibration needs every gesture of the plan",
    ]
    assert not (d / "x.toml").exists()


def test_check_accepts_the_user_library_and_names_the_line_of_a_broken_one(session, capsys):
    d, out, *_ = session
    code, stdout, _ = run_cli(capsys, "calibrate", "--check", str(out), show_warnings=False)
    assert code == 0
    assert stdout.startswith(f"{out}: fits ") and "largest shared overlap 0.103 <= 0.15" in stdout
    text = out.read_text(encoding="utf-8").replace(
        "[gestures.ZT]\ncode = 510", "[gestures.ZT]\ncode = 530"
    )
    bad = d / "bad.toml"
    bad.write_text(text, encoding="utf-8")
    line = text.splitlines().index("code = 530") + 1
    code, _, stderr = run_cli(capsys, "calibrate", "--check", str(bad), show_warnings=False)
    assert code == 1
    assert stderr == (
        f"handyman: error: {bad}:{line}: gestures.ZT.code: 530 differs from the base library "
        f"({load_library().source}): 510\n"
    )


def test_usage_errors(capsys, tmp_path):
    with pytest.raises(SystemExit) as info:
        main(["calibrate", "--glove", URL])
    assert info.value.code == 2
    assert "--glove needs --out USER.toml" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["calibrate", "--glove", URL, "--check", "x.toml"])
    assert "not allowed with argument" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["calibrate", "--glove", URL, "--out", "x", "--seconds", "0.5"])
    assert "must be a number of seconds >= 1" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["calibrate", "--glove", URL, "--out", str(tmp_path / "me.fis")])
    assert "--out is the library's TOML; its .fis is written next to it" in capsys.readouterr().err


def test_without_yes_it_waits_for_enter(monkeypatch, capsys, tmp_path):
    out = tmp_path / "u.toml"
    args = ["calibrate", "--glove", URL, "--out", str(out), "--mode", "5", "--seconds", "1"]
    args += ["--speed", "0"]
    monkeypatch.setattr(sys, "stdin", io.StringIO(""))
    code, _, stderr = run_cli(capsys, *args, show_warnings=False)
    assert code == 1 and not out.exists()
    assert stderr.splitlines()[-1] == (
        "handyman: error: no answer on standard input; use --yes to run unattended"
    )
    assert not (tmp_path / "u.recording.csv").exists()  # no frame was read: none to keep
    monkeypatch.setattr(sys, "stdin", io.StringIO("\n" * 20))
    code, _, stderr = run_cli(capsys, *args, show_warnings=False)
    assert code == 0, stderr
    assert stderr.count("press Enter when ready") == len(plan(load_library(), 5))


def test_an_unlabelled_source_is_followed_by_the_clock(capsys, tmp_path):
    """A live glove has no labels: countdown, then --seconds of frames, per gesture."""
    raw = simulate(resolve_scenario("calibration"), subject=2, seed=4)
    path = tmp_path / "live.csv"
    write_recording(path, dataclasses.replace(raw, labels=None))
    kept = tmp_path / "kept.csv"
    args = ["calibrate", "--glove", f"replay://{path}?speed=0", "--out", str(tmp_path / "u.toml")]
    args += ["--yes", "--mode", "5", "--seconds", "1", "--countdown", "2"]
    code, _, stderr = run_cli(capsys, *args, "--save-recording", str(kept), show_warnings=False)
    assert code == 0, stderr
    rec = read_recording(kept)
    names = plan(load_library(), 5)
    labels = rec.labels.tolist()
    assert len(labels) == 270 * len(names)  # 2 s countdown + 1 s recorded, at 90 Hz
    for k, name in enumerate(names):
        assert labels[270 * k : 270 * k + 180] == ["transition"] * 180
        assert labels[270 * k + 180 : 270 * (k + 1)] == [name] * 90


@pytest.mark.slow
def test_eval_measures_the_user_library_on_the_same_misfitted_subject(session, capsys):
    """``handyman eval --library``: the virtual operator performs the shipped gestures with
    the same ill-fitting glove; only the recogniser's library differs."""
    pytest.importorskip("matplotlib", reason="reports need matplotlib (extra 'plots')")
    import json

    d, out, *_ = session
    accuracy = {}
    for name, extra in (("default", []), ("user", ["--library", str(out)])):
        args = ["eval", "--out", str(d / name), "--subject", "1", "--fit", "3", "--trials", "1"]
        code, _, err = run_cli(
            capsys, *args, "--modes", "3", "--seed", "11", *extra, show_warnings=False
        )
        assert code == 0, err
        results = json.loads((d / name / "results.json").read_text())
        assert results["config"]["subjects"] == [1] and results["config"]["fit"] == 3.0
        assert results["config"]["library"] == (str(out) if extra else None)
        accuracy[name] = results["recognition"]["engines"]["fuzzy"]["accuracy"]
    assert accuracy["user"] > accuracy["default"] + 0.2, accuracy


# ---------------------------------------------------------------------- never lose a session
FAST = ["--yes", "--mode", "5", "--seconds", "1", "--speed", "0"]


def test_the_session_is_kept_next_to_out_and_refits_to_the_same_library(tmp_path, capsys):
    out = tmp_path / "me.toml"
    code, _, stderr = run_cli(
        capsys, "calibrate", "--glove", URL, "--out", str(out), *FAST, show_warnings=False
    )
    assert code == 0, stderr
    kept = tmp_path / "me.recording.csv"
    assert stderr.splitlines()[0].endswith(f"; every frame is kept in {kept}")
    rec = read_recording(kept)
    assert rec.meta["calibration"] == "mode 5, 1 s each"
    # --mode and --seconds come from the recording.
    again = tmp_path / "again.toml"
    code, _, stderr = run_cli(
        capsys, "calibrate", "--from-recording", str(kept), "--out", str(again), show_warnings=False
    )
    assert code == 0, stderr
    assert f"{len(plan(load_library(), 5))} gestures" in stderr and "from " in stderr
    a, b = load_library(again), load_library(out)
    assert a.description == b.description  # the glove URL, from the recording's meta
    assert same_library(a, b)
    assert not (tmp_path / "again.recording.csv").exists()  # nothing new to keep
    # An existing library is refused unless --force.
    args = ["calibrate", "--from-recording", str(kept), "--out", str(again)]
    code, _, stderr = run_cli(capsys, *args, show_warnings=False)
    assert code == 1 and stderr == f"handyman: error: {again}: exists; pass --force to replace it\n"
    code, _, stderr = run_cli(capsys, *args, "--force", show_warnings=False)
    assert code == 0, stderr


@pytest.mark.parametrize(
    ("case", "reason"),
    [
        ("no-folder", "no such folder"),
        ("folder", "is a directory (--out needs a file name)"),
        ("toml", "exists; pass --force to replace it"),
        ("fis", "exists; pass --force to replace it"),
        ("recording", "exists; pass --force to replace it"),
        ("device", "not a regular file"),
    ],
)
def test_a_bad_out_is_refused_before_recording(case, reason, tmp_path, capsys):
    out = tmp_path / "me.toml"
    named = {
        "no-folder": tmp_path / "nowhere",
        "folder": out,
        "toml": out,
        "fis": tmp_path / "me.fis",
        "recording": tmp_path / "me.recording.csv",
        "device": tmp_path / "me.recording.csv",
    }[case]
    extra = []
    if case == "no-folder":
        out = named / "me.toml"
    elif case == "folder":
        out.mkdir()
    elif case == "device":
        extra = ["--save-recording", os.devnull]
        named = type(tmp_path)(os.devnull)
    else:
        named.write_text("keep me", encoding="utf-8")
    before = sorted(tmp_path.rglob("*"))
    code, stdout, stderr = run_cli(
        capsys, "calibrate", "--glove", URL, "--out", str(out), *FAST, *extra, show_warnings=False
    )
    assert code == 1 and stdout == ""
    assert stderr.startswith(f"handyman: error: {named}: {reason}") and stderr.count("\n") == 1
    assert sorted(tmp_path.rglob("*")) == before  # nothing written, nothing recorded
    if case in ("toml", "fis", "recording"):
        assert named.read_text(encoding="utf-8") == "keep me"


def test_argument_mistakes_exit_2(tmp_path, capsys):
    rec = tmp_path / "r.csv"
    for args, message in (
        (["--glove", URL, "--out", "-"], "--out - is not supported"),
        (["--from-recording", str(rec)], "--from-recording needs --out USER.toml"),
        (
            ["--from-recording", str(rec), "--out", "u.toml", "--save-recording", "x.csv"],
            "--save-recording is for a session with --glove",
        ),
        (["--glove", URL, "--out", "u.toml", "--save-recording", "u.fis"], "u.fis is given twice"),
        (["--from-recording", "u.toml", "--out", "u.toml"], "u.toml is given twice"),
        (["--glove", URL, "--from-recording", str(rec), "--out", "u.toml"], "not allowed with"),
    ):
        with pytest.raises(SystemExit) as info:
            main(["calibrate", *args])
        assert info.value.code == 2, args
        assert message in capsys.readouterr().err, args


def test_a_failed_write_keeps_the_session_and_says_how_to_refit(tmp_path, capsys, monkeypatch):
    import handyman.apps.calibration as calibration

    out = tmp_path / "me.toml"

    def full(lib, path, *, header=()):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    with monkeypatch.context() as m:
        m.setattr(calibration, "save_library", full)
        code, _, stderr = run_cli(
            capsys, "calibrate", "--glove", URL, "--out", str(out), *FAST, show_warnings=False
        )
    kept = tmp_path / "me.recording.csv"
    assert code == 1
    assert stderr.splitlines()[-1] == (
        f"handyman: error: {out}: No space left on device; the session is kept in {kept}: "
        f"handyman calibrate --from-recording {kept} --out USER.toml"
    )
    assert not out.exists() and kept.is_file()
    code, _, stderr = run_cli(
        capsys, "calibrate", "--from-recording", str(kept), "--out", str(out), show_warnings=False
    )
    assert code == 0, stderr
    assert load_user_library(out, load_library()).names == load_library().names


def test_save_library_leaves_nothing_behind_when_a_write_fails(tmp_path):
    from handyman.apps.calibration import save_library

    (tmp_path / "me.fis").mkdir()  # the .fis cannot be opened: the .toml it wrote goes
    with pytest.raises(IsADirectoryError):
        save_library(load_library(), tmp_path / "me.toml")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["me.fis"]
