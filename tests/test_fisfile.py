"""The .fis reader and writer: golden files, quirks, errors with lines, round trips, fuzzing."""

from __future__ import annotations

import dataclasses
import string
import warnings
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from handyman.core.fuzzy import FIS, MembershipFunction, Rule, Variable
from handyman.core.fuzzy.fisfile import dumps_fis, load_fis, loads_fis, save_fis
from handyman.errors import FisFormatError, FisFormatWarning

DATA = Path(__file__).parent / "data" / "fis"
TIPPER_TEXT = (DATA / "tipper.fis").read_text()
# Line numbers in tipper.fis that the error tests point at:
#  2 Name   3 Type   5 NumInputs   7 NumRules   8 AndMethod   12 DefuzzMethod
#  14 [Input1]  15 Name='service'  16 Range  17 NumMFs=3  18-20 MF1..MF3
#  22 [Input2]  23 Name='food'  25 NumMFs=2  26-27 MF1..MF2
#  29 [Output1]  30 Name='tip'  31 Range  33-35 MF1..MF3   37 [Rules]  38-40 rules


def tipper() -> FIS:
    return load_fis(DATA / "tipper.fis")


def tipper_text(old: str = "", new: str = "") -> str:
    """tipper.fis with the first ``old`` replaced by ``new``."""
    if old:
        assert old in TIPPER_TEXT, old
    return TIPPER_TEXT.replace(old, new, 1) if old else TIPPER_TEXT


# ---------------------------------------------------------------------- golden files
def test_tipper_fields():
    fis = tipper()
    assert (fis.name, fis.type, fis.version) == ("tipper", "mamdani", "2.0")
    assert (fis.and_method, fis.or_method, fis.imp_method, fis.agg_method) == (
        "min",
        "max",
        "min",
        "max",
    )
    assert fis.defuzz_method == "centroid"
    assert fis.input_names == ("service", "food")
    assert fis.inputs[0].mfs[0] == MembershipFunction("poor", "gaussmf", (1.5, 0.0))
    assert fis.inputs[1].mfs[1] == MembershipFunction("delicious", "trapmf", (7, 9, 10, 10))
    assert fis.outputs[0].range == (0.0, 30.0)
    assert fis.rules == (
        Rule((1, 1), (1,), 1.0, 2),
        Rule((2, 0), (2,), 1.0, 1),
        Rule((3, 2), (3,), 1.0, 2),
    )


@pytest.mark.parametrize("name", ["tipper.fis", "sugeno.fis", "skfuzzy155.fis"])
def test_files_in_our_layout_rewrite_byte_identical(name):
    text = (DATA / name).read_text()
    assert dumps_fis(loads_fis(text)) == text


def test_old_layout_equals_current():
    old = load_fis(DATA / "tipper_old.fis")
    assert old.version == ""
    assert dataclasses.replace(old, version="2.0") == tipper()


def test_fuzzylite_export_loads():
    # Written by `fuzzylite -i tipper.fis -if fis -o tipper_fuzzylite.fis -of fis` (6.0):
    # '#' header, Version=6.0, 3 decimals, codes as floats, blank before the rule comma.
    fl = load_fis(DATA / "tipper_fuzzylite.fis")
    assert fl.version == "6.0"
    assert dataclasses.replace(fl, version="2.0") == tipper()


def test_sugeno_file():
    fis = load_fis(DATA / "sugeno.fis")
    assert fis.type == "sugeno"
    assert fis.outputs[0].mfs[1] == MembershipFunction("average", "linear", (0.5, 0.5, 10))
    assert fis.rules[1].weight == 0.5


def test_stale_keys_warn_with_file_and_line():
    path = DATA / "stale_keys.fis"
    with pytest.warns(FisFormatWarning) as record:
        fis = load_fis(path)
    messages = [str(w.message) for w in record]
    assert messages[0].startswith(f"{path}:17: ignoring the key 'Enabled'")
    assert [m.split(":")[1] for m in messages] == ["17", "19", "27", "29", "30"]
    assert (fis.and_method, fis.or_method, fis.version) == ("", "", "5.0")
    assert fis.rules[0] == Rule((1,), (3,), 1.0, 1)


