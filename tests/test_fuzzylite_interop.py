"""Interoperability with the fuzzylite 6.0 CLI (Debian package ``fuzzylite``).

fuzzylite is not a MATLAB oracle (it integrates differently), but it has its own ``.fis``
importer and exporter. Files handyman writes must import there with every variable, term
and rule intact (checked on fuzzylite's FLL export), and the ``.fis`` files fuzzylite
exports (3 decimals, ``Version=6.0``, codes as ``1.000``) must load in handyman's reader.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from handyman.core.fuzzy import FIS, Rule, load_fis
from handyman.core.fuzzy.fisfile import dumps_fis

pytestmark = pytest.mark.skipif(
    shutil.which("fuzzylite") is None, reason="the fuzzylite CLI is not on PATH"
)

DATA = Path(__file__).parent / "data"
FILES = sorted(
    [DATA / "fis" / n for n in ("tipper.fis", "sugeno.fis", "skfuzzy155.fis")]
    + list((DATA / "octave").glob("*.fis"))
)
FLL_DECIMALS = 9
FLL_ATOL = 0.6e-9  # FLL export rounded to 9 decimals
FIS_ATOL = 0.6e-3  # fuzzylite's .fis export keeps 3 decimals

# MATLAB type -> (fuzzylite term, permutation of MATLAB's parameters into fuzzylite's order)
TERMS = {
    "trimf": ("Triangle", (0, 1, 2)),
    "trapmf": ("Trapezoid", (0, 1, 2, 3)),
    "gaussmf": ("Gaussian", (1, 0)),
    "gauss2mf": ("GaussianProduct", (1, 0, 3, 2)),
    "gbellmf": ("Bell", (2, 0, 1)),
    "sigmf": ("Sigmoid", (1, 0)),
    "dsigmf": ("SigmoidDifference", (1, 0, 2, 3)),
    "psigmf": ("SigmoidProduct", (1, 0, 2, 3)),
    "smf": ("SShape", (0, 1)),
    "zmf": ("ZShape", (0, 1)),
    "pimf": ("PiShape", (0, 1, 2, 3)),
    "constant": ("Constant", (0,)),
}
NORMS = {"min": "Minimum", "prod": "AlgebraicProduct", "max": "Maximum",
         "probor": "AlgebraicSum", "sum": "UnboundedSum"}  # fmt: skip
DEFUZZ = {"centroid": "Centroid", "bisector": "Bisector", "mom": "MeanOfMaximum",
          "som": "SmallestOfMaximum", "lom": "LargestOfMaximum",
          "wtaver": "WeightedAverage", "wtsum": "WeightedSum"}  # fmt: skip


@dataclass
class FllVariable:
    name: str
    settings: dict[str, str] = field(default_factory=dict)
    terms: list[tuple[str, str, list[float]]] = field(default_factory=list)


@dataclass
class Fll:
    inputs: list[FllVariable] = field(default_factory=list)
    outputs: list[FllVariable] = field(default_factory=list)
    block: dict[str, str] = field(default_factory=dict)
    rules: list[str] = field(default_factory=list)


def parse_fll(text: str) -> Fll:
    """The parts of an FLL file this test compares."""
    fll = Fll()
    current: FllVariable | None = None
    for line in text.splitlines():
        key, _, value = line.strip().partition(": ")
        if key in ("InputVariable", "OutputVariable"):
            current = FllVariable(value)
            (fll.inputs if key == "InputVariable" else fll.outputs).append(current)
        elif key.startswith("RuleBlock"):
            current = None
        elif key == "term" and current is not None:
            name, kind, *params = value.split()
            current.terms.append((name, kind, [float(p) for p in params]))
        elif key == "rule":
            fll.rules.append(value)
        elif current is not None:
            current.settings[key] = value
        else:
            fll.block[key] = value
    return fll


def fuzzylite(*args: str) -> None:
    res = subprocess.run(["fuzzylite", *args], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "error" not in (res.stdout + res.stderr).lower(), res.stdout + res.stderr


def rule_text(fis: FIS, index: int) -> tuple[str, float]:
    """fuzzylite's text for rule ``index`` and its weight."""
    rule = fis.rules[index]
    join = " and " if rule.connection == 1 else " or "

    def term(var, code):
        return f"{var.name} is {'not ' if code < 0 else ''}{var.mfs[abs(code) - 1].name}"

    ante = join.join(term(v, c) for v, c in zip(fis.inputs, rule.antecedent, strict=True) if c)
    cons = " and ".join(term(v, c) for v, c in zip(fis.outputs, rule.consequent, strict=True) if c)
    return f"if {ante} then {cons}", rule.weight


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_our_files_import_into_fuzzylite(path, tmp_path):
    fis = load_fis(path)
    ours = tmp_path / "ours.fis"
    ours.write_text(dumps_fis(fis))
    fll_path = tmp_path / "ours.fll"
    fuzzylite("-i", str(ours), "-if", "fis", "-o", str(fll_path), "-of", "fll",
              "-decimals", str(FLL_DECIMALS))  # fmt: skip
    fll = parse_fll(fll_path.read_text())

    for variables, fll_variables in ((fis.inputs, fll.inputs), (fis.outputs, fll.outputs)):
        assert [v.name for v in fll_variables] == [v.name for v in variables]
        for var, fvar in zip(variables, fll_variables, strict=True):
            lo, hi = (float(t) for t in fvar.settings["range"].split())
            assert (lo, hi) == pytest.approx(var.range, abs=FLL_ATOL)
            assert [t[0] for t in fvar.terms] == [m.name for m in var.mfs]
            for mf, (_, kind, params) in zip(var.mfs, fvar.terms, strict=True):
                if mf.type == "linear":
                    assert kind == "Linear"
                    assert params == pytest.approx(mf.params, abs=FLL_ATOL)
                    continue
                want_kind, order = TERMS[mf.type]
                assert kind == want_kind
                assert params == pytest.approx([mf.params[i] for i in order], abs=FLL_ATOL)

    assert fll.block["conjunction"] == NORMS[fis.and_method]
    assert fll.block["disjunction"] == NORMS[fis.or_method]
    assert fll.block["implication"] == NORMS[fis.imp_method]
    for fvar in fll.outputs:
        assert fvar.settings["defuzzifier"].split()[0] == DEFUZZ[fis.defuzz_method]
        if fis.type == "mamdani":
            assert fvar.settings["aggregation"] == NORMS[fis.agg_method]

    assert len(fll.rules) == len(fis.rules)
    for i, text in enumerate(fll.rules):
        want, weight = rule_text(fis, i)
        m = re.fullmatch(r"(if .+ then .+?)(?: with (\S+))?", text)
        assert m is not None, text
        assert m.group(1) == want
        assert float(m.group(2) or 1.0) == pytest.approx(weight, abs=FLL_ATOL)


