"""Every hand, the same way: the shipped hands' MJCF agrees with their hand files, and a
third hand made here (three fingers, written to a temporary folder) is checked, grasped
and moved by the same controller, alone and in MuJoCo."""

import os
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from _helpers import run_cli
from handyman.core.hand.controller import HandController, Phase
from handyman.core.hand.kinematics import FingerKinematics
from handyman.core.hand.pose import Pose, task_vector
from handyman.core.hand.reach import range_of_motion
from handyman.core.slave import SlaveState, TaskTarget
from handyman.core.vocabulary import MODE_DOFS, Dof, Mode, TaskPosition
from handyman.edges.hands import load_hand, mjcf_path, shipped_hands
from handyman.errors import HandFileError

os.environ.setdefault("MUJOCO_GL", "egl")

FD_STEP = 1e-6
ATOL_JAC = 1e-8  # m/rad
DT = 1 / 90
MOVE_TOL = 0.15  # mm or deg: the commanded DoF's measured displacement against the command
CROSS_TOL = 0.5  # mm or deg: the other DoFs while one moves (docs/range-of-motion.md)
STEP = {True: 8.0, False: 5.0}  # deg, mm


def tgt(state, mode=None, dof=None, task=TaskPosition.ZERO):
    held = state in (SlaveState.GRASP, SlaveState.MANIPULATION)
    return TaskTarget(state, mode, dof, held, task, False, False)


def _mujoco():
    return pytest.importorskip("mujoco", reason="needs the sim extra (MuJoCo)")


# -- a synthetic hand: hand15 less its ring and little fingers ----------------------


def three_finger_hand(folder: Path) -> Path:
    """Write a three-finger hand (thumb, index, middle) to ``folder``: hand15's MJCF with
    two fingers cut out, and a hand file whose five-finger mode is all three fingers."""
    src = mjcf_path(load_hand("hand15")).parent
    tree = ET.parse(src / "hand.xml")
    root = tree.getroot()
    root.set("model", "tri3")
    gone = ("ring", "little")
    for parent in root.iter():
        for child in list(parent):
            name = child.get("name", "") + child.get("joint", "") + child.get("joint1", "")
            if any(name.startswith(f"{g}_") for g in gone):
                parent.remove(child)
    tree.write(folder / "tri.xml")
    scene = (src / "scene.xml").read_text(encoding="utf-8").replace("hand.xml", "tri.xml")
    (folder / "tri-scene.xml").write_text(scene, encoding="utf-8")
    text = (src / "hand.toml").read_text(encoding="utf-8")
    blocks = re.split(r"(?m)^(?=\[)", text)
    kept = [b for b in blocks if not re.search(r'name = "(ring|little)"', b)]
    text = "".join(kept)
    text = text.replace('name = "hand15"', 'name = "tri3"')
    text = text.replace('mjcf = "hand.xml"', 'mjcf = "tri.xml"')
    text = text.replace('scene = "scene.xml"', 'scene = "tri-scene.xml"')
    text = re.sub(r'\s*\{ finger = "(ring|little)"[^}]*\},', "", text)
    text = text.replace(
        '[grasp.5]\nobject = "rod"', '[grasp.5]\nobject = "rod"\nnote = "all three"'
    )
    (folder / "hand.toml").write_text(text, encoding="utf-8")
    return folder


@pytest.fixture(scope="module")
def tri(tmp_path_factory):
    return load_hand(three_finger_hand(tmp_path_factory.mktemp("tri3")))


def test_the_synthetic_hand_is_three_fingers(tri):
    assert tri.name == "tri3" and tri.finger_names == ("thumb", "index", "middle")
    assert tri.grasps[Mode.FIVE].fingers == (0, 1, 2)
    assert tri.grasps[Mode.PISTOL].trigger == 1


# -- without MuJoCo ------------------------------------------------------------------