# ---------------------------------------------------------------------- quirks
def test_crlf_bom_and_cr_only_line_ends():
    crlf = "\ufeff" + TIPPER_TEXT.replace("\n", "\r\n")
    assert loads_fis(crlf) == tipper()
    assert loads_fis(TIPPER_TEXT.replace("\n", "\r")) == tipper()


def test_utf8_bom_file(tmp_path):
    path = tmp_path / "bom.fis"
    path.write_bytes(b"\xef\xbb\xbf" + TIPPER_TEXT.encode())
    assert load_fis(path) == tipper()


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ("Name='tipper'", "Name = 'tipper'"),  # blanks around '='
        ("Name='tipper'", "  Name='tipper'   % the name"),  # indent, trailing comment
        ("[System]", "% a comment line\n# another\n[System]"),
        ("[Input1]", "\n\n   \n[ Input1 ]"),  # blank lines, blanks inside the header
        ("[1.5 0]", "[1.5 0 0 0]"),  # zero padding to four
        ("[1.5 0]", "[1.5, 0]"),  # commas between parameters
        ("[1.5 0]", "[1.50000 0.]"),  # trailing zeros, bare point
        ("[1.5 0]", "[1.5 0.0e-016]"),  # three-digit exponent (MATLAB on Windows)
        ("[0 10]", "[ 0.000e0  1e1 ]"),
        ("1 1, 1 (1) : 2", "1.000 1.000 , 1.000 (1.000) : 2   "),  # fuzzylite style
        ("1 1, 1 (1) : 2", "1 1,1(1):2"),  # no blanks at all
        ("Version=2.0", ""),  # old layout
        ("Version=2.0", "Version=6.0"),
        ("NumRules=3", "NumRules = 3 % three rules"),
    ],
)
def test_quirks_are_accepted(old, new):
    fis = loads_fis(tipper_text(old, new))
    assert dataclasses.replace(fis, version="2.0") == tipper()


def test_percent_inside_quotes_is_not_a_comment():
    fis = loads_fis(tipper_text("Name='service'", "Name='service%'"))
    assert fis.inputs[0].name == "service%"


def test_empty_method_is_legal_when_unused():
    # Rule 2 is the only AND rule and has one antecedent, so AndMethod is never applied.
    fis = loads_fis(tipper_text("AndMethod='min'", "AndMethod=''"))
    assert fis.and_method == ""


def test_nonzero_padding_warns():
    with pytest.warns(FisFormatWarning, match=r"x\.fis:33: .*ignoring the non-zero padding"):
        fis = loads_fis(tipper_text("[0 5 10]", "[0 5 10 7]"), source="x.fis")
    assert fis.outputs[0].mfs[0].params == (0.0, 5.0, 10.0)


def test_negative_codes_and_weights():
    fis = loads_fis(tipper_text("2 0, 2 (1) : 1", "-2 1, 2 (0.25) : 1"))
    assert fis.rules[1] == Rule((-2, 1), (2,), 0.25, 1)


