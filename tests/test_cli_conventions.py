"""The CLI's one convention: ``-`` for stdin/stdout, ``--force``, atomic writes, ``--library``
on every verb that takes one, and the warnings for what would otherwise go unnoticed (a
master talking to nobody, a library calibrated for another subject, a taken view port)."""

from __future__ import annotations

import errno
import json
import os
import socket
import stat
import warnings
from pathlib import Path
from types import SimpleNamespace

import pytest

from _helpers import assert_one_line_error, closed_udp_port, run_cli
from handyman.cli import main
from handyman.cli.eval import calibrated_subject, warn_subject
from handyman.core.histogram import DurationHistogram
from handyman.errors import HandymanError, HandymanWarning

TIPPER = Path(__file__).parents[1] / "examples" / "tipper.fis"
INPUTS = "service,food\n2,1\n4,5\n"


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> Path:
    """One second of the virtual operator doing XT."""
    path = tmp_path_factory.mktemp("rec") / "xt.csv"
    with warnings.catch_warnings():
        warnings.simplefilter("always", HandymanWarning)
        assert (
            main(["record", "--glove", "sim://XT?speed=0", "--seconds", "1", "--out", str(path)])
            == 0
        )
    return path


def test_dash_is_stdin_for_inputs(capsys, monkeypatch, tmp_path):
    fis = TIPPER.read_bytes()
    code, out, _ = run_cli(capsys, "fis", "check", "-", stdin=fis, monkeypatch=monkeypatch)
    assert code == 0 and out.startswith("-: valid mamdani FIS 'tipper'")
    (tmp_path / "in.csv").write_text(INPUTS, encoding="utf-8")
    by_file = run_cli(
        capsys, "fis", "eval", str(TIPPER), "--inputs", str(tmp_path / "in.csv"), "--out", "-"
    )
    by_stdin = run_cli(
        capsys,
        "fis",
        "eval",
        str(TIPPER),
        "--inputs",
        "-",
        "--out",
        "-",
        stdin=INPUTS.encode(),
        monkeypatch=monkeypatch,
    )
    assert by_file[0] == by_stdin[0] == 0 and by_file[1] == by_stdin[1]
    assert by_file[1].splitlines()[0] == "tip" and len(by_file[1].splitlines()) == 3
    code, out, _ = run_cli(
        capsys, "fis", "convert", "-", "--out", "-", stdin=fis, monkeypatch=monkeypatch
    )
    assert code == 0 and out.startswith("[System]")


def test_dash_is_stdin_for_a_recording_and_stdout_for_record(
    capsys, monkeypatch, tmp_path, recording
):
    import numpy as np

    from handyman.edges.glove.recording import read_recording

    code, rec, _ = run_cli(
        capsys, "record", "--glove", f"replay://{recording}?speed=0", "--seconds", "5", "--out", "-"
    )
    assert code == 0
    (tmp_path / "copy.csv").write_text(rec, encoding="utf-8")
    copy, original = read_recording(tmp_path / "copy.csv"), read_recording(recording)
    assert np.array_equal(copy.raw, original.raw) and np.allclose(copy.t, original.t)
    by_file = run_cli(capsys, "recognize", str(recording), "--out", "-")
    by_stdin = run_cli(
        capsys,
        "recognize",
        "-",
        "--out",
        "-",
        stdin=recording.read_bytes(),
        monkeypatch=monkeypatch,
    )
    assert by_file[0] == by_stdin[0] == 0
    assert by_file[1] == by_stdin[1] and len(by_file[1].splitlines()) == 91  # header + 90


def test_force_replaces_in_place_atomically_with_an_ordinary_mode(capsys, tmp_path):
    target = tmp_path / "t.fis"
    target.write_bytes(TIPPER.read_bytes().replace(b"\n", b"\r\n"))
    old = os.umask(0o022)
    try:
        assert run_cli(capsys, "fis", "convert", str(target), "--out", str(target))[0] == 1
        assert target.read_bytes().count(b"\r\n") > 0  # refused: untouched
        assert (
            run_cli(capsys, "fis", "convert", str(target), "--out", str(target), "--force")[0] == 0
        )
    finally:
        os.umask(old)
    assert b"\r\n" not in target.read_bytes() and target.read_bytes().startswith(b"[System]")
    assert stat.S_IMODE(target.stat().st_mode) == 0o644
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.fis"]  # no temporary file


def test_a_write_that_fails_half_way_keeps_the_old_file(capsys, monkeypatch, tmp_path):
    import handyman.cli.fis as fis_cli

    (tmp_path / "in.csv").write_text(INPUTS, encoding="utf-8")
    out = tmp_path / "out.csv"
    out.write_text("the old results\n", encoding="utf-8")

    def half(f, names, rows):
        f.write("tip\n1.0\n")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))  # as write() does: no name

    monkeypatch.setattr(fis_cli, "write_outputs", half)
    code, _, err = run_cli(
        capsys,
        "fis",
        "eval",
        str(TIPPER),
        "--inputs",
        str(tmp_path / "in.csv"),
        "--out",
        str(out),
        "--force",
    )
    assert code == 1
    assert err == f"handyman: error: {out}: No space left on device\n"
    assert out.read_text(encoding="utf-8") == "the old results\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.csv", "out.csv"]