def coded(rule: Rule) -> tuple[tuple[int, ...], tuple[int, ...], int]:
    """A rule's codes, with the connection of a one-term rule normalised to 1."""
    terms = sum(1 for c in rule.antecedent if c)
    return rule.antecedent, rule.consequent, rule.connection if terms > 1 else 1


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_fuzzylite_fis_export_loads_in_our_reader(path, tmp_path):
    fis = load_fis(path)
    exported = tmp_path / "fuzzylite.fis"
    fuzzylite("-i", str(path), "-if", "fis", "-o", str(exported), "-of", "fis")
    text = exported.read_text()
    assert text.startswith("#Code automatically generated with fuzzylite 6.0.")
    back = load_fis(exported)
    assert back.version == "6.0"
    for attr in ("name", "type", "and_method", "or_method", "imp_method", "agg_method",
                 "defuzz_method", "input_names", "output_names"):  # fmt: skip
        assert getattr(back, attr) == getattr(fis, attr), attr
    for var, bvar in zip(fis.inputs + fis.outputs, back.inputs + back.outputs, strict=True):
        assert bvar.range == pytest.approx(var.range, abs=FIS_ATOL)
        assert [(m.name, m.type) for m in bvar.mfs] == [(m.name, m.type) for m in var.mfs]
        for mf, bmf in zip(var.mfs, bvar.mfs, strict=True):
            assert bmf.params == pytest.approx(mf.params, abs=FIS_ATOL)
    # fuzzylite writes connection 1 for a one-term rule, where AND and OR are the same.
    assert [coded(r) for r in back.rules] == [coded(r) for r in fis.rules]
    assert [r.weight for r in back.rules] == pytest.approx(
        [r.weight for r in fis.rules], abs=FIS_ATOL
    )
