"""Search contact points on the rod for a grasp mode, or check the shipped ones.

A grasp is one contact per used finger on the rod's surface, given as (angle about the rod
axis, position along it). A candidate is kept if the controller can hold it: every
fingertip reachable within the joint limits, and the controller's collision rules
(``HandController.clearance``: links clear of the rod and of each other) met at the grasp
and at the pre-grasp. Its score is the kinematic range of motion: for each DoF of the mode,
how far (in steps of 1.5 mm / 3°, up to the link's ±15 mm / ±30°) the rod can be moved each
way before a rule breaks, the worse side counting most. The search is random restarts,
each hill-climbed into feasibility and then scored; the best is printed in the form of
``handyman.core.hand.model.GRASPS``.

Run: ``python scripts/design_grasps.py --check`` (the shipped grasps, a few
seconds) or ``... --mode 3 --restarts 200 --seed 4`` (a search, minutes); ``--hand NAME``
takes another hand (default: hand15). No MuJoCo needed.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from handyman.core.hand.controller import HandController
from handyman.core.hand.pose import DOFS, Pose, task_pose
from handyman.core.vocabulary import MODE_DOFS, Dof, Mode
from handyman.edges.hands import load_hand

_hand = sys.argv[sys.argv.index("--hand") + 1] if "--hand" in sys.argv else None
HAND = load_hand(_hand)
CTL = HandController(hand=HAND)
KIN = CTL.kin
GRASPS = {m.value: g for m, g in HAND.grasps.items()}
_ROD = HAND.objects[HAND.grasps[Mode.FIVE].object]
ROD_RADIUS, ROD_HALF_LENGTH = _ROD.radius, _ROD.half_length
SQUEEZE = float(HAND.grasps[Mode.FIVE].squeeze[0])
STANDBY_Q = HAND.standby
TIP_RADIUS = HAND.tip_radius
HOME = Pose(HAND.object_home.copy(), np.eye(3))
REACH_TOL = CTL.config.reach_tol
#: Where each finger's contact starts in a search: (angle, position along the axis); the
#: five-finger grasp's contacts.
_FIVE = HAND.grasps[Mode.FIVE]
START = {
    f: (float(np.arctan2(n[2], n[0])), float(p[1]))
    for f, n, p in zip(_FIVE.fingers, _FIVE.normals, _FIVE.points, strict=True)
}


def contacts(x: np.ndarray, fingers: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """Tip targets and normals (object frame) of the parameters ``x = [φ0, y0, φ1, …]``."""
    phi, y = x[0::2], x[1::2]
    normals = np.stack([np.cos(phi), np.zeros_like(phi), np.sin(phi)], axis=-1)
    points = normals * ROD_RADIUS + np.stack([0 * y, y, 0 * y], axis=-1)
    return points + normals * (TIP_RADIUS - SQUEEZE), normals


def hold(tips: np.ndarray, fingers: list[int], mode: Mode, pose: Pose, q0: np.ndarray):
    """The joints that hold the rod at ``pose``, and whether every rule is met."""
    mask = np.zeros(KIN.n, dtype=bool)
    mask[fingers] = True
    target = KIN.fingertips(STANDBY_Q)
    target[mask] = pose.apply(tips)
    sol = KIN.solve(target, q0, iterations=60, tol=1e-8, mask=mask)
    q = np.where(mask[:, None], sol.q, STANDBY_Q)
    ok = bool(np.all(sol.error[mask] < REACH_TOL)) and CTL.clearance(q, mode, pose) >= 0.0
    return q, ok, float(sol.error[mask].sum()), CTL.clearance(q, mode, pose)


def score(x: np.ndarray, fingers: list[int], mode: Mode) -> tuple[float, dict[Dof, tuple]]:
    """The range-of-motion score of a feasible grasp, and the reached range per DoF."""
    tips, normals = contacts(x, fingers)
    q0 = STANDBY_Q + np.array([0.0, 0.5, 0.5])
    q, ok, _, _ = hold(tips, fingers, mode, HOME, q0)
    if not ok:
        return -1.0, {}
    _, _, _, gap = hold(tips + normals * CTL.config.approach_gap, fingers, mode, HOME, q)
    if gap < 0.003:  # the approach posture must clear the rod
        return -1.0, {}
    centre = Pose((tips - normals * (TIP_RADIUS - SQUEEZE)).mean(axis=0), np.eye(3))
    total, rows = 0.0, {}
    for dof in MODE_DOFS[mode]:
        step, top = (3.0, 30.0) if dof.rotational else (1.5, 15.0)
        reach = []
        for sign in (1.0, -1.0):
            qq, got = q, 0.0
            for value in np.arange(step, top + 1e-9, step):
                task = np.zeros(len(DOFS))
                task[DOFS.index(dof)] = sign * value
                pose = HOME @ centre @ task_pose(task) @ centre.inverse()
                qn, ok, _, _ = hold(tips, fingers, mode, pose, qq)
                if not ok:
                    break
                qq, got = qn, value
            reach.append(got)
        rows[dof] = (-reach[1], reach[0])
        total += min(reach) / top + 0.3 * sum(reach) / (2 * top)
    return total, rows


def search(mode: Mode, restarts: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    fingers = list(GRASPS[mode.value].fingers)
    lo = np.tile([-np.pi, -(ROD_HALF_LENGTH - 0.004)], len(fingers))
    hi = np.tile([np.pi, ROD_HALF_LENGTH - 0.004], len(fingers))
    best: tuple[float, np.ndarray, dict] | None = None
    for _ in range(restarts):
        x = np.concatenate([np.array(START[f]) + rng.normal(0, [0.5, 0.006]) for f in fingers])
        x = np.clip(x, lo, hi)

        def penalty(x: np.ndarray) -> float:
            tips, _ = contacts(x, fingers)
            _, _, err, gap = hold(tips, fingers, mode, HOME, STANDBY_Q + np.array([0, 0.5, 0.5]))
            return 10 * err + 10 * max(0.0, 0.002 - gap)

        pen, sigma = penalty(x), np.tile([0.1, 0.003], len(fingers))
        for _ in range(250):
            if pen < 1e-6:
                break
            trial = np.clip(x + rng.normal(0, sigma), lo, hi)
            p = penalty(trial)
            if p < pen:
                x, pen = trial, p
            else:
                sigma *= 0.985
        if pen >= 1e-6:
            continue
        s, rows = score(x, fingers, mode)
        if best is None or s > best[0]:
            best = (s, x, rows)
            print(
                f"score {s:.2f}: "
                + ", ".join(
                    f"{f}: ({x[2 * i]:.3f}, {x[2 * i + 1]:.4f})" for i, f in enumerate(fingers)
                )
            )
    if best is None:
        print("no feasible grasp found")
        return
    for dof, (a, b) in best[2].items():
        print(f"  {dof.value}: {a:+.1f} … {b:+.1f} {dof.unit}")


def check() -> None:
    for mode in (Mode.TWO, Mode.THREE, Mode.FIVE):
        grasp = GRASPS[mode.value]
        phi = np.arctan2(grasp.normals[:, 2], grasp.normals[:, 0])
        x = np.stack([phi, grasp.points[:, 1]], axis=-1).ravel()
        s, rows = score(x, list(grasp.fingers), mode)
        print(
            f"mode {mode.value}: score {s:.2f}; "
            + "; ".join(f"{d.value} {a:+.1f} … {b:+.1f}" for d, (a, b) in rows.items())
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="score the shipped grasps")
    parser.add_argument("--mode", choices=["2", "3", "5"], default="3")
    parser.add_argument("--restarts", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--hand", help="a shipped hand's name or a hand folder (hand15)")
    args = parser.parse_args()
    if args.check:
        check()
    else:
        search(Mode(args.mode), args.restarts, args.seed)


if __name__ == "__main__":
    main()
