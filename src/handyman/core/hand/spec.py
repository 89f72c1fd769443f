"""A robot hand as data: :class:`HandSpec`, parsed from a hand file's TOML text.

A hand file (``hand.toml``, format in ``docs/hand-file.md``) sits next to its MJCF and
names everything the controller, the kinematics, the range-of-motion study and the
simulation need to know about a hand: the fingers (fingertip site, role, the three
commanded joints and the joints coupled to the last one, the base frame, the link lengths,
the joint limits, the open posture), the objects it grasps, the grasp per mode, the
pistol-grip trigger finger and the task-space speed limits.

The kinematic model every finger follows is the one of ``docs/hand.md`` ("Model"): a 2-DoF
base joint (abduction, then MCP flexion about axes through one point), a PIP flexion and
any number of joints coupled 1:1 to the PIP (the DIP), each link straight. The abduction
axis is across the finger (``side``: the whole finger swings sideways) or along it
(``roll``: the flexion plane turns about the finger, as on the Allegro hand). A finger
without a coupled joint may have a zero-length third link (a two-link thumb). Joints the
controller does not command (a thumb's rotation at the palm) are held at a fixed value.

Text in, values out: :func:`loads_hand` reads no file; :mod:`handyman.edges.hands` does.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ...errors import HandFileError
from ..tomltext import parse_toml
from ..vocabulary import Mode

__all__ = [
    "Abduction",
    "FingerSpec",
    "Grasp",
    "HandSpec",
    "ObjectSpec",
    "Role",
    "TaskLimits",
    "loads_hand",
]

Array = NDArray[np.float64]


class Role(Enum):
    """What a finger does in the hand, named after the human finger it stands for."""

    THUMB = "thumb"
    INDEX = "index"
    MIDDLE = "middle"
    RING = "ring"
    LITTLE = "little"


class Abduction(Enum):
    """Where a finger's abduction axis lies relative to the extended finger."""

    SIDE = "side"  # across it, in the flexion plane: the finger swings sideways
    ROLL = "roll"  # along it: the flexion plane turns about the finger


@dataclass(frozen=True, eq=False)
class FingerSpec:
    """One finger.

    Attributes:
        name: the finger's name (grasps refer to it).
        role: the human finger it stands for.
        tip: the MJCF site at the centre of the fingertip's hemisphere.
        joints: MJCF names of the commanded [abd, mcp, pip] joints (and their position
            actuators).
        coupled: MJCF joints that follow the pip 1:1 (the DIP), not commanded.
        base_pos: ``(3,)`` the base origin in the palm frame (m).
        base_rpy: ``(3,)`` the base orientation, URDF roll-pitch-yaw (rad).
        links: MCP→PIP, PIP→DIP and DIP→fingertip site (m); the last may be 0 on a
            finger without a coupled joint.
        lower, upper: ``(3,)`` joint limits of [abd, mcp, pip] (rad).
        standby: ``(3,)`` the open posture (rad).
        abduction: where the abduction axis lies.
    """

    name: str
    role: Role
    tip: str
    joints: tuple[str, str, str]
    coupled: tuple[str, ...]
    base_pos: Array
    base_rpy: Array
    links: tuple[float, float, float]
    lower: Array
    upper: Array
    standby: Array
    abduction: Abduction = Abduction.SIDE


@dataclass(frozen=True, eq=False)
class ObjectSpec:
    """A graspable object: the part the fingers touch is a cylinder along the object
    frame's y axis.

    Attributes:
        name: the object's body name in the scene (its free joint, carrier body
            ``NAME_carrier`` and weld ``NAME_hold`` follow from it).
        radius: the cylinder's radius (m).
        half_length: its half-length (m).
        centre: where its middle lies along the y axis (m).
        parking: ``(3,)`` where it waits on the table while another object is in use (m).
        trigger_joint: the slide joint of a trigger on it, or None.
        trigger_travel: how far (m) the trigger can be pressed (0 without a trigger).
    """

    name: str
    radius: float
    half_length: float
    centre: float
    parking: Array
    trigger_joint: str | None
    trigger_travel: float

    @property
    def extent(self) -> float:
        """The farthest a point of the cylinder lies from the object's origin (m)."""
        return math.hypot(abs(self.centre) + self.half_length, self.radius)


