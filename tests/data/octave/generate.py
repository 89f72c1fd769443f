"""Regenerate the Octave golden files in this folder (needs GNU Octave + fuzzy-logic-toolkit).

Usage, from the repository root::

    python tests/data/octave/generate.py

For every case this writes ``<case>.fis`` (with handyman's writer), ``<case>_inputs.csv``
(header of input names, one frame per row, ``repr`` floats), runs ``evaluate.m`` in
Octave (``readfis`` + ``evalfis``, 101 points) which writes ``<case>_octave.csv`` (``%.17g``),
and records the cases and tool versions in ``manifest.json``.

The systems respect the limits of fuzzy-logic-toolkit 0.4.6 (see README.md): strictly
increasing trimf/trapmf/smf/zmf/pimf parameters, integer gbellmf exponents, no ``probor``,
at least two rules, inputs inside their ranges, and (for centroid) output sets that are zero
at both ends of the output range, where its trapezoid-rule centroid equals MATLAB's discrete
one. The ``trapezoid`` cases break that last condition on purpose and are compared with a
trapezoid-rule centroid of handyman's aggregated set instead.
"""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

from handyman.core.fuzzy import FIS, MembershipFunction, Rule, Variable, save_fis

HERE = Path(__file__).resolve().parent
SEED = 20240531
ROWS = 40  # random frames per random system
N_RANDOM_MAMDANI = 8
N_RANDOM_SUGENO = 3
INPUT_TYPES = ("trimf", "trapmf", "gaussmf", "gauss2mf", "gbellmf", "sigmf", "dsigmf",
               "psigmf", "smf", "zmf", "pimf")  # fmt: skip


def tipper() -> FIS:
    """MathWorks' tipper with the food shoulders rewritten so that a < b (0.4.6 needs it)."""
    mf = MembershipFunction
    return FIS(
        name="tipper",
        inputs=(
            Variable("service", (0, 10), (mf("poor", "gaussmf", (1.5, 0)),
                                          mf("good", "gaussmf", (1.5, 5)),
                                          mf("excellent", "gaussmf", (1.5, 10)))),
            Variable("food", (0, 10), (mf("rancid", "trapmf", (-1, 0, 1, 3)),
                                       mf("delicious", "trapmf", (7, 9, 10, 11)))),
        ),
        outputs=(
            Variable("tip", (0, 30), (mf("cheap", "trimf", (0, 5, 10)),
                                      mf("average", "trimf", (10, 15, 20)),
                                      mf("generous", "trimf", (20, 25, 30)))),
        ),
        rules=(Rule((1, 1), (1,), 1, 2), Rule((2, 0), (2,), 1, 1), Rule((3, 2), (3,), 1, 2)),
    )  # fmt: skip


def skfuzzy155() -> FIS:
    """scikit-fuzzy #155 with its shoulders rewritten as strictly increasing triangles.

    The sets are identical on the ranges, but ``high`` is 1 at the top of the output range,
    so Octave's trapezoid-rule centroid differs from MATLAB's discrete one (19.8595 against
    19.9525 at [6.5 9.8]).
    """
    mf = MembershipFunction
    three = (mf("poor", "trimf", (-5, 0, 5)), mf("average", "trimf", (0, 5, 10)),
             mf("good", "trimf", (5, 10, 15)))  # fmt: skip
    return FIS(
        name="tipping",
        inputs=(Variable("quality", (0, 10), three), Variable("service", (0, 10), three)),
        outputs=(
            Variable("tip", (0, 25), (mf("low", "trimf", (-13, 0, 13)),
                                      mf("medium", "trimf", (0, 13, 25)),
                                      mf("high", "trimf", (13, 25, 37)))),
        ),
        rules=(Rule((1, 1), (1,), 1, 2), Rule((0, 2), (2,), 1, 1), Rule((3, 3), (3,), 1, 2)),
    )  # fmt: skip


def gaps() -> FIS:
    """Narrow input sets with gaps between them, so that some frames fire no rule.

    Octave returns NaN there; MATLAB (and handyman) return the mid-range.
    """
    mf = MembershipFunction
    sets = (mf("low", "trimf", (1, 2, 3)), mf("high", "trimf", (6, 7, 8)))
    out = Variable("z", (-10, 30), (mf("small", "trimf", (-5, 0, 5)),
                                    mf("big", "trapmf", (10, 15, 20, 25))))  # fmt: skip
    return FIS(
        name="gaps",
        inputs=(Variable("a", (0, 10), sets), Variable("b", (0, 10), sets)),
        outputs=(out,),
        rules=(Rule((1, 1), (1,), 1, 1), Rule((2, -1), (2,), 0.8, 1), Rule((0, 2), (2,), 1, 1)),
    )


