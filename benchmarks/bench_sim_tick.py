"""The whole simulated tick (``SimRobot.step``: controller, command, ``mj_step``), as the
real slave steps it, side by side with another source tree.

Run: ``MUJOCO_GL=egl python benchmarks/bench_sim_tick.py [--against OTHER_SRC] [--rounds N]
[--pace none|glove|both]`` (default 3 rounds, no pacing; about a minute, or 25 s a session
paced; ``OTHER_SRC`` another release's ``src``, e.g. from ``git archive REV src | tar -x
-C OLD``). Per session the master's bytes (a grasp, then each DoF of the mode out to
level 7 (+14 mm / +14°; the trigger to 15 mm) and back, each value repeated on 6 frames
as the master sends it) reach the slave's state machine one a glove frame, and after each
the ticks due are stepped back to back, as ``handyman slave`` does after each datagram.
Every tick's wall time and the thread's CPU time are kept. ``--pace glove`` waits for
each frame's due time (1/90 s apart) before its ticks, as the slave waits for each
datagram; ``none`` runs the frames back to back; ``both`` runs each tree both ways. Each
round runs every tree and way, each in a process of its own, in turns; the figures are
over all rounds' ticks. Prints p50 / p99 / max (µs) per session, tree and way; the p50 /
p99 of each tick's fastest round (a session's ticks are the same in every round, so this
takes most of the shared machine's noise out: what a change of the code changes); and the
ratios of this tree's p50 and p99 to the other's, both ways (and of paced to back to
back).
``--breakdown`` adds, per tree and way, the ticks by what they did (the controller's phase;
in a hold, whether a DoF moved, whether every link point was computed (a full collision
check, or the finger pairs') and whether some were computed again from the object alone)
with their p50 / p99 and how many of the slowest 1 % they are.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parents[1] / "src"
SESSIONS = (("hand15", "3"), ("hand15", "5"), ("hand15", "pistol"), ("allegro16", "3"))
FRAME = 1 / 90  # s, one glove frame


def session(
    hand_name: str, mode_name: str, paced: bool
) -> tuple[list[float], list[float], list[str]]:
    """One session's tick times (wall, CPU; s) and what each tick did (:func:`kind`), in
    this process's ``handyman``."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    from handyman.core.link.codec import StateWord, ValueWord, encode
    from handyman.core.master.machine import MasterState, MasterStatus
    from handyman.core.slave import SlaveMachine
    from handyman.core.vocabulary import MODE_DOFS, Dof, Mode
    from handyman.edges.hands import load_hand
    from handyman.edges.mujoco.sim import SimRobot

    mode = Mode(mode_name)
    grasp, manipulation = (
        next(s for s in MasterState if s.mode is mode and s.kind == kind)
        for kind in ("grasp", "manipulation")
    )
    words = [encode(StateWord(MasterStatus(grasp)))] * 135
    for dof in MODE_DOFS[mode]:
        state = StateWord(MasterStatus(manipulation, dof))
        words += [encode(state)] * 2
        top = 15 if dof is Dof.PG else 7
        for level in (*range(1, top + 1), *range(top - 1, -1, -1)):
            words += [encode(ValueWord(dof, level))] * 6 + [encode(state)]
    peer = ("127.0.0.1", 40000)
    wall: list[float] = []
    cpu: list[float] = []
    kinds: list[str] = []
    with SimRobot(hand=load_hand(hand_name)) as robot:
        ctl = robot.controller
        counts = watch(ctl)
        machine = SlaveMachine(start=0.0)
        start = time.monotonic()
        for i, word in enumerate(words):
            now = i * FRAME
            if paced:
                time.sleep(max(0.0, start + now - time.monotonic()))
            robot.controller.set_target(machine.receive(bytes((word,)), peer, now), robot.time)
            while robot.time + 0.5e-3 <= now + FRAME:
                task, before = ctl._task, dict(counts)  # _task is replaced when it moves
                began, began_cpu = time.perf_counter(), time.thread_time()
                robot.step()
                wall.append(time.perf_counter() - began)
                cpu.append(time.thread_time() - began_cpu)
                kinds.append(kind(ctl.phase.value, ctl._task is not task, before, counts))
    return wall, cpu, kinds


def watch(ctl: Any) -> dict[str, int]:
    """Count, on the controller ``ctl``, its computations of every link point (a full
    collision check, or the finger pairs': ``kin.link_points``) and of one finger's link
    points from the object alone (``_rod_keys``, which earlier releases do not have)."""
    counts = {"full": 0, "points": 0}
    for owner, name, what in ((ctl.kin, "link_points", "full"), (ctl, "_rod_keys", "points")):
        call = getattr(owner, name, None)
        if call is not None:

            def counted(*args: Any, _call: Any = call, _what: str = what) -> Any:
                counts[_what] += 1
                return _call(*args)

            setattr(owner, name, counted)
    return counts


def kind(phase: str, moved: bool, before: dict[str, int], after: dict[str, int]) -> str:
    """What a tick did: its phase, and in a hold whether a DoF moved and which collision
    computations ran (``hold, moving, full check`` ...)."""
    if phase != "hold":
        return phase
    parts = ["hold", "moving" if moved else "still"]
    if after["full"] > before["full"]:
        parts.append("full check")
    if after["points"] > before["points"]:
        parts.append("points from the object")
    return ", ".join(parts)