# ---------------------------------------------------------------------- errors
ERROR_CASES = [
    # (old, new, line, fragment of the problem)
    ("'gaussmf',[1.5 5]", "'foomf',[1.5 5]", 19, "unknown membership function type 'foomf'"),
    ("[1.5 0]", "[1.5]", 18, "gaussmf takes 2 parameters, got 1"),
    ("[1.5 0]", "[1.5 0 0 0 0]", 18, "got 5 (old files pad to 4, never more)"),
    ("[0 5 10]", "[10 5 0]", 33, "trimf needs a <= b <= c"),
    ("[7 9 10 10]", "[7 9 8 10]", 27, "trapmf needs a <= b <= c <= d"),
    ("[1.5 10]", "[0 10]", 20, "gaussmf sigma must not be 0"),
    ("3 2, 3 (1) : 2", "3 3, 3 (1) : 2", 40, "input 'food' has 2 MFs, rule names MF 3"),
    ("3 2, 3 (1) : 2", "3 2, 4 (1) : 2", 40, "output 'tip' has 3 MFs, rule names MF 4"),
    ("3 2, 3 (1) : 2", "3 -4, 3 (1) : 2", 40, "rule names MF -4"),
    ("NumRules=3", "NumRules=4", 7, "NumRules=4 but the [Rules] section (line 37) has 3 rules"),
    ("NumRules=3", "NumRules=2", 40, "NumRules=2 (line 7) but this is rule 3"),
    ("NumInputs=2", "NumInputs=3", 5, "NumInputs=3 but there is no [Input3] section"),
    ("NumInputs=2", "NumInputs=1", 22, "[Input2] found but NumInputs=1 (line 5)"),
    ("NumOutputs=1", "NumOutputs=0", 29, "[Output1] found but NumOutputs=0"),
    ("NumMFs=2", "NumMFs=3", 25, "[Input2]: NumMFs=3 but there is no MF3= line"),
    ("NumMFs=2", "NumMFs=1", 27, "[Input2]: MF2 is MF line 2 but NumMFs=1 (line 25)"),
    ("NumMFs=3", "NumMFs=x", 17, "NumMFs must be a non-negative integer, got 'x'"),
    ("Range=[0 10]", "Range=[10 0]", 16, "range must be [lo hi] with lo < hi"),
    ("Range=[0 10]", "Range=[5 5]", 16, "range must be [lo hi]"),
    ("Range=[0 10]", "Range=[0 10 20]", 16, "Range must be [lo hi], got 3 numbers"),
    ("Range=[0 10]", "Range=0 10", 16, "Range must be a list like [1 2 3]"),
    ("Range=[0 10]", "Range=[0 1e999]", 16, "'1e999' is out of the floating-point range"),
    ("[1.5 0]", "[1.5 zero]", 18, "'zero' is not a number"),
    ("Name='tip'", "", 29, "[Output1] has no Name= line"),
    ("Name='tip'", "Name=''", 30, "variable has an empty name"),
    ("DefuzzMethod='centroid'", "", 1, "[System] has no DefuzzMethod= line"),
    ("Name='tipper'", "Name=tipper", 2, "Name must be a quoted string"),
    ("Type='mamdani'", "Type='tsk'", 3, "Type must be 'mamdani' or 'sugeno', got 'tsk'"),
    ("OrMethod='max'", "OrMethod='maximum'", 9, "OrMethod 'maximum' is not supported"),
    ("OrMethod='max'", "OrMethod=''", 9, "OrMethod '' is not supported"),
    ("DefuzzMethod='centroid'", "DefuzzMethod='wtaver'", 12, "'wtaver' is not valid for a"),
    ("Name='food'", "Name='service'", 23, "duplicate input names ['service']: two inputs"),
    ("MF3='generous'", "MF3='cheap'", 35, "output 'tip': duplicate MF name 'cheap'"),
    ("NumMFs=3\n", "NumMFs=3\nNumMFs=3\n", 18, "duplicate key 'NumMFs' (first at line 17)"),
    ("1 1, 1 (1) : 2", "1.2 1, 1 (1) : 2", 38, "hedges (.05 somewhat, .2 very, ...) are not"),
    ("1 1, 1 (1) : 2", "1 1, 1 (1) : 3", 38, "connection must be 1 (AND) or 2 (OR), got 3"),
    ("1 1, 1 (1) : 2", "1 1, 1 (1.5) : 2", 38, "rule weight must be in [0, 1], got 1.5"),
    ("1 1, 1 (1) : 2", "0 0, 1 (1) : 2", 38, "rule has no premise"),
    ("1 1, 1 (1) : 2", "1 1, 1 (1)", 38, "rule 1: expected 5 numbers"),
    ("1 1, 1 (1) : 2", "1 1 1, 1 (1) : 2", 38, "got 6"),
    ("1 1, 1 (1) : 2", "1 x, 1 (1) : 2", 38, "rule 1: 'x' is not a number"),
    ("[Input2]", "[Input1]", 22, "duplicate section '[Input1]' (first at line 14)"),
    ("[Input2]", "[Input0]", 22, "numbering starts at 1"),
    ("[Input2]", "[Variable2]", 22, "unknown section '[Variable2]'"),
    ("[Rules]", "[Rules]\n[System]", 38, "duplicate section '[System]' (first at line 1)"),
    ("[Rules]\n", "", 37, "[Output1]: expected Key=value, got '1 1, 1 (1) : 2'"),
    ("NumMFs=2", "NumMF=2", 25, "unknown key 'NumMF'"),
    ("MF1='rancid':'trapmf',[0 0 1 3]", "MF1='rancid':trapmf,[0 0 1 3]", 26, "expected MFk="),
    ("[System]", "[Input1]", 1, "the file must start with [System], not '[Input1]'"),
    ("[System]", "tipper", 1, "expected the [System] section header, got 'tipper'"),
]