def grid_inputs(fis: FIS, n: int = 11) -> np.ndarray:
    """An n x n grid over the two input ranges: (n * n, 2)."""
    (lo0, hi0), (lo1, hi1) = (v.range for v in fis.inputs)
    a, b = np.meshgrid(np.linspace(lo0, hi0, n), np.linspace(lo1, hi1, n), indexing="ij")
    return np.column_stack([a.ravel(), b.ravel()])


def input_mf(rng: np.random.Generator, label: str, c: float, w: float) -> MembershipFunction:
    t = str(rng.choice(INPUT_TYPES))
    u = rng.uniform(0.3, 0.9)
    params: tuple[float, ...]
    if t == "trimf":
        params = (c - w * rng.uniform(0.5, 1.5), c, c + w * rng.uniform(0.5, 1.5))
    elif t == "trapmf":
        params = (c - w, c - w * u / 2, c + w * u / 2, c + w * rng.uniform(1, 1.5))
    elif t == "gaussmf":
        params = (w * rng.uniform(0.3, 0.8), c)
    elif t == "gauss2mf":
        params = (
            w * rng.uniform(0.2, 0.5),
            c - w * u / 2,
            w * rng.uniform(0.2, 0.5),
            c + w * u / 2,
        )
    elif t == "gbellmf":
        params = (w * rng.uniform(0.4, 0.8), float(rng.integers(1, 4)), c)
    elif t == "sigmf":
        params = (rng.choice([-1, 1]) * rng.uniform(2, 8) / w, c)
    elif t == "dsigmf":
        params = (rng.uniform(2, 8) / w, c - w * u, rng.uniform(2, 8) / w, c + w * u)
    elif t == "psigmf":
        params = (rng.uniform(2, 8) / w, c - w * u, -rng.uniform(2, 8) / w, c + w * u)
    elif t in ("smf", "zmf"):
        params = (c - w * u, c + w * u)
    else:  # pimf
        params = (c - w, c - w * u / 2, c + w * u / 2, c + w)
    return MembershipFunction(label, t, params)


def output_mf(rng: np.random.Generator, label: str, c: float, w: float) -> MembershipFunction:
    # Zero outside (c - w, c + w): the caller keeps that inside the output range.
    if rng.random() < 0.5:
        return MembershipFunction(label, "trimf", (c - w, c + rng.uniform(-0.3, 0.3) * w, c + w))
    u = rng.uniform(0.1, 0.6)
    return MembershipFunction(label, "trapmf", (c - w, c - u * w, c + u * w, c + w))


def random_variable(rng: np.random.Generator, name: str, output: bool, positive: bool) -> Variable:
    lo = rng.uniform(0, 50) if positive else rng.uniform(-60, 40)
    hi = lo + rng.uniform(1, 100)
    k = int(rng.integers(2, 5))
    if output:
        # Centres strictly inside, half-width small enough to stay off both ends.
        margin = (hi - lo) / (2 * k)
        centres = np.linspace(lo + margin, hi - margin, k)
        w = margin * rng.uniform(0.6, 0.95)
        mfs = tuple(output_mf(rng, f"{name}_{j + 1}", c, w) for j, c in enumerate(centres))
    else:
        centres = np.linspace(lo, hi, k) + rng.uniform(-0.1, 0.1, k) * (hi - lo) / k
        w = (hi - lo) / (k - 1) * rng.uniform(0.8, 1.4)
        mfs = tuple(input_mf(rng, f"{name}_{j + 1}", c, w) for j, c in enumerate(centres))
    return Variable(name, (lo, hi), mfs)


def random_rules(rng: np.random.Generator, inputs, outputs) -> tuple[Rule, ...]:
    rules = []
    for _ in range(int(rng.integers(3, 13))):
        ante = [0] * len(inputs)
        while not any(ante):
            for i, var in enumerate(inputs):
                if rng.random() < 0.7:
                    k = int(rng.integers(1, len(var.mfs) + 1))
                    ante[i] = -k if rng.random() < 0.15 else k
        cons = tuple(int(rng.integers(1, len(v.mfs) + 1)) for v in outputs)
        weight = 1.0 if rng.random() < 0.6 else float(rng.uniform(0.2, 1.0))
        rules.append(Rule(tuple(ante), cons, weight, int(rng.integers(1, 3))))  # type: ignore[arg-type]
    return tuple(rules)


def random_mamdani(rng: np.random.Generator, index: int) -> FIS:
    defuzz = str(rng.choice(["centroid", "centroid", "mom", "som", "lom"]))
    positive = defuzz in ("som", "lom")  # there MATLAB's |y| order equals Octave's x order
    m = int(rng.integers(1, 5))
    inputs = tuple(random_variable(rng, f"x{i + 1}", False, positive) for i in range(m))
    outputs = tuple(random_variable(rng, f"y{o + 1}", True, positive)
                    for o in range(int(rng.integers(1, 3))))  # fmt: skip
    return FIS(
        name=f"random_mamdani_{index}",
        inputs=inputs,
        outputs=outputs,
        rules=random_rules(rng, inputs, outputs),
        and_method=str(rng.choice(["min", "prod"])),
        or_method="max",
        imp_method=str(rng.choice(["min", "prod"])),
        agg_method=str(rng.choice(["max", "sum"])),
        defuzz_method=defuzz,
    )


