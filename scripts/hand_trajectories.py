"""The demo session's object trajectories on the two shipped hands, side by side.

Run: ``MUJOCO_GL=egl python scripts/hand_trajectories.py [--out docs/img/hand-trajectories.png]``.

The demo's scenario (``handyman demo``'s defaults: the mixed ``session`` scenario, design
subject 0, seed 0, three-finger mode, the fuzzy recogniser and the shipped gesture library)
goes through the master once; its byte stream is replayed offline on each shipped hand
as :func:`handyman.apps.experiments.hand_replay.replay_on_hand` does (every byte through
the slave's state machine at its frame's time, the simulated hand run up to that time: no
link, no clock, so the figure is the same on every run), sampled at 250 Hz.
One column per hand, one row per task DoF the session moves: the commanded task position
(what the slave passes on) and the held object's measured displacement from its grasp
pose, against time. The object lags the command by the task speed limits and stops where
the hand's reach ends (``docs/range-of-motion.md``); prints, per hand and DoF, how closely
the object follows the controller's own target (after those limits) while held.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from handyman import load_library
from handyman.apps.experiments.trace import trace_master
from handyman.core.recognizers import make_recognizer
from handyman.core.slave import SlaveConfig, SlaveMachine
from handyman.core.vocabulary import DOFS, Dof
from handyman.edges.hands import load_hand
from handyman.edges.mujoco.pose_log import displacement
from handyman.edges.mujoco.sim import SimRobot
from handyman.sim.operator import simulate_with_truth
from handyman.sim.scenarios import resolve_scenario

HANDS = ("hand15", "allegro16")
SUBJECT, SEED, MODE = 0, 0, 3  # the demo's defaults (subject 0 is a design subject)
RATE = 250.0  # samples per second of simulated time (the demo's pose-log rate)
SOURCE = ("127.0.0.1", 50091)  # the one master the replayed slave pairs with


class Series:
    """A replay's samples: time (s), the commanded task position, the controller's target
    and the object's displacement ``(m, 7)`` (NaN while nothing is held)."""

    def __init__(self) -> None:
        self.rows: list[tuple[float, list[float], list[float], tuple[float, ...] | None]] = []

    def sample(self, robot: SimRobot) -> None:
        zero = [0.0] * len(DOFS)
        target, cmd = robot.target, robot.command
        command = zero if target is None else [target.task[d] for d in Dof]
        given = zero if cmd is None else [cmd.task[d] for d in Dof]
        self.rows.append((robot.caller_time, command, given, displacement(robot)))

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        t = np.array([r[0] for r in self.rows])
        command = np.array([r[1] for r in self.rows])
        given = np.array([r[2] for r in self.rows])
        pose = np.array([r[3] if r[3] is not None else [np.nan] * len(DOFS) for r in self.rows])
        return t, command, given, pose


def replay(trace_t: list[float], trace_bytes: list[int], hand: str) -> Series:
    """The session's bytes on ``hand``, on glove time."""
    machine = SlaveMachine(SlaveConfig(), start=0.0)
    series = Series()
    with SimRobot(hand=load_hand(hand), step_budget=None) as robot:
        robot.add_observer(series.sample, 1.0 / RATE)
        for t, byte in zip(trace_t, trace_bytes, strict=True):
            robot.update(machine.receive(bytes((byte,)), SOURCE, t), t)
    return series


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/img/hand-trajectories.png"))
    args = parser.parse_args()

    library = load_library()
    rec, _ = simulate_with_truth(resolve_scenario("session"), subject=SUBJECT, seed=SEED, mode=MODE)
    trace = trace_master(rec, make_recognizer("fuzzy", library), library)
    t_list, b_list = trace.t.tolist(), trace.bytes.tolist()
    series = {name: replay(t_list, b_list, name).arrays() for name in HANDS}
    moved = [
        i for i, _ in enumerate(DOFS) if any(np.any(s[1][:, i] != 0.0) for s in series.values())
    ]
    fig, axes = plt.subplots(
        len(moved), len(HANDS), figsize=(8, 1.25 * len(moved) + 0.6), sharex=True, squeeze=False
    )
    for col, name in enumerate(HANDS):
        t, command, given, pose = series[name]
        axes[0, col].set_title(name, fontsize=9)
        for row, i in enumerate(moved):
            ax = axes[row, col]
            ax.plot(t, command[:, i], lw=0.8, color="0.55", label="commanded")
            ax.plot(t, pose[:, i], lw=0.9, color="C0", label="object")
            unit = "deg" if DOFS[i].endswith("R") else "mm"
            ax.set_ylabel(f"{DOFS[i]} ({unit})", fontsize=8)
            ax.tick_params(labelsize=7)
            held = np.isfinite(pose[:, i])
            gap = np.abs(pose[held, i] - given[held, i])
            print(
                f"{name:<10} {DOFS[i]}: |object - controller's target| while held: "
                f"p99 {np.percentile(gap, 99):.2f}, max {gap.max():.2f} {unit}"
            )
        axes[-1, col].set_xlabel("glove time (s)", fontsize=8)
    axes[0, 0].legend(fontsize=7, loc="upper left", frameon=False)
    fig.suptitle(
        f"demo session (subject {SUBJECT}, seed {SEED}, mode {MODE}): commanded task position "
        "and the held object",
        fontsize=9,
    )
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=90)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
