"""The inference engine: MATLAB golden values, every method, edge cases, both backends."""

from __future__ import annotations

import importlib.util
import itertools
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from handyman.core.fuzzy import FIS, Engine, Explanation, Rule, Variable
from handyman.core.fuzzy import MembershipFunction as MF
from handyman.core.fuzzy.pool import SERIAL_MAX, run_chunks
from handyman.errors import (
    FisError,
    HandymanError,
    InputRangeWarning,
    NoRuleFiredError,
    NoRuleFiredWarning,
)

GOLDEN_TOL = 1e-4  # MATLAB values are published with 4 decimals
HAND_TOL = 1e-12  # values computed by hand from the fis.c formulas
BACKEND_TOL = 1e-12  # numba kernel vs numpy path (they are in fact bit-identical)

HAVE_NUMBA = importlib.util.find_spec("numba") is not None
NUMBA = pytest.param(
    "numba",
    marks=pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed (extra 'fast')"),
)
BACKENDS = ["numpy", NUMBA]


# ---------------------------------------------------------------------- systems
def tipper(**methods: str) -> FIS:
    """MathWorks' tipper.fis (reference §6)."""
    return FIS(
        name="tipper",
        inputs=(
            Variable(
                "service",
                (0, 10),
                (
                    MF("poor", "gaussmf", (1.5, 0)),
                    MF("good", "gaussmf", (1.5, 5)),
                    MF("excellent", "gaussmf", (1.5, 10)),
                ),
            ),
            Variable(
                "food",
                (0, 10),
                (MF("rancid", "trapmf", (0, 0, 1, 3)), MF("delicious", "trapmf", (7, 9, 10, 10))),
            ),
        ),
        outputs=(
            Variable(
                "tip",
                (0, 30),
                (
                    MF("cheap", "trimf", (0, 5, 10)),
                    MF("average", "trimf", (10, 15, 20)),
                    MF("generous", "trimf", (20, 25, 30)),
                ),
            ),
        ),
        rules=(
            Rule((1, 1), (1,), 1.0, 2),
            Rule((2, 0), (2,), 1.0, 1),
            Rule((3, 2), (3,), 1.0, 2),
        ),
        **methods,
    )


def skfuzzy155() -> FIS:
    """scikit-fuzzy issue #155's tipping system (reference §6)."""

    def sets() -> tuple[MF, ...]:
        return (
            MF("poor", "trimf", (0, 0, 5)),
            MF("average", "trimf", (0, 5, 10)),
            MF("good", "trimf", (5, 10, 10)),
        )

    return FIS(
        name="sk155",
        inputs=(Variable("quality", (0, 10), sets()), Variable("service", (0, 10), sets())),
        outputs=(
            Variable(
                "tip",
                (0, 25),
                (
                    MF("low", "trimf", (0, 0, 13)),
                    MF("medium", "trimf", (0, 13, 25)),
                    MF("high", "trimf", (13, 25, 25)),
                ),
            ),
        ),
        rules=(
            Rule((1, 1), (1,), 1.0, 2),
            Rule((0, 2), (2,), 1.0, 1),
            Rule((3, 3), (3,), 1.0, 2),
        ),
    )


def one_input(out_range, out_sets, rules, **methods) -> FIS:
    """Input x on [-1, 1] whose MF 'one' is 1 everywhere there: rule strength = weight."""
    return FIS(
        name="probe",
        inputs=(Variable("x", (-1, 1), (MF("one", "trapmf", (-2, -2, 2, 2)),)),),
        outputs=(Variable("y", out_range, out_sets),),
        rules=rules,
        **methods,
    )


def engine(fis: FIS, backend: str, points: int = 101) -> Engine:
    return Engine(fis, points, backend=backend)


# ---------------------------------------------------------------------- golden values
@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize(
    ("x", "expected"),
    [([2, 1], 7.0169), ([4, 5], 14.4585), ([7, 8], 20.3414), ([1, 2], 5.5586)],
)
def test_tipper_matlab_golden(backend, x, expected):
    assert engine(tipper(), backend).evaluate(x)[0] == pytest.approx(expected, abs=GOLDEN_TOL)


@pytest.mark.parametrize("backend", BACKENDS)
def test_skfuzzy155_matlab_golden(backend):
    y = engine(skfuzzy155(), backend).evaluate([6.5, 9.8])[0]
    assert y == pytest.approx(19.9525, abs=GOLDEN_TOL)