@pytest.mark.parametrize(("old", "new", "line", "fragment"), ERROR_CASES)
def test_errors_name_file_line_and_problem(old, new, line, fragment):
    with pytest.raises(FisFormatError) as info:
        loads_fis(tipper_text(old, new), source="bad.fis")
    err = info.value
    assert (err.source, err.line) == ("bad.fis", line), str(err)
    assert fragment in err.problem
    assert str(err).startswith(f"bad.fis:{line}: ")


def test_sugeno_specific_errors():
    sugeno = (DATA / "sugeno.fis").read_text()
    cases = [
        ("'linear',[0.5 0.5 10]", "'linear',[0.5 10]", 34, "linear takes 3 parameters here"),
        ("'constant',[5]", "'constant',[5 0]", 33, "constant takes 1 parameters here"),
        ("'constant',[5]", "'trimf',[0 5 10]", 33, "must be 'constant' or 'linear'"),
        ("3 2, 3 (1) : 2", "3 2, -3 (1) : 2", 40, "Sugeno consequent cannot be negated"),
        ("DefuzzMethod='wtaver'", "DefuzzMethod='centroid'", 12, "not valid for a sugeno"),
    ]
    for old, new, line, fragment in cases:
        with pytest.raises(FisFormatError) as info:
            loads_fis(sugeno.replace(old, new, 1), source="s.fis")
        assert info.value.line == line, (old, str(info.value))
        assert fragment in info.value.problem
    with pytest.raises(FisFormatError, match=r"m\.fis:33: .*constant is a Sugeno output type"):
        loads_fis(tipper_text("'trimf',[0 5 10]", "'constant',[5]"), source="m.fis")
    with pytest.raises(FisFormatError, match=r"m\.fis:18: .*only valid for Sugeno outputs"):
        loads_fis(tipper_text("'gaussmf',[1.5 0]", "'constant',[5]"), source="m.fis")


@pytest.mark.parametrize(
    ("text", "line", "fragment"),
    [
        ("", None, "empty file"),
        ("% only a comment\n\n# and another\n", None, "empty file"),
        ("hello world\n", 1, "this is not a .fis file"),
        ("[System]\nName='x'\n", 1, "[System] has no Type= line"),
        ("\n\n[System]\x00\x01\x02", 3, "binary data"),
    ],
)
def test_not_a_fis(text, line, fragment):
    with pytest.raises(FisFormatError) as info:
        loads_fis(text, source="t.fis")
    assert info.value.line == line
    assert fragment in info.value.problem


def test_binary_file_names_file_and_line(tmp_path):
    path = tmp_path / "garbage.fis"
    path.write_bytes(b"[System]\nName='x'\n\xff\xfe\x00garbage")
    with pytest.raises(FisFormatError) as info:
        load_fis(path)
    assert (info.value.source, info.value.line) == (str(path), 3)
    assert "not UTF-8 text (byte 0xff)" in info.value.problem