def random_sugeno(rng: np.random.Generator, index: int) -> FIS:
    m = int(rng.integers(1, 4))
    inputs = tuple(random_variable(rng, f"x{i + 1}", False, False) for i in range(m))
    outputs = []
    for o in range(int(rng.integers(1, 3))):
        mfs = []
        for j in range(int(rng.integers(2, 5))):
            if rng.random() < 0.5:
                mfs.append(
                    MembershipFunction(f"z{o + 1}_{j + 1}", "constant", (rng.uniform(-50, 50),))
                )
            else:
                coef = tuple(rng.uniform(-3, 3, m + 1))
                mfs.append(MembershipFunction(f"z{o + 1}_{j + 1}", "linear", coef))
        outputs.append(Variable(f"y{o + 1}", (-100, 100), tuple(mfs)))
    return FIS(
        name=f"random_sugeno_{index}",
        type="sugeno",
        inputs=inputs,
        outputs=tuple(outputs),
        rules=random_rules(rng, inputs, outputs),
        and_method=str(rng.choice(["min", "prod"])),
        or_method="max",
        imp_method="prod",
        agg_method="sum",  # Octave merges equal singletons with AggMethod; sum is MATLAB's
        defuzz_method=str(rng.choice(["wtaver", "wtsum"])),
    )


def random_frames(rng: np.random.Generator, fis: FIS, n: int) -> np.ndarray:
    lo = np.array([v.range[0] for v in fis.inputs])
    hi = np.array([v.range[1] for v in fis.inputs])
    return lo + rng.random((n, len(lo))) * (hi - lo)  # (n, n_inputs), inside the ranges


def cases() -> list[tuple[str, FIS, np.ndarray, str]]:
    """(case name, system, frames (n, n_inputs), comparison mode)."""
    rng = np.random.default_rng(SEED)
    t = tipper()
    published = np.array([[2, 1], [4, 5], [7, 8], [1, 2], [5, 5]], dtype=float)
    out = [
        ("tipper", t, np.vstack([published, grid_inputs(t)]), "direct"),
        ("skfuzzy155", skfuzzy155(), np.vstack([[[6.5, 9.8]], grid_inputs(skfuzzy155())]),
         "trapezoid"),
    ]  # fmt: skip
    # Only Mamdani: with no rule fired, 0.4.6's Sugeno path stops with an index error.
    out.append(("gaps", gaps(), grid_inputs(gaps()), "direct"))
    for k in range(1, N_RANDOM_MAMDANI + 1):
        fis = random_mamdani(rng, k)
        out.append((fis.name, fis, random_frames(rng, fis, ROWS), "direct"))
    for k in range(1, N_RANDOM_SUGENO + 1):
        fis = random_sugeno(rng, k)
        out.append((fis.name, fis, random_frames(rng, fis, ROWS), "direct"))
    return out


def octave_versions() -> dict[str, str]:
    script = (
        "pkg load fuzzy-logic-toolkit; d = pkg('describe', 'fuzzy-logic-toolkit'); "
        "printf('%s\\n%s\\n', OCTAVE_VERSION, d{1}.version);"
    )
    res = subprocess.run(
        ["octave", "--no-gui", "--quiet", "--eval", script],
        capture_output=True, text=True, check=True, timeout=120,
    )  # fmt: skip
    octave, toolkit = res.stdout.split()[:2]
    return {"octave": octave, "fuzzy-logic-toolkit": toolkit}


def run_octave(folder: Path, names: list[str]) -> None:
    """Run evaluate.m in ``folder`` on the named cases (writes ``<name>_octave.csv``)."""
    res = subprocess.run(
        ["octave", "--no-gui", "--quiet", str(HERE / "evaluate.m"), *names],
        cwd=folder, timeout=600, capture_output=True, text=True,
    )  # fmt: skip
    if res.returncode != 0:
        raise RuntimeError(f"octave failed ({res.returncode}):\n{res.stderr}")


def main() -> int:
    if shutil.which("octave") is None:
        print("generate.py: octave is not on PATH", file=sys.stderr)
        return 1
    manifest = {"seed": SEED, "points": 101, **octave_versions(), "cases": []}
    names = []
    for name, fis, X, mode in cases():
        save_fis(fis, HERE / f"{name}.fis")
        with open(HERE / f"{name}_inputs.csv", "w", newline="") as f:
            writer = csv.writer(f, lineterminator="\n")
            writer.writerow(fis.input_names)
            writer.writerows([repr(float(v)) for v in row] for row in X)
        names.append(name)
        manifest["cases"].append({"name": name, "compare": mode, "rows": int(X.shape[0])})
    run_octave(HERE, names)
    (HERE / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")
    print(f"wrote {len(names)} cases to {HERE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
