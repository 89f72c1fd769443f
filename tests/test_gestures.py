"""The gesture library: its data, generated FIS, loader errors and uniqueness proof."""

from __future__ import annotations

import itertools
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _helpers import overlapping_library_text
from handyman.core.features import ANGLE_INPUTS, FEATURE_NAMES, RATE_INPUTS
from handyman.core.fuzzy import MembershipFunction, dumps_fis, load_fis
from handyman.core.gestures import (
    DEFAULT_THRESHOLD,
    MASTER_STATES,
    check_uniqueness,
    loads_library,
    overlap_point,
    set_overlap,
    witness_frame,
)
from handyman.edges.library import load_library
from handyman.errors import LibraryError

SHIPPED_FIS = Path(__file__).parents[1] / "src" / "handyman" / "data" / "fis" / "handyman.fis"
EXACT = 1e-12  # exact computations: float rounding only
OCTAVE_ATOL = 1e-9  # Octave against our engine: evaluation order only
OCTAVE_PROTOTYPES = ("standby", "grasp3", "XT", "PG")
OCTAVE_WITNESSES = (("XR", "YR"), ("standby", "YT"), ("formation3", "YR"), ("grasp_pistol", "XT"))
GRID_POINTS = 200_001  # fine-grid cross-check of the exact overlap
NAMES = ("standby", "formation2", "formation3", "grasp2", "grasp3", "grasp5", "grasp_pistol",
         "XR", "XT", "YR", "YT", "ZR", "ZT", "PG")  # fmt: skip
# Table 3.3, and the grasp codes chosen from the unused even slots (not 520).
CODES = {"XR": 500, "XT": 502, "YR": 504, "YT": 506, "ZR": 508, "ZT": 510, "formation2": 512,
         "formation3": 514, "standby": 516, "PG": 528, "grasp2": 518, "grasp3": 522,
         "grasp5": 524, "grasp_pistol": 526}  # fmt: skip
# Appendix B: the joint each DoF's displacement is taken from (YT from P3, ZT from P2).
MEASURED_ON = {"XR": "TProx", "XT": "MProx", "YR": "MProx", "YT": "P3", "ZR": "MProx",
               "ZT": "P2", "PG": "IProx"}  # fmt: skip
# Largest overlap in the shipped library (standby/YT, the IProx "5"/"45" crossing).
SHIPPED_MAX_OVERLAP = 0.1028


# ---------------------------------------------------------------------- the shipped data
def test_fourteen_gestures_with_the_thesis_codes(lib):
    assert lib.names == NAMES
    assert {n: g.code for n, g in lib.gestures.items()} == CODES
    kinds = {n: g.kind for n, g in lib.gestures.items()}
    assert kinds["standby"] == "standby"
    assert [n for n, k in kinds.items() if k == "formation"] == ["formation2", "formation3"]
    assert [n for n, k in kinds.items() if k == "grasp"] == [
        "grasp2", "grasp3", "grasp5", "grasp_pistol"
    ]  # fmt: skip
    assert [n for n, k in kinds.items() if k == "manipulation"] == list(MEASURED_ON)
    assert lib.gesture_for_code(528).name == "PG"
    assert lib.gesture_for_code(520) is None


def test_manipulations_drive_their_dof_measured_as_in_appendix_b(lib):
    for name, joint in MEASURED_ON.items():
        motion = lib.gestures[name].motion
        assert motion.dof == name
        assert motion.measured_on == joint
        assert set(motion.rates) <= {j for j, _ in motion.joints}
    assert lib.gestures["YR"].motion.joints == (("TBase", 1), ("IProx", -1), ("MProx", -1))
    assert lib.gestures["XT"].motion.rates == ("TProx", "IBase")  # 3.2.1: rates considered
    assert all(lib.gestures[n].motion is None for n in NAMES[:7])