def run_in(
    src: Path, hand_name: str, mode_name: str, paced: bool
) -> tuple[list[float], list[float], list[str]]:
    """One session in a child process whose ``handyman`` is the one under ``src``."""
    out = subprocess.run(
        [sys.executable, __file__, "--one", hand_name, mode_name, str(int(paced))],
        env={**os.environ, "PYTHONPATH": str(src)}, check=True, capture_output=True, text=True,
    )  # fmt: skip
    wall, cpu, kinds = json.loads(out.stdout)
    return wall, cpu, kinds


def figures(seconds: list[float]) -> tuple[float, float, float]:
    us = np.array(seconds) * 1e6
    p50, p99 = np.percentile(us, [50, 99])
    return float(p50), float(p99), float(us.max())


def breakdown(wall: list[float], cpu: list[float], kinds: list[str]) -> None:
    """Per kind of tick: how many, p50 / p99 (µs), and how many of the slowest 1 %."""
    del cpu  # within 1 % of the wall time here
    us = np.array(wall) * 1e6
    slow = us >= np.percentile(us, 99)
    labels = np.array(kinds)
    print(
        f"{'':<4} {'kind of tick':<50} {'ticks':>6}  p50   p99  of the slowest 1 % ({slow.sum()})"
    )
    for label in sorted(set(kinds), key=kinds.index):
        mine = labels == label
        p50, p99 = np.percentile(us[mine], [50, 99])
        print(
            f"{'':<4} {label:<50} {mine.sum():6d} {p50:5.0f} {p99:5.0f}  {(mine & slow).sum():5d}"
        )


def main() -> None:
    if sys.argv[1:2] == ["--one"]:
        print(json.dumps(session(sys.argv[2], sys.argv[3], sys.argv[4] == "1")))
        return
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--against", type=Path, help="another release's src to compare with")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--pace", choices=("none", "glove", "both"), default="none")
    parser.add_argument(
        "--breakdown", action="store_true", help="the ticks by what they did, per tree and way"
    )
    args = parser.parse_args()
    trees = {"this": HERE} | ({} if args.against is None else {"other": args.against})
    paces = {"none": (False,), "glove": (True,), "both": (False, True)}[args.pace]
    ways = [(tree, paced) for tree in trees for paced in paces]
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    began = time.monotonic()
    print(
        f"{'session':<17} {'tree':<5} {'paced':<5} {'ticks':>6}  wall µs: p50   p99    max    "
        "cpu µs: p50   p99"
    )
    for hand_name, mode_name in SESSIONS:
        got: dict[tuple[str, bool], tuple[list[float], list[float], list[str]]] = {
            k: ([], [], []) for k in ways
        }
        each: dict[tuple[str, bool], list[list[float]]] = {k: [] for k in ways}  # per round
        for r in range(args.rounds):
            for key in ways if r % 2 == 0 else reversed(ways):
                one = run_in(trees[key[0]], hand_name, mode_name, key[1])
                each[key].append(one[0])
                for kept, more in zip(got[key], one, strict=True):
                    kept.extend(more)  # type: ignore[arg-type]
        # A session's ticks are the same in every round: each tick's fastest round is its
        # cost with the shared machine's noise mostly taken out (what a change of the code
        # changes); the figures above are what the ticks took.
        fastest = {k: np.min(np.array(v), axis=0).tolist() for k, v in each.items()}
        for key in ways:
            w, c = figures(got[key][0]), figures(got[key][1])
            print(
                f"{hand_name + ' ' + mode_name:<17} {key[0]:<5} {'yes' if key[1] else 'no':<5} "
                f"{len(got[key][0]):6d}  wall {w[0]:6.0f} {w[1]:6.0f} {w[2]:6.0f}    "
                f"cpu {c[0]:6.0f} {c[1]:6.0f}"
            )
        for key in ways:
            f50, f99, _ = figures(fastest[key])
            print(
                f"{'':<23} {key[0]:<5} {'yes' if key[1] else 'no':<5} each tick's fastest of "
                f"{args.rounds} rounds: p50 {f50:6.0f}  p99 {f99:6.0f}"
            )
        for paced in paces:
            if ("other", paced) in got:
                t50, t99, _ = figures(got["this", paced][0])
                o50, o99, _ = figures(got["other", paced][0])
                print(f"{'':<23} this / other: p50 {t50 / o50:.2f}  p99 {t99 / o99:.2f}")
                t50, t99, _ = figures(fastest["this", paced])
                o50, o99, _ = figures(fastest["other", paced])
                print(f"{'':<23} this / other, fastest: p50 {t50 / o50:.2f}  p99 {t99 / o99:.2f}")
        if len(paces) == 2:
            for tree in trees:
                g50, g99, _ = figures(got[tree, True][0])
                n50, n99, _ = figures(got[tree, False][0])
                print(
                    f"{'':<23} {tree}, paced / back to back: p50 {g50 / n50:.2f}  "
                    f"p99 {g99 / n99:.2f}"
                )
        if args.breakdown:
            for key in ways:
                print(f"{hand_name + ' ' + mode_name:<17} {key[0]:<5} {'yes' if key[1] else 'no'}")
                breakdown(*got[key])
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}; "
          f"{time.monotonic() - began:.0f} s")  # fmt: skip


if __name__ == "__main__":
    main()