@pytest.mark.parametrize("backend", BACKENDS)
def test_tipper_derived_values(backend):
    assert engine(tipper(), backend).evaluate([5, 5])[0] == pytest.approx(15.0, abs=HAND_TOL)
    assert engine(tipper(), backend, 50).evaluate([2, 1])[0] == pytest.approx(
        7.0200, abs=GOLDEN_TOL
    )
    assert engine(tipper(), backend, 1001).evaluate([2, 1])[0] == pytest.approx(
        7.0151, abs=GOLDEN_TOL
    )


def test_fis_engine_is_cached_per_points_and_settings():
    fis = tipper()
    assert fis.engine() is fis.engine(101)
    assert fis.engine(50) is not fis.engine()
    assert fis.evaluate([[2, 1]]).shape == (1, 1)
    numpy_eng = fis.engine(backend="numpy")
    assert numpy_eng is fis.engine(101, backend="numpy") and numpy_eng.backend == "numpy"
    assert numpy_eng is not fis.engine()
    assert fis.engine(pool_map=map) is not fis.engine() and fis.engine(pool_map=map).pool_map is map


def test_the_backend_is_an_argument_not_the_environment(monkeypatch):
    monkeypatch.setenv("HANDYMAN_ENGINE", "gpu")  # the command line's business, not the core's
    eng = Engine(tipper())
    assert eng.backend == ("numba" if HAVE_NUMBA else "numpy")
    assert eng.pool_map is None
    assert Engine(tipper(), backend=" NumPy ").backend == "numpy"


# ---------------------------------------------------------------------- shapes
@pytest.mark.parametrize("backend", BACKENDS)
def test_shapes(backend):
    eng = engine(tipper(), backend)
    assert eng.evaluate([2, 1]).shape == (1,)
    assert eng.evaluate([[2, 1], [4, 5]]).shape == (2, 1)
    empty = eng.evaluate(np.zeros((0, 2)))
    assert empty.shape == (0, 1)
    assert eng.rule_strengths(np.zeros((0, 2))).shape == (0, 3)
    assert [s.shape for s in eng.set_strengths(np.zeros((0, 2)))] == [(0, 3)]
    assert eng.evaluate_one(np.array([2.0, 1.0])).shape == (1,)


@pytest.mark.parametrize("backend", BACKENDS)
def test_bad_input_raises(backend):
    eng = engine(tipper(), backend)
    with pytest.raises(FisError, match=r"shape \(n, 2\)"):
        eng.evaluate(np.zeros((3, 3)))
    with pytest.raises(FisError, match="expected 2 input values"):
        eng.evaluate([1, 2, 3])
    with pytest.raises(FisError, match="expected 2 input values"):
        eng.evaluate_one([1])
    with pytest.raises(FisError, match="'food' is nan in frame 1"):
        eng.evaluate([[2, 1], [2, np.nan]])
    with pytest.raises(FisError, match="'service' is inf"):
        eng.evaluate_one([np.inf, 1])
    with pytest.raises(ValueError, match="on_no_rule"):
        eng.evaluate([2, 1], on_no_rule="loud")  # type: ignore[arg-type]


def test_bad_backend_and_points():
    with pytest.raises(HandymanError, match="'gpu' is not one of"):
        Engine(tipper(), backend="gpu")
    with pytest.raises(FisError, match="points must be an integer >= 2"):
        Engine(tipper(), 1)


# ---------------------------------------------------------------------- no rule fired
def no_fire_fis() -> FIS:
    """Fires only for 0 < x < 2; y on [0, 14] (mid-range 7), evaluated on 141 points
    (step 0.1) so that the symmetric set around 5 has centroid 5."""
    return FIS(
        name="nofire",
        inputs=(Variable("x", (0, 10), (MF("low", "trimf", (0, 1, 2)),)),),
        outputs=(Variable("y", (0, 14), (MF("s", "trimf", (4, 5, 6)),)),),
        rules=(Rule((1,), (1,)),),
    )


NO_FIRE_POINTS = 141


