"""``handyman fis check | eval | plot | convert``, run in-process on temporary files."""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np
import pytest

from _helpers import assert_one_line_error, run_cli
from handyman.cli import build_parser, main
from handyman.core.fuzzy import load_fis

DATA = Path(__file__).parent / "data" / "fis"
TIPPER = DATA / "tipper.fis"
GAPS = Path(__file__).parent / "data" / "octave" / "gaps.fis"  # frames can fire no rule


def write_csv(path: Path, rows: list[list[object]]) -> Path:
    with open(path, "w", newline="") as f:
        csv.writer(f).writerows(rows)
    return path


def read_csv(text: str) -> tuple[list[str], np.ndarray]:
    rows = list(csv.reader(text.splitlines()))
    return rows[0], np.array([[float(v) for v in r] for r in rows[1:]])


# ---------------------------------------------------------------------- check
def test_check_valid_prints_summary(capsys):
    code, out, err = run_cli(capsys, "fis", "check", str(TIPPER))
    assert (code, err) == (0, "")
    assert out.splitlines() == [
        f"{TIPPER}: valid mamdani FIS 'tipper' (Version=2.0)",
        "methods: and=min or=max imp=min agg=max defuzz=centroid",
        "input 1: 'service' [0 10]: poor (gaussmf), good (gaussmf), excellent (gaussmf)",
        "input 2: 'food' [0 10]: rancid (trapmf), delicious (trapmf)",
        "output 1: 'tip' [0 30]: cheap (trimf), average (trimf), generous (trimf)",
        "rules: 3 (1 AND, 2 OR)",
        "warnings: none",
    ]


def test_check_reports_unused_sets_inputs_and_repeated_rules(capsys, tmp_path):
    path = tmp_path / "unused.fis"
    path.write_text(TIPPER.read_text().replace("3 2, 3 (1) : 2", "2 0, 2 (1) : 1"))
    code, out, _ = run_cli(capsys, "fis", "check", str(path))
    assert code == 0
    assert [line for line in out.splitlines() if line.startswith("warning")] == [
        "warning: input 'service' MF 'excellent' is used by no rule",
        "warning: input 'food' MF 'delicious' is used by no rule",
        "warning: output 'tip' MF 'generous' is used by no rule",
        "warning: rule 3 repeats rule 2",
    ]
    rules = "1 1, 1 (1) : 2\n2 0, 2 (1) : 1\n3 2, 3 (1) : 2\n"
    path.write_text(
        TIPPER.read_text().replace(rules, "1 0, 1 (1) : 2\n2 0, 2 (1) : 1\n3 0, 3 (1) : 2\n")
    )
    code, out, _ = run_cli(capsys, "fis", "check", str(path))
    assert [line for line in out.splitlines() if line.startswith("warning")] == [
        "warning: input 'food' is used by no rule"
    ]


def test_check_old_layout_and_stale_key_warnings(capsys):
    code, out, err = run_cli(capsys, "fis", "check", str(DATA / "tipper_old.fis"))
    assert code == 0
    assert "(old format, no Version line)" in out.splitlines()[0]
    code, out, err = run_cli(capsys, "fis", "check", str(DATA / "stale_keys.fis"))
    assert code == 0
    assert "methods: and='' or='' imp=min agg=max defuzz=centroid" in out
    lines = err.splitlines()
    assert len(lines) == 5
    assert lines[0] == (
        f"handyman: warning: {DATA / 'stale_keys.fis'}:17: ignoring the key 'Enabled' "
        "(written by old fuzzylite exports, not part of the MATLAB format)"
    )


def test_check_invalid_exits_1_naming_file_and_line(capsys, tmp_path):
    path = tmp_path / "bad.fis"
    path.write_text(TIPPER.read_text().replace("3 2, 3 (1) : 2", "3 3, 3 (1) : 2"))
    code, out, err = run_cli(capsys, "fis", "check", str(path))
    assert (code, out) == (1, "")
    assert_one_line_error(err, f"{path}:40: rule 3: input 'food' has 2 MFs, rule names MF 3")


def test_check_binary_file(capsys, tmp_path):
    path = tmp_path / "blob.fis"
    path.write_bytes(bytes(range(256)))
    code, _, err = run_cli(capsys, "fis", "check", str(path))
    assert code == 1
    assert_one_line_error(err, f"{path}:", "not a .fis")


def test_missing_file_is_one_line_error(capsys, tmp_path):
    missing = tmp_path / "nope.fis"
    for argv in (
        ("fis", "check", str(missing)),
        ("fis", "eval", str(missing), "--inputs", "x.csv", "--out", "-"),
        ("fis", "convert", str(missing), "--out", "-"),
    ):
        code, _, err = run_cli(capsys, *argv)
        assert code == 1
        assert_one_line_error(err, f"{missing}: no such file")


