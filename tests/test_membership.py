"""Membership functions: hand-computed values, MATLAB (fis.c) edge cases, properties."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from handyman.core.fuzzy.membership import MF_TYPES, PARAM_COUNTS, check_params, evaluate_mf

EXACT = 0.0  # piecewise-linear MFs at these points are exact in binary floating point
TOL = 1e-12  # transcendental MFs: formula vs library, a few ulp


def mf(kind: str, params: tuple[float, ...], x: float) -> float:
    return float(evaluate_mf(kind, params, x))


# (type, params, x, expected) computed by hand from the fis.c formulas.
CASES = [
    # trimf a < b < c
    ("trimf", (0, 5, 10), -1.0, 0.0),
    ("trimf", (0, 5, 10), 0.0, 0.0),
    ("trimf", (0, 5, 10), 2.5, 0.5),
    ("trimf", (0, 5, 10), 5.0, 1.0),
    ("trimf", (0, 5, 10), 7.5, 0.5),
    ("trimf", (0, 5, 10), 10.0, 0.0),
    # trimf a == b: 1 at a, falling flank, and 0 (not 1) left of a
    ("trimf", (0, 0, 5), -1.0, 0.0),
    ("trimf", (0, 0, 5), 0.0, 1.0),
    ("trimf", (0, 0, 5), 2.5, 0.5),
    ("trimf", (0, 0, 5), 5.0, 0.0),
    # trimf b == c: rising flank, 1 at c, 0 right of c
    ("trimf", (0, 5, 5), 2.5, 0.5),
    ("trimf", (0, 5, 5), 5.0, 1.0),
    ("trimf", (0, 5, 5), 6.0, 0.0),
    # trimf a == b == c: a spike
    ("trimf", (3, 3, 3), 3.0, 1.0),
    ("trimf", (3, 3, 3), 2.75, 0.0),
    ("trimf", (3, 3, 3), 3.25, 0.0),
    # trapmf
    ("trapmf", (0, 2, 4, 6), -1.0, 0.0),
    ("trapmf", (0, 2, 4, 6), 0.0, 0.0),
    ("trapmf", (0, 2, 4, 6), 1.0, 0.5),
    ("trapmf", (0, 2, 4, 6), 2.0, 1.0),
    ("trapmf", (0, 2, 4, 6), 3.0, 1.0),
    ("trapmf", (0, 2, 4, 6), 4.0, 1.0),
    ("trapmf", (0, 2, 4, 6), 5.0, 0.5),
    ("trapmf", (0, 2, 4, 6), 6.0, 0.0),
    # trapmf shoulders (tipper's rancid / delicious): 0 outside [a, d] even at a == b
    ("trapmf", (0, 0, 1, 3), -0.5, 0.0),
    ("trapmf", (0, 0, 1, 3), 0.0, 1.0),
    ("trapmf", (0, 0, 1, 3), 2.0, 0.5),
    ("trapmf", (7, 9, 10, 10), 8.0, 0.5),
    ("trapmf", (7, 9, 10, 10), 10.0, 1.0),
    ("trapmf", (7, 9, 10, 10), 10.5, 0.0),
    # trapmf b == c: a triangle
    ("trapmf", (0, 1, 1, 3), 1.0, 1.0),
    ("trapmf", (0, 1, 1, 3), 2.0, 0.5),
    # smf / zmf: splines, and a step at the midpoint when a >= b
    ("smf", (1, 8), 0.0, 0.0),
    ("smf", (1, 8), 1.0, 0.0),
    ("smf", (1, 8), 2.75, 0.125),
    ("smf", (1, 8), 4.5, 0.5),
    ("smf", (1, 8), 6.25, 0.875),
    ("smf", (1, 8), 8.0, 1.0),
    ("smf", (1, 8), 9.0, 1.0),
    ("smf", (5, 3), 3.75, 0.0),
    ("smf", (5, 3), 4.0, 1.0),
    ("smf", (2, 2), 1.75, 0.0),
    ("smf", (2, 2), 2.0, 1.0),
    ("zmf", (1, 8), 1.0, 1.0),
    ("zmf", (1, 8), 2.75, 0.875),
    ("zmf", (1, 8), 4.5, 0.5),
    ("zmf", (1, 8), 6.25, 0.125),
    ("zmf", (1, 8), 8.0, 0.0),
    ("zmf", (5, 3), 4.0, 1.0),
    ("zmf", (5, 3), 4.25, 0.0),
    # pimf = smf * zmf
    ("pimf", (1, 4, 5, 10), 2.5, 0.5),
    ("pimf", (1, 4, 5, 10), 4.5, 1.0),
    ("pimf", (1, 4, 5, 10), 7.5, 0.5),
    ("pimf", (1, 4, 5, 10), 11.0, 0.0),
    # gbellmf at and around the centre, including b = 0 and b < 0 (fis.c special cases)
    ("gbellmf", (2, 3, 0), 0.0, 1.0),
    ("gbellmf", (2, 3, 0), 2.0, 0.5),
    ("gbellmf", (2, 3, 0), -2.0, 0.5),
    ("gbellmf", (1, 0, 4), 4.0, 0.5),
    ("gbellmf", (1, 0, 4), 7.0, 0.5),
    ("gbellmf", (1, -1, 0), 0.0, 0.0),
    ("gbellmf", (1, -1, 0), 2.0, 0.8),
    ("sigmf", (2, 4), 4.0, 0.5),
]

TRANSCENDENTAL = [
    # gaussmf takes sigma first, then the centre
    ("gaussmf", (1.5, 0), 0.0, 1.0),
    ("gaussmf", (1.5, 0), 1.5, math.exp(-0.5)),
    ("gaussmf", (2, 5), 3.0, math.exp(-0.5)),
    ("gaussmf", (2, 5), 9.0, math.exp(-2.0)),
    ("gbellmf", (2, 1, 0), 1.0, 1 / (1 + 0.25)),
    ("sigmf", (2, 4), 5.0, 1 / (1 + math.exp(-2))),
    ("sigmf", (-2, 4), 5.0, 1 / (1 + math.exp(2))),
    # gauss2mf: 1 between the centres, Gaussian flanks outside
    ("gauss2mf", (1, 3, 2, 5), 4.0, 1.0),
    ("gauss2mf", (1, 3, 2, 5), 2.0, math.exp(-0.5)),
    ("gauss2mf", (1, 3, 2, 5), 7.0, math.exp(-0.5)),
    # c1 > c2: both flanks apply between the centres, the peak is below 1
    ("gauss2mf", (1, 5, 1, 3), 4.0, math.exp(-1.0)),
    ("dsigmf", (5, 2, 5, 7), 2.0, abs(0.5 - 1 / (1 + math.exp(25)))),
    ("dsigmf", (5, 2, 5, 7), 4.5, abs(1 / (1 + math.exp(-12.5)) - 1 / (1 + math.exp(12.5)))),
    ("psigmf", (2, 3, -5, 8), 3.0, 0.5 / (1 + math.exp(-25))),
    ("psigmf", (2, 3, -5, 8), 5.0, 1 / (1 + math.exp(-4)) / (1 + math.exp(-15))),
]


@pytest.mark.parametrize(("kind", "params", "x", "expected"), CASES)
def test_piecewise_values(kind, params, x, expected):
    assert abs(mf(kind, params, x) - expected) <= EXACT


@pytest.mark.parametrize(("kind", "params", "x", "expected"), TRANSCENDENTAL)
def test_transcendental_values(kind, params, x, expected):
    assert mf(kind, params, x) == pytest.approx(expected, rel=TOL, abs=TOL)


def test_shape_is_preserved():
    x = np.array([[0.0, 2.5], [5.0, 7.5]])
    y = evaluate_mf("trimf", (0, 5, 10), x)
    assert y.shape == (2, 2)
    assert y.tolist() == [[0.0, 0.5], [1.0, 0.5]]
    assert evaluate_mf("trimf", (0, 5, 10), 2.5).shape == ()


def test_unknown_type():
    with pytest.raises(ValueError, match="unknown membership function type 'tri'"):
        evaluate_mf("tri", (0, 1, 2), 0.5)


@pytest.mark.parametrize(
    ("kind", "params", "problem"),
    [
        ("trimf", (1, 0, 2), "a <= b <= c"),
        ("trimf", (0, 2, 1), "a <= b <= c"),
        ("trapmf", (0, 2, 1, 3), "a <= b <= c <= d"),
        ("gaussmf", (0, 1), "sigma must not be 0"),
        ("gauss2mf", (1, 0, 0, 1), "sigmas must not be 0"),
        ("gbellmf", (0, 1, 0), "width a must not be 0"),
        ("trimf", (0, math.nan, 1), "finite"),
    ],
)
def test_check_params_rejects(kind, params, problem):
    msg = check_params(kind, params)
    assert msg is not None
    assert problem in msg


def test_check_params_accepts_matlab_edge_cases():
    for kind, params in [
        ("trimf", (0, 0, 5)),
        ("trimf", (3, 3, 3)),
        ("trapmf", (0, 0, 1, 3)),
        ("smf", (5, 3)),
        ("gbellmf", (1, -1, 0)),
    ]:
        assert check_params(kind, params) is None


# ---------------------------------------------------------------------- properties
finite = st.floats(min_value=-100.0, max_value=100.0, allow_nan=False)
positive = st.floats(min_value=0.01, max_value=50.0)
signed = st.floats(min_value=-20.0, max_value=20.0, allow_nan=False)


@st.composite
def valid_mf(draw: st.DrawFn) -> tuple[str, tuple[float, ...]]:
    kind = draw(st.sampled_from(MF_TYPES))
    if kind in ("trimf", "trapmf", "pimf"):
        params = tuple(
            sorted(draw(st.lists(finite, min_size=PARAM_COUNTS[kind], max_size=PARAM_COUNTS[kind])))
        )
    elif kind in ("smf", "zmf"):
        params = (draw(finite), draw(finite))
    elif kind == "gaussmf":
        params = (draw(positive), draw(finite))
    elif kind == "gauss2mf":
        params = (draw(positive), draw(finite), draw(positive), draw(finite))
    elif kind == "gbellmf":
        params = (draw(positive), draw(signed), draw(finite))
    elif kind == "sigmf":
        params = (draw(signed), draw(finite))
    else:  # dsigmf, psigmf
        params = (draw(signed), draw(finite), draw(signed), draw(finite))
    assert check_params(kind, params) is None
    return kind, params


@settings(max_examples=300, deadline=None)
@given(valid_mf(), st.lists(finite, min_size=1, max_size=20))
def test_bounded_and_batch_equals_scalar(kind_params, xs):
    kind, params = kind_params
    batch = evaluate_mf(kind, params, np.array(xs))
    assert np.all((batch >= 0.0) & (batch <= 1.0)), (kind, params, xs, batch)
    scalar = np.array([float(evaluate_mf(kind, params, x)) for x in xs])
    assert np.array_equal(batch, scalar)