@pytest.mark.parametrize("name", [*shipped_hands(), "tri3"])
def test_jacobian_matches_finite_differences(name, tri):
    hand = tri if name == "tri3" else load_hand(name)
    kin = FingerKinematics(hand)
    q = np.random.default_rng(0).uniform(hand.lower, hand.upper, size=(10, *hand.lower.shape))
    _, jac = kin.jacobian(q)
    for j in range(3):
        dq = np.zeros(3)
        dq[j] = FD_STEP
        numeric = (kin.fingertips(q + dq) - kin.fingertips(q - dq)) / (2 * FD_STEP)
        np.testing.assert_allclose(jac[..., j], numeric, atol=ATOL_JAC)


def test_the_controller_grasps_and_moves_the_synthetic_hand(tri):
    ctl = HandController(hand=tri)
    home = Pose(tri.object_home.copy(), np.eye(3))
    objects = {name: home for name in tri.objects}
    t = 0.0
    for target, seconds in (
        (tgt(SlaveState.GRASP, Mode.FIVE), 2.0),
        (tgt(SlaveState.MANIPULATION, Mode.FIVE, Dof.XR, TaskPosition(XR=6.0)), 0.5),
    ):
        ctl.set_target(target, t)
        for _ in range(round(seconds / ctl.config.dt)):
            cmd = ctl.step(t, objects)
            t += ctl.config.dt
    assert cmd.phase is Phase.HOLD and cmd.q.shape == (3, 3)
    assert pytest.approx(6.0) == cmd.task.XR
    assert cmd.object_target is not None


def test_an_unreachable_grasp_is_named(tri, tmp_path):
    folder = three_finger_hand(tmp_path)
    text = (folder / "hand.toml").read_text(encoding="utf-8")
    text = text.replace("home = [0.0565, 0.005, 0.1684]", "home = [0.3, 0.005, 0.1684]")
    (folder / "hand.toml").write_text(text, encoding="utf-8")
    with pytest.raises(HandFileError, match=r"hand\.toml: grasp\.2: the controller cannot"):
        range_of_motion(load_hand(folder), modes=(Mode.TWO,))


# -- with MuJoCo ---------------------------------------------------------------------


@pytest.mark.parametrize("name", [*shipped_hands(), "tri3"])
def test_the_mjcf_agrees_with_the_hand_file(name, tri):
    _mujoco()
    from handyman.edges.mujoco.handcheck import check_scene

    hand = tri if name == "tri3" else load_hand(name)
    model = check_scene(hand, poses=50)  # names, limits, couplings, fingertips to 1 µm
    assert model.nu == 3 * len(hand.fingers) + len(hand.fixed)


def _broken(tmp_path, old, new, file="tri.xml"):
    folder = three_finger_hand(tmp_path)
    path = folder / file
    text = path.read_text(encoding="utf-8")
    assert old in text
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    return load_hand(folder)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('name="index_tip"', 'name="index_end"', r"finger\[1\]\.tip: no site 'index_tip'"),
        (
            '<joint range="-0.261799 0.261799" />',
            "<joint />",
            r"finger\[0\]\.joints: joint 'thumb_abd' has no range",
        ),
        (
            'polycoef="0 1 0 0 0"',
            'polycoef="0 0.5 0 0 0"',
            r"finger\[0\]\.coupled: joint 'thumb_dip' has no 1:1",
        ),
        (
            'pos="-0.002529881 0.03680013 0.107783545"',
            'pos="-0.002529881 0.03680013 0.110783545"',
            r"finger\[1\]\.base_pos/base_rpy/links: the fingertip lies 3\.000 mm",
        ),
    ],
    ids=["missing site", "joint without a limit", "coupling", "base frame"],
)
def test_a_mismatch_between_mjcf_and_hand_file_is_one_line(tmp_path, old, new, message):
    _mujoco()
    from handyman.edges.mujoco.handcheck import check_scene

    hand = _broken(tmp_path, old, new)
    with pytest.raises(HandFileError, match=message) as info:
        check_scene(hand)
    assert "\n" not in str(info.value) and str(info.value).startswith(hand.source)


class Session:
    """Drives a SimRobot like the slave does: a target every 1/90 s."""

    def __init__(self, robot):
        self.robot, self.t = robot, 0.0

    def run(self, target, seconds):
        for _ in range(round(seconds / DT)):
            self.t += DT
            self.robot.update(target, self.t)