@pytest.mark.parametrize("backend", BACKENDS)
def test_no_rule_fired_mid_range_and_warning(backend):
    eng = engine(no_fire_fis(), backend, NO_FIRE_POINTS)
    with pytest.warns(NoRuleFiredWarning, match=r"output 'y': no rule fired in 2 of 3 frame"):
        y = eng.evaluate([[5], [1], [9]])
    assert y[:, 0].tolist()[0] == 7.0
    assert y[2, 0] == 7.0
    assert y[1, 0] == pytest.approx(5.0, abs=HAND_TOL)
    with pytest.warns(NoRuleFiredWarning, match="mid-range value 7"):
        assert eng.evaluate_one([5])[0] == 7.0


@pytest.mark.parametrize("backend", BACKENDS)
def test_no_rule_fired_error_and_ignore(backend):
    eng = engine(no_fire_fis(), backend, NO_FIRE_POINTS)
    with pytest.raises(NoRuleFiredError, match="output 'y'"):
        eng.evaluate([5], on_no_rule="error")
    with pytest.raises(NoRuleFiredError):
        eng.evaluate_one([5], on_no_rule="error")
    assert eng.evaluate([5], on_no_rule="ignore")[0] == 7.0  # filterwarnings=error: silent
    assert eng.evaluate_one([5], on_no_rule="ignore")[0] == 7.0


@pytest.mark.parametrize("backend", BACKENDS)
def test_empty_aggregated_set_is_mid_range(backend):
    # The rule fires but concludes nothing for output 2, so that set is empty.
    fis = FIS(
        name="partial",
        inputs=(Variable("x", (0, 10), (MF("all", "trapmf", (0, 0, 10, 10)),)),),
        outputs=(
            Variable("a", (0, 2), (MF("s", "trimf", (0, 1, 2)),)),
            Variable("b", (10, 20), (MF("s", "trimf", (10, 11, 12)),)),
        ),
        rules=(Rule((1,), (1, 0)),),
    )
    eng = engine(fis, backend)
    with pytest.warns(NoRuleFiredWarning, match="output 'b': the aggregated set was empty"):
        y = eng.evaluate([5])
    assert y[0] == pytest.approx(1.0, abs=HAND_TOL)
    assert y[1] == 15.0


@pytest.mark.parametrize("backend", BACKENDS)
def test_no_rules_at_all(backend):
    fis = FIS(
        name="empty",
        inputs=(Variable("x", (0, 1), (MF("a", "trimf", (0, 0, 1)),)),),
        outputs=(Variable("y", (0, 1), (MF("a", "trimf", (0, 0, 1)),)),),
    )
    assert engine(fis, backend).evaluate([0.5], on_no_rule="ignore")[0] == 0.5


# ---------------------------------------------------------------------- out of range
@pytest.mark.parametrize("backend", BACKENDS)
def test_out_of_range_is_not_clipped(backend):
    eng = engine(tipper(), backend)
    # delicious = trapmf [7 9 10 10] is 1 at 10 but 0 at 12: clipping would give 1.
    with pytest.warns(InputRangeWarning, match=r"1 of 1 frame.*'food' \[0, 10\] in 1 frame"):
        y12 = eng.evaluate([2, 12])[0]
    assert y12 == eng.evaluate([2, 5])[0]
    assert y12 != eng.evaluate([2, 10])[0]
    with pytest.warns(InputRangeWarning, match="used unclipped"):
        assert eng.evaluate_one([2, 12])[0] == y12
    with pytest.raises(FisError, match="outside their range"):
        eng.evaluate([[2, 1], [2, 12]], on_out_of_range="error")
    assert eng.evaluate([-1, 1], on_out_of_range="ignore").shape == (1,)


# ---------------------------------------------------------------------- defuzzification
def plateau_fis(method: str) -> FIS:
    """One rule of strength 1; y on [-10, 10] at step 1 (21 points); the set is
    trapmf [-5 -4 2 8], so A is 1 on -4..2 and falls by 1/6 per step to 0 at 8."""
    return one_input(
        (-10, 10), (MF("s", "trapmf", (-5, -4, 2, 8)),), (Rule((1,), (1,)),), defuzz_method=method
    )