def test_admissible_states(lib):
    for g in lib.gestures.values():
        assert g.admissible and set(g.admissible) <= set(MASTER_STATES)
    assert lib.gestures["standby"].admissible == MASTER_STATES
    assert "manipulation2" not in lib.gestures["ZR"].admissible  # thesis 2.1: no ZR in 2-finger
    manip = {"XR", "XT", "YR", "YT", "ZT"}
    for mode in ("2", "3", "5"):
        assert manip <= set(lib.admissible(f"manipulation{mode}"))
    assert set(lib.admissible("manipulation_pistol")) == {"standby", "grasp_pistol", "PG"}
    assert lib.admissible(None) == NAMES
    with pytest.raises(ValueError, match="unknown master state"):
        lib.admissible("flying")


def test_inputs_are_the_feature_columns_and_the_output_grid_lands_on_codes(lib):
    fis = lib.fis()
    assert fis.input_names == FEATURE_NAMES
    assert [m.name for m in fis.inputs[0].mfs] == ["5", "45", "90"]
    assert [m.name for m in fis.inputs[1].mfs] == ["5", "45"]  # TProx: two ranges
    rate_sets = [[m.name for m in v.mfs] for v in fis.inputs[len(ANGLE_INPUTS) :]]
    assert all(len(s) == 11 and s.count("still") == 1 for s in rate_sets)  # 10 moving, still
    assert lib.rate_range == (-1000.0, 1000.0)
    out = fis.outputs[0]
    assert out.range == (495.0, 545.0)
    grid = np.linspace(495.0, 545.0, 101)
    for mf in out.mfs:
        assert np.any(np.abs(grid - mf.params[1]) < EXACT)
        assert mf.params[2] - mf.params[1] == 1.0


def test_table_3_2_ranges_are_the_triangle_feet(lib):
    tbase = lib.inputs[0].mfs
    # TBase, IProx and MBase "90": the range's rising half, then a shoulder to 255 (a
    # flexion stroke from high in "45" must not run off the set's end; full up to 254, the
    # largest count).
    assert [m.params for m in tbase] == [(55.0, 76.4, 97.8), (91.39, 142.495, 193.6),
                                         (187.2, 200.0, 254.0, 255.0)]  # fmt: skip
    iprox = lib.inputs[ANGLE_INPUTS.index("IProx")].mfs
    assert iprox[0].params == (10.0, 33.335, 56.67)  # the thesis's only IProx range
    shoulders = {"TBase": (212.8, 200.0), "IProx": (194.0, 178.0), "MBase": (230.5, 215.0)}
    for v in lib.inputs[: len(ANGLE_INPUTS)]:
        for m in v.mfs:
            if m.type == "trapmf":
                assert m.name == "90" and m.params[2:] == (254.0, 255.0)
                c, b = shoulders[v.name]  # the table's range end and middle
                a = m.params[0]
                assert m.params[1] == b and b == pytest.approx((a + c) / 2, abs=EXACT)
                continue
            a, b, c = m.params
            assert b == pytest.approx((a + c) / 2, abs=EXACT)


def test_no_rule_fired_is_520_and_a_lone_set_defuzzifies_to_its_code(lib):
    fis = lib.fis()
    assert fis.evaluate(np.zeros(22), on_no_rule="ignore")[0] == 520.0
    for name in NAMES:
        sub = lib.fis(lib.gestures[name].admissible[0])
        x = _prototype_frame(lib, name, rate=120.0)
        strength = sub.engine().set_strengths(x, on_out_of_range="ignore")[0]
        assert np.count_nonzero(strength) == 1
        assert sub.evaluate(x, on_out_of_range="ignore")[0] == pytest.approx(CODES[name], abs=EXACT)