def test_missing_rules_section():
    text = tipper_text("\n[Rules]\n1 1, 1 (1) : 2\n2 0, 2 (1) : 1\n3 2, 3 (1) : 2\n", "\n")
    with pytest.raises(FisFormatError, match=r"<string>:7: NumRules=3 but there is no \[Rules\]"):
        loads_fis(text)


# ---------------------------------------------------------------------- writer
def test_writer_layout_matches_matlab_key_order():
    lines = dumps_fis(tipper()).splitlines()
    assert lines[:12] == TIPPER_TEXT.splitlines()[:12]
    assert lines[3] == "Version=2.0"  # Octave 0.4.6 requires it third, after Name and Type


def test_writer_uses_repr_for_non_integral_floats():
    out = Variable("tip", (0.1, 30.5), (MembershipFunction("a", "trimf", (2e-7, 1 / 3, 29)),))
    fis = dataclasses.replace(tipper(), outputs=(out,), rules=(Rule((1, 1), (1,), 1 / 3, 2),))
    text = dumps_fis(fis)
    assert "Range=[0.1 30.5]" in text
    assert "MF1='a':'trimf',[2e-07 0.3333333333333333 29]" in text
    assert "1 1, 1 (0.3333333333333333) : 2" in text
    assert loads_fis(text) == fis


@pytest.mark.parametrize("bad", ["it's", 'say"hi"', "50%", "a=b", "x:y", "p,q", "[a]", "a\tb"])
def test_writer_refuses_names_readers_cannot_read(bad):
    base = dataclasses.replace(tipper(), rules=())
    service = base.inputs[0]
    bad_label = dataclasses.replace(service, mfs=(MembershipFunction(bad, "gaussmf", (1, 0)),))
    with pytest.raises(FisFormatError, match="cannot write MF label"):
        dumps_fis(dataclasses.replace(base, inputs=(bad_label, base.inputs[1])))
    bad_input = dataclasses.replace(service, name=bad)
    with pytest.raises(FisFormatError, match="cannot write input name"):
        dumps_fis(dataclasses.replace(base, inputs=(bad_input, base.inputs[1])))
    if bad:  # the FIS name may be empty
        with pytest.raises(FisFormatError, match="cannot write FIS name"):
            dumps_fis(dataclasses.replace(base, name=bad))


def test_reader_accepts_labels_with_blanks():
    fis = loads_fis(tipper_text("'poor'", "'very poor'"))
    assert fis.inputs[0].mfs[0].name == "very poor"


def test_save_fis_writes_lf_utf8(tmp_path):
    path = tmp_path / "out.fis"
    save_fis(tipper(), path)
    assert path.read_bytes() == TIPPER_TEXT.encode()


# ---------------------------------------------------------------------- round trips
NAME = st.text(string.ascii_letters + string.digits + "_-.", min_size=1, max_size=8)
FLOAT = st.floats(allow_nan=False, allow_infinity=False, width=64)
SMALL = st.floats(-1e6, 1e6, allow_nan=False)
NONZERO = FLOAT.filter(lambda v: v != 0)


@st.composite
def mf_params(draw, mf_type, n_inputs):
    if mf_type == "constant":
        return (draw(FLOAT),)
    if mf_type == "linear":
        return tuple(draw(st.lists(FLOAT, min_size=n_inputs + 1, max_size=n_inputs + 1)))
    if mf_type in ("trimf", "trapmf"):
        k = 3 if mf_type == "trimf" else 4
        return tuple(sorted(draw(st.lists(FLOAT, min_size=k, max_size=k))))
    if mf_type == "gaussmf":
        return (draw(NONZERO), draw(FLOAT))
    if mf_type == "gauss2mf":
        return (draw(NONZERO), draw(FLOAT), draw(NONZERO), draw(FLOAT))
    if mf_type == "gbellmf":
        return (draw(NONZERO), draw(FLOAT), draw(FLOAT))
    k = {"sigmf": 2, "smf": 2, "zmf": 2}.get(mf_type, 4)
    return tuple(draw(st.lists(FLOAT, min_size=k, max_size=k)))


