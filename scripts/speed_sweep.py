"""Recall on moving frames against mean stroke speed and amplitude, per manipulation type.

For every manipulation type (XR XT YR YT ZR ZT in the finger modes where it is
admissible, PG in the pistol states), every mean stroke speed and every amplitude, the
virtual operator performs the type's built-in scenario (formation, grasp, ten out-and-back
strokes, release) with ``simulate_with_truth(..., stroke_speed=, amplitude=)``; the fuzzy
recogniser and the command algorithm (thesis eq. 1) then recognise the frames in the
manipulation state (``manipulation{mode}`` / ``manipulation_pistol``) and are scored on
the same frames:

* **recall**: frames inside a stroke (``Truth.moving``) of the performed manipulation
  reported as that manipulation;
* **out / back**: the same, split by stroke direction (``Truth.phase`` 2 / 3);
* **drift**: frames of the performed manipulation reported as another manipulation;
* **static**: frames of a held static posture (standby, formation, grasp, not in a
  transition) reported as any manipulation, and the static recall on them (reported as
  their own gesture, in the state where they are performed: None for standby in mode 5).

Run from the repository root (``PYTHONPATH=src``)::

    python scripts/speed_sweep.py                      # design subjects 1-4, seed 21
    python scripts/speed_sweep.py --quick              # 4 speeds x 1 amplitude, 2 subjects
    python scripts/speed_sweep.py --subjects 0 3 5 --seeds 1 2 --types XT PG --modes 3

It prints one Markdown table per engine pair: rows are types, columns mean stroke
speeds, cells ``fuzzy / command`` recall pooled over amplitudes, subjects and seeds, then
a per-amplitude table and the drift and static figures.
"""

from __future__ import annotations

import argparse
import sys
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from handyman.core.features import compute_features
from handyman.core.gestures import GestureLibrary
from handyman.core.recognizers.command import CommandRecognizer
from handyman.core.recognizers.fuzzy import FuzzyRecognizer, Recognizer
from handyman.edges.library import load_library
from handyman.sim.operator import DESIGN_SUBJECTS, TRANSITION, simulate_with_truth
from handyman.sim.scenarios import resolve_scenario

SPEEDS = (20.0, 25.0, 30.0, 40.0, 60.0, 100.0, 150.0, 200.0, 300.0)
AMPLITUDES = (15.0, 30.0, 60.0)
TYPES = ("XR", "XT", "YR", "YT", "ZR", "ZT", "PG")
MODES = (2, 3, 5)


@dataclass
class Counts:
    """Frame counts of one cell (type, mode, speed, amplitude) for one engine."""

    moving: int = 0
    hit: int = 0
    out: int = 0
    out_hit: int = 0
    back: int = 0
    back_hit: int = 0
    doing: int = 0
    drift: int = 0
    static: int = 0
    static_manip: int = 0
    static_hit: int = 0

    def add(self, other: Counts) -> None:
        for k, v in vars(other).items():
            setattr(self, k, getattr(self, k) + v)


def type_modes(
    lib: GestureLibrary, name: str, modes: Sequence[int] = MODES
) -> list[tuple[int | None, str]]:
    """(mode, manipulation state) pairs where manipulation ``name`` is admissible."""
    g = lib.gestures[name]
    if "manipulation_pistol" in g.admissible:
        return [(None, "manipulation_pistol")]
    return [(m, f"manipulation{m}") for m in modes if f"manipulation{m}" in g.admissible]


def score(
    rec: Recognizer,
    lib: GestureLibrary,
    name: str,
    state: str,
    F: np.ndarray,
    labels: np.ndarray,
    phase: np.ndarray,
) -> Counts:
    """Score one recording (see the module docstring)."""
    manip = {n for n, g in lib.gestures.items() if g.motion is not None}
    rec.reset()
    got = np.array([g or "" for g in rec.recognize(F, state).gestures], dtype=object)
    doing = labels == name
    moving = doing & (phase >= 2)
    static = np.array([lab != TRANSITION and lab not in manip for lab in labels])
    is_manip = np.isin(got, sorted(manip))
    c = Counts()
    c.moving = int(moving.sum())
    c.hit = int(np.sum(moving & (got == name)))
    for ph, tot, hit in ((2, "out", "out_hit"), (3, "back", "back_hit")):
        m = doing & (phase == ph)
        setattr(c, tot, int(m.sum()))
        setattr(c, hit, int(np.sum(m & (got == name))))
    c.doing = int(doing.sum())
    c.drift = int(np.sum(doing & is_manip & (got != name)))
    c.static = int(static.sum())
    c.static_manip = int(np.sum(static & is_manip))
    # Static recall in the state where each static posture is performed.
    states = {lab: _static_state(lib, lab, state) for lab in set(labels[static])}
    for lab, st in states.items():
        m = static & (labels == lab)
        res = rec.recognize(F[m], st).gestures
        c.static_hit += sum(g == lab for g in res)
    return c


def _static_state(lib: GestureLibrary, label: str, manip_state: str) -> str | None:
    """The master state in which static gesture ``label`` is held in the scenario: its
    own state if it has one, else the manipulation state's mode's formation state."""
    g = lib.gestures[label]
    return label if label in g.admissible else manip_state