def test_rule_expansion(lib):
    # XR: TBase "45" x the ten moving rate sets of TProx (five each way), never "still".
    rules = lib.rules_for("XR")
    assert len(rules) == 10
    tprox = FEATURE_NAMES.index("D_TProx")
    rate_names = [m.name for m in lib.inputs[tprox].mfs]
    still = rate_names.index("still") + 1
    moving = [k for k in range(1, len(rate_names) + 1) if k != still]
    assert sorted(r.antecedent[tprox] for r in rules) == moving
    # YR: IProx "45"/"90" x (TBase up, IProx down | TBase down, IProx up): 2 x 2 x 25.
    yr = lib.rules_for("YR")
    assert len(yr) == 100
    tb, ip = FEATURE_NAMES.index("D_TBase"), FEATURE_NAMES.index("D_IProx")
    pos = {rate_names.index(f"p{i}") + 1 for i in range(1, 6)}
    assert all((r.antecedent[tb] in pos) != (r.antecedent[ip] in pos) for r in yr)
    assert all(r.antecedent[FEATURE_NAMES.index("D_P2")] == 0 for r in yr)
    assert len(lib.rules_for("standby")) == 1
    # The pistol grasp: one rule, its index rate "still"; PG's rules never test "still".
    (gp,) = lib.rules_for("grasp_pistol")
    assert gp.antecedent[FEATURE_NAMES.index("D_IProx")] == still
    assert all(r.antecedent[FEATURE_NAMES.index("D_IProx")] in moving for r in lib.rules_for("PG"))
    assert sum(len(lib.rules_for(n)) for n in NAMES) == len(lib.fis().rules)


def test_state_fis_keeps_only_admissible_rules(lib):
    full = lib.fis()
    pistol = lib.fis("manipulation_pistol")
    assert pistol.inputs == full.inputs and pistol.outputs == full.outputs
    concluded = {full.outputs[0].mfs[r.consequent[0] - 1].name for r in pistol.rules}
    assert concluded == {"standby", "grasp_pistol", "PG"}
    assert lib.fis("manipulation_pistol") is pistol  # cached


def test_prototypes(lib):
    tbase = lib.inputs[0]
    for name in NAMES:
        proto = lib.prototype(name)
        assert tuple(proto) == ANGLE_INPUTS
        g = lib.gestures[name]
        for joint, labels in g.posture.items():
            mf = lib.inputs[ANGLE_INPUTS.index(joint)].mfs
            first = next(m for m in mf if m.name == labels[0])
            assert proto[joint] == first.params[1]
    assert lib.prototype("standby")["TBase"] == tbase.mfs[0].params[1]
    assert lib.prototype("formation3")["RProx"] == 175.0  # override of a don't-care joint
    assert lib.prototype("XR")["TProx"] == lib.neutral["TProx"]


def test_shipped_fis_is_generated_from_the_library(lib):
    """The checked-in .fis is byte-equal to a fresh export (regenerate with
    `handyman gestures export-fis --out src/handyman/data/fis/handyman.fis`)."""
    assert SHIPPED_FIS.read_bytes() == dumps_fis(lib.fis()).encode("utf-8")
    assert load_fis(SHIPPED_FIS) == lib.fis()


def test_loading_is_cached_per_unchanged_file(lib, tmp_path, library_text):
    assert load_library() is lib
    p = tmp_path / "lib.toml"
    p.write_text(library_text, encoding="utf-8")
    first = load_library(p)
    assert load_library(p) is first
    p.write_text(library_text.replace('name = "handyman"', 'name = "other"'), encoding="utf-8")
    assert load_library(p).name == "other"


# ---------------------------------------------------------------------- loader errors
def _error(text: str) -> LibraryError:
    with pytest.raises(LibraryError) as exc:
        loads_library(text, source="lib.toml")
    return exc.value


def _line_of(text: str, pattern: str, after: str = "") -> int:
    start = text.index(after) if after else 0
    return text[: start + text[start:].index(pattern)].count("\n") + 1