INPUT_TYPES = ["trimf", "trapmf", "gaussmf", "gauss2mf", "gbellmf", "sigmf", "dsigmf",
               "psigmf", "smf", "zmf", "pimf"]  # fmt: skip


@st.composite
def variables(draw, n, types, n_inputs, used_names, min_mfs=0):
    out = []
    for _ in range(n):
        name = draw(NAME.filter(lambda s: s not in used_names))
        used_names.add(name)
        lo, hi = sorted(draw(st.lists(FLOAT, min_size=2, max_size=2, unique=True)))
        labels = draw(st.lists(NAME, min_size=min_mfs, max_size=4, unique=True))
        mfs = []
        for label in labels:
            t = draw(st.sampled_from(types))
            mfs.append(MembershipFunction(label, t, draw(mf_params(t, n_inputs))))
        out.append(Variable(name, (lo, hi), tuple(mfs)))
    return tuple(out)


@st.composite
def systems(draw):
    fis_type = draw(st.sampled_from(["mamdani", "sugeno"]))
    m = draw(st.integers(1, 4))
    n = draw(st.integers(1, 2))
    used: set[str] = set()
    inputs = draw(variables(m, INPUT_TYPES, m, used, min_mfs=1))
    out_types = ["constant", "linear"] if fis_type == "sugeno" else INPUT_TYPES
    outputs = draw(variables(n, out_types, m, used))
    rules = []
    for _ in range(draw(st.integers(0, 5))):
        ante = tuple(draw(st.integers(-len(v.mfs), len(v.mfs))) for v in inputs)
        if not any(ante):
            continue  # a rule needs a premise
        low = 0 if fis_type == "sugeno" else -1
        cons = tuple(draw(st.integers(low * len(v.mfs), len(v.mfs))) for v in outputs)
        weight = draw(st.floats(0, 1))
        rules.append(Rule(ante, cons, weight, draw(st.sampled_from([1, 2]))))
    defuzz = ("wtaver", "wtsum") if fis_type == "sugeno" else ("centroid", "bisector", "mom")
    try:
        return FIS(
            name=draw(NAME | st.just("")),
            inputs=inputs,
            outputs=outputs,
            rules=tuple(rules),
            type=fis_type,
            and_method=draw(st.sampled_from(["min", "prod", ""])),
            or_method=draw(st.sampled_from(["max", "probor", ""])),
            imp_method=draw(st.sampled_from(["min", "prod"])),
            agg_method=draw(st.sampled_from(["max", "probor", "sum"])),
            defuzz_method=draw(st.sampled_from(defuzz)),
        )
    except FisFormatError:
        assume(False)
        raise


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(systems())
def test_round_trip(fis):
    text = dumps_fis(fis)
    back = loads_fis(text)
    assert back == fis
    assert dumps_fis(back) == text


# ---------------------------------------------------------------------- fuzzing
def _parse_or_format_error(text: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FisFormatWarning)
        try:
            result = loads_fis(text, source="fuzz.fis")
        except FisFormatError as exc:
            assert exc.source == "fuzz.fis"
            assert exc.line is None or exc.line >= 1
            return
    assert isinstance(result, FIS)


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=400))
def test_random_text_only_raises_format_error(text):
    _parse_or_format_error(text)


@settings(max_examples=300, deadline=None)
@given(
    st.text(alphabet="[]SystemInputOutputRulesNameTypeNumMFs='=:,()%#0123456789.-\n ", max_size=400)
)
def test_random_fis_like_text_only_raises_format_error(text):
    _parse_or_format_error("[System]\n" + text)


MUTATIONS = ("delete", "duplicate", "swap", "insert", "replace_token")


