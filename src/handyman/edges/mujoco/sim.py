"""The simulated hand: MuJoCo stepping at 1 kHz under :class:`HandController`.

:class:`SimRobot` is what ``handyman slave --robot sim`` drives: it implements the link
runner's ``Robot`` protocol (``update(target, t)``), advances the simulation to the
slave's clock one 1 ms tick at a time, runs the controller every tick and applies its
command: the hand's position actuators get the joint targets, and a held object follows the
controller's object target through a weld to a mocap *carrier* (the kinematic grasp
attachment, ``docs/hand.md``).

The scene also has a *presenter* standing in for the person who hands the robot its
objects: when a grasp's approach is done it places the mode's object (on the shipped
hands the rod, or the pistol-grip tool) at the home pose in front of the palm, held by its
carrier, and parks the other objects on the table; a released object falls and lies
where it lands until the next grasp.

MuJoCo is imported lazily; without it :func:`import_mujoco` raises a
:class:`~handyman.errors.HandymanError` naming the ``sim`` extra.
"""

from __future__ import annotations

import os
import re
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ...core.hand.controller import ControllerConfig, HandCommand, HandController, Phase
from ...core.hand.model import DEFAULT_HAND
from ...core.hand.pose import Pose, Rows, compose
from ...core.hand.spec import HandSpec
from ...core.histogram import DurationHistogram
from ...core.slave import SlaveStatus, TaskTarget
from ...core.vocabulary import Mode
from ...errors import HandymanError
from .._closing import Closing
from ..hands import scene_path
from .render import Camera, RenderWorker

__all__ = ["SimRobot", "SimStats", "Snapshot", "import_mujoco"]


def import_mujoco() -> ModuleType:
    """Import MuJoCo, choosing the EGL offscreen backend when there is no display.

    Raises:
        HandymanError: MuJoCo is not installed.
    """
    if "MUJOCO_GL" not in os.environ and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        os.environ["MUJOCO_GL"] = "egl"
    try:
        import mujoco
    except ImportError:
        raise HandymanError(
            "the simulated hand needs MuJoCo: pip install 'handyman[sim]'"
        ) from None
    return mujoco


@dataclass(frozen=True)
class Snapshot:
    """A PNG written at a key moment.

    Attributes:
        path: the file.
        t: simulation time (s).
        label: what the picture shows, e.g. ``"end of manipulation 3 XT"``.
        status: the slave's task state that was ending (or current, for manual ones).
    """

    path: Path
    t: float
    label: str
    status: SlaveStatus


@dataclass
class SimStats:
    """Counters of a :class:`SimRobot`.

    Attributes:
        steps: 1 ms ticks simulated.
        skipped: seconds of the caller's clock not simulated because the simulation fell
            more than ``max_lag`` behind (a stalled machine).
        presented: objects placed by the presenter.
        attached, released: grasps attached and let go.
        warnings: MuJoCo warning counts by name (``mjWARN_…``), since start.
        ticks: the wall time of every tick since start (:meth:`SimRobot.step`: the
            controller, its command, ``mj_step`` and the observers), in fixed bins
            (10 µs up to 2 ms, :mod:`handyman.core.histogram`); ``ticks.summary()`` gives
            the count (= ``steps``), p50, p99 and max.
    """

    steps: int = 0
    skipped: float = 0.0
    presented: int = 0
    attached: int = 0
    released: int = 0
    warnings: dict[str, int] = field(default_factory=dict)
    ticks: DurationHistogram = field(default_factory=DurationHistogram)


class _Object:
    """Ids of one graspable object in the compiled model."""

    def __init__(self, model: Any, name: str) -> None:
        body = model.body(name)
        joint = model.joint(name)
        self.name = name
        self.body = body.id
        self.qpos = int(joint.qposadr[0])
        self.dof = int(joint.dofadr[0])
        self.mocap = int(model.body_mocapid[model.body(f"{name}_carrier").id])
        self.weld = model.equality(f"{name}_hold").id
        # presented | held | free | parked: the scene starts with its active weld presented
        self.state = "presented" if model.eq_active0[self.weld] else "parked"
        self.carrier_at_grasp: Pose | None = None
        self.grasp_pose: Pose | None = None
        # carrier_at_grasp @ grasp_pose⁻¹ on floats, made once per grasp: the carrier's
        # target is this @ the object's target.
        self.carrier_per_object: Rows | None = None
        # The object target the carrier was last put at (None: not since placed or
        # grasped); a tick that keeps it leaves the carrier where it is.
        self.carried: Pose | None = None