# (old text, new text, field path, problem, table the error is in, text on its line)
SCHEMA_ERRORS = [
    ('PProx = "45"\n\n[gestures.XR.motion]', 'PProx = "50"\n\n[gestures.XR.motion]',
     "gestures.XR.posture.PProx", "unknown label '50'", "[gestures.XR.posture]", 'PProx = "50"'),
    ("code = 502", "code = 500", "gestures.XT.code", "already used by XR", "[gestures.XT]",
     "code = 500"),
    ("code = 502", "code = 502.5", "gestures.XT.code", "expected an integer", "[gestures.XT]",
     "code = 502.5"),
    ("code = 528", "code = 520", "gestures.PG.code", "no-gesture value", "[gestures.PG]",
     "code = 520"),
    ("code = 528", "code = 560", "gestures.PG.code", "inside output_range", "[gestures.PG]",
     "code = 560"),
    ('kind = "grasp"', 'kind = "grab"', "gestures.grasp2.kind", "not one of",
     "[gestures.grasp2]", 'kind = "grab"'),
    ('admissible = ["formation2", "grasp2"', 'admissible = ["formation2", "grasping"',
     "gestures.grasp2.admissible", "unknown master state 'grasping'", "[gestures.grasp2]",
     "admissible = "),
    ('measured_on = "IProx"', 'measured_on = "MProx"', "gestures.PG.motion.measured_on",
     "not one of the moving joints", "[gestures.PG.motion]", 'measured_on = "MProx"'),
    ('rates = ["MBase"]', 'rates = ["IBase"]', "gestures.ZR.motion.rates",
     "not one of the moving joints", "[gestures.ZR.motion]", 'rates = ["IBase"]'),
    ('joints = [["P2", 1]]', 'joints = [["P2", 2]]', "gestures.ZT.motion.joints",
     "expected [joint, 1]", "[gestures.ZT.motion]", "joints = "),
    ('dof = "ZT"', 'dof = "XT"', "gestures.ZT.motion.dof", "already driven by XT",
     "[gestures.ZT.motion]", 'dof = "XT"'),
    ("p1 = [4.0, 7.5, 12.0, 30.0]", "p1 = [-5.0, 7.5, 12.0, 30.0]", "rates.sets.p1",
     "only one rate set may cover 0", "[rates.sets]", "p1 = "),
    ("still = [-4.0, 0.0, 4.0]", "still = [-4.0, 1.0, 4.0]", "rates.sets.still",
     "must peak at 0", "[rates.sets]", "still = "),
    ("still = [-4.0, 0.0, 4.0]", "still = [-5.0, 0.0, 5.0]", "rates.sets.still",
     "must not overlap a moving set (n1)", "[rates.sets]", "still = "),
    ('still = ["IProx"]', 'still = ["Wrist"]', "gestures.grasp_pistol.still",
     "unknown joint 'Wrist'", "[gestures.grasp_pistol]", "still = "),
    ("still = [-4.0, 0.0, 4.0]\n", "", "gestures.grasp_pistol.still",
     "no still rate set", "[gestures.grasp_pistol]", "still = "),
    ('admissible = ["grasp_pistol", "manipulation_pistol"]\n',
     'admissible = ["grasp_pistol", "manipulation_pistol"]\nstill = ["IProx"]\n',
     "gestures.PG.still", "IProx moves in this gesture", "[gestures.PG]", "still = "),
    ('TProx = { "5"', 'TProx = { "5 a"', "angles.sets.TProx.5 a", "not a valid name",
     "[angles.sets]", "TProx = "),
    ("[55.0, 76.4, 97.8]", "[55.0, 99.0, 97.8]", "angles.sets.TBase.5", "a <= b <= c",
     "[angles.sets]", "TBase = "),
    ("[55.0, 76.4, 97.8]", "[55.0, 76.4]", "angles.sets.TBase.5", "got 2 numbers",
     "[angles.sets]", "TBase = "),
    ("[55.0, 76.4, 97.8]", '{ type = "gaussmf", params = [5.0, 76.4] }',
     "angles.sets.TBase.5", "type must be trimf or trapmf", "[angles.sets]", "TBase = "),
    ("output_halfwidth = 1.0", "output_halfwidth = 1.5", "gestures.XT.code", "closer than two",
     "[gestures.XT]", "code = 502"),
    ("output_halfwidth = 1.0", "output_halfwid = 1.0", "library.output_halfwid",
     "unknown field", "[library]", "output_halfwid = "),
]  # fmt: skip


