"""The hand's kinematics and task-space controller, alone (numpy) and driving the MuJoCo
simulation: grasps in every mode, each DoF in turn, the trigger, safety behaviour."""

import functools
import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from handyman.core.hand.controller import ControllerConfig, HandController, Phase
from handyman.core.hand.kinematics import FingerKinematics, _chain, _dls_step
from handyman.core.hand.model import GRASPS, JOINT_LOWER, JOINT_UPPER, OBJECT_HOME, STANDBY_Q
from handyman.core.hand.pose import (
    DOFS,
    Pose,
    compose,
    matrix_rotvec,
    rotvec_matrix,
    task_pose,
    task_pose_between,
    task_vector,
)
from handyman.core.slave import SlaveState, TaskTarget
from handyman.core.vocabulary import MODE_DOFS, Dof, Mode, TaskPosition
from handyman.edges.hands import load_hand, shipped_hands
from handyman.errors import HandymanError

os.environ.setdefault("MUJOCO_GL", "egl")

FD_STEP = 1e-6  # rad, central differences
ATOL_JAC = 1e-8  # m/rad: analytic against finite-difference Jacobian
IK_TOL = 1e-7  # m: a reachable target is met this closely
MOVE_TOL = 0.05  # mm or deg: the held object's displacement against the command
TRIGGER_TOL = 0.5  # mm: trigger travel against PG (the finger presses a 60 N/m spring)
TIP_TOL = 0.5  # mm: fingertips stay this close to their contact targets while held
PENETRATION_TOL = 1.0  # mm: deepest contact while holding and manipulating
DT = 1 / 90  # the slave's target rate
STEP = {True: 8.0, False: 5.0}  # commanded amount per DoF: deg (rotations), mm
HOME = Pose(OBJECT_HOME.copy(), np.eye(3))


def tgt(state, mode=None, dof=None, task=TaskPosition.ZERO, holding=False, lost=False):
    held = state in (SlaveState.GRASP, SlaveState.MANIPULATION)
    return TaskTarget(state, mode, dof, held, task, holding or lost, lost)


# -- kinematics (numpy) --------------------------------------------------------------


def test_jacobian_matches_finite_differences():
    kin = FingerKinematics()
    rng = np.random.default_rng(0)
    q = rng.uniform(JOINT_LOWER, JOINT_UPPER, size=(20, 5, 3))  # a batch
    _, jac = kin.jacobian(q)
    numeric = np.empty_like(jac)
    for j in range(3):
        dq = np.zeros(3)
        dq[j] = FD_STEP
        numeric[..., j] = (kin.fingertips(q + dq) - kin.fingertips(q - dq)) / (2 * FD_STEP)
    np.testing.assert_allclose(jac, numeric, atol=ATOL_JAC)


@pytest.mark.parametrize("name", shipped_hands())
def test_the_solvers_float_chain_is_the_numpy_kinematics(name):
    """The IK's per-finger float formulas (fingertip, Jacobian, damped step) agree with the
    numpy kinematics and numpy's solve, on hands with side and roll abduction."""
    kin = FingerKinematics(load_hand(name))
    rng = np.random.default_rng(2)
    for q in rng.uniform(kin.lower, kin.upper, size=(30, kin.n, 3)):
        tips, jac = kin.jacobian(q)
        err = rng.normal(scale=1e-3, size=3)
        for f in range(kin.n):
            p, j = _chain(q[f].tolist(), kin._links[f], kin._rolls[f], jacobian=True)
            rot = kin.base_rot[f]
            np.testing.assert_allclose(rot @ p + kin.base_pos[f], tips[f], atol=1e-15)
            jl = np.array(j).reshape(3, 3)
            np.testing.assert_allclose(rot @ jl, jac[f], atol=1e-15)
            drop = rng.random(3) < 0.3
            jm = jl * ~drop
            want = np.linalg.solve(jm.T @ jm + 4e-6 * np.eye(3), jm.T @ err)
            got = _dls_step(j, err.tolist(), drop.tolist(), 4e-6)
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-15)
            np.testing.assert_array_equal(np.array(got)[drop], 0.0)