# ---------------------------------------------------------------------- eval
def test_eval_matches_fis_evaluate(capsys, tmp_path):
    X = np.array([[2, 1], [4, 5], [7, 8], [1, 2], [0.25, 9.75]])
    # Columns in another order than the FIS inputs: matched by name.
    inputs = write_csv(tmp_path / "in.csv", [["food", "service"], *X[:, ::-1].tolist()])
    out_path = tmp_path / "out.csv"
    code, out, err = run_cli(capsys, "fis", "eval", str(TIPPER), "--inputs", str(inputs),
                         "--out", str(out_path))  # fmt: skip
    assert (code, out, err) == (0, "", "")
    header, Y = read_csv(out_path.read_text())
    assert header == ["tip"]
    expected = load_fis(TIPPER).evaluate(X)
    np.testing.assert_array_equal(Y, expected)  # repr round-trips: exact
    assert Y[0, 0] == pytest.approx(7.0169, abs=1e-4)


@pytest.mark.parametrize("backend", ["numpy", "auto"])
def test_eval_backend_from_the_environment_same_numbers(capsys, tmp_path, monkeypatch, backend):
    # 2,000 rows: a batch the numba path spreads over the command's threads.
    X = np.random.default_rng(3).uniform(0, 10, (2000, 2))
    inputs = write_csv(tmp_path / "in.csv", [["service", "food"], *X.tolist()])
    monkeypatch.setenv("HANDYMAN_ENGINE", backend)
    code, out, _ = run_cli(capsys, "fis", "eval", str(TIPPER), "--inputs", str(inputs),
                           "--out", "-")  # fmt: skip
    assert code == 0
    np.testing.assert_array_equal(read_csv(out)[1], load_fis(TIPPER).evaluate(X))


def test_eval_bad_backend_in_the_environment_is_one_line_error(capsys, tmp_path, monkeypatch):
    inputs = write_csv(tmp_path / "in.csv", [["service", "food"], [2, 1]])
    monkeypatch.setenv("HANDYMAN_ENGINE", "gpu")
    code, out, err = run_cli(capsys, "fis", "eval", str(TIPPER), "--inputs", str(inputs),
                             "--out", "-")  # fmt: skip
    assert (code, out) == (1, "")
    assert_one_line_error(err, "HANDYMAN_ENGINE='gpu' is not one of")


def test_eval_to_stdout_and_points(capsys, tmp_path):
    inputs = write_csv(tmp_path / "in.csv", [["service", "food"], [2, 1]])
    code, out, _ = run_cli(capsys, "fis", "eval", str(TIPPER), "--inputs", str(inputs),
                       "--out", "-", "--points", "11")  # fmt: skip
    assert code == 0
    _, Y = read_csv(out)
    assert Y[0, 0] == load_fis(TIPPER).evaluate([[2, 1]], points=11)[0, 0]
    assert out.splitlines()[1] == repr(float(Y[0, 0]))


def test_eval_example_files(capsys):
    root = Path(__file__).parent.parent / "examples"
    code, out, _ = run_cli(capsys, "fis", "eval", str(root / "tipper.fis"), "--inputs",
                       str(root / "tipper-inputs.csv"), "--out", "-")  # fmt: skip
    assert code == 0
    _, Y = read_csv(out)
    np.testing.assert_allclose(Y[:, 0], [7.0169, 14.4585, 20.3414, 5.5586], atol=1e-4)


def test_eval_no_rule_policies(capsys, tmp_path):
    inputs = write_csv(tmp_path / "in.csv", [["a", "b"], [5, 5], [2, 2]])  # row 2: no rule
    base = ("fis", "eval", str(GAPS), "--inputs", str(inputs), "--out", "-")
    code, out, err = run_cli(capsys, *base)
    assert code == 0
    assert err.startswith("handyman: warning: output 'z': no rule fired in 1 of 2")
    assert read_csv(out)[1][0, 0] == 10.0  # mid-range of [-10 30]
    code, out, err = run_cli(capsys, *base, "--on-no-rule", "ignore")
    assert (code, err) == (0, "")
    code, out, err = run_cli(capsys, *base, "--on-no-rule", "error")
    assert code == 1
    assert_one_line_error(err, "no rule fired")