@dataclass(frozen=True, eq=False)
class Grasp:
    """Where each finger of a mode touches its object.

    Attributes:
        object: the object's body name in the scene.
        fingers: indices into the hand's fingers of those that touch it.
        points: ``(n, 3)`` contact points on the object's surface, object frame (m).
        normals: ``(n, 3)`` outward surface normals at the points.
        squeeze: ``(n,)`` how far (m) each fingertip is aimed inside the surface, so the
            contact carries a little force.
        tip_radius: the fingertip hemisphere's radius (m).
        trigger: index into ``fingers`` of the finger on the trigger, or None. It presses
            along ``-normal``.
        note: what the grasp stands for on this hand (e.g. five-finger mode on four).
    """

    object: str
    fingers: tuple[int, ...]
    points: Array
    normals: Array
    squeeze: Array
    tip_radius: float
    trigger: int | None = None
    note: str = ""

    @property
    def tips(self) -> Array:
        """``(n, 3)`` fingertip-site targets in the object frame: the point, pushed out by
        the fingertip radius and in by the squeeze."""
        return self.points + self.normals * (self.tip_radius - self.squeeze)[:, None]

    @property
    def centre(self) -> Array:
        """``(3,)`` the grasp frame's origin in the object frame: the contact centroid. The
        task rotations turn the object about it."""
        out: Array = self.points.mean(axis=0)
        return out


@dataclass(frozen=True)
class TaskLimits:
    """Task-space speed limits of the held object.

    Attributes:
        linear_speed: translation and trigger speed limit (mm/s).
        angular_speed: rotation speed limit (deg/s).
    """

    linear_speed: float
    angular_speed: float


@dataclass(frozen=True, eq=False)
class HandSpec:
    """A robot hand, as its hand file describes it.

    Attributes:
        name: short name (``handyman slave --hand NAME``).
        description: one line.
        source: where the hand file was read from (in errors).
        mjcf: the hand's MJCF file, relative to the hand file's folder.
        scene: the scene (hand, table, objects, carriers, cameras), same.
        palm: the palm body: the controller's frame.
        fingers: the fingers, in array order.
        tip_radius: fingertip hemisphere and link capsule radius (m).
        joint_speed: joint-target speed limit (rad/s).
        objects: the graspable objects by name.
        object_home: ``(3,)`` where the presenter holds an object for grasping (palm
            frame, m); objects are presented with their axes aligned with the palm.
        grasps: the grasp per mode.
        task: the task-space speed limits.
        fixed: MJCF joints the controller does not command, held at these values (rad);
            the finger base frames are given for them.
    """

    name: str
    description: str
    source: str
    mjcf: str
    scene: str
    palm: str
    fingers: tuple[FingerSpec, ...]
    tip_radius: float
    joint_speed: float
    objects: dict[str, ObjectSpec]
    object_home: Array
    grasps: dict[Mode, Grasp]
    task: TaskLimits
    fixed: dict[str, float]

    @property
    def finger_names(self) -> tuple[str, ...]:
        """The fingers' names, in array order."""
        return tuple(f.name for f in self.fingers)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """MJCF names of the commanded joints (and actuators), finger-major, ``3n``."""
        return tuple(j for f in self.fingers for j in f.joints)

    @property
    def tip_sites(self) -> tuple[str, ...]:
        """The fingertip sites, in finger order."""
        return tuple(f.tip for f in self.fingers)

    @property
    def base_pos(self) -> Array:
        """``(n, 3)`` finger base origins (m)."""
        return np.stack([f.base_pos for f in self.fingers])

    @property
    def base_rpy(self) -> Array:
        """``(n, 3)`` finger base orientations, roll-pitch-yaw (rad)."""
        return np.stack([f.base_rpy for f in self.fingers])

    @property
    def links(self) -> Array:
        """``(n, 3)`` link lengths (m)."""
        return np.array([f.links for f in self.fingers])

    @property
    def lower(self) -> Array:
        """``(n, 3)`` lower joint limits (rad)."""
        return np.stack([f.lower for f in self.fingers])

    @property
    def upper(self) -> Array:
        """``(n, 3)`` upper joint limits (rad)."""
        return np.stack([f.upper for f in self.fingers])

    @property
    def standby(self) -> Array:
        """``(n, 3)`` the open hand (rad)."""
        return np.stack([f.standby for f in self.fingers])

    def grasp(self, mode: Mode) -> Grasp:
        """The grasp of ``mode``."""
        return self.grasps[mode]