PLATEAU_AREA = 7 + (5 + 4 + 3 + 2 + 1) / 6  # 9.5
PLATEAU_MOMENT = (-4 - 3 - 2 - 1 + 0 + 1 + 2) + (5 * 3 + 4 * 4 + 3 * 5 + 2 * 6 + 1 * 7) / 6


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize(
    ("method", "expected"),
    [
        ("centroid", PLATEAU_MOMENT / PLATEAU_AREA),
        ("bisector", 0.0),  # running sums 1, 2, 3, 4, 5 at y = -4..0 reach 9.5 / 2 at 0
        ("mom", -1.0),  # mean of -4..2
        ("som", 0.0),  # smallest |y| among the maxima, not the leftmost (-4)
        ("lom", -4.0),  # largest |y| among the maxima, not the rightmost (2)
    ],
)
def test_defuzz_methods(backend, method, expected):
    y = engine(plateau_fis(method), backend, 21).evaluate([0])[0]
    assert y == pytest.approx(expected, abs=HAND_TOL)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize(("method", "expected"), [("som", -3.0), ("lom", -3.0), ("mom", 0.0)])
def test_som_lom_ties_take_the_first(backend, method, expected):
    # Two equal peaks at -3 and 3: equal |y|, fis.c keeps the first one found.
    fis = one_input(
        (-10, 10),
        (MF("l", "trimf", (-4, -3, -2)), MF("r", "trimf", (2, 3, 4))),
        (Rule((1,), (1,)), Rule((1,), (2,))),
        defuzz_method=method,
    )
    assert engine(fis, backend, 21).evaluate([0])[0] == pytest.approx(expected, abs=HAND_TOL)


# Two rules of strength 0.6 and 0.8 on a 5-point grid y = 0..4:
# s1 = trimf [0 2 4] -> [0, .5, 1, .5, 0], s2 = trimf [1 3 5] -> [0, 0, .5, 1, .5].
def overlap_fis(**methods: str) -> FIS:
    return one_input(
        (0, 4),
        (MF("s1", "trimf", (0, 2, 4)), MF("s2", "trimf", (1, 3, 5))),
        (Rule((1,), (1,), 0.6), Rule((1,), (2,), 0.8)),
        **methods,
    )


def centroid(A: list[float]) -> float:
    return sum(a * y for a, y in zip(A, range(5), strict=True)) / sum(A)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize(
    ("methods", "aggregate"),
    [
        ({}, [0, 0.5, 0.6, 0.8, 0.5]),  # min / max
        ({"agg_method": "sum"}, [0, 0.5, 1.1, 1.3, 0.5]),
        ({"agg_method": "probor"}, [0, 0.5, 0.6 + 0.5 - 0.3, 0.5 + 0.8 - 0.4, 0.5]),
        ({"imp_method": "prod"}, [0, 0.3, 0.6, 0.8, 0.4]),
        ({"imp_method": "prod", "agg_method": "sum"}, [0, 0.3, 1.0, 1.1, 0.4]),
    ],
)
def test_implication_and_aggregation(backend, methods, aggregate):
    eng = engine(overlap_fis(**methods), backend, 5)
    assert eng.evaluate([0])[0] == pytest.approx(centroid(aggregate), abs=HAND_TOL)
    np.testing.assert_allclose(eng.explain([0]).aggregated[0], aggregate, atol=HAND_TOL)


# ---------------------------------------------------------------------- rules
@pytest.mark.parametrize("backend", BACKENDS)
def test_and_or_not_and_weights(backend):
    x = [3.0, 2.0]
    poor, good, exc = (float(np.exp(-((3 - c) ** 2) / (2 * 1.5**2))) for c in (0, 5, 10))
    rancid, delicious = 0.5, 0.0  # trapmf [0 0 1 3] at 2; trapmf [7 9 10 10] at 2
    rules = (
        Rule((1, 1), (1,), 1.0, 1),  # poor AND rancid
        Rule((1, 1), (1,), 1.0, 2),  # poor OR rancid
        Rule((-2, 0), (2,), 0.5, 1),  # NOT good, weight 0.5
        Rule((-3, -2), (3,), 1.0, 2),  # NOT excellent OR NOT delicious
        Rule((2, 1), (2,), 0.0, 1),  # weight 0 never fires
    )
    for and_m, or_m, and_f, or_f in [
        ("min", "max", min, max),
        ("prod", "probor", lambda a, b: a * b, lambda a, b: a + b - a * b),
    ]:
        fis = FIS(
            name="ops",
            inputs=tipper().inputs,
            outputs=tipper().outputs,
            rules=rules,
            and_method=and_m,
            or_method=or_m,
        )
        f = engine(fis, backend).rule_strengths(x)
        expected = [
            and_f(poor, rancid),
            or_f(poor, rancid),
            0.5 * (1 - good),
            or_f(1 - exc, 1 - delicious),
            0.0,
        ]
        np.testing.assert_allclose(f, expected, atol=HAND_TOL)


