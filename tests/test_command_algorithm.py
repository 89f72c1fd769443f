"""The original command algorithm (thesis eq. 1): patterns, weights, ties, and its drift
against the fuzzy recogniser on the same virtual-operator frames."""

from __future__ import annotations

import numpy as np
import pytest

from handyman.core.features import ANGLE_INPUTS, FEATURE_NAMES, compute_features
from handyman.core.recognizers.command import CommandRecognizer, classify_rates, rate_patterns
from handyman.core.recognizers.fuzzy import FuzzyRecognizer
from handyman.sim.operator import DESIGN_SUBJECTS, simulate
from handyman.sim.scenarios import resolve_scenario

THRESHOLD = 4.0  # counts/s: the shipped library's slowest moving rate set, the default threshold
SEED = 5
DRIFT_MIN = 0.005  # the baseline reports another manipulation on at least 0.5 % of frames
FUZZY_DRIFT_MAX = 5e-4  # the fuzzy recogniser on at most 0.05 % (measured: 13 of 56,045, 0.02 %:
# subject 4's pause after a YR extension that leaves IProx at 47, below YR's "45" and in XR's
# "5", while TProx still reads 7-14 counts/s; docs/gestures.md, "Limits")


@pytest.fixture(scope="module")
def cmd(lib):
    return CommandRecognizer(lib, prepare=False)


def _rates(**rates: float) -> np.ndarray:
    """A frame whose angles fire no posture set, with the rates given (counts/s)."""
    x = np.zeros(len(FEATURE_NAMES))
    x[: len(ANGLE_INPUTS)] = 1.0  # below every angle set: no posture rule can fire
    for joint, value in rates.items():
        x[FEATURE_NAMES.index(f"D_{joint}")] = value
    return x


def test_patterns_from_the_library(lib):
    pats = {f"{p.gesture}{'+' if p.sign > 0 else '-'}": p for p in rate_patterns(lib)}
    assert len(pats) == 14  # six DoF and the pistol grip, each way
    xr = pats["XR+"]
    assert (xr.positive, xr.negative) == (("TProx",), ())
    assert xr.still == ("TBase", "IBase", "IProx", "MBase", "P2", "P3")
    yr = pats["YR-"]
    assert (yr.positive, yr.negative) == (("IProx",), ("TBase",))
    assert pats["XT+"].still == ("P2", "P3")  # XT moves all other tested joints
    assert str(pats["ZT-"]) == "ZT-: P={} N={P2} Z={TBase,TProx,IBase,IProx,MBase,P3}"


def test_classify_rates_threshold():
    F = np.array([_rates(TBase=60, TProx=-60, IBase=40, P3=-50.0)])
    c = classify_rates(F, 50.0)
    assert c.shape == (1, 12)
    assert c[0, :4].tolist() == [1, -1, 0, 0]
    assert c[0, -1] == 0  # |rate| must exceed the threshold
    per_joint = np.full(12, 70.0)
    assert classify_rates(F, per_joint)[0, :2].tolist() == [0, 0]


def test_weight_function(lib, cmd):
    idx = {f"{p.gesture}{'+' if p.sign > 0 else '-'}": i for i, p in enumerate(cmd.patterns)}
    fw = cmd.weights(np.array([_rates(TProx=150.0), _rates(TProx=150.0, P2=150.0),
                               _rates(TBase=150.0, IProx=-150.0)]))  # fmt: skip
    assert fw[0, idx["XR+"]] == 1 and fw[0, idx["XR-"]] == -1
    assert fw[0, idx["XT+"]] == 1  # P={TProx, IBase}: the still IBase costs nothing
    assert fw[0, idx["ZT+"]] == -1  # TProx is expected still for ZT
    assert fw[1, idx["XR+"]] == 0  # +1 for TProx, -1 for the moving P2
    assert fw[2, idx["YR+"]] == 2
    assert fw[2, idx["PG-"]] == 0  # IProx negative (+1), TBase expected still (-1)


def test_ties_take_the_first_maximum_like_matlab(lib, cmd):
    r = cmd.step(_rates(TProx=150.0), "manipulation3")
    assert r.gesture == "XR" and r.ambiguous  # XR and XT both weigh 1; XR comes first
    assert r.strengths["XR"] == 1 and r.strengths["XT"] == 1
    assert r.output == 500.0
    strict = CommandRecognizer(lib, on_tie="none", prepare=False)
    assert strict.step(_rates(TProx=150.0), "manipulation3").gesture is None
    assert cmd.step(_rates(TProx=150.0, IBase=150.0), "manipulation3").gesture == "XT"


def test_min_weight_and_admissibility(lib, cmd):
    assert cmd.step(_rates(TProx=150.0, P2=150.0), "manipulation3").gesture is None  # fw 0
    lenient = CommandRecognizer(lib, min_weight=0, prepare=False)
    r = lenient.step(_rates(TProx=150.0, P2=150.0), "manipulation3")
    assert (r.gesture, r.ambiguous) == ("XR", True)  # weight 0 counts now: XR ties XT, first
    # PG's pattern in a 3-finger state: PG is not admissible, YR- (IProx up) is.
    assert cmd.step(_rates(IProx=150.0), "manipulation3").gesture == "YR"
    assert cmd.step(_rates(IProx=150.0), "manipulation_pistol").gesture == "PG"
    assert cmd.step(_rates(P3=150.0), "standby").gesture is None  # no manipulation there


def test_static_gestures_use_the_posture_rules(lib, cmd):
    for name, g in lib.gestures.items():
        if g.motion is not None:
            continue
        proto = lib.prototype(name)
        x = np.zeros(len(FEATURE_NAMES))
        x[: len(ANGLE_INPUTS)] = [proto[j] for j in ANGLE_INPUTS]
        r = cmd.step(x, g.admissible[-1])
        assert r.gesture == name and r.output == g.code
        assert r.strengths[name] == 1.0


def test_default_threshold_is_the_library_motion_threshold(cmd):
    assert cmd.threshold == THRESHOLD
    with pytest.raises(ValueError):
        CommandRecognizer(cmd.library, threshold=-1.0, prepare=False)
    with pytest.raises(ValueError):
        CommandRecognizer(cmd.library, on_tie="last", prepare=False)  # type: ignore[arg-type]


def test_baseline_drifts_and_the_fuzzy_recogniser_does_not(lib, cmd):
    """While one manipulation is performed, the command algorithm also reports others
    (the thesis's Figs. 4.2 and 4.4); the fuzzy recogniser, on the same frames, almost
    never does (design subjects)."""
    fuzzy = FuzzyRecognizer(lib, prepare=False)
    manipulations = {n for n, g in lib.gestures.items() if g.motion is not None}
    frames = {"fuzzy": 0, "command": 0}
    drift = {"fuzzy": 0, "command": 0}
    for name in ("XT", "ZR", "YR"):
        scenario = resolve_scenario(name)
        for subject in DESIGN_SUBJECTS:
            r = simulate(scenario, subject=subject, seed=SEED, mode=3)
            F = compute_features(r.raw, r.rate)
            performing = np.asarray(r.labels) == name
            for key, recognizer in (("fuzzy", fuzzy), ("command", cmd)):
                got = np.array(recognizer.recognize(F, "manipulation3").gestures, dtype=object)
                other = np.isin(got, list(manipulations - {name}))
                drift[key] += int(np.sum(other & performing))
                frames[key] += int(performing.sum())
    assert drift["fuzzy"] <= FUZZY_DRIFT_MAX * frames["fuzzy"], drift
    assert drift["command"] >= DRIFT_MIN * frames["command"]