def test_ik_error_decreases_monotonically_and_converges():
    kin = FingerKinematics()
    rng = np.random.default_rng(1)
    start = STANDBY_Q + np.array([0.0, 0.4, 0.4])
    solved = 0
    while solved < 10:
        goal_q = rng.uniform(JOINT_LOWER, JOINT_UPPER, size=(5, 3))
        target = kin.fingertips(goal_q)
        errors = np.array(
            [kin.solve(target, start, iterations=n, tol=0.0).error for n in range(30)]
        )
        assert np.all(np.diff(errors, axis=0) <= 1e-15), "the error rose"  # (iterations, 5)
        # Convergence where the target is well conditioned: the fingertip at least 20 mm
        # from the abduction axis (nearer, abduction hardly moves it, and damped least
        # squares slows down there on purpose).
        local = kin.to_base(target)
        conditioned = np.hypot(local[:, 0], local[:, 1]) > 0.02
        assert np.all(errors[-1][conditioned] < IK_TOL)
        solved += int(conditioned.sum() > 0)


def test_ik_stays_within_joint_limits_for_unreachable_targets():
    kin = FingerKinematics()
    far = kin.fingertips(STANDBY_Q) + np.array([0.2, 0.0, -0.3])  # out of every reach
    sol = kin.solve(far, STANDBY_Q, iterations=50)
    assert np.all(sol.q >= JOINT_LOWER - 1e-12) and np.all(sol.q <= JOINT_UPPER + 1e-12)
    assert np.all(sol.error > 0.1)
    start = np.linalg.norm(far - kin.fingertips(STANDBY_Q), axis=-1)
    assert np.all(sol.error <= start)


def test_ik_mask_leaves_other_fingers_alone():
    kin = FingerKinematics()
    q0 = STANDBY_Q + 0.3
    target = kin.fingertips(STANDBY_Q + np.array([0.1, 0.5, 0.5]))
    mask = np.array([True, False, True, False, False])
    sol = kin.solve(target, q0, mask=mask, tol=1e-12)
    np.testing.assert_array_equal(sol.q[~mask], kin.clip(q0)[~mask])
    assert np.all(sol.error[mask] < IK_TOL)


def test_pose_algebra_and_task_displacement():
    rng = np.random.default_rng(2)
    for _ in range(20):
        v = rng.uniform(-2.5, 2.5, 3)
        np.testing.assert_allclose(matrix_rotvec(rotvec_matrix(v)), v, atol=1e-12)
        r = rotvec_matrix(v)
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
        task = rng.uniform(-30, 30, len(DOFS))
        task[DOFS.index(Dof.PG)] = 0.0
        np.testing.assert_allclose(task_vector(task_pose(task)), task, atol=1e-9)
        a = Pose(rng.normal(size=3), r)
        pts = rng.normal(size=(4, 3))
        np.testing.assert_allclose((a @ a.inverse()).apply(pts), pts, atol=1e-12)
    # One DoF is the plain rotation about its axis.
    x = np.zeros(len(DOFS))
    x[DOFS.index(Dof.ZR)] = 90.0
    np.testing.assert_allclose(task_pose(x).apply([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0], atol=1e-12)


_vec = st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3)


@settings(max_examples=60, deadline=None)
@given(_vec, _vec, _vec, _vec, st.lists(st.floats(-40.0, 40.0), min_size=7, max_size=7))
def test_the_float_poses_are_the_array_poses(v, p, w, q, task):
    """The controller's per-tick pose arithmetic on floats (``compose``, ``apply_rows``,
    ``task_pose_between``) is the numpy one, to rounding."""
    a = Pose(np.array(p), rotvec_matrix(np.array(v)))
    b = Pose(np.array(q), rotvec_matrix(np.array(w)))
    rot, pos = compose(a.rows(), b.rows())
    np.testing.assert_allclose(rot, (a @ b).rot, atol=1e-12)
    np.testing.assert_allclose(pos, (a @ b).pos, atol=1e-12)
    pts = np.array([v, p, w])  # (3, 3)
    np.testing.assert_allclose(a.apply_rows(pts.tolist()), a.apply(pts), atol=1e-12)
    between = task_pose_between(a.rows(), task, b.rows())
    want = a @ task_pose(np.array(task)) @ b
    np.testing.assert_allclose(between.rot, want.rot, atol=1e-12)
    np.testing.assert_allclose(between.pos, want.pos, atol=1e-12)


