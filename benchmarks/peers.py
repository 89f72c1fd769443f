"""Adapters that build the same Mamdani FIS in peer libraries, for bench_engine.py.

Only the subset the benchmark system needs is translated: trimf/trapmf/gaussmf inputs and
outputs, AND/OR rules with positive codes and weights, min/max/min/max/centroid. Each
adapter returns a callable ``evaluate(X) -> (n,)`` for the first output; peers' "no rule
fired" values (NaN, 0, a missing key) come back as NaN.
"""

from __future__ import annotations

import math
import shutil
import subprocess
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from handyman.core.fuzzy import FIS, Rule
from handyman.core.fuzzy.fisfile import dumps_fis

Evaluate = Callable[[np.ndarray], np.ndarray]


def _check_supported(fis: FIS) -> None:
    if fis.type != "mamdani" or len(fis.outputs) != 1:
        raise ValueError("peer adapters handle single-output Mamdani systems only")
    for rule in fis.rules:
        if any(c < 0 for c in rule.antecedent + rule.consequent):
            raise ValueError("peer adapters do not translate NOT terms")
    for var in fis.inputs + fis.outputs:
        for mf in var.mfs:
            if mf.type not in ("trimf", "trapmf", "gaussmf"):
                raise ValueError(f"peer adapters do not translate {mf.type}")


def _terms(fis: FIS, rule: Rule, fmt: str) -> list[str]:
    return [
        fmt.format(var=v.name, term=v.mfs[c - 1].name)
        for c, v in zip(rule.antecedent, fis.inputs, strict=True)
        if c != 0
    ]


# ---------------------------------------------------------------------- simpful
def simpful_engine(fis: FIS, subdivisions: int = 101) -> Evaluate:
    """simpful 2.12 with ``Mamdani_inference(subdivisions=...)`` (per frame)."""
    import simpful as sf

    _check_supported(fis)
    fs = sf.FuzzySystem(show_banner=False, verbose=False)
    for var in fis.inputs + fis.outputs:
        sets = []
        for mf in var.mfs:
            p = mf.params
            if mf.type == "trimf":
                sets.append(sf.TriangleFuzzySet(*p, term=mf.name))
            elif mf.type == "trapmf":
                sets.append(sf.TrapezoidFuzzySet(*p, term=mf.name))
            else:
                sets.append(sf.GaussianFuzzySet(mu=p[1], sigma=p[0], term=mf.name))
        fs.add_linguistic_variable(
            var.name, sf.LinguisticVariable(sets, universe_of_discourse=list(var.range))
        )
    out = fis.outputs[0]
    rules = []
    for rule in fis.rules:
        terms = _terms(fis, rule, "({var} IS {term})")
        op = " AND " if rule.connection == 1 else " OR "
        expr = terms[0]
        for k, t in enumerate(terms[1:]):
            expr = f"{expr}{op}{t}" if k == 0 else f"({expr}){op}{t}"
        rules.append(
            f"IF {expr} THEN ({out.name} IS {out.mfs[rule.consequent[0] - 1].name}) "
            f"WEIGHT {rule.weight}"
        )
    fs.add_rules(rules)
    names = [v.name for v in fis.inputs]

    def evaluate(X: np.ndarray) -> np.ndarray:
        y = np.empty(X.shape[0])
        for k, x in enumerate(X):
            for name, value in zip(names, x, strict=True):
                fs.set_variable(name, float(value))
            y[k] = fs.Mamdani_inference(
                [out.name], subdivisions=subdivisions, ignore_warnings=True
            )[out.name]
        return y

    return evaluate


# ---------------------------------------------------------------------- pyfuzzylite
def pyfuzzylite_engine(fis: FIS, resolution: int | None = None) -> tuple[Evaluate, Evaluate]:
    """pyfuzzylite 8 (``Centroid(resolution)``; None = its default). Returns
    (vectorised evaluate, per-frame evaluate)."""
    import fuzzylite as fl

    _check_supported(fis)

    def term(mf):  # type: ignore[no-untyped-def]
        p = mf.params
        if mf.type == "trimf":
            return fl.Triangle(mf.name, *p)
        if mf.type == "trapmf":
            return fl.Trapezoid(mf.name, *p)
        return fl.Gaussian(mf.name, p[1], p[0])

    out = fis.outputs[0]
    centroid = fl.Centroid() if resolution is None else fl.Centroid(resolution)
    rules = []
    for rule in fis.rules:
        joiner = " and " if rule.connection == 1 else " or "
        text = (
            f"if {joiner.join(_terms(fis, rule, '{var} is {term}'))} then "
            f"{out.name} is {out.mfs[rule.consequent[0] - 1].name}"
        )
        if rule.weight != 1.0:
            text += f" with {rule.weight!r}"
        rules.append(fl.Rule.create(text))
    engine = fl.Engine(
        name=fis.name,
        input_variables=[
            fl.InputVariable(
                name=v.name,
                minimum=v.range[0],
                maximum=v.range[1],
                lock_range=False,
                terms=[term(m) for m in v.mfs],
            )
            for v in fis.inputs
        ],
        output_variables=[
            fl.OutputVariable(
                name=out.name,
                minimum=out.range[0],
                maximum=out.range[1],
                lock_range=False,
                lock_previous=False,
                default_value=fl.nan,
                aggregation=fl.Maximum(),
                defuzzifier=centroid,
                terms=[term(m) for m in out.mfs],
            )
        ],
        rule_blocks=[
            fl.RuleBlock(
                conjunction=fl.Minimum(),
                disjunction=fl.Maximum(),
                implication=fl.Minimum(),
                activation=fl.General(),
                rules=rules,
            )
        ],
    )

    def batch(X: np.ndarray) -> np.ndarray:
        for i, var in enumerate(engine.input_variables):
            var.value = X[:, i].copy()
        engine.process()
        return np.asarray(engine.output_variables[0].value, dtype=float).reshape(-1)

    def single(X: np.ndarray) -> np.ndarray:
        y = np.empty(X.shape[0])
        for k, x in enumerate(X):
            for var, value in zip(engine.input_variables, x, strict=True):
                var.value = float(value)
            engine.process()
            y[k] = float(engine.output_variables[0].value)
        return y

    return batch, single


