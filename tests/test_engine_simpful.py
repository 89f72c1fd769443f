"""Differential test: random Mamdani systems against simpful (reference §8, oracle 1).

simpful's ``Mamdani_inference(subdivisions=101)`` samples the output on
``linspace(lo, hi, 101)`` and takes the discrete weighted mean, which is MATLAB's
centroid. It implements min implication only, and its shoulder sets (a == b) are 1 left
of a, unlike MATLAB, so the generated MFs have strictly increasing parameters. Frames
where no rule fires are skipped (simpful returns 0 there, MATLAB the mid-range), and so
are frames whose rules barely fire (:data:`WEAKEST`).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from handyman.core.fuzzy import FIS, Engine, Rule, Variable
from handyman.core.fuzzy import MembershipFunction as MF

simpful = pytest.importorskip("simpful", reason="simpful not installed (extra 'oracles')")

TOL = 1e-9  # same grid and formula; only MF rounding ((x - a) / w vs (x - a) * (1 / w)) differs
#: Frames whose aggregated set peaks below this are skipped. simpful's falling slope is
#: 1 + (x - b) * (-1 / (c - b)), which cancels to about 1e-16 absolute: a degree of 5e-123
#: (MATLAB's (c - x) / (c - b), exact) came out 0 there, "no rule fired", against our
#: centroid of 1.0. At a peak of 1e-6 that rounding moves the centroid by under 1e-9 of a
#: range of 50.
WEAKEST = 1e-6
POINTS = 101
INPUT_NAMES = ("xa", "xb", "xc")
TERM_NAMES = ("ma", "mb", "mc", "md")  # letters only: simpful's rule regexes split on digits
OUT_NAME = "out"


@st.composite
def mf(draw: st.DrawFn, name: str, lo: float, hi: float) -> MF:
    kind = draw(st.sampled_from(("trimf", "trapmf", "gaussmf")))
    span = hi - lo
    if kind == "gaussmf":
        return MF(name, kind, (draw(st.floats(0.05 * span, 0.6 * span)), draw(st.floats(lo, hi))))
    n = 3 if kind == "trimf" else 4
    points = draw(
        st.lists(
            st.floats(lo - 0.3 * span, hi + 0.3 * span), min_size=n, max_size=n, unique=True
        ).filter(lambda p: min(np.diff(sorted(p))) > 1e-3 * span)
    )
    return MF(name, kind, tuple(sorted(points)))


@st.composite
def variable(draw: st.DrawFn, name: str) -> Variable:
    lo = draw(st.floats(-50, 50))
    hi = lo + draw(st.floats(1, 50))
    n = draw(st.integers(2, 4))
    return Variable(name, (lo, hi), tuple(draw(mf(TERM_NAMES[k], lo, hi)) for k in range(n)))


@st.composite
def mamdani(draw: st.DrawFn) -> FIS:
    n_in = draw(st.integers(1, 3))
    inputs = tuple(draw(variable(INPUT_NAMES[i])) for i in range(n_in))
    output = draw(variable(OUT_NAME))
    rules = []
    for _ in range(draw(st.integers(1, 6))):
        codes = [
            draw(st.sampled_from([0, *range(1, len(v.mfs) + 1), *range(-len(v.mfs), 0)]))
            for v in inputs
        ]
        if not any(codes):
            codes[0] = 1
        rules.append(
            Rule(
                tuple(codes),
                (draw(st.integers(1, len(output.mfs))),),
                draw(st.sampled_from([0.25, 0.5, 0.75, 1.0])),
                draw(st.sampled_from([1, 2])),
            )
        )
    return FIS(
        name="random",
        inputs=inputs,
        outputs=(output,),
        rules=tuple(rules),
        and_method=draw(st.sampled_from(["min", "prod"])),
        or_method=draw(st.sampled_from(["max", "probor"])),
        imp_method="min",
        agg_method=draw(st.sampled_from(["max", "sum", "probor"])),
        defuzz_method="centroid",
    )


def simpful_term(mf: MF) -> object:
    p = mf.params
    if mf.type == "trimf":
        return simpful.TriangleFuzzySet(p[0], p[1], p[2], term=mf.name)
    if mf.type == "trapmf":
        return simpful.TrapezoidFuzzySet(p[0], p[1], p[2], p[3], term=mf.name)
    return simpful.GaussianFuzzySet(mu=p[1], sigma=p[0], term=mf.name)  # MATLAB: sigma first


def simpful_rule(fis: FIS, rule: Rule) -> str:
    clauses = []
    for code, var in zip(rule.antecedent, fis.inputs, strict=True):
        if code == 0:
            continue
        clause = f"({var.name} IS {var.mfs[abs(code) - 1].name})"
        # Doubled parentheses: simpful parses any text starting with "(NOT" as one NOT.
        clauses.append(f"((NOT {clause}))" if code < 0 else clause)
    # AND becomes a product through simpful's AND_PRODUCT operator (simpful_system).
    op = "AND" if rule.connection == 1 else ("OR" if fis.or_method == "max" else "OR_p")
    expr = clauses[0]
    for k, clause in enumerate(clauses[1:]):
        expr = f"{expr} {op} {clause}" if k == 0 else f"({expr}) {op} {clause}"
    out = fis.outputs[0]
    return (
        f"IF {expr} THEN ({out.name} IS {out.mfs[rule.consequent[0] - 1].name}) "
        f"WEIGHT {rule.weight}"
    )


def simpful_system(fis: FIS) -> simpful.FuzzySystem:
    operators = ["AND_PRODUCT"] if fis.and_method == "prod" else None
    fs = simpful.FuzzySystem(operators=operators, show_banner=False, verbose=False)
    for var in (*fis.inputs, *fis.outputs):
        terms = [simpful_term(m) for m in var.mfs]
        fs.add_linguistic_variable(
            var.name,
            simpful.LinguisticVariable(terms, universe_of_discourse=list(var.range)),
        )
    fs.add_rules([simpful_rule(fis, r) for r in fis.rules])
    return fs


AGGREGATION = {"max": max, "sum": sum, "probor": simpful.probor}


@settings(
    max_examples=50,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
@given(fis=mamdani(), data=st.data())
def test_matches_simpful(fis, data):
    eng = Engine(fis, POINTS)
    frames = np.array(
        [
            [data.draw(st.floats(*v.range)) for v in fis.inputs]
            for _ in range(data.draw(st.integers(1, 4)))
        ]
    )
    ours = eng.evaluate(frames, on_no_rule="ignore")[:, 0]
    explained = [eng.explain(x) for x in frames]
    fired = [not e.no_rule_fired[0] and e.aggregated[0].max() >= WEAKEST for e in explained]
    fs = simpful_system(fis)
    for x, y, ok in zip(frames, ours, fired, strict=True):
        if not ok:
            continue
        for var, value in zip(fis.inputs, x, strict=True):
            fs.set_variable(var.name, float(value))
        ref = fs.Mamdani_inference(
            [OUT_NAME], subdivisions=POINTS, aggregation_function=AGGREGATION[fis.agg_method]
        )[OUT_NAME]
        assert abs(y - ref) <= TOL, (x, y, ref, [str(r) for r in fis.rules])