@pytest.mark.parametrize("backend", BACKENDS)
def test_weight_scales_before_implication(backend):
    # Strength 1 * weight 0.25: with min implication the set is clipped at 0.25.
    fis = one_input((0, 4), (MF("s", "trimf", (0, 2, 4)),), (Rule((1,), (1,), 0.25),))
    assert engine(fis, backend, 5).explain([0]).aggregated[0].tolist() == [0, 0.25, 0.25, 0.25, 0]


@pytest.mark.parametrize("backend", BACKENDS)
def test_not_consequent_uses_the_complement(backend):
    fis = one_input((0, 4), (MF("s", "trimf", (0, 2, 4)),), (Rule((1,), (-1,), 0.8),))
    eng = engine(fis, backend, 5)
    aggregate = [0.8, 0.5, 0.0, 0.5, 0.8]  # min(0.8, 1 - s)
    np.testing.assert_allclose(eng.explain([0]).aggregated[0], aggregate, atol=HAND_TOL)
    assert eng.evaluate([0])[0] == pytest.approx(centroid(aggregate), abs=HAND_TOL)
    # A NOT consequent does not count towards the set's strength.
    assert eng.set_strengths([0])[0].tolist() == [0.0]


@pytest.mark.parametrize("backend", BACKENDS)
def test_multiple_outputs_equal_separate_systems(backend):
    base = tipper()
    out2 = Variable("mood", (0, 1), (MF("sad", "trimf", (0, 0, 1)), MF("glad", "trimf", (0, 1, 1))))
    both = FIS(
        name="two",
        inputs=base.inputs,
        outputs=(*base.outputs, out2),
        rules=(
            Rule((1, 1), (1, 1), 1.0, 2),
            Rule((2, 0), (2, 0), 1.0, 1),
            Rule((3, 2), (3, 2), 1.0, 2),
        ),
    )
    mood_only = FIS(
        name="mood",
        inputs=base.inputs,
        outputs=(out2,),
        rules=(Rule((1, 1), (1,), 1.0, 2), Rule((3, 2), (2,), 1.0, 2)),
    )
    X = np.array([[2, 1], [4, 5], [7, 8], [1, 2]], dtype=float)
    y = engine(both, backend).evaluate(X)
    np.testing.assert_allclose(y[:, 0], engine(base, backend).evaluate(X)[:, 0], atol=HAND_TOL)
    np.testing.assert_allclose(y[:, 1], engine(mood_only, backend).evaluate(X)[:, 0], atol=HAND_TOL)


# ---------------------------------------------------------------------- Sugeno
def sugeno(method: str) -> FIS:
    return FIS(
        name="tsk",
        type="sugeno",
        inputs=(
            Variable("a", (0, 10), (MF("lo", "trimf", (0, 0, 10)), MF("hi", "trimf", (0, 10, 10)))),
            Variable("b", (0, 10), (MF("any", "trapmf", (0, 0, 10, 10)),)),
        ),
        outputs=(
            Variable("z", (0, 100), (MF("c", "constant", (10,)), MF("l", "linear", (2, 3, 1)))),
            Variable("w", (-1, 1), (MF("c", "constant", (1,)),)),
        ),
        rules=(
            Rule((1, 0), (1, 1)),  # strength lo(a)
            Rule((2, 1), (2, 0)),  # strength hi(a); no consequent for w
            Rule((2, 0), (0, 1), 0.5),  # no consequent for z: z_r = 0, still in wtaver
        ),
        defuzz_method=method,
    )


@pytest.mark.parametrize(("method", "index"), [("wtaver", 0), ("wtsum", 1)])
def test_sugeno(method, index):
    a, b = 3.0, 4.0
    f = [0.7, 0.3, 0.5 * 0.3]
    lin = 2 * a + 3 * b + 1
    z_num = f[0] * 10 + f[1] * lin + f[2] * 0
    w_num = f[0] * 1 + f[1] * 0 + f[2] * 1
    total = sum(f)
    expected = [(z_num / total, w_num / total), (z_num, w_num)][index]
    eng = Engine(sugeno(method))
    assert eng.backend == "numpy"
    np.testing.assert_allclose(eng.evaluate([a, b]), expected, atol=HAND_TOL)
    np.testing.assert_allclose(eng.evaluate_one([a, b]), expected, atol=HAND_TOL)
    assert eng.explain([a, b]).outputs == pytest.approx(expected, abs=HAND_TOL)


