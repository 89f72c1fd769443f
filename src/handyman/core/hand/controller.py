"""The slave's local task-space controller: 90 Hz task targets in, 1 kHz joint targets out.

Pure numpy: the controller sees the world only through the object poses it is given each
tick and answers with a :class:`HandCommand` (the hand's joint targets, and where a held
object should be). Everything about the hand (fingers, limits, grasps, objects, speed
limits) comes from its :class:`~handyman.core.hand.spec.HandSpec`.
:class:`~handyman.edges.mujoco.sim.SimRobot` connects it to MuJoCo; a real hand would
connect it the same way.

What it does per slave state (``docs/hand.md``, "Controller"):

* ``standby``: move to the open hand (the spec's ``standby`` posture).
* ``grasp`` / ``manipulation`` in a mode: the preprogrammed approach (a joint-space move to
  the mode's pre-grasp posture), the close (the used fingertips move in straight lines onto
  their contact points on the object as it is now), then hold: the object counts as
  attached. Unused fingers keep the open posture: out of the way, not retracted into the
  workspace (thesis 2.2).
* While held, the object's target pose is its pose at grasp composed with the task
  displacement (about the grasp centre, in the grasp-time object axes); the fingertip
  targets are the contact points carried along; per-finger inverse kinematics
  (:class:`~handyman.core.hand.kinematics.FingerKinematics`) gives the joints. In pistol-grip
  mode the tool stays put and the trigger travel moves the trigger finger's fingertip
  along the trigger's stroke.
* ``release``: let go at once and open to the pre-grasp posture.
* ``holding`` or ``link_lost``: repeat the last command exactly.

Smoothness and limits: each new 90 Hz task value is reached by a linear ramp over one
command period (a first-order hold), then rate-limited per DoF. A DoF whose next step would
put a fingertip out of reach, or a finger into the object or into another finger, stops
where it is while the others go on: the object never leaves the fingers, and the reachable
range is what the hand can really do. Joint targets are rate-limited to the joints'
velocity limit.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from enum import Enum

import numpy as np
from numpy.typing import NDArray

from ..slave import SlaveState, TaskTarget
from ..vocabulary import MODE_DOFS, Dof, Mode, TaskPosition
from .default import default_hand
from .kinematics import FingerKinematics
from .pose import DOFS, Pose, Rows, task_pose_between
from .spec import Grasp, HandSpec

__all__ = ["ControllerConfig", "HandCommand", "HandController", "Phase"]

Array = NDArray[np.float64]

_N = len(DOFS)
_PG = DOFS.index(Dof.PG)


class Phase(Enum):
    """What the hand is doing; the value is its name in logs."""

    STANDBY = "standby"
    APPROACH = "approach"
    CLOSE = "close"
    HOLD = "hold"
    MISSED = "missed"
    RELEASE = "release"


@dataclass(frozen=True)
class HandCommand:
    """The controller's output for one tick.

    Attributes:
        q: ``(n, 3)`` joint targets [abd, mcp, pip] per finger (rad).
        phase: the controller's phase.
        mode: the grasp mode (None in standby).
        object: body name of the object the phase is about (None in standby).
        attached: the object is held: it should follow ``object_target``.
        object_target: where the held object should be (None unless attached).
        task: the displacement the object has actually been given (deg, mm), after
            speed limits and reachability; the trigger travel in ``task.PG``.
        holding: the command was frozen by ``holding`` / ``link_lost``.
    """

    q: Array
    phase: Phase
    mode: Mode | None
    object: str | None
    attached: bool
    object_target: Pose | None
    task: TaskPosition
    holding: bool


@dataclass(frozen=True)
class ControllerConfig:
    """Controller settings.

    Attributes:
        dt: tick (s).
        command_period: the period of incoming task targets (s): the interpolation ramp.
        joint_speed: joint-target speed limit (rad/s); :meth:`for_hand` takes the hand's.
        linear_speed: task translation and trigger speed limit (mm/s); the hand's task
            limits in :meth:`for_hand`.
        angular_speed: task rotation speed limit (deg/s); same.
        close_speed: fingertip speed while closing on the object (m/s).
        approach_gap: pre-grasp distance of the fingertip surface from the object (m).
        reach_tol: largest fingertip IK error (m) that still counts as reached.
        link_gap: least clearance (m) kept between a finger's links and the held object
            (the touching fingertip and its distal phalanx excepted) and between fingers.
        ik_iterations: inverse-kinematics iterations per solve (warm-started).
        missed_after: seconds the close may overrun before the grasp counts as missed.
    """

    dt: float = 0.001
    command_period: float = 1.0 / 90.0
    joint_speed: float = 3.14
    linear_speed: float = 40.0
    angular_speed: float = 60.0
    close_speed: float = 0.05
    approach_gap: float = 0.015
    reach_tol: float = 2e-4
    link_gap: float = 5e-4
    ik_iterations: int = 6
    missed_after: float = 0.3

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(f"ControllerConfig.{name} must be positive, got {value!r}")

    @classmethod
    def for_hand(cls, hand: HandSpec, **overrides: float) -> ControllerConfig:
        """The settings with ``hand``'s joint speed and task-space limits, then
        ``overrides``."""
        values: dict[str, float] = {
            "joint_speed": hand.joint_speed,
            "linear_speed": hand.task.linear_speed,
            "angular_speed": hand.task.angular_speed,
        }
        values.update(overrides)
        return cls(**values)  # type: ignore[arg-type]


@dataclass(frozen=True)
class _Budget:
    """What the collision rules have left, as of the joints ``q`` and the object at
    ``frame``.

    The finger pairs' margins are those of the last time they were computed, at the
    joints ``pair_q``. The link points' rules from the object are kept as keys: ``moved``
    adds up, per finger, the joint bound of every step since the hold's first check (m),
    ``carried`` the object's; a point computed when they were ``M`` and ``C`` with margin
    ``m`` keeps ``m + M + C`` as its key and is met while its key is more than what they
    add up to now.
    """

    q: list[list[float]]  # (n, 3)
    frame: Rows
    pair_q: list[list[float]]  # (n, 3)
    pairs: list[float]  # (P,) the pairs of fingers' margins at pair_q (the order of _pairs)
    moved: list[float]  # (n,)
    carried: float
    points: list[list[float]]  # (n, K) the link points' keys from the object
    fingers: list[float]  # (n,) the least key of each finger's points


def _between(weights: list[float]) -> tuple[int, float, int, float]:
    """A link point's weights over [MCP, PIP, DIP, tip] as its two joint centres and their
    weights (a point on a centre: that one twice, the second weight 0)."""
    (a, *rest) = [k for k, w in enumerate(weights) if w != 0.0]
    b = rest[0] if rest else a
    return a, weights[a], b, weights[b] if rest else 0.0


def _mask(grasp: Grasp, n: int) -> NDArray[np.bool_]:
    mask = np.zeros(n, dtype=bool)
    mask[list(grasp.fingers)] = True
    return mask


class HandController:
    """Task targets → joint targets; call :meth:`set_target` at 90 Hz, :meth:`step` at 1 kHz.

    Args:
        config: speeds, tolerances and the tick (default: :meth:`ControllerConfig.for_hand`).
        kinematics: finger kinematics (default: the hand's).
        home: the object pose the preprogrammed approach postures are made for (default:
            the presenter's home, axes aligned with the palm).
        hand: the hand (default: the kinematics' hand, else
            :func:`~handyman.core.hand.default.default_hand`).
    """

    def __init__(
        self,
        config: ControllerConfig | None = None,
        kinematics: FingerKinematics | None = None,
        home: Pose | None = None,
        hand: HandSpec | None = None,
    ) -> None:
        hand = hand or (kinematics.hand if kinematics is not None else default_hand())
        self.hand = hand
        self.config = config or ControllerConfig.for_hand(hand)
        self.kin = kinematics or FingerKinematics(hand)
        if self.kin.hand is not hand:
            raise ValueError("the kinematics are of another hand")
        n = self.kin.n
        home = home or Pose(hand.object_home.copy(), np.eye(3))
        self._standby = hand.standby  # (n, 3)
        self._grasps = hand.grasps
        self._vmax = [  # (7,) the largest task step of a tick
            self.config.dt
            * (self.config.angular_speed if d.rotational else self.config.linear_speed)
            for d in DOFS
        ]
        # How far (m) each finger's link points can move per radian of [abd, mcp, pip]
        # (n, 3): the abduction and MCP axes pass through the finger's base, so its length
        # (L1 + L2 + L3); the PIP turns the last two links and the coupled DIP the last
        # again, so L2 + 2·L3.
        links = hand.links
        length = links.sum(axis=1)
        self._reach_rows = np.stack(
            [length, length, links[:, 1] + 2.0 * links[:, 2]], axis=1
        ).tolist()
        self._pairs = np.triu_indices(n, 1)  # (P,), (P,): every pair of fingers once
        self._pair_rows: tuple[list[int], list[int]] = (
            self._pairs[0].tolist(),
            self._pairs[1].tolist(),
        )
        self._masks = {m: _mask(g, n) for m, g in self._grasps.items()}
        self._solved = {m: np.flatnonzero(k).tolist() for m, k in self._masks.items()}
        self._standby_rows = self._standby.tolist()
        # (k lists of 3): the grasp's fingertips in the object frame, on floats
        self._tips = {m: g.tips.tolist() for m, g in self._grasps.items()}
        self._allowed = {mode: [d in MODE_DOFS[mode] for d in DOFS] for mode in self._masks}
        # The least distance of each link point from the object: the capsule's radius
        # added to what its surface keeps (_link_need).
        self._rod_need = {m: self._link_need(g) + hand.tip_radius for m, g in self._grasps.items()}
        self._extent = {m: hand.objects[g.object].extent for m, g in self._grasps.items()}
        self._need_rows = {m: need.tolist() for m, need in self._rod_need.items()}
        # Per link point, the two joint centres it lies between and their weights.
        self._between = [_between(w) for w in self.kin.link_weights.tolist()]
        #: Per mode, the preprogrammed approach posture ``(n, 3)``.
        self.pregrasp = {m: self._pregrasp(g, home) for m, g in self._grasps.items()}
        self._target: TaskTarget | None = None
        self._q = self._standby.copy()  # commanded joints (rate-limited)
        self._q_des = self._standby.copy()  # where the phase wants the joints
        self._phase = Phase.STANDBY
        self._mode: Mode | None = None
        self._phase_t = 0.0
        # The fingertips' start and goal (world, (k, 3) each) and the largest distance (m)
        self._close: tuple[Array, Array, float] | None = None
        self._grasp_pose: Pose | None = None  # the object at grasp (world)
        self._frame: Pose | None = None  # the grasp frame in the object frame
        # The held object's target is _grasp_pose @ _frame @ task_pose @ _frame⁻¹; the
        # constant factors are made once per grasp, on floats.
        self._hold: tuple[Rows, Rows] | None = None  # _grasp_pose @ _frame, _frame⁻¹
        self._task = np.zeros(_N)  # the achieved displacement
        self._made_task: tuple[Array, TaskPosition] | None = None  # _task, as a TaskPosition
        self._object_pose: Pose | None = None  # the held object's target for _task
        self._blocked: dict[int, tuple[float, bytes, str]] = {}  # DoF → (direction, _task, why)
        # What the collision rules have left; None before a hold's first check.
        self._budget: _Budget | None = None
        # The interpolation ramp: from, to (7 floats each, DOFS order), start time.
        self._ramp: tuple[list[float], list[float], float] = ([0.0] * _N, [0.0] * _N, -math.inf)
        self._last: HandCommand | None = None

    # -- preprogrammed postures and collision rules -----------------------------------

    def _pregrasp(self, grasp: Grasp, home: Pose) -> Array:
        """The approach posture: used fingertips ``approach_gap`` off their contact points
        (as near as the joints allow)."""
        mask = _mask(grasp, self.kin.n)
        target = self.kin.fingertips(self._standby)  # (n, 3): the others stay open
        target[mask] = home.apply(grasp.tips + grasp.normals * self.config.approach_gap)
        q0 = self._standby.copy()
        q0[:, 1:] += 0.5  # start from a bent finger: the straight one is singular
        sol = self.kin.solve(target, q0, iterations=200, tol=1e-7, mask=mask)
        return np.where(mask[:, None], sol.q, self._standby)

    def _link_need(self, grasp: Grasp) -> Array:
        """``(n, K)``: the least distance (m) each link point's capsule keeps from the object:
        ``link_gap``, but a touching finger's distal phalanx may dip as deep as its squeeze
        plus ``link_gap``, and its fingertip is the IK's business."""
        gap = self.config.link_gap
        distal = self.kin.link_distal  # (n, K)
        need = np.full(distal.shape, gap)
        for f, squeeze in zip(grasp.fingers, grasp.squeeze, strict=True):
            need[f, distal[f]] = -(squeeze + gap)
            need[f, -1] = -np.inf
        return need

    def clearance(self, q: Array, mode: Mode, rod: Pose | None) -> float:
        """The smallest margin (m) of the hand at ``q (n, 3)`` over its collision rules;
        negative means a rule is broken.

        Rules: the fingers' link capsules keep ``link_gap`` from each other; given the pose
        of the mode's object (``rod``), every link keeps the distance :meth:`_link_need`
        sets from its cylinder.
        """
        pts = self.kin.link_points(q)  # (n, K, 3)
        rods = self._rod_margins(pts, mode, rod) if rod is not None else np.empty(0)
        return min(
            float(self._pair_margins(pts).min(initial=math.inf)),
            float(rods.min(initial=math.inf)),
        )

    def _pair_margins(self, pts: Array) -> Array:
        """``(P,)``: the margin of each pair of fingers (in the order of ``self._pairs``)
        whose link points are ``pts (n, K, 3)``."""
        i, j = self._pairs
        a, b = pts[i], pts[j]  # (P, K, 3) each
        d2 = (  # (P, K, K) squared distances between the two fingers' points
            np.einsum("pkx,pkx->pk", a, a)[:, :, None]
            + np.einsum("pkx,pkx->pk", b, b)[:, None, :]
            - 2.0 * (a @ b.transpose(0, 2, 1))
        )
        near = np.maximum(d2.reshape(len(i), -1).min(axis=1, initial=math.inf), 0.0)  # (P,)
        out: Array = np.sqrt(near) - (2.0 * self.hand.tip_radius + self.config.link_gap)
        return out

    def _rod_margins(self, pts: Array, mode: Mode, rod: Pose) -> Array:
        """``(n, K)``: the margin of each link point ``pts (n, K, 3)`` from the mode's
        object at ``rod`` (infinite at a fingertip site that may touch it)."""
        obj = self.hand.objects[self._grasps[mode].object]
        loc = (pts - rod.pos) @ rod.rot  # object frame; its axis is y
        radial = np.hypot(loc[..., 0], loc[..., 2]) - obj.radius
        axial = np.abs(loc[..., 1] - obj.centre) - obj.half_length
        inside = np.minimum(np.maximum(radial, axial), 0.0)
        outside = np.hypot(np.maximum(radial, 0.0), np.maximum(axial, 0.0))
        out: Array = outside + inside - self._rod_need[mode]  # (n, K)
        return out

    # -- state -------------------------------------------------------------------------

    @property
    def phase(self) -> Phase:
        """The current phase."""
        return self._phase

    @property
    def mode(self) -> Mode | None:
        """The mode of the current or last grasp."""
        return self._mode

    @property
    def object_name(self) -> str | None:
        """The object the current phase is about."""
        return None if self._mode is None else self._grasps[self._mode].object

    @property
    def grasp_pose(self) -> Pose | None:
        """The held object's pose at grasp (world); None unless holding it."""
        return self._grasp_pose if self._phase is Phase.HOLD else None

    @property
    def grasp_frame(self) -> Pose | None:
        """The grasp frame (origin at the contact centroid) in the object frame; None
        unless holding."""
        return self._frame if self._phase is Phase.HOLD else None

    @property
    def blocked(self) -> dict[Dof, str]:
        """The DoFs held at the edge of what the hand can do, and why: ``"reach"`` (a
        fingertip cannot get there within the joint limits) or ``"collision"`` (a finger
        would touch the object with more than its fingertip, or another finger)."""
        return {DOFS[i]: why for i, (_, _, why) in self._blocked.items()}

    # -- inputs ------------------------------------------------------------------------

    def set_target(self, target: TaskTarget, t: float) -> None:
        """Take the slave's latest target; ``t`` is on the clock :meth:`step` gets."""
        prev = self._target
        self._target = target
        if target.holding or target.link_lost:
            return
        if prev is None or prev.task != target.task or prev.holding or prev.link_lost:
            goal = [target.task[d] for d in DOFS]
            self._ramp = (self._reference(t), goal, t)

    def _reference(self, t: float) -> list[float]:
        # On floats, like the rest of a tick's 7-vector arithmetic: numpy's per-call
        # overhead would cost more than the arithmetic.
        start, goal, t0 = self._ramp
        f = min(1.0, max(0.0, (t - t0) / self.config.command_period))
        return [a + (b - a) * f for a, b in zip(start, goal, strict=True)]

    # -- the tick ----------------------------------------------------------------------

    def step(self, t: float, objects: Mapping[str, Pose]) -> HandCommand:
        """One tick at time ``t``: the joint targets and the held object's target.

        Args:
            t: seconds, on the clock of :meth:`set_target`.
            objects: the measured pose of each object by body name; only the object of
                the current mode is read, and only while closing on it.
        """
        target = self._target
        if target is not None and (target.holding or target.link_lost) and self._last:
            return self._command(holding=True)
        self._transition(target, t)
        phase = self._phase
        if phase is Phase.STANDBY:
            self._q_des = self._standby
        elif phase is Phase.APPROACH or phase is Phase.RELEASE:
            assert self._mode is not None
            self._q_des = self.pregrasp[self._mode]
            if phase is Phase.APPROACH and np.array_equal(self._q, self._q_des):
                self._enter(Phase.CLOSE, t)
        elif phase is Phase.CLOSE:
            self._do_close(t, objects)
        elif phase is Phase.HOLD:
            self._do_hold(t)
        # Each joint moves toward its target by at most `limit`; on floats, where numpy's
        # per-call overhead on an (n, 3) array would be most of the cost.
        limit = self.config.joint_speed * self.config.dt
        self._q = np.array(
            [
                [
                    d if abs(d - x) <= limit else (x + limit if d > x else x - limit)
                    for d, x in zip(row_des, row, strict=True)
                ]
                for row_des, row in zip(self._q_des.tolist(), self._q.tolist(), strict=True)
            ]
        )
        return self._command(holding=False)

    def _command(self, *, holding: bool) -> HandCommand:
        held = self._phase is Phase.HOLD
        idle = self._phase is Phase.STANDBY
        cmd = HandCommand(
            q=self._q.copy(),
            phase=self._phase,
            mode=None if idle else self._mode,
            object=None if idle else self.object_name,
            attached=held,
            object_target=self._object_pose if held else None,
            task=self._task_position(),
            holding=holding,
        )
        self._last = cmd
        return cmd

    def _task_position(self) -> TaskPosition:
        # _task is replaced, never changed in place, when the task moves: one
        # TaskPosition per change, not one per tick.
        made = self._made_task
        if made is None or made[0] is not self._task:
            made = self._made_task = (self._task, TaskPosition(*self._task.tolist()))
        return made[1]

    def _enter(self, phase: Phase, t: float) -> None:
        self._phase = phase
        self._phase_t = t
        self._close = None
        self._grasp_pose = self._frame = self._object_pose = None
        self._hold = None
        self._task = np.zeros(_N)
        self._blocked.clear()
        self._budget = None

    def _transition(self, target: TaskTarget | None, t: float) -> None:
        if target is None or target.state is SlaveState.STANDBY:
            if self._phase is not Phase.STANDBY:
                self._enter(Phase.STANDBY, t)
            return
        if target.state is SlaveState.RELEASE:
            if self._phase not in (Phase.RELEASE, Phase.STANDBY):
                self._enter(Phase.RELEASE, t)
            return
        mode = target.mode
        if mode is None:
            return
        if self._phase in (Phase.STANDBY, Phase.RELEASE) or mode is not self._mode:
            self._mode = mode
            self._enter(Phase.APPROACH, t)

    # -- close -------------------------------------------------------------------------

    def _do_close(self, t: float, objects: Mapping[str, Pose]) -> None:
        assert self._mode is not None
        grasp = self._grasps[self._mode]
        mask = self._masks[self._mode]
        if self._close is None:
            # The first close tick only plans, from the next observation on: a presenter
            # may place the object when the approach ends.
            if t > self._phase_t:
                start = self.kin.fingertips(self._q)[mask]
                goal = objects[grasp.object].apply(grasp.tips)
                span = float(np.max(np.linalg.norm(goal - start, axis=-1)))
                self._close = (start, goal, span)
                self._phase_t = t
            return
        start, goal, span = self._close
        elapsed = t - self._phase_t
        f = 1.0 if span == 0.0 else min(1.0, self.config.close_speed * elapsed / span)
        rows, reached = self._solve(self._mode, (start + (goal - start) * f).tolist())
        self._q_des = np.array(rows)
        if f >= 1.0 and reached and np.array_equal(self._q, self._q_des):
            self._phase = Phase.HOLD
            self._phase_t = t
            self._grasp_pose = objects[grasp.object]
            self._frame = Pose(grasp.centre, np.eye(3))
            self._hold = ((self._grasp_pose @ self._frame).rows(), self._frame.inverse().rows())
            self._task = np.zeros(_N)
            self._object_pose = self._object_target(self._task)
            self._ramp = ([0.0] * _N, self._ramp[1], t)
        elif f >= 1.0 and elapsed - span / self.config.close_speed > self.config.missed_after:
            self._phase = Phase.MISSED

    # -- hold --------------------------------------------------------------------------

    def _object_target(self, task: Array) -> Pose:
        assert self._grasp_pose is not None
        if self._mode is Mode.PISTOL:
            return self._grasp_pose
        assert self._hold is not None
        return task_pose_between(self._hold[0], task.tolist(), self._hold[1])

    def _do_hold(self, t: float) -> None:
        assert self._mode is not None and self._target is not None
        mode = self._mode
        grasp = self._grasps[mode]
        if self._target.state is SlaveState.MANIPULATION:
            allowed = self._allowed[mode]
            ref = [r if a else 0.0 for r, a in zip(self._reference(t), allowed, strict=True)]
        else:
            ref = [0.0] * _N
        if grasp.trigger is not None:
            travel = self.hand.objects[grasp.object].trigger_travel
            ref[_PG] = min(max(ref[_PG], 0.0), travel * 1e3)
        steps = [
            min(max(r - x, -v), v)
            for r, x, v in zip(ref, self._task.tolist(), self._vmax, strict=True)
        ]
        for i in [i for i in self._blocked if steps[i] == 0.0]:
            del self._blocked[i]  # no longer pressing against the edge
        for i, step in enumerate(steps):
            if step == 0.0:
                continue
            direction = math.copysign(1.0, step)
            key = self._task.tobytes()
            seen = self._blocked.get(i)
            if seen is not None and seen[:2] == (direction, key):
                continue  # the same step from the same place failed before
            trial = self._task.copy()
            trial[i] += step
            pose = self._object_target(trial)
            tips = self._tips[mode]  # on floats, as the solve
            if grasp.trigger is not None:
                k, press = grasp.trigger, float(trial[_PG]) * 1e-3
                tips = list(tips)
                normal = grasp.normals[k].tolist()
                tips[k] = [c - n * press for c, n in zip(tips[k], normal, strict=True)]
            rows, reached = self._solve(mode, pose.apply_rows(tips))
            if not reached:
                self._blocked[i] = (direction, key, "reach")
            elif not self._clear(rows, mode, pose, rod=grasp.trigger is None):
                self._blocked[i] = (direction, key, "collision")
            else:
                self._task, self._q_des, self._object_pose = trial, np.array(rows), pose
                self._blocked.pop(i, None)

    def _solve(self, mode: Mode, tips: list[list[float]]) -> tuple[list[list[float]], bool]:
        """The joints (n lists of 3) that put the mode's fingers on ``tips`` (k lists of 3,
        palm frame), from the last targets, the other fingers at the open posture; and
        whether every solved finger is within ``reach_tol``. On floats: the close and a
        moving DoF solve every tick."""
        goal: list[list[float] | None] = [None] * self.kin.n
        for finger, tip in zip(self._solved[mode], tips, strict=True):
            goal[finger] = tip
        rows, errors = self.kin.solve_rows(
            goal, self._q_des.tolist(), iterations=self.config.ik_iterations
        )
        for finger, e in enumerate(errors):
            if e is None:
                rows[finger] = self._standby_rows[finger]
        return rows, all(e < self.config.reach_tol for e in errors if e is not None)

    def _clear(self, rows: list[list[float]], mode: Mode, pose: Pose, *, rod: bool = True) -> bool:
        """Whether the joints ``rows`` (n lists of 3), with the mode's object at ``pose``,
        meet the collision rules (the rod's only if ``rod``), a rule computed only when
        its margin might be used up since it last was. A step that meets them is taken:
        the rules' budget (:class:`_Budget`) moves to it.

        Every rule is a distance between link points of two fingers (or between a link
        point and the rod) minus a constant, so it changes by at most how far those
        points move: a finger's points move at most
        ``L·(|Δa| + |Δb|) + (L₂ + 2·L₃)·|Δc|`` (L its length; the PIP turns the last two
        links, the coupled DIP the last again), the rod's by its translation plus its
        rotation angle times its farthest point's distance.

        - The finger pairs: while each pair's margin is more than its two fingers' motion
          since the pairs were computed, they are met; else they are computed again, all
          at once (a pair has K·K pairs of points: picking out the few near their limit
          would cost as much).
        - Each link point from the rod: while its key is more than the motion since,
          added up, it is met; else that point is computed again alone. A finger that
          rests on the object has a few points a fraction of a millimetre from it,
          computed again every few ticks of motion; a finger far from it never is.
        """
        # On floats, but for the pairs' distances: this runs on every tick that moves a
        # DoF, where numpy's per-call overhead on (n, 3) arrays would be most of the cost.
        budget = self._budget
        if budget is None:
            return self._full_check(rows, mode, pose, rod=rod)
        pair_q, pairs = budget.pair_q, budget.pairs
        since = self._moved(rows, pair_q)
        if not all(
            m > since[i] + since[j] for m, i, j in zip(pairs, *self._pair_rows, strict=True)
        ):
            pair_q, pairs = rows, self._pair_margins(self.kin.link_points(np.array(rows))).tolist()
            if min(pairs) < 0.0:
                return False
        frame, moved, carried = budget.frame, budget.moved, budget.carried
        points, fingers = budget.points, budget.fingers
        if rod:
            frame = pose.rows()
            step = self._moved(rows, budget.q)
            moved = [a + d for a, d in zip(moved, step, strict=True)]
            carried += self._carried(budget.frame, frame, mode)
            for f, key in enumerate(budget.fingers):
                spent = moved[f] + carried
                if key > spent:
                    continue
                nodes = self.kin.skeleton_rows(rows, [f])[0]
                keys = self._rod_keys(nodes, frame, mode, f, budget.points[f], spent)
                if keys is None:
                    return False
                if points is budget.points:
                    points, fingers = list(points), list(fingers)
                points[f], fingers[f] = keys, min(keys)
        self._budget = _Budget(rows, frame, pair_q, pairs, moved, carried, points, fingers)
        return True

    def _full_check(self, rows: list[list[float]], mode: Mode, pose: Pose, *, rod: bool) -> bool:
        """:meth:`_clear` with every rule computed (a hold's first check, or the first
        after one that failed); the budget starts from their margins."""
        pts = self.kin.link_points(np.array(rows))  # (n, K, 3)
        n, k = pts.shape[:2]
        pairs = self._pair_margins(pts).tolist()
        points = self._rod_margins(pts, mode, pose).tolist() if rod else [[math.inf] * k] * n
        fingers = [min(p) for p in points]
        if min(pairs, default=0.0) < 0.0 or min(fingers) < 0.0:
            return False
        frame = pose.rows()
        self._budget = _Budget(rows, frame, rows, pairs, [0.0] * n, 0.0, points, fingers)
        return True

    def _carried(self, was: Rows, now: Rows, mode: Mode) -> float:
        """How far (m) the mode's object's points may have moved from pose ``was`` to
        ``now``: the translation plus the rotation angle times the farthest point's
        distance."""
        # The rotation angle from the trace: trace(AᵀB) = Σ A∘B.
        (a0, a1, a2), p = was
        (b0, b1, b2), q = now
        trace = sum(x * y for x, y in zip(a0 + a1 + a2, b0 + b1 + b2, strict=True))
        turn = math.acos(min(1.0, max(-1.0, (trace - 1.0) / 2.0)))
        return math.dist(p, q) + turn * self._extent[mode]

    def _rod_keys(
        self,
        nodes: list[list[float]],
        frame: Rows,
        mode: Mode,
        f: int,
        keys: list[float],
        spent: float,
    ) -> list[float] | None:
        """Finger ``f``'s link points' keys (:class:`_Budget`) with those no more than
        ``spent`` computed again, its joint centres and tip (palm frame) ``nodes`` and the
        object at ``frame``: :meth:`_rod_margins` for those points, on floats; None if
        one of them breaks the rule."""
        obj = self.hand.objects[self._grasps[mode].object]
        radius, centre, half = obj.radius, obj.centre, obj.half_length
        (r0, r1, r2), (t0, t1, t2) = frame
        local = [  # Rᵀ (p − t): the columns of R dotted with p − t
            (
                r0[0] * (x - t0) + r1[0] * (y - t1) + r2[0] * (z - t2),
                r0[1] * (x - t0) + r1[1] * (y - t1) + r2[1] * (z - t2),
                r0[2] * (x - t0) + r1[2] * (y - t1) + r2[2] * (z - t2),
            )
            for x, y, z in nodes
        ]
        out = list(keys)
        need = self._need_rows[mode][f]
        for k, key in enumerate(keys):
            if key > spent:
                continue
            a, wa, b, wb = self._between[k]
            (ax, ay, az), (bx, by, bz) = local[a], local[b]
            x, y, z = wa * ax + wb * bx, wa * ay + wb * by, wa * az + wb * bz
            radial = math.hypot(x, z) - radius
            axial = abs(y - centre) - half
            inside = min(max(radial, axial), 0.0)
            outside = math.hypot(max(radial, 0.0), max(axial, 0.0))
            margin = outside + inside - need[k]
            if margin < 0.0:
                return None
            out[k] = margin + spent
        return out

    def _moved(self, rows: list[list[float]], ref: list[list[float]]) -> list[float]:
        """How far (m) each finger's link points may have moved from joints ``ref`` to
        ``rows`` (n lists of 3)."""
        return [
            abs(a0 - b0) * r0 + abs(a1 - b1) * r1 + abs(a2 - b2) * r2
            for (a0, a1, a2), (b0, b1, b2), (r0, r1, r2) in zip(
                rows, ref, self._reach_rows, strict=True
            )
        ]