def run(
    subjects: Sequence[int],
    seeds: Sequence[int],
    speeds: Sequence[float],
    amplitudes: Sequence[float],
    types: Sequence[str],
    modes: Sequence[int] = MODES,
) -> dict[tuple[str, str, str | None, float, float], Counts]:
    lib = load_library()
    engines: dict[str, Recognizer] = {
        "fuzzy": FuzzyRecognizer(lib, prepare=False),
        "command": CommandRecognizer(lib, prepare=False),
    }
    out: dict[tuple[str, str, str | None, float, float], Counts] = defaultdict(Counts)
    for name in types:
        scenario = resolve_scenario(name)
        for mode, state in type_modes(lib, name, modes):
            for v in speeds:
                for a in amplitudes:
                    for s in subjects:
                        for seed in seeds:
                            rec, truth = simulate_with_truth(
                                scenario,
                                subject=s,
                                seed=seed,
                                mode=mode or 3,
                                stroke_speed=v,
                                amplitude=a,
                            )
                            F = compute_features(rec.raw, rec.rate)
                            labels = np.asarray(rec.labels)
                            for ename, engine in engines.items():
                                key = (ename, name, state, v, a)
                                out[key].add(
                                    score(engine, lib, name, state, F, labels, truth.phase)
                                )
            print(f"  done {name} {state}", file=sys.stderr)
    return out


def _ratio(h: int, t: int) -> str:
    return f"{h / t:.2f}" if t else "—"


def report(
    res: dict[tuple[str, str, str | None, float, float], Counts],
    speeds: Sequence[float],
    amplitudes: Sequence[float],
    types: Sequence[str],
) -> None:
    def pooled(engine: str, name: str, v: float | None, a: float | None) -> Counts:
        c = Counts()
        for (e, n, _, vv, aa), cc in res.items():
            if e == engine and n == name and v in (None, vv) and a in (None, aa):
                c.add(cc)
        return c

    print(
        "Recall on moving frames, fuzzy / command, pooled over amplitudes "
        f"{', '.join(f'{a:g}' for a in amplitudes)} (mean stroke speed, counts/s):\n"
    )
    print("| type | " + " | ".join(f"{v:g}" for v in speeds) + " |")
    print("|---|" + "---|" * len(speeds))
    for name in types:
        cells = []
        for v in speeds:
            f, c = pooled("fuzzy", name, v, None), pooled("command", name, v, None)
            cells.append(f"{_ratio(f.hit, f.moving)} / {_ratio(c.hit, c.moving)}")
        print(f"| {name} | " + " | ".join(cells) + " |")
    cells = []
    for v in speeds:
        f, c = Counts(), Counts()
        for name in types:
            f.add(pooled("fuzzy", name, v, None))
            c.add(pooled("command", name, v, None))
        cells.append(f"{_ratio(f.hit, f.moving)} / {_ratio(c.hit, c.moving)}")
    print("| all | " + " | ".join(cells) + " |")

    print(
        "\nFuzzy recall per amplitude (rows: type, amplitude; columns: speed), "
        "out / back strokes:\n"
    )
    print("| type | A | " + " | ".join(f"{v:g}" for v in speeds) + " |")
    print("|---|---|" + "---|" * len(speeds))
    for name in types:
        for a in amplitudes:
            cells = []
            for v in speeds:
                f = pooled("fuzzy", name, v, a)
                cells.append(f"{_ratio(f.out_hit, f.out)}/{_ratio(f.back_hit, f.back)}")
            print(f"| {name} | {a:g} | " + " | ".join(cells) + " |")

    print(
        "\nDrift (frames of the performed manipulation reported as another) and static "
        "postures (frames reported as a manipulation; static recall):\n"
    )
    print(
        "| type | fuzzy drift | command drift | fuzzy static→manip | command static→manip "
        "| fuzzy static recall | command static recall |"
    )
    print("|---|---|---|---|---|---|---|")
    for name in types:
        f, c = pooled("fuzzy", name, None, None), pooled("command", name, None, None)
        print(
            f"| {name} | {f.drift}/{f.doing} | {c.drift}/{c.doing} | "
            f"{f.static_manip}/{f.static} | {c.static_manip}/{c.static} | "
            f"{_ratio(f.static_hit, f.static)} | {_ratio(c.static_hit, c.static)} |"
        )


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument(
        "--subjects",
        type=int,
        nargs="+",
        default=[1, 2, 3, 4],
        help="design subjects (default 1 2 3 4)",
    )
    p.add_argument("--seeds", type=int, nargs="+", default=[21], help="session seeds")
    p.add_argument("--types", nargs="+", default=list(TYPES), choices=TYPES)
    p.add_argument("--speeds", type=float, nargs="+", default=list(SPEEDS))
    p.add_argument("--amplitudes", type=float, nargs="+", default=list(AMPLITUDES))
    p.add_argument(
        "--modes",
        type=int,
        nargs="+",
        default=list(MODES),
        choices=MODES,
        help="finger modes of XR..ZT (PG: the pistol states)",
    )
    p.add_argument(
        "--quick", action="store_true", help="speeds 20 40 100 300, amplitude 30, subjects 1 2"
    )
    args = p.parse_args(argv)
    bad = sorted(set(args.subjects) - set(DESIGN_SUBJECTS))
    if bad:
        p.error(f"subjects {bad} are not design subjects ({list(DESIGN_SUBJECTS)})")
    if args.quick:
        args.speeds, args.amplitudes = [20.0, 40.0, 100.0, 300.0], [30.0]
        args.subjects = args.subjects[:2]
    res = run(args.subjects, args.seeds, args.speeds, args.amplitudes, args.types, args.modes)
    print(f"design subjects {args.subjects}, seeds {args.seeds}, modes {args.modes}\n")
    report(res, args.speeds, args.amplitudes, args.types)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