def test_sugeno_no_rule_fired():
    eng = Engine(sugeno("wtaver"))
    with pytest.warns(NoRuleFiredWarning, match="'z'.*mid-range value 50"):
        y = eng.evaluate([20, 5], on_out_of_range="ignore")  # outside both triangles
    assert y.tolist() == [50.0, 0.0]


# ---------------------------------------------------------------------- strengths, explain
@pytest.mark.parametrize("backend", BACKENDS)
def test_set_strengths_and_rule_strengths(backend):
    eng = engine(tipper(), backend)
    X = np.array([[2, 1], [4, 5], [7, 8]], dtype=float)
    f = eng.rule_strengths(X)
    (sets,) = eng.set_strengths(X)
    # One rule per set in tipper, so F_k is that rule's strength.
    np.testing.assert_array_equal(sets, f)
    assert eng.set_strengths([2, 1])[0].shape == (3,)


@pytest.mark.parametrize("backend", BACKENDS)
def test_evaluate_with_sets_is_both_in_one_pass(backend):
    eng = engine(tipper(), backend)
    X = np.array([[2, 1], [4, 5], [7, 8]], dtype=float)
    out, (sets,) = eng.evaluate_with_sets(X)
    np.testing.assert_array_equal(out, eng.evaluate(X))
    np.testing.assert_array_equal(sets, eng.set_strengths(X)[0])
    one, (one_sets,) = eng.evaluate_with_sets(X[0])
    assert one.shape == (1,)
    assert one_sets.tolist() == sets[0].tolist()
    # More frames than the serial cut-off go through the parallel kernel.
    big = np.tile(X, (400, 1))
    out_big, (sets_big,) = eng.evaluate_with_sets(big)
    np.testing.assert_array_equal(out_big, np.tile(out, (400, 1)))
    np.testing.assert_array_equal(sets_big, np.tile(sets, (400, 1)))


@pytest.mark.parametrize("backend", BACKENDS)
def test_evaluate_one_and_explain_agree(backend):
    eng = engine(tipper(), backend)
    X = np.array([[2, 1], [4, 5], [7, 8], [1, 2], [0, 10], [10, 0]], dtype=float)
    batch = eng.evaluate(X)
    for x, y in zip(X, batch, strict=True):
        assert eng.evaluate_one(x).tolist() == y.tolist()
        assert eng.explain(x).outputs == pytest.approx(tuple(y), abs=BACKEND_TOL)


@pytest.mark.parametrize("backend", BACKENDS)
def test_evaluate_one_with_sets_is_evaluate_one_and_set_strengths(backend):
    # Bit for bit (bytes compared, so even the sign of a zero counts), on random systems
    # with several outputs and every method, frames in and out of range.
    rng = np.random.default_rng(20240612)
    quiet = {"on_no_rule": "ignore", "on_out_of_range": "ignore"}
    for _ in range(15):
        fis = random_system(rng)
        eng = Engine(fis, int(rng.choice([11, 101])), backend=backend)
        X = np.column_stack([rng.uniform(v.range[0] - 1, v.range[1] + 1, 40) for v in fis.inputs])
        for j, v in enumerate(fis.inputs):  # frames exactly on breakpoints
            X[:10, j] = rng.choice(np.round([p for m in v.mfs for p in m.params], 1), 10)
        for x in X:
            out, sets = eng.evaluate_one_with_sets(x, **quiet)
            assert out.tobytes() == eng.evaluate_one(x, **quiet).tobytes()
            want = eng.set_strengths(x, on_out_of_range="ignore")
            assert [s.tobytes() for s in sets] == [s.tobytes() for s in want]
    eng = engine(tipper(), backend)
    with pytest.warns(InputRangeWarning, match="used unclipped"):
        eng.evaluate_one_with_sets([12.0, 1.0])
    with pytest.raises(FisError, match="expected 2 input values"):
        eng.evaluate_one_with_sets([1.0])