# -- controller (numpy) --------------------------------------------------------------


def _run(ctl, target, seconds, t0, objects=None):
    objects = objects or {"rod": HOME, "pistol": HOME}
    t = t0
    cmds = []
    for i in range(round(seconds / ctl.config.dt)):
        if i % 11 == 0:
            ctl.set_target(target, t)
        cmds.append(ctl.step(t, objects))
        t += ctl.config.dt
    return cmds, t


def test_config_rejects_bad_values():
    with pytest.raises(ValueError, match="joint_speed"):
        ControllerConfig(joint_speed=0.0)


def test_grasp_postures_are_clear_and_unused_fingers_stay_open():
    ctl = HandController()
    for mode in Mode:
        grasp = GRASPS[mode.value]
        rod = None if grasp.trigger is not None else HOME
        assert ctl.clearance(ctl.pregrasp[mode], mode, rod) >= 0.0, mode
        cmds, _ = _run(ctl, tgt(SlaveState.GRASP, mode), 1.0, 0.0)
        assert cmds[-1].phase is Phase.HOLD, mode
        unused = [f for f in range(5) if f not in grasp.fingers]
        for cmd in cmds:
            np.testing.assert_array_equal(cmd.q[unused], STANDBY_Q[unused])
        assert ctl.clearance(cmds[-1].q, mode, rod) >= 0.0
        _run(ctl, tgt(SlaveState.STANDBY), 0.5, 1.0)
        assert ctl.phase is Phase.STANDBY


@settings(max_examples=25, deadline=None)
@given(
    mode=st.sampled_from([Mode.TWO, Mode.THREE, Mode.FIVE]),
    hand=st.sampled_from(shipped_hands()),
    seed=st.integers(0, 2**32 - 1),
    scale=st.sampled_from([1e-4, 1e-3, 1e-2]),
)
def test_the_incremental_collision_check_agrees_with_the_full_one(mode, hand, seed, scale):
    """``_clear`` answers from its rules' budget (motion bounds since each rule was last
    computed) whenever it can; its answer is that of the full computation, along random
    walks of the joints and the rod from the grasp, small steps (the bounds hold) to large
    ones (the rules break)."""
    spec = load_hand(hand)
    ctl, oracle = HandController(hand=spec), HandController(hand=spec)
    rng = np.random.default_rng(seed)
    q, rod = ctl.pregrasp[mode], Pose(spec.object_home.copy(), np.eye(3))
    full = 0
    link_points = ctl.kin.link_points

    def counted(q):
        nonlocal full
        full += 1
        return link_points(q)

    ctl.kin.link_points = counted
    for _ in range(60):
        q = ctl.kin.clip(q + rng.normal(0.0, scale, q.shape))
        rod = Pose(
            rod.pos + rng.normal(0.0, scale * 0.02, 3),
            rod.rot @ rotvec_matrix(rng.normal(0.0, scale, 3)),
        )
        assert ctl._clear(q.tolist(), mode, rod) == (oracle.clearance(q, mode, rod) >= 0.0)
    if scale == 1e-4:
        assert full < 60  # the bounds did answer
    assert full > 0


