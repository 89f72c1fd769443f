"""Everyday movement (stage 4): finger flexions, fist, point, pinch, wrist, glove tugs, rest."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.features import ANGLE_INPUTS
from ...core.sensors import SENSORS_22
from ..scenarios import EVERYDAY
from .body import enslaving_matrix
from .subjects import _J, JOINTS, Subject, label_region
from .timeline import _Timeline

if TYPE_CHECKING:
    from numpy.typing import NDArray

# One block of everyday movements, performed in a random order, block after block (as a
# NinaPro exercise goes through all its movements): each finger on its own, then the rest.
_EVERYDAY_BLOCK = (
    *(f"finger {f}" for f in "TIMRP"),
    *("extend", "fist", "point", "pinch", "wrist", "deviate", "tug", "rest"),
)


def _everyday(
    tl: _Timeline,
    q: NDArray[np.float64],
    duration: float,
    subject: Subject,
    lib: Any,
    rng: np.random.Generator,
) -> NDArray[np.float64]:
    """Append ``duration`` s of everyday movement starting in ``q``; returns the end pose."""
    home = q.copy()  # the open hand the movements start from and return to
    full = home.copy()  # each angle joint's most flexed set peak
    for k, var in enumerate(lib.inputs[: len(ANGLE_INPUTS)]):
        full[k] = max(max(label_region(mf)) for mf in var.mfs)
    span = full - home
    e = enslaving_matrix(subject.enslaving, subject.crosstalk)
    zero = np.zeros(len(JOINTS))
    finger = {f: [_J[f"{f}Base"], _J[f"{f}Prox"]] for f in "TIMRP"}
    end = tl.end + duration

    def pose(intent: NDArray[np.float64]) -> NDArray[np.float64]:
        # the neighbours follow what the person means to do (enslaving), up to the
        # joint's most flexed posture
        return np.asarray(np.minimum(home + e @ (intent - home), np.maximum(full, intent)))

    def go(target: NDArray[np.float64], hold: float) -> None:
        # move to target and hold it; the activity ends with the first move past its end
        nonlocal q
        if tl.end >= end:
            return
        dur = float(np.clip(np.exp(rng.uniform(np.log(0.2), np.log(2.5))) / subject.speed,
                            0.2, 2.5))  # fmt: skip
        tl.move(dur, q, target, EVERYDAY, subject, rng)
        q = target
        tl.add(min(hold, max(end - tl.end, 0.2)), q, q, zero, zero, EVERYDAY)

    def rest_pose() -> NDArray[np.float64]:
        intent = home.copy()
        for joints in finger.values():
            intent[joints] += rng.uniform(0.1, 0.4) * span[joints]
        intent[-2:] += rng.normal(0.0, 5.0, 2)
        return pose(intent)

    block: list[str] = []
    while tl.end < end:
        if not block:
            block = [_EVERYDAY_BLOCK[i] for i in rng.permutation(len(_EVERYDAY_BLOCK))]
        kind = block.pop()
        intent = home.copy()
        if kind.startswith("finger"):  # one finger flexes and extends, 1-4 times
            joints = finger[kind[-1]]
            for _ in range(int(rng.integers(1, 5))):
                flexed = home.copy()
                flexed[joints] += rng.uniform(0.3, 1.0) * span[joints]
                go(pose(flexed), rng.uniform(0.1, 1.0))
                go(home, rng.uniform(0.1, 0.8))
            continue
        if kind == "extend":  # a finger stretched back beyond the open hand
            intent[finger[str(rng.choice(list("IMRP")))]] -= rng.uniform(5.0, 20.0)
        elif kind == "fist":
            for f in "IMRP":
                intent[finger[f]] += rng.uniform(0.7, 1.0, 2) * span[finger[f]]
            intent[finger["T"]] += rng.uniform(0.3, 0.6, 2) * span[finger["T"]]
        elif kind == "point":  # index straight, the others curled
            for f in "MRP":
                intent[finger[f]] += rng.uniform(0.6, 1.0, 2) * span[finger[f]]
            intent[finger["T"]] += rng.uniform(0.3, 0.6, 2) * span[finger["T"]]
        elif kind == "pinch":  # thumb and index tips meet
            intent[finger["T"]] += rng.uniform(0.4, 0.7, 2) * span[finger["T"]]
            intent[finger["I"]] += rng.uniform(0.3, 0.6, 2) * span[finger["I"]]
        elif kind == "wrist":  # flexion or extension
            intent[_J["P2"]] += rng.choice([-1.0, 1.0]) * rng.uniform(20.0, 60.0)
        elif kind == "deviate":  # radial or ulnar deviation
            intent[_J["P3"]] += rng.choice([-1.0, 1.0]) * rng.uniform(15.0, 40.0)
        elif kind == "tug":  # the other hand pulls the glove straight
            dur = rng.uniform(0.2, 0.4)
            which = rng.choice(len(SENSORS_22), int(rng.integers(2, 6)), replace=False)
            shift, bend = np.zeros(len(SENSORS_22)), np.zeros(len(SENSORS_22))
            shift[which] = rng.choice([-1.0, 1.0], len(which)) * rng.uniform(2.0, 6.0, len(which))
            bend[which] = rng.choice([-1.0, 1.0], len(which)) * rng.uniform(5.0, 20.0, len(which))
            tl.tugs.append((tl.end, dur, shift, bend))
            tl.add(dur + rng.uniform(0.3, 1.0), q, q, zero, zero, EVERYDAY)
            continue
        if kind == "rest":
            go(rest_pose(), rng.uniform(1.0, 5.0))
        else:
            go(pose(intent), rng.uniform(0.2, 2.5))
        if rng.random() < 0.5:
            go(home, rng.uniform(0.3, 1.5))
        else:
            go(rest_pose(), rng.uniform(1.0, 5.0))
    return q
