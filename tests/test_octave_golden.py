"""handyman's engine against GNU Octave's fuzzy-logic-toolkit 0.4.6 (an independent evalfis).

The committed goldens under ``tests/data/octave/`` were produced by ``generate.py`` there
(files written by handyman's writer, evaluated by Octave's ``readfis`` + ``evalfis``); these
tests need no Octave. The two live tests at the end re-run Octave where it is installed.

Comparison rules (README.md in that folder): where Octave returns NaN no rule fired, and
MATLAB's answer (and ours) is the mid-range; the ``trapezoid`` cases have an aggregated set
that is non-zero at a range end, where Octave's trapezoid-rule centroid differs from
MATLAB's discrete one, so there we compare a trapezoid-rule centroid of our aggregated set.
"""

from __future__ import annotations

import csv
import importlib.util
import json
import shutil
import subprocess
import warnings
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

from handyman.core.fuzzy import FIS, load_fis
from handyman.core.fuzzy.fisfile import dumps_fis
from handyman.errors import FisFormatWarning, NoRuleFiredWarning

OCTAVE = Path(__file__).parent / "data" / "octave"
MANIFEST = json.loads((OCTAVE / "manifest.json").read_text())
CASES = {case["name"]: case for case in MANIFEST["cases"]}
ATOL = 1e-9  # Octave and handyman differ only by floating-point evaluation order
MATLAB_ATOL = 1e-4  # published MATLAB values have 4 decimals