def test_batch_folders_are_reused_only_with_force(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    plots = tmp_path / "plots"
    assert run_cli(capsys, "fis", "plot", str(TIPPER), "--out", str(plots))[0] == 0
    first = sorted(p.name for p in plots.iterdir())
    assert first == ["input1-service.png", "input2-food.png", "output1-tip.png"]
    code, _, err = run_cli(capsys, "fis", "plot", str(TIPPER), "--out", str(plots))
    assert code == 1 and "folder exists and is not empty; pass --force" in err
    assert run_cli(capsys, "fis", "plot", str(TIPPER), "--out", str(plots), "--force")[0] == 0
    assert sorted(p.name for p in plots.iterdir()) == first


def test_gestures_take_library_as_an_option_and_positionally(capsys, tmp_path):
    from handyman.edges.library import load_library

    lib = str(load_library().source)
    assert run_cli(capsys, "gestures", "list", "--library", lib) == run_cli(
        capsys, "gestures", "list", lib
    )
    out = tmp_path / "g.fis"
    assert run_cli(capsys, "gestures", "export-fis", "--library", lib, "--out", str(out))[0] == 0
    assert run_cli(capsys, "gestures", "export-fis", lib, "--out", str(out))[0] == 1
    assert run_cli(capsys, "gestures", "export-fis", lib, "--out", str(out), "--force")[0] == 0


def test_the_master_says_when_nothing_listens(capsys, tmp_path, recording):
    log = tmp_path / "m.jsonl"
    code, _, err = run_cli(
        capsys,
        "master",
        "--glove",
        f"replay://{recording}",
        "--speed",
        "0",
        "--slave",
        f"udp://127.0.0.1:{closed_udp_port()}",
        "--log",
        str(log),
    )
    assert code == 0
    warned = [ln for ln in err.splitlines() if "nothing is listening at udp://127.0.0.1:" in ln]
    assert len(warned) == 1 and warned[0].startswith("handyman: master: warning: ")
    assert "datagrams refused: nothing was listening" in err.splitlines()[-1]
    events = [json.loads(line) for line in log.read_text(encoding="utf-8").splitlines()]
    assert [e["event"] for e in events].count("no_listener") == 1
    assert events[-1]["event"] == "final" and events[-1]["stats"]["refused"] > 0


def test_the_master_is_quiet_when_something_listens(capsys, recording, udp_listener):
    code, _, err = run_cli(
        capsys,
        "master",
        "--glove",
        f"replay://{recording}",
        "--speed",
        "0",
        "--slave",
        f"udp://127.0.0.1:{udp_listener.getsockname()[1]}",
    )
    assert code == 0 and "listening" not in err and "warning" not in err


def test_a_library_calibrated_for_another_subject_is_named(tmp_path):
    base = "handyman gesture library -- calibrated for sim://calibration?subject=5&fit=2"
    assert calibrated_subject(base) == 5
    assert calibrated_subject("x -- calibrated for sim://calibration?fit=2") == 0  # the default
    assert calibrated_subject("x -- calibrated for serial:///dev/ttyUSB0") is None
    assert calibrated_subject("the shipped library") is None
    with pytest.warns(
        HandymanWarning,
        match=r"^me.toml was calibrated for simulated subject 5; this run uses subjects "
        r"0, 1, 2, 3 \(use --subject 5\)$",
    ):
        warn_subject("me.toml", base, (0, 1, 2, 3))
    with pytest.warns(HandymanWarning, match="this run uses subject 0 "):
        warn_subject("me.toml", base, (0,))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warn_subject("me.toml", base, (5,))  # the right subject: no warning


class _FakeSim:
    """What BrowserView needs of a SimRobot, without MuJoCo."""

    snapshot_size = (64, 48)
    command = None
    target = None
    time = 0.0
    stats = SimpleNamespace(ticks=DurationHistogram())  # no tick yet

    def render_async(self, done, camera):
        done(b"\x89PNG\r\n\x1a\n")

    def add_observer(self, fn, period):
        pass


def test_the_browser_view_falls_back_to_a_free_port_only_for_the_default():
    from handyman.edges.mujoco.viewer import BrowserView

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        view = BrowserView(_FakeSim(), port=port, fallback=True, fps=0)
        try:
            assert view.port not in (0, port) and view.url == f"http://127.0.0.1:{view.port}/"
        finally:
            view.close()
        with pytest.raises(HandymanError, match=f"cannot serve the live view on 127.0.0.1:{port}"):
            BrowserView(_FakeSim(), port=port, fps=0)


def test_the_native_view_without_a_display_says_what_to_do(monkeypatch):
    from handyman.edges.mujoco.viewer import NativeView

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(HandymanError, match=r"^no display here; use --view browser$"):
        NativeView(_FakeSim())


def test_recognize_takes_the_engine_path_from_the_environment(capsys, monkeypatch, recording):
    """``HANDYMAN_ENGINE`` reaches the recognisers of every command, not only ``fis``."""
    rows = {}
    for backend in ("numpy", "numba"):
        monkeypatch.setenv("HANDYMAN_ENGINE", backend)
        code, rows[backend], _ = run_cli(capsys, "recognize", str(recording), "--out", "-")
        assert code == 0
    assert rows["numpy"] == rows["numba"] and len(rows["numpy"].splitlines()) == 91
    monkeypatch.setenv("HANDYMAN_ENGINE", "gpu")
    code, out, err = run_cli(capsys, "recognize", str(recording), "--out", "-")
    assert (code, out) == (1, "")
    assert_one_line_error(err, "HANDYMAN_ENGINE='gpu' is not one of")