@pytest.mark.parametrize(("old", "new", "field", "problem", "table", "at"), SCHEMA_ERRORS)
def test_schema_errors_name_file_line_and_field(library_text, old, new, field, problem, table, at):
    assert old in library_text
    broken = library_text.replace(old, new, 1)
    err = _error(broken)
    assert err.source == "lib.toml"
    assert err.problem.startswith(f"{field}: ") and problem in err.problem
    assert err.line == _line_of(broken, at, after=table)
    assert str(err).startswith(f"lib.toml:{err.line}: ")


def test_error_line_points_at_the_key(library_text):
    broken = library_text.replace(
        'PProx = "45"\n\n[gestures.XR.motion]', 'PProx = "50"\n\n[gestures.XR.motion]'
    )
    err = _error(broken)
    assert err.line == _line_of(broken, 'PProx = "50"')


def test_toml_syntax_error_has_line_and_column(library_text):
    broken = library_text.replace("code = 516", "code = = 516")
    err = _error(broken)
    assert err.line == _line_of(broken, "code = = 516")
    assert err.column == len("code = =")  # the second "="
    assert "invalid TOML" in err.problem


@pytest.mark.parametrize(
    ("cut", "problem"),
    [
        ("[gestures.XR.motion]\njoints", "a manipulation gesture needs a [motion] table"),
        ("TBase = { ", "missing field 'TBase'"),
    ],
)
def test_missing_parts(library_text, cut, problem):
    start = library_text.index(cut)
    end = library_text.index("\n\n", start)
    assert problem in _error(library_text[:start] + library_text[end:]).problem


def test_motion_on_a_static_gesture_and_wrong_input_order(library_text):
    broken = library_text.replace("[gestures.grasp2.posture]",
                                  '[gestures.grasp2.motion]\njoints = [["P2", 1]]\ndof = "ZT"\n'
                                  'measured_on = "P2"\n\n[gestures.grasp2.posture]')  # fmt: skip
    assert "only manipulation gestures move" in _error(broken).problem
    lines = library_text.splitlines(keepends=True)
    i = next(k for k, ln in enumerate(lines) if ln.startswith("TBase = {"))
    swapped = "".join([*lines[:i], lines[i + 1], lines[i], *lines[i + 2 :]])
    assert "FIS input order" in _error(swapped).problem
    assert (
        "must be exactly"
        in _error(library_text.replace('"D_P2", "D_P3"', '"D_P3", "D_P2"')).problem
    )


def test_prototype_override_only_for_dont_care_joints(library_text):
    broken = library_text.replace("RProx = 175.0  # folded", "PProx = 175.0  # folded")
    assert "overrides are for don't-care joints" in _error(broken).problem