def test_explain_contents_and_text():
    ex = Engine(tipper()).explain([2, 1])
    assert isinstance(ex, Explanation)
    assert ex.input_names == ("service", "food")
    assert ex.degree("food", "rancid") == 1.0
    assert ex.degree("service", "poor") == pytest.approx(np.exp(-4 / 4.5), abs=HAND_TOL)
    assert [r.number for r in ex.ranked()] == [1, 2, 3]
    r1 = ex.rules[0]
    assert r1.connection == "or"
    assert r1.text == "if service is poor or food is rancid then tip is cheap"
    assert r1.limiting_term == "food is rancid"  # OR: the largest term decides
    assert ex.rules[1].terms[1] is None  # don't-care
    assert ex.grids[0].shape == ex.aggregated[0].shape == (101,)
    assert ex.outputs[0] == pytest.approx(7.0169, abs=GOLDEN_TOL)
    assert ex.no_rule_fired == (False,)
    text = str(ex)
    assert "rules: 3 of 3 fired; 3 shown" in text
    assert text.index("food is rancid (1)") < text.index("if service is good")
    assert "excellent=6.658e-07" in text  # tiny degrees keep their significant digits
    assert "tip = 7.0169" in text
    assert "1 shown" in ex.format(top=1)


def test_explain_reports_why_nothing_fired():
    ex = Engine(no_fire_fis(), NO_FIRE_POINTS).explain([5])
    assert ex.no_rule_fired == (True,)
    assert ex.outputs == (7.0,)
    assert ex.rules[0].strength == 0.0
    assert "(no rule fired: mid-range)" in ex.format()
    far = Engine(tipper()).explain([2, 12])
    assert far.input_in_range == (True, False)
    assert "outside its range" in far.format()


# ---------------------------------------------------------------------- numba == numpy
def random_system(rng: np.random.Generator) -> FIS:
    kinds = (
        ["trimf", "trapmf"]
        if rng.random() < 0.5
        else ["trimf", "trapmf", "gaussmf", "gbellmf", "sigmf", "smf", "zmf", "pimf"]
    )

    def mf(k: int, lo: float, hi: float, types: list[str]) -> MF:
        t = str(rng.choice(types))
        w = hi - lo
        if t in ("trimf", "trapmf", "pimf"):
            n = 3 if t == "trimf" else 4
            p = np.sort(rng.uniform(lo - 0.2 * w, hi + 0.2 * w, n))
            if rng.random() < 0.3:
                p[1] = p[0]  # shoulder
            p = np.round(p, 1)  # breakpoints that frames hit exactly
        elif t == "gaussmf":
            p = np.array([rng.uniform(0.05, 0.5) * w, rng.uniform(lo, hi)])
        elif t == "gbellmf":
            p = np.array(
                [rng.uniform(0.05, 0.5) * w, rng.choice([0.0, 1.0, 2.5]), rng.uniform(lo, hi)]
            )
        elif t == "sigmf":
            p = np.array([rng.uniform(-5, 5), rng.uniform(lo, hi)])
        else:
            p = np.sort(rng.uniform(lo, hi, 2))
        return MF(f"m{k}", t, tuple(float(v) for v in p))

    def var(name: str, types: list[str]) -> Variable:
        lo = float(rng.uniform(-5, 5))
        hi = lo + float(rng.uniform(1, 10))
        return Variable(
            name, (lo, hi), tuple(mf(k, lo, hi, types) for k in range(int(rng.integers(1, 6))))
        )

    ins = tuple(var(f"x{i}", kinds) for i in range(int(rng.integers(1, 5))))
    outs = tuple(
        var(f"y{o}", ["trimf", "trapmf", "gaussmf"]) for o in range(int(rng.integers(1, 3)))
    )
    rules = []
    for _ in range(int(rng.integers(1, 90))):
        ant = [
            int(rng.integers(-len(v.mfs), len(v.mfs) + 1)) if rng.random() < 0.8 else 0 for v in ins
        ]
        if not any(ant):
            ant[0] = 1
        cons = [int(rng.integers(-len(v.mfs), len(v.mfs) + 1)) for v in outs]
        rules.append(
            Rule(
                tuple(ant),
                tuple(cons),
                float(rng.choice([1.0, 0.5, 0.0, 0.3])),
                int(rng.choice([1, 1, 2])),
            )
        )
    return FIS(
        name="random",
        inputs=ins,
        outputs=outs,
        rules=tuple(rules),
        and_method=str(rng.choice(["min", "prod"])),
        or_method=str(rng.choice(["max", "probor"])),
        imp_method=str(rng.choice(["min", "prod"])),
        agg_method=str(rng.choice(["max", "sum", "probor"])),
        defuzz_method=str(rng.choice(["centroid", "bisector", "mom", "som", "lom"])),
    )


@pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed (extra 'fast')")
def test_numba_equals_numpy_on_random_systems():
    rng = np.random.default_rng(20240611)
    quiet = {"on_no_rule": "ignore", "on_out_of_range": "ignore"}
    for _ in range(40):
        fis = random_system(rng)
        points = int(rng.choice([11, 101]))
        fast, ref = Engine(fis, points, backend="numba"), Engine(fis, points, backend="numpy")
        X = np.column_stack([rng.uniform(v.range[0] - 1, v.range[1] + 1, 700) for v in fis.inputs])
        for j, v in enumerate(fis.inputs):  # frames exactly on breakpoints
            X[:60, j] = rng.choice(np.round([p for m in v.mfs for p in m.params], 1), 60)
        y_fast, y_ref = fast.evaluate(X, **quiet), ref.evaluate(X, **quiet)
        np.testing.assert_allclose(y_fast, y_ref, rtol=0, atol=BACKEND_TOL)
        for a, b in zip(
            fast.set_strengths(X, on_out_of_range="ignore"),
            ref.set_strengths(X, on_out_of_range="ignore"),
            strict=True,
        ):
            np.testing.assert_allclose(a, b, rtol=0, atol=BACKEND_TOL)
        for x, y in zip(X[:20], y_ref[:20], strict=True):
            np.testing.assert_allclose(fast.evaluate_one(x, **quiet), y, rtol=0, atol=BACKEND_TOL)


@pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed (extra 'fast')")
def test_kernel_codes_match_engine():
    from handyman.core.fuzzy import _kernel, tables

    assert _kernel.FLAG_NO_RULE == tables.FLAG_NO_RULE
    assert _kernel.FLAG_EMPTY_SET == tables.FLAG_EMPTY_SET
    # The header-row constants the kernel indexes with follow LAYOUT's order.
    for k, (name, _) in enumerate(_kernel.LAYOUT):
        assert getattr(_kernel, f"K_{name.upper()}") == k, name
    assert Engine(tipper(), backend="numba").backend == "numba"
    assert Engine(tipper(), backend="numpy").backend == "numpy"


@settings(max_examples=200, deadline=None)
@given(n=st.integers(0, 200_000))
def test_run_chunks_covers_every_frame_once(n):
    calls: list[tuple[int, int]] = []
    mapped: list[int] = []

    def pool_map(fn, starts):
        mapped.append(len(starts))
        return map(fn, starts)

    run_chunks(lambda lo, hi: calls.append((lo, hi)), n, pool_map)
    assert sorted(calls) == calls and calls[0][0] == 0 and calls[-1][1] == n
    assert all(a[1] == b[0] for a, b in itertools.pairwise(calls))
    assert mapped == ([] if n <= SERIAL_MAX else [len(calls)])
    assert all(hi - lo >= SERIAL_MAX for lo, hi in calls[:-1])


@pytest.mark.skipif(not HAVE_NUMBA, reason="numba not installed (extra 'fast')")
def test_a_pool_changes_no_number():
    """A batch spread over caller-owned threads gives the serial numbers bit for bit."""
    rng = np.random.default_rng(7)
    fis = random_system(rng)
    X = np.column_stack([rng.uniform(v.range[0] - 1, v.range[1] + 1, 5000) for v in fis.inputs])
    quiet = {"on_no_rule": "ignore", "on_out_of_range": "ignore"}
    serial = Engine(fis, backend="numba")
    with ThreadPoolExecutor(2) as pool:
        pooled = Engine(fis, backend="numba", pool_map=pool.map)
        y, (sets, *rest) = pooled.evaluate_with_sets(X, **quiet)
    y_ref, (sets_ref, *rest_ref) = serial.evaluate_with_sets(X, **quiet)
    np.testing.assert_array_equal(y, y_ref)
    np.testing.assert_array_equal(sets, sets_ref)
    for a, b in zip(rest, rest_ref, strict=True):
        np.testing.assert_array_equal(a, b)