@pytest.mark.parametrize(
    ("rows", "fragment"),
    [
        ([["service"], [1]], ":1: missing input columns ['food']"),
        ([["service", "food", "tip"], [1, 2, 3]], ":1: unknown columns ['tip']"),
        ([["service", "food", "food"], [1, 2, 3]], ":1: duplicate columns ['food']"),
        ([["service", "food"], [1, 2], [3, "x"]], ":3: column food: 'x' is not a finite number"),
        ([["service", "food"], [1, 2], ["nan", 1]], ":3: column service: 'nan' is not a finite"),
        ([["service", "food"], [1, ""]], ":2: column food: '' is not a finite number"),
        ([["service", "food"], [1, 2, 3]], ":2: expected 2 cells, got 3"),
        ([], ": empty file: expected a header row of input names"),
    ],
)
def test_eval_bad_inputs_name_file_line_column(capsys, tmp_path, rows, fragment):
    inputs = write_csv(tmp_path / "in.csv", rows)
    code, out, err = run_cli(capsys, "fis", "eval", str(TIPPER), "--inputs", str(inputs),
                         "--out", "-")  # fmt: skip
    assert (code, out) == (1, "")
    assert_one_line_error(err, f"{inputs}{fragment}")


def test_eval_blank_lines_are_skipped(capsys, tmp_path):
    path = tmp_path / "in.csv"
    path.write_text("service,food\n2,1\n\n4,5\n")
    code, out, _ = run_cli(capsys, "fis", "eval", str(TIPPER), "--inputs", str(path), "--out", "-")
    assert code == 0
    assert len(read_csv(out)[1]) == 2