def read_table(path: Path) -> tuple[list[str], np.ndarray]:
    """Header and (n_rows, n_columns) float data of a golden CSV ('NaN' allowed)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    data = np.array([[float(v) for v in row] for row in rows[1:]], dtype=np.float64)
    return rows[0], data.reshape(len(rows) - 1, len(rows[0]))


def _script(name: str) -> ModuleType:
    """A helper script of tests/data/octave/ (generate.py, agreement.py) as a module."""
    spec = importlib.util.spec_from_file_location(f"octave_{name}", OCTAVE / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def load_case(name: str) -> tuple[FIS, np.ndarray, np.ndarray]:
    fis = load_fis(OCTAVE / f"{name}.fis")
    in_names, X = read_table(OCTAVE / f"{name}_inputs.csv")
    out_names, Y = read_table(OCTAVE / f"{name}_octave.csv")
    assert tuple(in_names) == fis.input_names
    assert tuple(out_names) == fis.output_names
    assert X.shape[0] == Y.shape[0] == CASES[name]["rows"]
    return fis, X, Y


def test_manifest_records_the_oracle():
    assert (MANIFEST["octave"], MANIFEST["fuzzy-logic-toolkit"]) == ("7.3.0", "0.4.6")
    assert MANIFEST["points"] == 101
    assert len(CASES) >= 10
    assert {"sugeno"} <= {load_fis(OCTAVE / f"{n}.fis").type for n in CASES}


@pytest.mark.parametrize("name", sorted(CASES))
def test_golden_fis_files_are_our_writer_output(name):
    text = (OCTAVE / f"{name}.fis").read_text()
    assert dumps_fis(load_fis(OCTAVE / f"{name}.fis")) == text


@pytest.mark.parametrize("name", sorted(n for n, c in CASES.items() if c["compare"] == "direct"))
def test_engine_matches_octave(name):
    fis, X, Y = load_case(name)
    ours = fis.evaluate(X, on_no_rule="ignore")  # (n_rows, n_outputs)
    fired = np.isfinite(Y)
    assert fired.any()
    np.testing.assert_allclose(ours[fired], Y[fired], rtol=0, atol=ATOL)
    # Octave's NaN is "no rule fired"; MATLAB returns the mid-range there.
    mid = np.array([(v.range[0] + v.range[1]) / 2 for v in fis.outputs])
    no_fire = ~fired.all(axis=1)
    np.testing.assert_array_equal(ours[~fired], np.broadcast_to(mid, ours.shape)[~fired])
    if no_fire.any():
        with pytest.warns(NoRuleFiredWarning):
            fis.evaluate(X[no_fire])


def test_no_fire_case_has_both_kinds_of_rows():
    _, _, Y = load_case("gaps")
    assert 0 < np.isnan(Y).sum() < Y.size


@pytest.mark.parametrize("name", sorted(n for n, c in CASES.items() if c["compare"] == "trapezoid"))
def test_trapezoid_cases_match_octave_via_trapezoid_centroid(name):
    fis, X, Y = load_case(name)
    trap = _script("agreement").trapezoid_centroid(fis, X)  # Octave 0.4.6's centroid
    np.testing.assert_allclose(trap, Y, rtol=0, atol=ATOL)


def test_skfuzzy155_shows_octave_differs_from_matlab():
    fis, X, Y = load_case("skfuzzy155")
    assert X[0].tolist() == [6.5, 9.8]
    ours = fis.evaluate(X[:1])[0, 0]
    assert ours == pytest.approx(19.9525, abs=MATLAB_ATOL)  # MATLAB, issue #155
    assert Y[0, 0] == pytest.approx(19.8595, abs=MATLAB_ATOL)  # Octave's trapezoid rule
    assert abs(ours - Y[0, 0]) > 0.09


def test_tipper_goldens_match_published_matlab():
    _, X, Y = load_case("tipper")
    published = {(2, 1): 7.0169, (4, 5): 14.4585, (7, 8): 20.3414, (1, 2): 5.5586, (5, 5): 15}
    for x, y in zip(X[:5], Y[:5, 0], strict=True):
        assert y == pytest.approx(published[tuple(x)], abs=MATLAB_ATOL)


# ---------------------------------------------------------------------- live Octave
@pytest.fixture(scope="module")
def octave() -> None:
    """Skip unless Octave and its fuzzy-logic-toolkit package are installed."""
    if shutil.which("octave") is None:
        pytest.skip("GNU Octave is not on PATH")
    res = subprocess.run(["octave", "--no-gui", "--quiet", "--eval", "pkg list"],
                         capture_output=True, text=True, timeout=120)  # fmt: skip
    if "fuzzy-logic-toolkit" not in res.stdout:
        pytest.skip("Octave's fuzzy-logic-toolkit package is not installed")


def test_live_octave_cross_check(octave, tmp_path):
    gen = _script("generate")
    # A committed case, re-run: Octave must reproduce its own golden exactly.
    for suffix in (".fis", "_inputs.csv"):
        shutil.copy(OCTAVE / f"tipper{suffix}", tmp_path / f"tipper{suffix}")
    # A fresh random system (another seed), written by our writer and read by Octave.
    rng = np.random.default_rng(gen.SEED + 1)
    fresh = gen.random_mamdani(rng, 99)
    X = gen.random_frames(rng, fresh, 25)
    (tmp_path / "fresh.fis").write_text(dumps_fis(fresh))
    with open(tmp_path / "fresh_inputs.csv", "w", newline="") as f:
        csv.writer(f).writerows([fresh.input_names, *[[repr(v) for v in row] for row in X]])
    gen.run_octave(tmp_path, ["tipper", "fresh"])
    _, live = read_table(tmp_path / "tipper_octave.csv")
    _, committed = read_table(OCTAVE / "tipper_octave.csv")
    np.testing.assert_array_equal(live, committed)
    _, Y = read_table(tmp_path / "fresh_octave.csv")
    fired = np.isfinite(Y)
    ours = fresh.evaluate(X, on_no_rule="ignore")
    assert fired.any()
    np.testing.assert_allclose(ours[fired], Y[fired], rtol=0, atol=ATOL)


def test_live_octave_writefis_output_loads_in_our_reader(octave, tmp_path):
    # Octave's writefis prints 15 significant digits and rule weights with 4 decimals.
    names = ["random_mamdani_1", "random_sugeno_1", "gaps"]
    for name in names:
        shutil.copy(OCTAVE / f"{name}.fis", tmp_path / f"{name}.fis")
    script = "pkg load fuzzy-logic-toolkit; " + " ".join(
        f"writefis(readfis('{n}.fis'), '{n}_octave.fis');" for n in names
    )
    subprocess.run(["octave", "--no-gui", "--quiet", "--eval", script],
                   cwd=tmp_path, capture_output=True, timeout=120, check=True)  # fmt: skip
    for name in names:
        ours, theirs = load_fis(OCTAVE / f"{name}.fis"), load_fis(tmp_path / f"{name}_octave.fis")
        assert theirs.version == "2.0"
        assert [
            (v.name, [(m.name, m.type) for m in v.mfs]) for v in theirs.inputs + theirs.outputs
        ] == [(v.name, [(m.name, m.type) for m in v.mfs]) for v in ours.inputs + ours.outputs]
        for v, w in zip(ours.inputs + ours.outputs, theirs.inputs + theirs.outputs, strict=True):
            assert w.range == pytest.approx(v.range, rel=1e-13)
            for m, n in zip(v.mfs, w.mfs, strict=True):
                assert n.params == pytest.approx(m.params, rel=1e-13, abs=1e-13)
        assert [(r.antecedent, r.consequent, r.connection) for r in theirs.rules] == [
            (r.antecedent, r.consequent, r.connection) for r in ours.rules
        ]
        assert [r.weight for r in theirs.rules] == pytest.approx(
            [r.weight for r in ours.rules], abs=0.5e-4
        )


# The files of what MATLAB accepts (tests/data/fis/matlab/) that Octave can read: Octave's
# readfis + evalfis on them against our reading. Octave refuses a repeated MF key, so it
# reads a copy renumbered by position, which is how MATLAB (and we) read the original.
QUIRKS = Path(__file__).parent / "data" / "fis" / "matlab"
QUIRK_FRAMES = {
    "same_name": [[-5.0, 20.0], [3.0, 80.0], [9.0, 50.0]],  # input 'power', output 'power'
    "trailing_blank": [[2.0, 0.3], [7.0, 0.9], [5.0, 0.5]],  # input 'User '
    "latin1": [[5.0], [20.0], [35.0]],  # Windows-1252 labels
    "repeated_mf_key": [[-0.7], [0.1], [0.6]],  # MF1= MF2= MF2=
}


def test_live_octave_evaluates_the_matlab_quirk_files_as_we_do(octave, tmp_path):
    for name, X in QUIRK_FRAMES.items():
        data = (QUIRKS / f"{name}.fis").read_bytes()
        if name == "repeated_mf_key":
            for label in (b"'right'", b"'pull'"):
                data = data.replace(b"MF2=" + label, b"MF3=" + label)
        (tmp_path / f"{name}.fis").write_bytes(data)
        (tmp_path / f"{name}_inputs.csv").write_text(
            "header\n" + "".join(",".join(repr(v) for v in row) + "\n" for row in X)
        )
    _script("generate").run_octave(tmp_path, list(QUIRK_FRAMES))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FisFormatWarning)  # the quirks' own warnings
        for name, X in QUIRK_FRAMES.items():
            Y = np.loadtxt(tmp_path / f"{name}_octave.csv", delimiter=",", skiprows=1,
                           ndmin=2, encoding="latin-1")  # fmt: skip
            ours = load_fis(QUIRKS / f"{name}.fis").evaluate(X)
            np.testing.assert_allclose(ours, Y, rtol=0, atol=ATOL, err_msg=name)


def test_live_octave_cannot_read_names_with_blanks(octave, tmp_path):
    # Why `fis convert` warns about blanks (MATLAB's readfis reads them).
    shutil.copy(QUIRKS / "blank_names.fis", tmp_path)
    script = (
        "pkg load fuzzy-logic-toolkit; "
        "try, readfis('blank_names.fis'); disp('read'); catch, disp('refused'); end"
    )
    res = subprocess.run(["octave", "--no-gui", "--quiet", "--eval", script],
                         cwd=tmp_path, capture_output=True, text=True, timeout=120)  # fmt: skip
    assert res.stdout.strip() == "refused"
