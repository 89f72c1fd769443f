"""The command line's top level: help, version, and that errors never become tracebacks."""

import errno
import subprocess
import sys

import pytest

from handyman import __version__
from handyman.cli import main
from handyman.errors import FisFormatError


def test_no_command_prints_a_short_usage_and_where_to_start(capsys):
    assert main([]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.startswith("usage: handyman")
    assert "start with `handyman demo`" in err
    assert len(err.splitlines()) <= 3  # short: the full help is --help


def test_top_level_help_says_where_to_start(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    assert "Start with `handyman demo`" in " ".join(capsys.readouterr().out.split())


def test_global_flags_are_accepted_after_the_subcommand(capsys):
    assert main(["fis", "check", "-q", "examples/tipper.fis"]) == 0
    assert main(["-q", "fis", "check", "examples/tipper.fis"]) == 0
    assert "valid mamdani FIS" in capsys.readouterr().out


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"handyman {__version__}"


def test_unknown_command_is_usage_error(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["no-such-verb"])
    assert exc.value.code == 2
    assert "invalid choice" in capsys.readouterr().err


def test_console_script_runs_as_module():
    out = subprocess.run(
        [sys.executable, "-m", "handyman", "--help"], capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 0
    assert "fis" in out.stdout


@pytest.mark.parametrize(
    ("raised", "line"),
    [
        (MemoryError("Unable to allocate 745. GiB"), "out of memory: Unable to allocate 745. GiB"),
        (OSError(errno.EIO, "Input/output error", "/proc/version"), "/proc/version: Input/output"),
        (OSError(errno.ENOSPC, "No space left on device"), "No space left on device"),
        (FileNotFoundError(errno.ENOENT, "x", "no/such/dir/f.csv"), "no/such/dir: no such folder"),
        (FileNotFoundError(errno.ENOENT, "x", "gone.csv"), "gone.csv: no such file"),
        (UnicodeDecodeError("utf-8", b"ab\xff", 2, 3, "invalid"), "not UTF-8 text (byte 0xff"),
        (FisFormatError("bad", source="f.fis", line=3), "f.fis:3: bad"),
    ],
)
def test_the_error_boundary_makes_one_line_and_exit_1(monkeypatch, capsys, raised, line):
    import handyman.cli.fis as fis_cli

    def fail(args):
        raise raised

    monkeypatch.setattr(fis_cli, "_check", fail)
    assert main(["fis", "check", "examples/tipper.fis"]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"handyman: error: {line}") and err.count("\n") == 1, err