# ---------------------------------------------------------------------- plot
def test_plot_writes_one_png_per_variable(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    out_dir = tmp_path / "plots"
    code, out, err = run_cli(capsys, "fis", "plot", str(DATA / "sugeno.fis"), "--out", str(out_dir))
    assert (code, err) == (0, "")
    names = sorted(p.name for p in out_dir.iterdir())
    assert names == ["input1-service.png", "input2-food.png", "output1-tip.png"]
    for p in out_dir.iterdir():
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert p.stat().st_size > 5000  # a real figure, not an empty canvas
    assert out.splitlines() == [str(out_dir / n) for n in names]


def test_plot_without_matplotlib_is_a_clear_error(capsys, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)
    monkeypatch.setitem(sys.modules, "matplotlib.backends.backend_agg", None)
    code, _, err = run_cli(capsys, "fis", "plot", str(TIPPER), "--out", str(tmp_path))
    assert code == 1
    assert_one_line_error(err, "plotting needs matplotlib: pip install 'handyman[plots]'")


# ---------------------------------------------------------------------- convert
def test_convert_old_layout_to_version_2(capsys, tmp_path):
    out_path = tmp_path / "new.fis"
    code, _, _ = run_cli(
        capsys, "fis", "convert", str(DATA / "tipper_old.fis"), "--out", str(out_path)
    )
    assert code == 0
    assert out_path.read_bytes() == TIPPER.read_bytes()
    code, out, _ = run_cli(
        capsys, "fis", "convert", str(DATA / "tipper_fuzzylite.fis"), "--out", "-"
    )
    assert code == 0
    assert out == TIPPER.read_text()


def test_convert_writes_names_with_blanks_and_warns_that_octave_cannot_read_them(capsys, tmp_path):
    # MATLAB's readfis reads names with blanks; Octave's does not: a warning, not a refusal.
    path = tmp_path / "blank.fis"
    path.write_text(TIPPER.read_text().replace("'poor'", "'very poor'"))
    out_path = tmp_path / "out.fis"
    code, out, err = run_cli(capsys, "fis", "convert", str(path), "--out", str(out_path))
    assert (code, out) == (0, "")
    assert err == (
        f"handyman: warning: {out_path}:18: MF label 'very poor' of input 'service' contains "
        "a blank: MATLAB's readfis reads it, GNU Octave's readfis cannot (it splits names on "
        "blanks)\n"
    )
    assert out_path.read_text() == TIPPER.read_text().replace("'poor'", "'very poor'")


def test_convert_refuses_names_matlab_cannot_read(capsys, tmp_path):
    path = tmp_path / "colon.fis"
    path.write_text(TIPPER.read_text().replace("Name='service'", "Name='a:b'"))
    code, _, err = run_cli(capsys, "fis", "convert", str(path), "--out", "-")
    assert code == 1
    assert_one_line_error(err, f"{path}: cannot write input name 'a:b'")


MATLAB = DATA / "matlab"


@pytest.mark.parametrize("header", ["User,score", " user , score", "USER,Score", "User ,score"])
def test_eval_matches_headers_as_a_user_types_them(capsys, tmp_path, header):
    # The file names its first input 'User ' (a trailing blank, as MATLAB wrote it).
    inputs = tmp_path / "in.csv"
    inputs.write_text(f"{header}\n2,0.3\n7,0.9\n")
    fis = MATLAB / "trailing_blank.fis"
    code, out, err = run_cli(capsys, "fis", "eval", str(fis), "--inputs", str(inputs), "--out", "-")
    assert (code, err) == (0, "")
    names, Y = read_csv(out)
    assert names == ["rank"]
    np.testing.assert_array_equal(Y, load_fis(fis).evaluate([[2, 0.3], [7, 0.9]]))


def test_eval_refuses_a_header_that_could_name_two_inputs(capsys, tmp_path):
    fis_path = tmp_path / "two.fis"
    text = (MATLAB / "trailing_blank.fis").read_text().replace("Name='score'", "Name='user'")
    fis_path.write_text(text)  # inputs 'User ' and 'user'
    inputs = write_csv(tmp_path / "in.csv", [["USER", "user"], [1, 0.5]])
    code, _, err = run_cli(
        capsys, "fis", "eval", str(fis_path), "--inputs", str(inputs), "--out", "-"
    )
    assert code == 1
    assert_one_line_error(
        err,
        f"{inputs}:1: column 'USER' could be any of the inputs ['User ', 'user'], which differ "
        "only in blanks or letter case; write the name exactly as in the FIS",
    )
    # Written exactly, each names its own input.
    inputs.write_text("User ,user\n1,0.5\n")
    code, out, _ = run_cli(
        capsys, "fis", "eval", str(fis_path), "--inputs", str(inputs), "--out", "-"
    )
    assert code == 0 and out.startswith("rank\n")


def test_eval_two_columns_for_one_input_are_duplicates(capsys, tmp_path):
    inputs = write_csv(tmp_path / "in.csv", [["service", "Service", "food"], [1, 2, 3]])
    code, _, err = run_cli(
        capsys, "fis", "eval", str(TIPPER), "--inputs", str(inputs), "--out", "-"
    )
    assert code == 1
    assert_one_line_error(
        err, f"{inputs}:1: duplicate columns ['Service', 'service'] (both name the input 'service')"
    )


def test_eval_same_name_input_and_output(capsys, tmp_path):
    inputs = write_csv(tmp_path / "in.csv", [["power", "error"], [20, -5], [80, 3]])
    fis = MATLAB / "same_name.fis"
    code, out, err = run_cli(capsys, "fis", "eval", str(fis), "--inputs", str(inputs), "--out", "-")
    assert (code, err) == (0, "")
    names, Y = read_csv(out)
    assert names == ["power"]
    np.testing.assert_array_equal(Y, load_fis(fis).evaluate([[-5, 20], [3, 80]]))


@pytest.mark.parametrize(
    ("name", "warning"),
    [
        ("latin1.fis", ":3: not UTF-8 (byte 0xf6); read as Windows-1252"),
        ("repeated_mf_key.fis", ":20: [Input1]: MF2 is MF line 3; read as MF3, by position"),
    ],
)
def test_check_prints_reader_warnings_one_line_each(capsys, name, warning):
    code, out, err = run_cli(capsys, "fis", "check", str(MATLAB / name))
    assert code == 0 and "valid mamdani FIS" in out
    lines = err.splitlines()
    assert lines[0].startswith(f"handyman: warning: {MATLAB / name}{warning}")
    assert all(line.startswith("handyman: warning: ") for line in lines)


def test_check_reports_the_type_before_a_later_mf_problem(capsys):
    path = MATLAB / "fundamental_first.fis"
    code, _, err = run_cli(capsys, "fis", "check", str(path))
    assert code == 1
    assert_one_line_error(err, f"{path}:5: Type must be 'mamdani' or 'sugeno', got 'tsukamoto'")


# ---------------------------------------------------------------------- help
def _fis_subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    top = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    fis = top.choices["fis"]
    sub = next(a for a in fis._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def test_every_option_has_help():
    subs = _fis_subparsers()
    assert sorted(subs) == ["check", "convert", "eval", "plot"]
    for name, parser in subs.items():
        for action in parser._actions:
            assert action.help, f"fis {name}: {action.dest} has no help"


def test_bad_points_is_usage_error(capsys):
    with pytest.raises(SystemExit) as info:
        main(["fis", "eval", str(TIPPER), "--inputs", "x", "--out", "-", "--points", "1"])
    assert info.value.code == 2
    assert "must be in 2..100000, got 1" in capsys.readouterr().err


def test_quiet_hides_reader_warnings(capsys):
    code, out, err = run_cli(capsys, "-q", "fis", "check", str(DATA / "stale_keys.fis"))
    assert (code, err) == (0, "")
    assert out.startswith(f"{DATA / 'stale_keys.fis'}: valid mamdani FIS 'dimmer'")