@pytest.mark.parametrize("hand", shipped_hands())
@pytest.mark.parametrize("mode", [Mode.TWO, Mode.THREE, Mode.FIVE], ids=lambda m: m.value)
def test_the_collision_check_of_a_held_object_is_the_full_one_and_seldom_full(hand, mode):
    """Through a hold that moves the object along each DoF of the mode out and back, as the
    master commands it, every answer of ``_clear`` is the full computation's; and the
    fingers on the object, whose points near it are computed again alone, leave the full
    computation of every link point to a few ticks in a hundred."""
    spec = load_hand(hand)
    ctl, oracle = HandController(hand=spec), HandController(hand=spec)
    counts = {"full": 0, "calls": 0}
    link_points, clear = ctl.kin.link_points, ctl._clear

    def counted(q):
        counts["full"] += 1
        return link_points(q)

    def checked(rows, mode_, pose, *, rod=True):
        counts["calls"] += 1
        got = clear(rows, mode_, pose, rod=rod)
        assert got == (oracle.clearance(np.array(rows), mode_, pose if rod else None) >= 0.0)
        return got

    ctl.kin.link_points, ctl._clear = counted, checked
    objects = {name: Pose(spec.object_home.copy(), np.eye(3)) for name in spec.objects}
    _, t = _run(ctl, tgt(SlaveState.GRASP, mode), 2.0, 0.0, objects)
    assert ctl.phase is Phase.HOLD
    for dof in MODE_DOFS[mode]:
        for amount in (6.0, -6.0, 0.0):
            target = tgt(SlaveState.MANIPULATION, mode, dof, TaskPosition(**{dof.name: amount}))
            _, t = _run(ctl, target, 0.4, t, objects)
    assert counts["calls"] > 1000  # the DoFs did move
    assert counts["full"] < 0.05 * counts["calls"]