class _Poses(Mapping[str, Pose]):
    """The objects' poses as the controller asks for them: each read from the simulation
    only when looked up (the controller reads one, and only while closing on it)."""

    def __init__(self, robot: SimRobot) -> None:
        self._robot = robot

    def __getitem__(self, name: str) -> Pose:
        if name not in self._robot._objects:
            raise KeyError(name)
        return self._robot.object_pose(name)

    def __iter__(self) -> Iterator[str]:
        return iter(self._robot._objects)

    def __len__(self) -> int:
        return len(self._robot._objects)


def _quat_matrix(mujoco: ModuleType, quat: NDArray[np.float64]) -> NDArray[np.float64]:
    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, quat)
    return mat.reshape(3, 3)


def _matrix_quat(mujoco: ModuleType, rot: NDArray[np.float64]) -> NDArray[np.float64]:
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rot).ravel())
    return quat


class SimRobot(Closing):
    """The MuJoCo hand behind the slave.

    Args:
        scene: the MJCF scene (default: the hand's scene file).
        hand: the hand (default: :data:`~handyman.core.hand.model.DEFAULT_HAND`); the
            scene must have its joints, actuators, fingertip sites and objects.
        config: controller settings (its ``dt`` must equal the model's timestep; default:
            the hand's, :meth:`ControllerConfig.for_hand`).
        present: run the presenter (see the module docstring).
        max_lag: in :meth:`update`, the most simulated time (s) the simulation may be
            behind the caller's clock; beyond it the simulation skips ahead, so a stalled
            machine never makes it fall further and further behind the link.
        step_budget: in :meth:`update`, the most wall time (s) one call spends stepping;
            the rest is caught up by later calls. It keeps the slave's receive loop (and
            its 0.1 s watchdog) served while the simulation catches up. None: no limit
            (every call steps the whole interval; for offline runs and tests).
        snapshot_dir: if given, a PNG is written there at the end of every task state
            (just before the slave's status changes) and by :meth:`close`: the hand in
            standby, grasped, at the end of each manipulation, after the release. They
            render on a thread of their own; :meth:`close` waits for them.
        camera: camera of the automatic snapshots (``front``, ``side`` or ``top``).
        snapshot_size: (width, height) of snapshots in pixels.

    Raises:
        HandymanError: MuJoCo missing, or a scene without the hand's joints, actuators,
            objects or carriers.
    """

    def __init__(
        self,
        scene: str | Path | None = None,
        *,
        hand: HandSpec | None = None,
        config: ControllerConfig | None = None,
        present: bool = True,
        max_lag: float = 0.25,
        step_budget: float | None = 0.02,
        snapshot_dir: str | Path | None = None,
        camera: Camera = "front",
        snapshot_size: tuple[int, int] = (480, 360),
    ) -> None:
        mj = import_mujoco()
        self._mj = mj
        hand = hand or DEFAULT_HAND
        self.hand = hand
        path = Path(scene) if scene is not None else scene_path(hand)
        try:
            self.model = mj.MjModel.from_xml_path(str(path))
        except ValueError as exc:
            raise HandymanError(f"{path}: cannot load the MJCF scene: {exc}") from None
        self.data = mj.MjData(self.model)
        #: The MJCF scene file the model was loaded from.
        self.scene_file = path
        try:
            self._act = np.array([self.model.actuator(n).id for n in hand.joint_names])
            self._joint_names = tuple(
                str(self.model.joint(int(self.model.actuator_trnid[a, 0])).name) for a in self._act
            )
            self._tips = np.array([self.model.site(s).id for s in hand.tip_sites])
            joints = [self.model.joint(n) for n in hand.joint_names]
            coupled = [[self.model.joint(n) for n in f.coupled] for f in hand.fingers]
            fixed = {self.model.joint(n): v for n, v in hand.fixed.items()}
            # A fixed joint's position actuator (same name) holds it.
            held = {self.model.actuator(n).id: v for n, v in hand.fixed.items()}
            self._objects = {n: _Object(self.model, n) for n in hand.objects}
            self._triggers = {
                n: int(self.model.joint(o.trigger_joint).qposadr[0])
                for n, o in hand.objects.items()
                if o.trigger_joint is not None
            }
        except KeyError as exc:
            raise HandymanError(f"{path}: not a {hand.name} scene: {exc}") from None
        self.controller = HandController(config, hand=hand)
        if abs(self.controller.config.dt - self.model.opt.timestep) > 1e-12:
            raise HandymanError(
                f"controller tick {self.controller.config.dt} s differs from the model's "
                f"timestep {self.model.opt.timestep} s"
            )
        self.present = present
        self.max_lag = max_lag
        self.step_budget = step_budget
        self.stats = SimStats()
        self._offset = 0.0  # caller's clock minus simulation time
        self._slack = 1e-3 * self.model.opt.timestep  # far above float error, far below a tick
        self._observers: list[tuple[float, Callable[[SimRobot], None], list[float], bool]] = []
        self._last_cmd: HandCommand | None = None
        self._target: TaskTarget | None = None
        self._status: SlaveStatus | None = None
        self.snapshots: list[Snapshot] = []
        self._snapshot_dir = None if snapshot_dir is None else Path(snapshot_dir)
        self._camera = camera
        self._size = snapshot_size
        self._worker: RenderWorker | None = None
        # Start in the standby pose, at rest.
        standby = hand.standby  # (n, 3)
        q = standby.ravel()
        for j, value in zip(joints, q, strict=True):
            self.data.qpos[j.qposadr[0]] = value
        for f, follow in enumerate(coupled):
            for joint in follow:
                self.data.qpos[joint.qposadr[0]] = standby[f, 2]
        for joint, value in fixed.items():
            self.data.qpos[joint.qposadr[0]] = value
        for act, value in held.items():
            self.data.ctrl[act] = value
        self.data.ctrl[self._act] = q
        mj.mj_forward(self.model, self.data)
        if self._snapshot_dir is not None:
            self._renderer()  # start the GL context now, not at the first key moment

    # -- Robot protocol ----------------------------------------------------------------

    def update(self, target: TaskTarget, t: float) -> None:
        """Take the slave's target and simulate up to the slave's time ``t`` (s)."""
        status = target.status
        if self._snapshot_dir is not None and self._status is not None and status != self._status:
            self._key_snapshot(self._status)
        self._status = status
        self._target = target
        self.controller.set_target(target, self.time)
        lag = t - self._offset - self.time
        if lag > self.max_lag:
            self._offset += lag - self.max_lag
            self.stats.skipped += lag - self.max_lag
        self.run_until(t - self._offset, budget=self.step_budget)

    # -- stepping ----------------------------------------------------------------------

    @property
    def time(self) -> float:
        """Simulation time (s)."""
        return float(self.data.time)

    @property
    def caller_time(self) -> float:
        """The simulation time on the clock :meth:`update` is given (the slave's: seconds
        since it started); it differs from :attr:`time` by the seconds skipped."""
        return float(self.data.time) + self._offset

    @property
    def target(self) -> TaskTarget | None:
        """The last target :meth:`update` was given (None before the first)."""
        return self._target

    def run_until(self, t: float, budget: float | None = None) -> None:
        """Step until the simulation time reaches ``t`` (within half a tick), or until
        ``budget`` seconds of wall time are spent."""
        dt = self.model.opt.timestep
        deadline = None if budget is None else time.perf_counter() + budget
        while self.data.time + 0.5 * dt <= t:
            self.step()
            if deadline is not None and time.perf_counter() > deadline:
                break

    def step(self) -> HandCommand:
        """One tick: observe, run the controller, apply its command, ``mj_step``, call the
        observers; its wall time goes to ``stats.ticks``."""
        began = time.perf_counter()
        cmd = self.controller.step(self.time, _Poses(self))
        self._apply(cmd)
        self._mj.mj_step(self.model, self.data)
        self.stats.steps += 1
        now = self.data.time
        for period, callback, due, spaced in self._observers:
            if now >= due[0] - self._slack:  # the time sums its ticks inexactly
                due[0] = now + period if spaced else max(due[0] + period, now)
                callback(self)
        self.stats.ticks.add(time.perf_counter() - began)
        return cmd

    def add_observer(
        self, callback: Callable[[SimRobot], None], period: float, *, spaced: bool = False
    ) -> None:
        """Call ``callback(robot)`` every ``period`` seconds of simulated time (every tick
        for a period up to one tick), from the stepping thread, after the tick (a live
        view's, a log's or a stream's hook).

        By default the calls keep to the period's grid: each at the first tick on or
        after a multiple of ``period``, so they average exactly ``1 / period`` a second (a
        log's rate). With ``spaced`` each call is at least ``period`` after the last, the
        period rounded up to whole ticks (a stream that must never go faster than asked).
        """
        self._observers.append((period, callback, [self.time], spaced))

    def _apply(self, cmd: HandCommand) -> None:
        self.data.ctrl[self._act] = cmd.q.ravel()
        last = self._last_cmd
        self._last_cmd = cmd
        if (
            self.present
            and cmd.phase is Phase.CLOSE
            and (last is None or last.phase is not Phase.CLOSE)
            and cmd.object is not None
        ):
            self._present(cmd.object)
        for obj in self._objects.values():
            held = cmd.attached and cmd.object == obj.name
            if held and obj.state != "held":
                self._attach(obj)
            elif not held and obj.state == "held":
                self.data.eq_active[obj.weld] = 0
                obj.state = "free"
                self.stats.released += 1
            if held and cmd.object_target is not None and cmd.object_target is not obj.carried:
                assert obj.carrier_per_object is not None
                rot, pos = compose(obj.carrier_per_object, cmd.object_target.rows())
                self.data.mocap_pos[obj.mocap] = pos
                self.data.mocap_quat[obj.mocap] = _matrix_quat(self._mj, np.array(rot))
                obj.carried = cmd.object_target

    def _attach(self, obj: _Object) -> None:
        grasp = self.controller.grasp_pose
        if grasp is None:  # the controller attaches only with a grasp pose
            raise AssertionError("attached without a grasp pose")
        if obj.state != "presented":
            # A free object: the carrier takes it where it is.
            pose = self.object_pose(obj.name)
            self.data.mocap_pos[obj.mocap] = pose.pos
            self.data.mocap_quat[obj.mocap] = _matrix_quat(self._mj, pose.rot)
            self.data.eq_active[obj.weld] = 1
        quat = self.data.mocap_quat[obj.mocap]
        obj.carrier_at_grasp = Pose(
            self.data.mocap_pos[obj.mocap].copy(), _quat_matrix(self._mj, quat)
        )
        obj.grasp_pose = grasp
        obj.carrier_per_object = (obj.carrier_at_grasp @ grasp.inverse()).rows()
        obj.carried = None
        obj.state = "held"
        self.stats.attached += 1

    def _place(self, obj: _Object, pos: NDArray[np.float64], hold: bool) -> None:
        self.data.qpos[obj.qpos : obj.qpos + 3] = pos
        self.data.qpos[obj.qpos + 3 : obj.qpos + 7] = (1.0, 0.0, 0.0, 0.0)
        self.data.qvel[obj.dof : obj.dof + 6] = 0.0
        self.data.mocap_pos[obj.mocap] = pos
        self.data.mocap_quat[obj.mocap] = (1.0, 0.0, 0.0, 0.0)
        self.data.eq_active[obj.weld] = 1 if hold else 0
        obj.carried = None
        if obj.name in self._triggers:
            self.data.qpos[self._triggers[obj.name]] = 0.0
        obj.state = "presented" if hold else "parked"

    def _present(self, name: str) -> None:
        for obj in self._objects.values():
            if obj.name == name and obj.state != "presented":
                self._place(obj, self.hand.object_home, hold=True)
                self.stats.presented += 1
            elif obj.name != name and obj.state != "parked":
                self._place(obj, self.hand.objects[obj.name].parking, hold=False)

    # -- observations ------------------------------------------------------------------

    def object_pose(self, name: str) -> Pose:
        """The pose of object ``name`` (one of the hand's objects) in the world (palm) frame."""
        obj = self._objects[name]
        q = self.data.qpos[obj.qpos : obj.qpos + 7]
        return Pose(q[:3].copy(), _quat_matrix(self._mj, q[3:]))

    def object_state(self, name: str) -> str:
        """``presented``, ``held``, ``free`` or ``parked``."""
        return self._objects[name].state

    @property
    def command(self) -> HandCommand | None:
        """The controller's last command."""
        return self._last_cmd

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The MJCF names of the joints the command drives, in the order of
        :meth:`joint_targets` (read from the compiled model's actuators)."""
        return self._joint_names

    def joint_targets(self) -> NDArray[np.float64]:
        """``(n,)`` the joint targets applied now (rad), in :attr:`joint_names` order: the
        last command's, or the standby pose before the first tick."""
        q: NDArray[np.float64] = self.data.ctrl[self._act].copy()
        return q

    @property
    def slave_time(self) -> float:
        """The simulation time on the caller's clock (the ``t`` of :meth:`update`): the
        simulation time plus what was skipped after stalls (s)."""
        return self.time + self._offset

    def fingertips(self) -> NDArray[np.float64]:
        """``(n, 3)`` fingertip site positions in the simulation now."""
        self._mj.mj_kinematics(self.model, self.data)
        tips: NDArray[np.float64] = self.data.site_xpos[self._tips].copy()
        return tips

    def trigger(self) -> float:
        """The pistol grip's trigger travel (m)."""
        obj = self.controller.hand.grasps[Mode.PISTOL].object
        return float(self.data.qpos[self._triggers[obj]])

    def warnings(self) -> dict[str, int]:
        """MuJoCo's warning counters that are not zero, by name."""
        out = {}
        for w in self._mj.mjtWarning.__members__.values():
            if w.name == "mjNWARNING":
                continue
            n = int(self.data.warning[int(w)].number)
            if n:
                out[w.name] = n
        self.stats.warnings = out
        return out

    # -- snapshots ---------------------------------------------------------------------

    @property
    def snapshot_size(self) -> tuple[int, int]:
        """(width, height) of snapshots in pixels."""
        return self._size

    def _renderer(self) -> RenderWorker:
        if self._worker is None:
            self._worker = RenderWorker(self.model, *self._size)
        return self._worker

    def snapshot(self, path: str | Path, camera: Camera | None = None) -> Path:
        """Write a PNG of the scene now (``camera`` defaults to the robot's); returns when
        the file is written.

        Raises:
            HandymanError: no offscreen rendering here, or the file cannot be written.
        """
        self._renderer().submit(self.data, camera or self._camera, path).result()
        return Path(path)

    def _key_snapshot(self, status: SlaveStatus, final: bool = False) -> None:
        assert self._snapshot_dir is not None
        parts = [status.state.value]
        if status.mode is not None:
            parts.append(status.mode.value)
        if status.manipulation is not None:
            parts.append(status.manipulation.value)
        label = ("final " if final else "end of ") + " ".join(parts)
        slug = re.sub(r"[^a-z0-9]+", "-", "-".join(parts).lower())
        path = self._snapshot_dir / f"{len(self.snapshots):02d}-{self.time:07.3f}s-{slug}.png"
        self._renderer().submit(self.data, self._camera, path)  # written in the background
        self.snapshots.append(Snapshot(path, self.time, label, status))

    def close(self) -> None:
        """Write the last key snapshot (if enabled), wait for pending pictures and free
        the renderer.

        Raises:
            HandymanError: a picture could not be rendered or written.
        """
        if self._snapshot_dir is not None and self._status is not None:
            self._key_snapshot(self._status, final=True)
            self._status = None
        worker, self._worker = self._worker, None
        if worker is not None:
            worker.close()