@settings(max_examples=400, deadline=None)
@given(st.data())
def test_mutated_file_only_raises_format_error(data):
    source = data.draw(st.sampled_from(["tipper.fis", "sugeno.fis", "tipper_old.fis"]))
    lines = (DATA / source).read_text().split("\n")
    for _ in range(data.draw(st.integers(1, 4))):
        kind = data.draw(st.sampled_from(MUTATIONS))
        i = data.draw(st.integers(0, len(lines) - 1))
        if kind == "delete" and len(lines) > 1:
            del lines[i]
        elif kind == "duplicate":
            lines.insert(i, lines[i])
        elif kind == "swap":
            j = data.draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
        elif kind == "insert":
            junk = data.draw(st.text(max_size=12))
            at = data.draw(st.integers(0, len(lines[i])))
            lines[i] = lines[i][:at] + junk + lines[i][at:]
        else:
            tokens = lines[i].replace(",", " , ").split(" ")
            k = data.draw(st.integers(0, len(tokens) - 1))
            tokens[k] = data.draw(
                st.sampled_from(["", "0", "-1", "99", "1.5", "nan", "1e400", "'x'"])
            )
            lines[i] = " ".join(tokens)
    _parse_or_format_error("\n".join(lines))


@settings(max_examples=100, deadline=None)
@given(st.binary(max_size=300))
def test_random_bytes_only_raise_format_error(tmp_path_factory, blob):
    path = tmp_path_factory.mktemp("fuzz") / "blob.fis"
    path.write_bytes(blob)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FisFormatWarning)
        try:
            load_fis(path)
        except FisFormatError as exc:
            assert exc.source == str(path)


# ---------------------------------------------------------------------- what MATLAB accepts
# One file per case under tests/data/fis/matlab/, written for it; the live Octave
# cross-checks of the ones Octave can read are in tests/test_octave_golden.py.
MATLAB = DATA / "matlab"


def test_an_input_and_an_output_may_share_a_name():
    fis = load_fis(MATLAB / "same_name.fis")  # input 2 and output 1 are both 'power'
    assert (fis.input_names, fis.output_names) == (("error", "power"), ("power",))
    assert loads_fis(dumps_fis(fis)) == fis
    # Two inputs (or two outputs) with one name are still refused, and the message says
    # which kind clashes.
    text = (MATLAB / "same_name.fis").read_text().replace("Name='error'", "Name='power'")
    with pytest.raises(FisFormatError) as info:
        loads_fis(text, source="x.fis")
    assert (info.value.line, info.value.problem) == (
        24,
        "duplicate input names ['power']: two inputs cannot share a name "
        "(an input and an output can)",
    )


def test_mf_lines_are_read_by_position_with_a_warning_where_the_key_disagrees():
    path = MATLAB / "repeated_mf_key.fis"  # MF1= MF2= MF2= in both variables
    with pytest.warns(FisFormatWarning) as record:
        fis = load_fis(path)
    assert [str(w.message) for w in record] == [
        f"{path}:20: [Input1]: MF2 is MF line 3; read as MF3, by position, as MATLAB does",
        f"{path}:28: [Output1]: MF2 is MF line 3; read as MF3, by position, as MATLAB does",
    ]
    assert [m.name for m in fis.inputs[0].mfs] == ["left", "center", "right"]
    assert [m.name for m in fis.outputs[0].mfs] == ["push", "none", "pull"]
    # Out of order is the same: by position, not by the number.
    poor, good = "MF1='poor':'gaussmf',[1.5 0]", "MF2='good':'gaussmf',[1.5 5]"
    swapped = TIPPER_TEXT.replace(f"{poor}\n{good}", f"{good}\n{poor}")
    with pytest.warns(FisFormatWarning) as record:
        fis = loads_fis(swapped, source="t.fis")
    assert [str(w.message)[:40] for w in record] == [
        "t.fis:18: [Input1]: MF2 is MF line 1; re",
        "t.fis:19: [Input1]: MF1 is MF line 2; re",
    ]
    assert [m.name for m in fis.inputs[0].mfs] == ["good", "poor", "excellent"]