@pytest.mark.parametrize("name", shipped_hands())
def test_one_fingers_float_margins_are_the_array_ones(name):
    """The joint centres on floats are the skeleton, and a link point's margin from the
    object computed alone on floats (``_rod_keys``) is the full computation's, for random
    postures and object poses."""
    spec = load_hand(name)
    ctl = HandController(hand=spec)
    kin = ctl.kin
    rng = np.random.default_rng(5)
    for _ in range(20):
        q = rng.uniform(kin.lower, kin.upper, size=(kin.n, 3))
        rows = q.tolist()
        np.testing.assert_allclose(
            np.array(kin.skeleton_rows(rows, list(range(kin.n)))), kin.skeleton(q), atol=1e-15
        )
        rod = Pose(
            spec.object_home + rng.normal(0.0, 0.01, 3), rotvec_matrix(rng.normal(0, 0.5, 3))
        )
        for mode in (Mode.TWO, Mode.THREE, Mode.FIVE):
            want = ctl._rod_margins(kin.link_points(q), mode, rod)  # (n, K)
            for f in range(kin.n):
                nodes = kin.skeleton_rows(rows, [f])[0]
                keys = [-1.0] * want.shape[1]  # every point computed, with nothing spent
                got = ctl._rod_keys(nodes, rod.rows(), mode, f, keys, 0.0)
                if got is None:
                    assert want[f].min() < 0.0
                else:
                    np.testing.assert_allclose(got, want[f], rtol=0.0, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(
    hand=st.sampled_from(shipped_hands()),
    seed=st.integers(0, 2**32 - 1),
    reach=st.sampled_from([1e-3, 1e-2, 5e-2]),
)
def test_the_float_solve_is_the_array_solve(hand, seed, reach):
    """``solve_rows`` (the moving tick's) gives the angles and errors ``solve`` gives,
    bit for bit, for random subsets of fingers and targets near and far from reach."""
    kin = FingerKinematics(load_hand(hand))
    rng = np.random.default_rng(seed)
    q0 = rng.uniform(kin.lower, kin.upper)  # (n, 3)
    mask = rng.random(kin.n) < 0.6
    target = kin.fingertips(rng.uniform(kin.lower, kin.upper)) * (1 - reach) + rng.normal(
        0.0, reach, (kin.n, 3)
    )
    want = kin.solve(target, q0, iterations=3, mask=mask)
    goal = [row if m else None for row, m in zip(target.tolist(), mask.tolist(), strict=True)]
    rows, errors = kin.solve_rows(goal, q0.tolist(), iterations=3)
    assert np.array_equal(np.array(rows), want.q)
    assert [e is None for e in errors] == (~mask).tolist()
    assert [e for e in errors if e is not None] == want.error[mask].tolist()


def test_link_points_are_the_skeleton_interpolated():
    """The link points from the link vectors are the weighted skeleton (and the skeleton's
    last point the fingertip), for batches of poses on every shipped hand."""
    rng = np.random.default_rng(4)
    for name in shipped_hands():
        kin = FingerKinematics(load_hand(name))
        q = rng.uniform(kin.lower, kin.upper, size=(7, kin.n, 3))
        skeleton = kin.skeleton(q)  # (7, n, 4, 3)
        np.testing.assert_allclose(kin.link_points(q), kin.link_weights @ skeleton, atol=1e-15)
        np.testing.assert_allclose(skeleton[..., 3, :], kin.fingertips(q), atol=1e-15)
        links = np.linalg.norm(np.diff(skeleton, axis=-2), axis=-1)  # (7, n, 3)
        np.testing.assert_allclose(links, np.broadcast_to(kin.links, links.shape), atol=1e-15)


def test_task_motion_is_smooth_and_speed_limited():
    cfg = ControllerConfig()
    ctl = HandController(cfg)
    _, t = _run(ctl, tgt(SlaveState.GRASP, Mode.THREE), 1.0, 0.0)
    cmds, _ = _run(
        ctl, tgt(SlaveState.MANIPULATION, Mode.THREE, Dof.XT, TaskPosition(XT=10.0)), 0.5, t
    )
    xt = np.array([c.task.XT for c in cmds])
    assert xt[-1] == pytest.approx(10.0)
    assert np.all(np.diff(xt) >= 0.0)
    assert np.max(np.diff(xt)) <= cfg.linear_speed * cfg.dt + 1e-12
    q = np.array([c.q for c in cmds])
    assert np.max(np.abs(np.diff(q, axis=0))) <= cfg.joint_speed * cfg.dt + 1e-12


def test_a_dof_the_hand_cannot_reach_stops_at_the_edge():
    ctl = HandController()
    _, t = _run(ctl, tgt(SlaveState.GRASP, Mode.FIVE), 1.0, 0.0)
    target = tgt(SlaveState.MANIPULATION, Mode.FIVE, Dof.XT, TaskPosition(XT=-15.0))
    cmds, t = _run(ctl, target, 1.0, t)
    edge = cmds[-1].task.XT
    assert -15.0 < edge < -2.0  # five fingers cannot pull the rod 15 mm to the palm
    assert edge == cmds[-100].task.XT  # it stopped
    assert ctl.clearance(cmds[-1].q, Mode.FIVE, cmds[-1].object_target) >= 0.0
    # It comes back at once when the command does.
    cmds, _ = _run(ctl, tgt(SlaveState.MANIPULATION, Mode.FIVE, Dof.XT, TaskPosition()), 1.0, t)
    assert abs(cmds[-1].task.XT) < 1e-9


def test_dofs_outside_the_mode_are_ignored():
    ctl = HandController()
    _, t = _run(ctl, tgt(SlaveState.GRASP, Mode.TWO), 1.0, 0.0)
    cmds, _ = _run(
        ctl, tgt(SlaveState.MANIPULATION, Mode.TWO, Dof.ZR, TaskPosition(ZR=20.0, PG=5.0)), 0.5, t
    )
    assert cmds[-1].task == TaskPosition.ZERO


def test_holding_and_link_loss_freeze_the_command():
    ctl = HandController()
    _, t = _run(ctl, tgt(SlaveState.GRASP, Mode.THREE), 1.0, 0.0)
    cmds, t = _run(
        ctl, tgt(SlaveState.MANIPULATION, Mode.THREE, Dof.YR, TaskPosition(YR=4.0)), 0.02, t
    )
    last = cmds[-1]
    assert 0.0 < last.task.YR < 4.0  # mid-move
    for frozen in (dict(holding=True), dict(lost=True)):
        target = tgt(SlaveState.RELEASE, Mode.THREE, **frozen)  # anything else is ignored
        cmds, t = _run(ctl, target, 0.3, t)
        for c in cmds:
            np.testing.assert_array_equal(c.q, last.q)
            assert c.task == last.task and c.attached and c.holding


# -- the simulation ------------------------------------------------------------------


@pytest.fixture(scope="module")
def sim_robot():
    pytest.importorskip("mujoco", reason="needs the sim extra (MuJoCo)")
    from handyman.edges.mujoco.sim import SimRobot

    # No wall-time budget: every test steps the whole interval it asks for, however
    # loaded the machine (the budget is the live slave's, measured by the benchmarks).
    return functools.partial(SimRobot, step_budget=None)


class Session:
    """Drives a SimRobot like the slave does: a target every 1/90 s."""

    def __init__(self, robot):
        self.robot = robot
        self.t = 0.0

    def run(self, target, seconds):
        worst = 0.0
        for _ in range(round(seconds / DT)):
            self.t += DT
            self.robot.update(target, self.t)
            data = self.robot.data
            if data.ncon:
                worst = max(worst, -float(data.contact.dist[: data.ncon].min()))
        return worst * 1e3  # mm


def _displacement(robot, grasp_pose, frame, name):
    """The held object's task displacement (deg, mm) measured in the simulation."""
    now = robot.object_pose(name)
    return task_vector(frame.inverse() @ grasp_pose.inverse() @ now @ frame)


@pytest.mark.parametrize("mode", [Mode.TWO, Mode.THREE, Mode.FIVE], ids=lambda m: m.value)
def test_each_dof_moves_the_object_by_the_command_and_nothing_else(sim_robot, mode):
    with sim_robot() as robot:
        s = Session(robot)
        s.run(tgt(SlaveState.GRASP, mode), 1.2)
        ctl = robot.controller
        assert ctl.phase is Phase.HOLD and robot.object_state("rod") == "held"
        np.testing.assert_allclose(ctl.grasp_pose.pos, OBJECT_HOME, atol=2e-4)
        # Displacements count from the settled grasp: the fingertips' light touch tilts the
        # light rod on its (mass-scaled, soft) carrier weld by a few hundredths of a degree.
        grasp_pose, frame = robot.object_pose("rod"), ctl.grasp_frame
        dofs = MODE_DOFS[mode]
        assert (Dof.ZR in dofs) == (mode is not Mode.TWO)
        for dof in dofs:
            for value in (STEP[dof.rotational], 0.0):
                task = TaskPosition.ZERO.with_value(dof, value)
                depth = s.run(tgt(SlaveState.MANIPULATION, mode, dof, task), 0.4)
                moved = _displacement(robot, grasp_pose, frame, "rod")
                want = np.array([task[d] for d in DOFS])
                np.testing.assert_allclose(moved, want, atol=MOVE_TOL, err_msg=dof.value)
                tips = robot.fingertips()[list(GRASPS[mode.value].fingers)]
                aimed = robot.command.object_target.apply(GRASPS[mode.value].tips)
                assert np.linalg.norm(tips - aimed, axis=1).max() * 1e3 < TIP_TOL
                assert depth < PENETRATION_TOL
        assert robot.warnings() == {}


def test_two_finger_mode_cannot_turn_the_object_about_z(sim_robot):
    with sim_robot() as robot:
        s = Session(robot)
        s.run(tgt(SlaveState.GRASP, Mode.TWO), 1.2)
        before = robot.object_pose("rod")
        s.run(tgt(SlaveState.MANIPULATION, Mode.TWO, Dof.ZR, TaskPosition(ZR=20.0)), 0.5)
        after = robot.object_pose("rod")
        assert np.degrees(np.linalg.norm(matrix_rotvec(before.rot.T @ after.rot))) < MOVE_TOL
        np.testing.assert_allclose(after.pos, before.pos, atol=MOVE_TOL * 1e-3)


def test_pistol_trigger_moves_the_index_finger_on_the_trigger(sim_robot):
    with sim_robot() as robot:
        s = Session(robot)
        s.run(tgt(SlaveState.GRASP, Mode.PISTOL), 1.2)
        assert robot.object_state("pistol") == "held" and robot.object_state("rod") == "parked"
        grasp = GRASPS["pistol"]
        tool = robot.object_pose("pistol")
        tips0 = robot.fingertips()
        trigger0 = robot.trigger()
        for pg in (10.0, 0.0):
            s.run(tgt(SlaveState.MANIPULATION, Mode.PISTOL, Dof.PG, TaskPosition(PG=pg)), 0.5)
            assert (robot.trigger() - trigger0) * 1e3 == pytest.approx(pg, abs=TRIGGER_TOL)
            index = grasp.fingers[grasp.trigger]
            stroke = -(tool.rot @ grasp.normals[grasp.trigger])
            moved = robot.fingertips() - tips0
            assert moved[index] @ stroke * 1e3 == pytest.approx(pg, abs=TRIGGER_TOL)
            others = [f for f in range(5) if f != index]
            assert np.abs(moved[others]).max() * 1e3 < TIP_TOL
            np.testing.assert_allclose(robot.object_pose("pistol").pos, tool.pos, atol=1e-4)


def test_holding_keeps_the_simulated_hand_still(sim_robot):
    with sim_robot() as robot:
        s = Session(robot)
        s.run(tgt(SlaveState.GRASP, Mode.THREE), 1.2)
        s.run(tgt(SlaveState.MANIPULATION, Mode.THREE, Dof.XT, TaskPosition(XT=5.0)), 0.4)
        pose, tips, ctrl = robot.object_pose("rod"), robot.fingertips(), robot.data.ctrl.copy()
        for frozen in (dict(holding=True), dict(lost=True)):
            s.run(
                tgt(SlaveState.MANIPULATION, Mode.THREE, Dof.XT, TaskPosition(XT=-5.0), **frozen),
                0.3,
            )
            np.testing.assert_array_equal(robot.data.ctrl, ctrl)
            np.testing.assert_allclose(robot.object_pose("rod").pos, pose.pos, atol=2e-5)
            np.testing.assert_allclose(robot.fingertips(), tips, atol=2e-5)


def test_release_lets_go_and_standby_opens_the_hand(sim_robot):
    with sim_robot() as robot:
        s = Session(robot)
        s.run(tgt(SlaveState.GRASP, Mode.FIVE), 1.2)
        held = robot.object_pose("rod").pos
        s.run(tgt(SlaveState.RELEASE, Mode.FIVE), 0.6)
        assert robot.object_state("rod") == "free"
        assert robot.object_pose("rod").pos[2] < held[2] - 0.05  # it fell
        s.run(tgt(SlaveState.STANDBY), 0.6)
        np.testing.assert_allclose(robot.command.q, STANDBY_Q)
        assert robot.stats.released == 1 and robot.warnings() == {}
        # The next grasp gets the rod presented again.
        s.run(tgt(SlaveState.GRASP, Mode.THREE), 1.2)
        assert robot.controller.phase is Phase.HOLD and robot.stats.presented == 1


def test_update_skips_ahead_when_far_behind(sim_robot):
    with sim_robot(max_lag=0.05) as robot:
        robot.update(tgt(SlaveState.STANDBY), 1.0)
        assert robot.time == pytest.approx(0.05)
        assert robot.stats.skipped == pytest.approx(0.95)


def test_key_moment_snapshots(sim_robot, tmp_path):
    robot = sim_robot(snapshot_dir=tmp_path, snapshot_size=(160, 120))
    s = Session(robot)
    try:
        s.run(tgt(SlaveState.STANDBY), 0.1)
        s.run(tgt(SlaveState.GRASP, Mode.TWO), 0.3)
    except HandymanError as exc:
        pytest.skip(f"no offscreen OpenGL here: {exc}")
    robot.close()
    labels = [snap.label for snap in robot.snapshots]
    assert labels == ["end of standby", "final grasp 2"]
    assert all(snap.path.read_bytes()[:4] == b"\x89PNG" for snap in robot.snapshots)


def test_bad_scene_and_tick_are_reported(sim_robot, tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body/></worldbody></mujoco>")
    with pytest.raises(HandymanError, match="not a hand15 scene"):
        sim_robot(bad)
    with pytest.raises(HandymanError, match="timestep"):
        sim_robot(config=ControllerConfig(dt=0.002))
