"""The seeded gesture-like benchmark system (docs/performance.md, reference §9).

Shaped like the thesis's recogniser: 22 inputs (10 joint angles on [0, 255] with 3 trimf,
12 joint rates on [-50, 50] with 10 trimf of half-width 10 centred at -45..45), one output
on [495, 545] with 10 trimf of half-width 2 centred at 500, 502, ..., 516 and 528, and 240
AND rules of 8-14 antecedents built around 10 gesture prototypes; min/max/min/max/centroid.
"""

from __future__ import annotations

import numpy as np

from handyman.core.fuzzy import FIS, Rule, Variable
from handyman.core.fuzzy import MembershipFunction as MF

N_ANGLES = 10
N_RATES = 12
N_PROTOTYPES = 10
RULES_PER_PROTOTYPE = 24
OUTPUT_CENTRES = (500, 502, 504, 506, 508, 510, 512, 514, 516, 528)
RATE_CENTRES = tuple(range(-45, 46, 10))


def _angle_var(i: int) -> Variable:
    return Variable(
        f"angle{i}",
        (0.0, 255.0),
        (
            MF("low", "trimf", (0.0, 0.0, 127.5)),
            MF("mid", "trimf", (0.0, 127.5, 255.0)),
            MF("high", "trimf", (127.5, 255.0, 255.0)),
        ),
    )


def _rate_var(i: int) -> Variable:
    return Variable(
        f"rate{i}",
        (-50.0, 50.0),
        tuple(
            MF(f"r{k}", "trimf", (c - 10.0, float(c), c + 10.0)) for k, c in enumerate(RATE_CENTRES)
        ),
    )


def prototypes(seed: int = 7) -> np.ndarray:
    """(10, 22) prototype frames: angles uniform in [20, 235], rates in [-35, 35]."""
    rng = np.random.default_rng(seed)
    angles = rng.uniform(20.0, 235.0, (N_PROTOTYPES, N_ANGLES))
    rates = rng.uniform(-35.0, 35.0, (N_PROTOTYPES, N_RATES))
    return np.hstack([angles, rates])


def build_gesture_fis(seed: int = 7) -> FIS:
    """The benchmark FIS (deterministic for a given seed)."""
    rng = np.random.default_rng(seed + 1)
    inputs = tuple(_angle_var(i) for i in range(N_ANGLES)) + tuple(
        _rate_var(i) for i in range(N_RATES)
    )
    output = Variable(
        "gesture",
        (495.0, 545.0),
        tuple(MF(f"g{c}", "trimf", (c - 2.0, float(c), c + 2.0)) for c in OUTPUT_CENTRES),
    )
    protos = prototypes(seed)
    n_in = N_ANGLES + N_RATES
    rules = []
    for p in range(N_PROTOTYPES):
        for _ in range(RULES_PER_PROTOTYPE):
            n_ant = int(rng.integers(8, 15))
            chosen = rng.choice(n_in, size=n_ant, replace=False)
            codes = [0] * n_in
            for i in chosen:
                noise = 12.0 if i < N_ANGLES else 3.0
                v = float(np.clip(protos[p, i] + rng.normal(0.0, noise), *inputs[i].range))
                degrees = [float(mf(v)) for mf in inputs[i].mfs]
                codes[i] = int(np.argmax(degrees)) + 1
            rules.append(Rule(tuple(codes), (p + 1,), 1.0, 1))
    return FIS(
        name="gesture_bench",
        inputs=inputs,
        outputs=(output,),
        rules=tuple(rules),
        and_method="min",
        or_method="max",
        imp_method="min",
        agg_method="max",
        defuzz_method="centroid",
    )


def make_frames(n: int = 2000, seed: int = 7) -> np.ndarray:
    """(n, 22) frames: noisy prototypes (most fire), plus 10 % uniform random frames."""
    rng = np.random.default_rng(seed + 2)
    protos = prototypes(seed)
    which = rng.integers(0, N_PROTOTYPES, n)
    noise = np.hstack([np.full(N_ANGLES, 10.0), np.full(N_RATES, 3.0)])
    X = protos[which] + rng.normal(0.0, 1.0, (n, protos.shape[1])) * noise
    rand = rng.random(n) < 0.10
    X[rand, :N_ANGLES] = rng.uniform(0.0, 255.0, (int(rand.sum()), N_ANGLES))
    X[rand, N_ANGLES:] = rng.uniform(-50.0, 50.0, (int(rand.sum()), N_RATES))
    X[:, :N_ANGLES] = np.clip(X[:, :N_ANGLES], 0.0, 255.0)
    X[:, N_ANGLES:] = np.clip(X[:, N_ANGLES:], -50.0, 50.0)
    return X