def test_names_with_trailing_blanks_are_kept():
    fis = load_fis(MATLAB / "trailing_blank.fis")
    assert fis.input_names == ("User ", "score")
    with pytest.warns(FisFormatWarning, match="<string>:15: input name 'User ' contains a blank"):
        assert loads_fis(dumps_fis(fis)) == fis


def test_windows_1252_labels_are_read_with_a_warning():
    path = MATLAB / "latin1.fis"
    assert b"k\xfchl" in path.read_bytes()  # Windows-1252, not UTF-8
    with pytest.warns(FisFormatWarning) as record:
        fis = load_fis(path)
    assert [str(w.message) for w in record] == [
        f"{path}:3: not UTF-8 (byte 0xf6); read as Windows-1252 (Latin-1), as MATLAB on "
        "Windows writes it"
    ]
    assert (fis.name, fis.inputs[0].mfs[0].name, fis.output_names) == (
        "Grösse",
        "kühl",
        ("Lüfter",),
    )


def test_bytes_that_are_neither_utf8_nor_windows_1252_are_an_error(tmp_path):
    path = tmp_path / "x.fis"
    path.write_bytes(TIPPER_TEXT.replace("'tip'", "'t\x81p'").encode("latin-1"))
    with pytest.raises(FisFormatError) as info:
        load_fis(path)
    assert (info.value.line, info.value.problem) == (
        30,
        "not UTF-8 text (byte 0x81), nor Windows-1252 text: not a .fis file, or one saved "
        "in another encoding (re-save it as UTF-8)",
    )


def test_names_with_blanks_are_written_with_a_warning_that_octave_cannot_read_them():
    fis = load_fis(MATLAB / "blank_names.fis")
    with pytest.warns(FisFormatWarning) as record:
        text = dumps_fis(fis, target="out.fis")
    octave = "MATLAB's readfis reads it, GNU Octave's readfis cannot (it splits names on blanks)"
    assert [str(w.message) for w in record] == [
        f"out.fis:2: FIS name 'room climate' contains a blank: {octave}",
        f"out.fis:15: input name 'room temperature' contains a blank: {octave}",
        f"out.fis:18: MF label 'too cold' of input 'room temperature' contains a blank: {octave}",
        f"out.fis:19: MF label 'just right' of input 'room temperature' contains a blank: {octave}",
        f"out.fis:22: output name 'heater power' contains a blank: {octave}",
        f"out.fis:26: MF label 'full on' of output 'heater power' contains a blank: {octave}",
    ]
    lines = text.splitlines()
    assert (lines[1], lines[14], lines[17]) == (
        "Name='room climate'",
        "Name='room temperature'",
        "MF1='too cold':'trapmf',[-1 0 15 25]",
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FisFormatWarning)
        assert loads_fis(text) == fis


def test_the_most_fundamental_problem_is_reported_first():
    # Type='tsukamoto' on line 5 and an unknown MF type on line 28: the Type first.
    path = MATLAB / "fundamental_first.fis"
    with pytest.raises(FisFormatError) as info:
        load_fis(path)
    assert (info.value.line, info.value.problem) == (
        5,
        "Type must be 'mamdani' or 'sugeno', got 'tsukamoto'",
    )
    fixed = path.read_text().replace("'tsukamoto'", "'mamdani'")
    with pytest.raises(FisFormatError, match="unknown membership function type 'foomf'") as info:
        loads_fis(fixed)
    assert info.value.line == 28
    # So is an unknown method, before any variable.
    with pytest.raises(FisFormatError) as info:
        loads_fis(fixed.replace("OrMethod='max'", "OrMethod='maximum'"))
    assert (info.value.line, info.value.problem) == (
        8,
        "OrMethod 'maximum' is not supported (valid: max, probor)",
    )