def test_missing_file_is_a_file_error(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_library(tmp_path / "none.toml")


# ---------------------------------------------------------------------- overlaps
def _grid_overlap(a: MembershipFunction, b: MembershipFunction) -> float:
    lo = min(a.params[0], b.params[0])
    hi = max(a.params[-1], b.params[-1])
    x = np.linspace(lo, hi, GRID_POINTS)
    return float(np.max(np.minimum(a(x), b(x))))


def test_overlap_of_neighbouring_table_3_2_sets():
    # Two triangles that cross on their facing flanks: h = overlap / (w1 + w2).
    a = MembershipFunction("5", "trimf", (55.0, 76.4, 97.8))
    b = MembershipFunction("45", "trimf", (91.39, 142.495, 193.6))
    h = (97.8 - 91.39) / (21.4 + 51.105)
    assert set_overlap(a, b) == pytest.approx(h, abs=EXACT)
    x, v = overlap_point(a, b)
    assert float(a(x)) == pytest.approx(v, abs=EXACT) and float(b(x)) == pytest.approx(v, abs=EXACT)
    c = MembershipFunction("90", "trimf", (187.2, 200.0, 212.8))
    assert set_overlap(a, c) == 0.0
    assert set_overlap(a, a) == 1.0


@st.composite
def _pl_sets(draw):
    kind = draw(st.sampled_from(["trimf", "trapmf"]))
    n = 3 if kind == "trimf" else 4
    pts = sorted(draw(st.lists(st.floats(-100, 100, allow_nan=False), min_size=n, max_size=n)))
    return MembershipFunction("s", kind, pts)


def _continuous(m: MembershipFunction) -> bool:
    """No shoulder: MATLAB's a == b (or c == d) set jumps from 0 to 1 at the support's edge."""
    p = m.params
    return p[0] < p[1] and p[-2] < p[-1]


@settings(max_examples=200, deadline=None)
@given(_pl_sets(), _pl_sets())
def test_exact_overlap_bounds_a_fine_grid(a, b):
    """The exact value is never below what a fine grid finds; for continuous sets it
    exceeds it by at most one grid step along the steepest flank. (With a shoulder the
    maximum can sit on a single point, which a grid misses: only the first bound holds.)"""
    exact = set_overlap(a, b)
    grid = _grid_overlap(a, b)
    assert 0.0 <= exact <= 1.0
    assert exact == set_overlap(b, a)
    assert exact >= grid - EXACT
    if _continuous(a) and _continuous(b):
        lo = min(a.params[0], b.params[0])
        hi = max(a.params[-1], b.params[-1])
        step = (hi - lo) / (GRID_POINTS - 1)
        flank = min(
            w for m in (a, b) for w in (m.params[1] - m.params[0], m.params[-1] - m.params[-2])
        )
        assert exact - grid <= step / flank + EXACT


def test_shipped_library_is_unique_in_every_state(lib):
    report = check_uniqueness(lib)
    assert report.ok
    assert report.threshold == DEFAULT_THRESHOLD
    assert report.max_shared() == pytest.approx(SHIPPED_MAX_OVERLAP, abs=1e-4)
    assert report.max_any() == pytest.approx(SHIPPED_MAX_OVERLAP, abs=1e-4)  # also across states
    assert report.witness[("standby", "formation2")].input == "MBase"
    assert report.witness[("XT", "YR")].input == "MBase"
    assert np.array_equal(report.matrix, report.matrix.T)
    assert not report.shared[NAMES.index("grasp2"), NAMES.index("grasp3")]
    assert report.shared[NAMES.index("XR"), NAMES.index("standby")]


def test_every_bound_is_attained_by_its_witness_frame(lib):
    report = check_uniqueness(lib)
    engine = lib.fis().engine()
    # Every pair can fire together at some strength except the pistol grasp with the two
    # manipulations that move the index proximal: its rate "still" is disjoint from theirs.
    disjoint = {("grasp_pistol", "YR"), ("grasp_pistol", "PG")}
    assert set(itertools.combinations(NAMES, 2)) - set(report.witness) == disjoint
    assert all(report.value(a, b) == 0.0 for a, b in disjoint)
    for (a, b), w in report.witness.items():
        x = witness_frame(lib, report, a, b)
        s = engine.set_strengths(x, on_out_of_range="ignore")[0]
        both = min(s[NAMES.index(a)], s[NAMES.index(b)])
        assert both == pytest.approx(w.value, abs=EXACT), (a, b)


def test_overlapping_library_fails_the_check(library_text):
    """XT given XR's posture: both fire on any frame where the thumb proximal moves with
    the index base (XT's rates include XR's), so the check must reject the library."""
    lib = loads_library(overlapping_library_text(library_text), source="overlap.toml")
    report = check_uniqueness(lib)
    assert not report.ok
    assert ("XR", "XT", 1.0) in report.violations
    assert report.value("XR", "XT") == 1.0
    x = witness_frame(lib, report, "XR", "XT")
    s = lib.fis().engine().set_strengths(x, on_out_of_range="ignore")[0]
    assert s[NAMES.index("XR")] == s[NAMES.index("XT")] == 1.0


def test_threshold_is_a_parameter(lib):
    assert not check_uniqueness(lib, threshold=0.05).ok  # neighbouring sets cross at ~0.1
    assert check_uniqueness(lib, threshold=SHIPPED_MAX_OVERLAP + 1e-3).ok


def test_disjoint_pair_has_no_witness(lib, library_text):
    # PG and the pistol grasp share a posture; the index rate "still" against PG's moving
    # sets keeps them apart: no shared frame.
    report = check_uniqueness(lib)
    assert report.value("grasp_pistol", "PG") == 0.0
    with pytest.raises(ValueError, match="cannot fire on the same frame"):
        witness_frame(lib, report, "PG", "grasp_pistol")
    # Without the "still" requirement the two fire together at full strength.
    loose = check_uniqueness(loads_library(library_text.replace('still = ["IProx"]\n', "")))
    assert loose.value("grasp_pistol", "PG") == 1.0 and not loose.ok


def _prototype_frame(lib, name: str, rate: float) -> np.ndarray:
    g = lib.gestures[name]
    proto = lib.prototype(name)
    x = np.zeros(len(FEATURE_NAMES))
    x[: len(ANGLE_INPUTS)] = [proto[j] for j in ANGLE_INPUTS]
    if g.motion is not None:
        for j, d in g.motion.joints:
            x[FEATURE_NAMES.index(f"D_{j}")] = d * rate
    return x


def test_rate_inputs_cover_every_rate_joint(lib):
    assert tuple(v.name for v in lib.inputs[len(ANGLE_INPUTS) :]) == RATE_INPUTS


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("octave") is None, reason="GNU Octave is not installed")
def test_shipped_fis_against_octave(lib, tmp_path):
    """The checked-in .fis, read and evaluated by Octave's fuzzy-logic-toolkit (an
    independent readfis/evalfis), gives our engine's outputs on prototypes and on witness
    frames, where two sets fire and the centroid is a blend. (Octave takes about 0.7 s
    per frame on this system, hence a few chosen frames.)"""
    if subprocess.run(["octave", "--no-gui", "--quiet", "--eval", "pkg load fuzzy-logic-toolkit"],
                      capture_output=True, timeout=120).returncode != 0:  # fmt: skip
        pytest.skip("Octave's fuzzy-logic-toolkit is not installed")
    report = check_uniqueness(lib)
    frames = [_prototype_frame(lib, n, rate=120.0) for n in OCTAVE_PROTOTYPES]
    frames += [witness_frame(lib, report, a, b) for a, b in OCTAVE_WITNESSES]
    X = np.array(frames)  # (8, 22), every input inside its range, some rule fires on each
    np.savetxt(tmp_path / "x.txt", X, fmt="%.17g")
    script = tmp_path / "run.m"
    script.write_text(
        "pkg load fuzzy-logic-toolkit\n"
        f"fis = readfis('{SHIPPED_FIS}');\n"
        f"y = evalfis(load('{tmp_path / 'x.txt'}'), fis);\n"
        f"fid = fopen('{tmp_path / 'y.txt'}', 'w'); fprintf(fid, '%.17g\\n', y); fclose(fid);\n"
    )
    subprocess.run(["octave", "--no-gui", "--quiet", str(script)], capture_output=True,
                   timeout=300, check=False)  # fmt: skip
    octave = np.loadtxt(tmp_path / "y.txt")
    ours = lib.fis().evaluate(X)[:, 0]
    assert octave.shape == ours.shape
    assert np.max(np.abs(octave - ours)) <= OCTAVE_ATOL
    assert not np.isin(np.round(ours[len(OCTAVE_PROTOTYPES) :], 6), list(CODES.values())).all()