# ============================================================================== parsing


def loads_hand(text: str, source: str = "<string>") -> HandSpec:
    """Parse a hand file from its TOML ``text``; ``source`` names it in errors.

    Raises:
        HandFileError: not TOML, or a field is missing, of the wrong type or
            inconsistent; the message names ``source``, the line of the table and the
            field.
    """
    doc = parse_toml(text, source=source, error=HandFileError)
    return _Parser(text, source).build(doc)


_HAND_KEYS = {
    "name", "description", "mjcf", "scene", "palm", "tip_radius", "joint_speed", "squeeze",
    "fixed",
}  # fmt: skip
_FINGER_KEYS = {
    "name", "role", "tip", "joints", "coupled", "base_pos", "base_rpy", "links", "lower",
    "upper", "standby", "abduction",
}  # fmt: skip
_OBJECT_KEYS = {"radius", "half_length", "centre", "parking", "trigger_joint", "trigger_travel"}
_GRASP_KEYS = {"object", "contacts", "trigger", "note"}
_CONTACT_KEYS = {"finger", "angle", "along"}


class _Parser:
    """Validates a parsed hand file and builds the :class:`HandSpec`."""

    def __init__(self, text: str, source: str) -> None:
        self.source = source
        self.headers: dict[str, list[int]] = {}
        for i, line in enumerate(text.split("\n"), 1):
            m = re.match(r"\s*\[\[?\s*([^\[\]]+?)\s*\]\]?\s*(#.*)?$", line)
            if m:
                key = re.sub(r"\s+", "", m.group(1)).replace('"', "")
                self.headers.setdefault(key, []).append(i)

    # -- errors ------------------------------------------------------------------------

    def fail(self, field: str, problem: str, table: str | None = None, index: int = 0) -> None:
        parts = re.sub(r"\[\d+\]", "", field).split(".")
        tables = ([table] if table else []) + [
            ".".join(parts[:k]) for k in range(len(parts), 0, -1)
        ]
        found = next((self.headers[t] for t in tables if t in self.headers), [])
        line = found[index] if index < len(found) else (found[0] if found else None)
        raise HandFileError(f"{field}: {problem}", source=self.source, line=line)

    def table(self, doc: dict[str, Any], key: str, field: str) -> dict[str, Any]:
        value = doc.get(key)
        if not isinstance(value, dict):
            self.fail(field, "missing table" if value is None else "must be a table")
        assert isinstance(value, dict)
        return value

    def keys(
        self, t: dict[str, Any], allowed: set[str], field: str, table: str, i: int = 0
    ) -> None:
        unknown = sorted(set(t) - allowed)
        if unknown:
            self.fail(f"{field}.{unknown[0]}" if field else unknown[0], "unknown field", table, i)

    def get(self, t: dict[str, Any], key: str, field: str, table: str, i: int = 0) -> Any:
        if key not in t:
            self.fail(f"{field}.{key}", "missing", table, i)
        return t[key]

    def text(self, t: dict[str, Any], key: str, field: str, table: str, i: int = 0) -> str:
        value = self.get(t, key, field, table, i)
        if not isinstance(value, str) or not value.strip():
            self.fail(f"{field}.{key}", f"must be a non-empty string, got {value!r}", table, i)
        return str(value)

    def number(
        self,
        t: dict[str, Any],
        key: str,
        field: str,
        table: str,
        i: int = 0,
        *,
        positive: bool = True,
        default: float | None = None,
    ) -> float:
        if key not in t and default is not None:
            return default
        value = self.get(t, key, field, table, i)
        ok = isinstance(value, int | float) and not isinstance(value, bool)
        if not ok or not math.isfinite(value) or (positive and value <= 0):
            kind = "a positive number" if positive else "a finite number"
            self.fail(f"{field}.{key}", f"must be {kind}, got {value!r}", table, i)
        return float(value)

    def vector(self, t: dict[str, Any], key: str, field: str, table: str, i: int = 0) -> Array:
        value = self.get(t, key, field, table, i)
        ok = (
            isinstance(value, list)
            and len(value) == 3
            and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
            and all(math.isfinite(v) for v in value)
        )
        if not ok:
            self.fail(f"{field}.{key}", f"must be 3 finite numbers, got {value!r}", table, i)
        return np.array(value, dtype=float)

    def names(
        self, t: dict[str, Any], key: str, field: str, table: str, i: int, n: int | None
    ) -> tuple[str, ...]:
        value = self.get(t, key, field, table, i)
        ok = isinstance(value, list) and all(isinstance(v, str) and v for v in value)
        if not ok or (n is not None and len(value) != n):
            want = "a list of names" if n is None else f"{n} names"
            self.fail(f"{field}.{key}", f"must be {want}, got {value!r}", table, i)
        return tuple(value)

    # -- the document ------------------------------------------------------------------

    def build(self, doc: dict[str, Any]) -> HandSpec:
        self.keys(doc, {"hand", "task", "presenter", "finger", "object", "grasp"}, "", "")
        hand = self.table(doc, "hand", "hand")
        self.keys(hand, _HAND_KEYS, "hand", "hand")
        name = self.text(hand, "name", "hand", "hand")
        if not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
            self.fail("hand.name", f"must be letters, digits, '_', '.' or '-', got {name!r}")
        description = str(hand.get("description", ""))
        tip_radius = self.number(hand, "tip_radius", "hand", "hand")
        squeeze = self.number(hand, "squeeze", "hand", "hand", positive=False, default=0.0)
        if squeeze < 0 or squeeze >= tip_radius:
            self.fail("hand.squeeze", f"must be in [0, tip_radius), got {squeeze!r}")
        task = self.table(doc, "task", "task")
        self.keys(task, {"linear_speed", "angular_speed"}, "task", "task")
        presenter = self.table(doc, "presenter", "presenter")
        self.keys(presenter, {"home"}, "presenter", "presenter")
        fingers = self.fingers(doc)
        objects = self.objects(doc)
        grasps = self.grasps(doc, fingers, objects, tip_radius, squeeze)
        fixed_raw = hand.get("fixed", {})
        if not isinstance(fixed_raw, dict):
            self.fail("hand.fixed", "must be a table of joint = value")
        fixed = {
            joint: self.number(fixed_raw, joint, "hand.fixed", "hand", positive=False)
            for joint in fixed_raw
        }
        used = {j for f in fingers for j in (*f.joints, *f.coupled)}
        for joint in fixed:
            if joint in used:
                self.fail(f"hand.fixed.{joint}", "is a finger joint; it cannot also be fixed")
        return HandSpec(
            name=name,
            description=description,
            source=self.source,
            mjcf=self.text(hand, "mjcf", "hand", "hand"),
            scene=self.text(hand, "scene", "hand", "hand"),
            palm=self.text(hand, "palm", "hand", "hand"),
            fingers=fingers,
            tip_radius=tip_radius,
            joint_speed=self.number(hand, "joint_speed", "hand", "hand"),
            objects=objects,
            object_home=self.vector(presenter, "home", "presenter", "presenter"),
            grasps=grasps,
            task=TaskLimits(
                linear_speed=self.number(task, "linear_speed", "task", "task"),
                angular_speed=self.number(task, "angular_speed", "task", "task"),
            ),
            fixed=fixed,
        )

    def fingers(self, doc: dict[str, Any]) -> tuple[FingerSpec, ...]:
        raw = doc.get("finger")
        if not isinstance(raw, list) or not raw or not all(isinstance(f, dict) for f in raw):
            self.fail("finger", "needs at least one [[finger]] table")
        assert isinstance(raw, list)
        out: list[FingerSpec] = []
        for i, t in enumerate(raw):
            field = f"finger[{i}]"
            self.keys(t, _FINGER_KEYS, field, "finger", i)
            name = self.text(t, "name", field, "finger", i)
            role_text = self.text(t, "role", field, "finger", i)
            try:
                role = Role(role_text)
            except ValueError:
                roles = ", ".join(r.value for r in Role)
                self.fail(
                    f"{field}.role", f"must be one of {roles}, got {role_text!r}", "finger", i
                )
            links = self.vector(t, "links", field, "finger", i)
            coupled = self.names(t, "coupled", field, "finger", i, None) if "coupled" in t else ()
            abd_text = t.get("abduction", "side")
            try:
                abduction = Abduction(abd_text)
            except ValueError:
                self.fail(
                    f"{field}.abduction", f"must be side or roll, got {abd_text!r}", "finger", i
                )
            if np.any(links[:2] <= 0) or links[2] < 0 or (links[2] == 0 and coupled):
                self.fail(
                    f"{field}.links",
                    "must be positive lengths (the last may be 0 without coupled joints), "
                    f"got {list(links)}",
                    "finger",
                    i,
                )
            lower = self.vector(t, "lower", field, "finger", i)
            upper = self.vector(t, "upper", field, "finger", i)
            if np.any(lower > upper):
                self.fail(f"{field}.lower", "is above upper", "finger", i)
            standby = self.vector(t, "standby", field, "finger", i)
            if np.any(standby < lower) or np.any(standby > upper):
                self.fail(f"{field}.standby", "lies outside [lower, upper]", "finger", i)
            joints = self.names(t, "joints", field, "finger", i, 3)
            out.append(
                FingerSpec(
                    name=name,
                    role=role,
                    tip=self.text(t, "tip", field, "finger", i),
                    joints=(joints[0], joints[1], joints[2]),
                    coupled=coupled,
                    base_pos=self.vector(t, "base_pos", field, "finger", i),
                    base_rpy=self.vector(t, "base_rpy", field, "finger", i),
                    links=(float(links[0]), float(links[1]), float(links[2])),
                    lower=lower,
                    upper=upper,
                    standby=standby,
                    abduction=abduction,
                )
            )
        for what, values in (
            ("name", [f.name for f in out]),
            ("role", [f.role.value for f in out]),
            ("tip", [f.tip for f in out]),
            ("joints", [j for f in out for j in (*f.joints, *f.coupled)]),
        ):
            seen: set[str] = set()
            for i, v in enumerate(values):
                if v in seen:
                    index = i // 3 if what == "joints" else i
                    self.fail(f"finger.{what}", f"{v!r} is used twice", "finger", index)
                seen.add(v)
        return tuple(out)

    def objects(self, doc: dict[str, Any]) -> dict[str, ObjectSpec]:
        raw = self.table(doc, "object", "object")
        if not raw:
            self.fail("object", "needs at least one [object.NAME] table")
        out: dict[str, ObjectSpec] = {}
        for name, t in raw.items():
            field = table = f"object.{name}"
            if not isinstance(t, dict):
                self.fail(field, "must be a table")
            self.keys(t, _OBJECT_KEYS, field, table)
            trigger = t.get("trigger_joint")
            if trigger is not None and (not isinstance(trigger, str) or not trigger):
                self.fail(f"{field}.trigger_joint", f"must be a joint name, got {trigger!r}")
            travel = self.number(t, "trigger_travel", field, table) if trigger is not None else 0.0
            if trigger is None and "trigger_travel" in t:
                self.fail(f"{field}.trigger_travel", "needs a trigger_joint", table)
            out[name] = ObjectSpec(
                name=name,
                radius=self.number(t, "radius", field, table),
                half_length=self.number(t, "half_length", field, table),
                centre=self.number(t, "centre", field, table, positive=False, default=0.0),
                parking=self.vector(t, "parking", field, table),
                trigger_joint=trigger,
                trigger_travel=travel,
            )
        return out

    def grasps(
        self,
        doc: dict[str, Any],
        fingers: tuple[FingerSpec, ...],
        objects: dict[str, ObjectSpec],
        tip_radius: float,
        squeeze: float,
    ) -> dict[Mode, Grasp]:
        raw = self.table(doc, "grasp", "grasp")
        modes = {m.value for m in Mode}
        for key in raw:
            if key not in modes:
                self.fail(f"grasp.{key}", f"unknown mode (modes: {', '.join(sorted(modes))})")
        names = [f.name for f in fingers]
        out: dict[Mode, Grasp] = {}
        for mode in Mode:
            field = table = f"grasp.{mode.value}"
            t = raw.get(mode.value)
            if not isinstance(t, dict):
                self.fail(field, "missing (every mode needs a grasp)", "grasp")
            assert isinstance(t, dict)
            self.keys(t, _GRASP_KEYS, field, table)
            obj_name = self.text(t, "object", field, table)
            obj = objects.get(obj_name)
            if obj is None:
                self.fail(f"{field}.object", f"no [object.{obj_name}]", table)
            assert obj is not None
            contacts = self.get(t, "contacts", field, table)
            if not isinstance(contacts, list) or not contacts:
                self.fail(f"{field}.contacts", "must be a non-empty list of contacts", table)
            used: list[int] = []
            phi, along = [], []
            for k, c in enumerate(contacts):
                cf = f"{field}.contacts[{k}]"
                if not isinstance(c, dict):
                    self.fail(cf, "must be {finger, angle, along}", table)
                self.keys(c, _CONTACT_KEYS, cf, table)
                finger = self.text(c, "finger", cf, table)
                if finger not in names:
                    self.fail(f"{cf}.finger", f"no finger {finger!r}", table)
                if names.index(finger) in used:
                    self.fail(f"{cf}.finger", f"{finger!r} touches twice", table)
                used.append(names.index(finger))
                phi.append(self.number(c, "angle", cf, table, positive=False))
                y = self.number(c, "along", cf, table, positive=False)
                along.append(y)
            trigger_name = t.get("trigger")
            trigger: int | None = None
            if trigger_name is not None:
                if mode is not Mode.PISTOL:
                    self.fail(f"{field}.trigger", "only the pistol grip has a trigger", table)
                if trigger_name not in names or names.index(trigger_name) not in used:
                    self.fail(f"{field}.trigger", f"{trigger_name!r} is not a contact", table)
                trigger = used.index(names.index(trigger_name))
            if mode is Mode.PISTOL and (trigger is None or obj.trigger_joint is None):
                self.fail(
                    f"{field}.trigger", "the pistol grip needs a trigger finger and an object "
                    "with a trigger_joint", table
                )  # fmt: skip
            a = np.array(phi)
            normals = np.stack([np.cos(a), np.zeros_like(a), np.sin(a)], axis=-1)
            points = normals * obj.radius + np.stack(
                [np.zeros_like(a), np.array(along), np.zeros_like(a)], axis=-1
            )
            squeezes = np.full(len(used), squeeze)
            if trigger is not None:
                squeezes[trigger] = 0.0  # the trigger finger rests on it; pressing is the task
            out[mode] = Grasp(
                obj_name,
                tuple(used),
                points,
                normals,
                squeezes,
                tip_radius,
                trigger,
                str(t.get("note", "")),
            )
        return out