# ---------------------------------------------------------------------- scikit-fuzzy
def skfuzzy_build(fis: FIS, input_step: float = 0.5, output_step: float = 0.1):  # type: ignore[no-untyped-def]
    """scikit-fuzzy 0.5 control system (universes sampled at the given steps); returns the
    ControlSystemSimulation. Building it is O(rules^2) and slow."""
    import skfuzzy as fuzz
    from skfuzzy import control as ctrl

    _check_supported(fis)

    def universe(var, step):  # type: ignore[no-untyped-def]
        lo, hi = var.range
        return np.linspace(lo, hi, round((hi - lo) / step) + 1)

    def sample(mf, x):  # type: ignore[no-untyped-def]
        p = list(mf.params)
        if mf.type == "trimf":
            return fuzz.trimf(x, p)
        if mf.type == "trapmf":
            return fuzz.trapmf(x, p)
        return fuzz.gaussmf(x, p[1], p[0])

    ants = []
    for var in fis.inputs:
        a = ctrl.Antecedent(universe(var, input_step), var.name)
        for mf in var.mfs:
            a[mf.name] = sample(mf, a.universe)
        ants.append(a)
    out = fis.outputs[0]
    cons = ctrl.Consequent(universe(out, output_step), out.name)
    for mf in out.mfs:
        cons[mf.name] = sample(mf, cons.universe)
    rules = []
    for rule in fis.rules:
        terms = [
            a[v.mfs[c - 1].name]
            for c, v, a in zip(rule.antecedent, fis.inputs, ants, strict=True)
            if c != 0
        ]
        expr = terms[0]
        for t in terms[1:]:
            expr = (expr & t) if rule.connection == 1 else (expr | t)
        if rule.weight != 1.0:
            raise ValueError("the scikit-fuzzy adapter does not translate rule weights")
        rules.append(ctrl.Rule(expr, cons[out.mfs[rule.consequent[0] - 1].name]))
    return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules))


def skfuzzy_evaluate(sim, fis: FIS, X: np.ndarray) -> np.ndarray:  # type: ignore[no-untyped-def]
    out = fis.outputs[0].name
    y = np.empty(X.shape[0])
    for k, x in enumerate(X):
        for var, value in zip(fis.inputs, x, strict=True):
            sim.input[var.name] = float(value)
        sim.compute()
        y[k] = sim.output.get(out, math.nan)
    return y


# ---------------------------------------------------------------------- fuzzylite CLI
def fuzzylite_cli() -> str | None:
    """Path of the fuzzylite 6.0 CLI, or None."""
    return shutil.which("fuzzylite")


def fuzzylite_fll(fis: FIS, workdir: Path, resolution: int | None) -> Path:
    """Export ``fis`` through handyman's .fis writer and the CLI's importer to FLL, with the
    Centroid resolution set (None keeps the importer's)."""
    cli = fuzzylite_cli()
    assert cli is not None
    fis_path = workdir / f"{fis.name}.fis"
    fis_path.write_text(dumps_fis(fis))
    fll = workdir / f"{fis.name}-{resolution}.fll"
    subprocess.run(
        [cli, "-i", str(fis_path), "-if", "fis", "-o", str(fll), "-of", "fll", "-decimals", "12"],
        check=True,
        capture_output=True,
    )
    if resolution is not None:
        lines = [
            f"  defuzzifier: Centroid {resolution}" if ln.strip().startswith("defuzzifier:") else ln
            for ln in fll.read_text().splitlines()
        ]
        fll.write_text("\n".join(lines) + "\n")
    return fll


def fuzzylite_run(
    fis: FIS, X: np.ndarray, resolution: int | None, runs: int
) -> tuple[np.ndarray, str]:
    """Evaluate X with the CLI (FLD export, 9 decimals) and time it with
    ``fuzzylite benchmark``; returns (outputs, the benchmark's report text)."""
    cli = fuzzylite_cli()
    assert cli is not None
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        fll = fuzzylite_fll(fis, work, resolution)
        data = work / "in.fld"
        header = " ".join(v.name for v in fis.inputs)
        data.write_text(
            header + "\n" + "\n".join(" ".join(repr(float(v)) for v in x) for x in X) + "\n"
        )
        out = work / "out.fld"
        subprocess.run(
            [cli, "-i", str(fll), "-if", "fll", "-o", str(out), "-of", "fld", "-d", str(data),
             "-decimals", "9", "-dheader", "true", "-dinputs", "true"],
            check=True,
            capture_output=True,
        )  # fmt: skip
        rows = [ln.split() for ln in out.read_text().splitlines()[1:] if ln.strip()]
        y = np.array([float(r[-1]) for r in rows])
        report = subprocess.run(
            [cli, "benchmark", str(fll), str(out), str(runs)],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
    return y, report