@pytest.mark.parametrize(
    ("name", "mode"), [("allegro16", Mode.THREE), ("allegro16", Mode.FIVE), ("tri3", Mode.FIVE)]
)
def test_each_dof_moves_the_object_and_nothing_else(name, mode, tri):
    _mujoco()
    from handyman.edges.mujoco.sim import SimRobot

    hand = tri if name == "tri3" else load_hand(name)
    # A generous step budget: the simulation keeps up with the session on a loaded machine.
    with SimRobot(hand=hand, step_budget=None, max_lag=100.0) as robot:
        s = Session(robot)
        s.run(tgt(SlaveState.GRASP, mode), 2.0)
        ctl = robot.controller
        assert ctl.phase is Phase.HOLD, ctl.phase
        grasp_pose, frame = robot.object_pose(ctl.object_name), ctl.grasp_frame
        for dof in MODE_DOFS[mode]:
            amount = STEP[dof.rotational]
            s.run(tgt(SlaveState.MANIPULATION, mode, dof, TaskPosition(**{dof.value: amount})), 0.8)
            now = robot.object_pose(ctl.object_name)
            moved = task_vector(frame.inverse() @ grasp_pose.inverse() @ now @ frame)  # (7,)
            k = list(Dof).index(dof)
            assert moved[k] == pytest.approx(amount, abs=MOVE_TOL), dof
            others = np.delete(moved, [k, list(Dof).index(Dof.PG)])
            assert np.all(np.abs(others) <= CROSS_TOL), (dof, moved)
            s.run(tgt(SlaveState.MANIPULATION, mode, dof, TaskPosition.ZERO), 0.5)
        assert robot.warnings() == {}


def test_the_allegro_trigger_follows_pg():
    _mujoco()
    from handyman.edges.mujoco.sim import SimRobot

    with SimRobot(hand=load_hand("allegro16"), step_budget=None, max_lag=100.0) as robot:
        s = Session(robot)
        s.run(tgt(SlaveState.GRASP, Mode.PISTOL), 2.0)
        assert robot.controller.phase is Phase.HOLD
        trigger0 = robot.trigger()
        s.run(tgt(SlaveState.MANIPULATION, Mode.PISTOL, Dof.PG, TaskPosition(PG=10.0)), 1.0)
        assert (robot.trigger() - trigger0) * 1e3 == pytest.approx(10.0, abs=0.5)


# -- the command line ------------------------------------------------------------------


def test_hand_list_names_the_shipped_hands(capsys):
    code, out, _ = run_cli(capsys, "hand", "list")
    assert code == 0
    assert [line.split("\t")[0] for line in out.splitlines()] == list(shipped_hands())


def test_hand_check_of_a_bad_file_is_one_line_and_exit_1(capsys, tmp_path):
    folder = three_finger_hand(tmp_path)
    path = folder / "hand.toml"
    path.write_text(path.read_text(encoding="utf-8").replace("tip_radius = 0.008", ""))
    code, out, err = run_cli(capsys, "hand", "check", str(folder))
    assert code == 1 and out == ""
    assert err.strip().count("\n") == 0
    assert re.search(r"hand\.toml:\d+: hand\.tip_radius: missing", err), err


def test_hand_check_of_the_synthetic_hand_prints_its_range(capsys, tmp_path):
    _mujoco()
    folder = three_finger_hand(tmp_path)
    code, out, err = run_cli(capsys, "hand", "check", str(folder))
    assert code == 0, err
    assert "tri3: 3 fingers" in out and "forward kinematics agree" in out
    rows = [line.split() for line in out.splitlines() if re.match(r"(2|3|5|pistol) +[A-Z]", line)]
    assert {(r[0], r[1]) for r in rows} == {(m.value, d.value) for m in Mode for d in MODE_DOFS[m]}
    xr = next(r for r in rows if r[:2] == ["5", "XR"])
    assert float(xr[2]) < 0.0 < float(xr[3])
