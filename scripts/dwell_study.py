"""How long a static gesture is glimpsed in passing, on the design subjects: the guard's dwell.

Run: ``python scripts/dwell_study.py [--seeds N] [--engine fuzzy|command]``.

The virtual operator performs the mixed session (``sim://session``) in modes 2, 3 and 5
for every design subject (:data:`handyman.sim.operator.DESIGN_SUBJECTS`), and the master
runs with its guard at each candidate dwell (0.2, 0.25, 0.3 s). For every run of a static
gesture (a formation, a grasp, standby) that the recogniser reports on frames labelled
otherwise, the hand on its way between two other postures, the run's length is a
*glimpse*. A run on the transition into or out of its own gesture (the labelled gesture
just before or just after it, transitions skipped) is the posture reached early or left
late, not a shape passed through, and is no glimpse. A dropout of up to
:data:`handyman.core.master.guard.GAP` does not end a run, as in the guard. A session that never
enters one of its manipulations (the label's frames never in that manipulation) is what a
dwell too long for the operator's holds costs. The dwell chosen is the longest candidate
that exceeds every glimpse and with which every session still enters every manipulation.
"""

from __future__ import annotations

import argparse

import numpy as np

from handyman.core.master.guard import GAP, GuardConfig
from handyman.core.recognizers import make_recognizer
from handyman.edges.library import load_library
from handyman.sim.operator import DESIGN_SUBJECTS, simulate
from handyman.sim.scenarios import resolve_scenario

LO = 0.2  # s: the shortest dwell considered
CANDIDATES = (0.2, 0.25, 0.3)  # s


def runs(gestures, labels, static, gap):
    """(gesture, length, matched) for runs of static gestures; ``matched``: the run lies
    on its own gesture's frames or on the transition right before or after them."""
    n = len(labels)
    before, after = [""] * n, [""] * n  # the nearest label that is not a transition
    last = ""
    for i in range(n):
        last = labels[i] if labels[i] != "transition" else last
        before[i] = last
    last = ""
    for i in range(n - 1, -1, -1):
        last = labels[i] if labels[i] != "transition" else last
        after[i] = last
    out = []
    cur, start, seen = None, 0, -1
    for i, g in enumerate([*gestures, "__end__"]):
        if g is None and cur is not None and i - seen <= gap:
            continue
        if g == cur:
            seen = i
            continue
        if cur is not None:
            own = {*labels[start : seen + 1].tolist(), before[start], after[seen]}
            out.append((cur, seen - start + 1, cur in own))
        cur, start, seen = (g, i, i) if g in static else (None, i, -1)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--engine", default="fuzzy")
    ap.add_argument(
        "--posture",
        type=float,
        default=GuardConfig().posture,
        help="the guard's held-posture strength (default: the guard's)",
    )
    ap.add_argument(
        "--dwell",
        type=float,
        nargs="*",
        default=CANDIDATES,
        help="candidate dwells, s (default 0.2 0.25 0.3)",
    )
    args = ap.parse_args()
    from handyman.apps.experiments import trace_master

    lib = load_library()
    static = {n for n, g in lib.gestures.items() if g.motion is None}
    recognizer = make_recognizer(args.engine, lib)
    manipulations = [n for n, g in lib.gestures.items() if g.motion is not None]
    rate = 90.0
    print(
        f"engine {args.engine}, {len(DESIGN_SUBJECTS)} design subjects, seeds {args.seeds}, "
        f"held posture from strength {args.posture:g}"
    )
    chosen, longest = LO, 0.0
    for dwell in args.dwell:
        guard = GuardConfig(dwell=dwell, posture=args.posture)
        gap = guard.frames(GAP, rate)
        glimpses, missed, sessions = [], [], 0
        for mode in (2, 3, 5):
            for subject in DESIGN_SUBJECTS:
                for seed in range(args.seeds):
                    url = f"mode {mode} subject {subject} seed {seed}"
                    rec = simulate(
                        resolve_scenario("session"), subject=subject, seed=seed, mode=mode
                    )
                    rate = rec.rate
                    trace = trace_master(rec, recognizer, lib, guard=guard)
                    sessions += 1
                    for g, n, matched in runs(trace.gestures, trace.labels, static, gap):
                        if not matched:
                            glimpses.append((n, g, url))
                    for m in manipulations:
                        on = np.flatnonzero(trace.labels == m)
                        if len(on) and not any(trace.manipulation[i] == m for i in on):
                            missed.append((m, url))
        glimpses.sort(reverse=True)
        longest = max(longest, glimpses[0][0] / rate if glimpses else 0.0)
        print(
            f"dwell {dwell:.2f} s: {sessions} sessions, {len(glimpses)} glimpses "
            f"(longest {glimpses[0][0] if glimpses else 0} frames"
            + (f", {glimpses[0][1]} in {glimpses[0][2]}" if glimpses else "")
            + f"), manipulations never entered: {len(missed)} {missed[:6]}",
            flush=True,
        )
        if not missed and dwell > longest:
            chosen = dwell
    print(f"longest glimpse {longest:.3f} s; chosen dwell {chosen:.2f} s")


if __name__ == "__main__":
    main()
