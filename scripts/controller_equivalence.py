"""Whether a change of the hand controller changed what it commands, tick by tick.

Run: ``python scripts/controller_equivalence.py OTHER_SRC`` (``OTHER_SRC`` another
release's ``src``, e.g. from ``git archive REV src | tar -x -C OLD``). For every shipped
hand and mode, the controller alone (numpy, no MuJoCo) is driven through the slave's
state machine by the master's bytes of one session: the grasp, then every DoF of the mode
out to level 7 and -7 (±14 mm / ±14°; the trigger to 15 mm) and back, each new value
repeated on 6 frames as the master sends it. This tree and ``OTHER_SRC`` each run it in a
process of their own; per session the script prints the largest difference of the joint
targets (rad) and of the achieved task (mm, deg) over all ticks, and whether the phase
and the number of blocked DoFs agree at every tick. Exit status 1 if any differ.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parents[1] / "src"
RUN = r"""
import sys
import numpy as np
from handyman.core.hand.controller import HandController
from handyman.core.hand.pose import Pose
from handyman.core.link.codec import StateWord, ValueWord, encode
from handyman.core.master.machine import MasterState, MasterStatus
from handyman.core.slave import SlaveMachine
from handyman.core.vocabulary import MODE_DOFS, Dof, Mode
from handyman.edges.hands import load_hand, shipped_hands

PEER = ("127.0.0.1", 40000)
STATES = {
    Mode.TWO: (MasterState.GRASP2, MasterState.MANIPULATION2),
    Mode.THREE: (MasterState.GRASP3, MasterState.MANIPULATION3),
    Mode.FIVE: (MasterState.GRASP5, MasterState.MANIPULATION5),
    Mode.PISTOL: (MasterState.GRASP_PISTOL, MasterState.MANIPULATION_PISTOL),
}
out = {}
for name in shipped_hands():
    hand = load_hand(name)
    for mode, (grasp, manipulation) in STATES.items():
        words = [encode(StateWord(MasterStatus(grasp)))] * 135
        for dof in MODE_DOFS[mode]:
            state = StateWord(MasterStatus(manipulation, dof))
            words += [encode(state)] * 2
            if dof is Dof.PG:
                levels = (*range(1, 16), *range(14, -1, -1))
            else:
                levels = (*range(1, 8), *range(6, -8, -1), *range(-6, 1))
            for level in levels:
                words += [encode(ValueWord(dof, level))] * 6 + [encode(state)]
        ctl = HandController(hand=hand)
        home = Pose(hand.object_home.copy(), np.eye(3))
        objects = {n: home for n in hand.objects}
        machine, sent, rows = SlaveMachine(start=0.0), 0, []
        for tick in range(round(len(words) / 90 * 1000)):
            t = tick * 1e-3
            while sent < len(words) and sent / 90 <= t:
                machine.receive(bytes((words[sent],)), PEER, t)
                sent += 1
            ctl.set_target(machine.tick(t), t)
            cmd = ctl.step(t, objects)
            task = [cmd.task[d] for d in Dof]
            phase = list(type(cmd.phase)).index(cmd.phase)
            rows.append([*cmd.q.ravel(), *task, phase, len(ctl.blocked)])
        out[f"{name} {mode.value}"] = np.array(rows)
np.savez(sys.argv[1], **out)
"""


def run(src: Path, out: Path) -> dict[str, np.ndarray]:
    env = {"PYTHONPATH": str(src), "PATH": "/usr/bin:/bin"}
    subprocess.run([sys.executable, "-c", RUN, str(out)], check=True, env=env)
    with np.load(out) as data:
        return {k: data[k] for k in data.files}


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        raise SystemExit("usage: python scripts/controller_equivalence.py OTHER_SRC")
    other = Path(argv[0]).resolve()
    if not (other / "handyman" / "__init__.py").is_file():
        # Without it the other process would import this tree and compare it with itself.
        raise SystemExit(f"{argv[0]}: no handyman package there (give a release's src)")
    with tempfile.TemporaryDirectory() as tmp:
        theirs = run(other, Path(tmp) / "other.npz")
        ours = run(HERE, Path(tmp) / "this.npz")
    differ = False
    print(f"{'session':18s} {'ticks':>6s} {'joints (rad)':>13s} {'task':>9s}  phases, blocked")
    for key, a in theirs.items():
        b = ours[key]
        joints = b.shape[1] - 9  # then 7 task values, the phase, the blocked count
        dq = float(np.abs(a[:, :joints] - b[:, :joints]).max())
        dt = float(np.abs(a[:, joints:-2] - b[:, joints:-2]).max())
        same = bool((a[:, -2:] == b[:, -2:]).all())
        differ |= dq > 0.0 or dt > 0.0 or not same
        agree = "the same" if same else "DIFFER"
        print(f"{key:18s} {len(a):6d} {dq:13.3g} {dt:9.3g}  {agree}")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
