"""The 15-DoF hand's names, dimensions and shipped MJCF files.

Numbers come from ``qqianfeng/hithand_ros`` (``hithand_description/urdf/hithand.xacro``
at HEAD, commit 4896732) and Liu et al., IROS 2008 (the DLR/HIT Hand II paper); the MJCF
folder's ``README.md`` lists each one and where it comes from. The MJCF
(``data/mjcf/hand15``) and these constants must agree: ``tests/test_hand_model.py``
compares them.

Conventions: the palm frame has x along the palm normal (the side the fingers flex to), y
across the palm (index side positive) and z along the extended fingers. A finger's joint
vector is [abd, mcp, pip]; its DIP is coupled 1:1 to the PIP and not commanded.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "ACTUATOR_NAMES",
    "BASE_POS",
    "BASE_RPY",
    "FINGERS",
    "GRASPS",
    "HANDLE_HALF_LENGTH",
    "HANDLE_Y",
    "JOINTS",
    "JOINT_LOWER",
    "JOINT_NAMES",
    "JOINT_UPPER",
    "LINKS",
    "MJCF_DIR",
    "OBJECT_HOME",
    "PARKING",
    "ROD_HALF_LENGTH",
    "ROD_RADIUS",
    "SQUEEZE",
    "STANDBY_Q",
    "TIP_RADIUS",
    "TRIGGER_TRAVEL",
    "Grasp",
    "hand_path",
    "scene_path",
]

#: Finger order everywhere (arrays are indexed by it).
FINGERS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "little")
#: The commanded joints of a finger, in array order.
JOINTS: tuple[str, ...] = ("abd", "mcp", "pip")
#: MuJoCo names of the 15 commanded joints (and of their position actuators), finger-major.
JOINT_NAMES: tuple[str, ...] = tuple(f"{f}_{j}" for f in FINGERS for j in JOINTS)
ACTUATOR_NAMES: tuple[str, ...] = JOINT_NAMES

#: MCP→PIP, PIP→DIP (hithand.xacro joint origins) and DIP→fingertip site (m). The site is
#: the centre of the fingertip hemisphere: 35 mm (the xacro's DIP-to-tip distance) less
#: the 8 mm link radius.
LINKS: tuple[float, float, float] = (0.055, 0.025, 0.027)
#: Radius of every finger link's capsule (m).
TIP_RADIUS = 0.008

#: Finger base origins in the palm frame (m), hithand.xacro, FINGERS order.
BASE_POS = np.array(
    [
        [0.06217593, 0.044372912, 0.078734808],
        [-0.002529881, 0.03680013, 0.107783545],
        [-0.0037, 0.01, 0.117783545],
        [0.0, -0.01680013, 0.11258354],
        [0.000971571, -0.0433963, 0.093583545],
    ]
)
#: Finger base orientations, URDF roll-pitch-yaw (rad), hithand.xacro, FINGERS order.
BASE_RPY = np.array(
    [
        [0.225810, -1.083656, 0.411355],
        [3.054326, -1.570796, 0.0],
        [-3.141593, -1.570796, 0.0],
        [-3.054326, -1.570796, 0.0],
        [-2.967060, -1.570796, 0.0],
    ]
)

#: Joint limits of [abd, mcp, pip] (rad), hithand.xacro: ±15°, 0–85°, 0–65°.
JOINT_LOWER = np.array([-0.261799, 0.0, 0.0])
JOINT_UPPER = np.array([0.261799, 1.48353, 1.13446])

#: The open hand (thesis fig. 2.3): fingers straight, MCP and PIP at hithand_ros's 5°
#: software limit rather than on the mechanical stop. ``(5, 3)``.
STANDBY_Q = np.tile(np.array([0.0, 0.0872665, 0.0872665]), (5, 1))

#: The folder of the shipped MJCF files.
MJCF_DIR = "mjcf/hand15"


def _data_file(name: str) -> Path:
    return Path(str(resources.files("handyman").joinpath("data", MJCF_DIR, name)))


def hand_path() -> Path:
    """Path of ``hand.xml`` (the hand alone, fixed at the world origin)."""
    return _data_file("hand.xml")


def scene_path() -> Path:
    """Path of ``scene.xml`` (the hand, a table, the rod and the pistol-grip tool)."""
    return _data_file("scene.xml")


# -- objects and grasps -----------------------------------------------------------------

#: The rod (the object of the 2-, 3- and 5-finger grasps): a cylinder along the object
#: frame's y axis, radius and half-length (m): 16 mm thick, 80 mm long.
ROD_RADIUS = 0.008
ROD_HALF_LENGTH = 0.040
#: Where the presenter holds an object for grasping, in the palm frame (m); the rod and the
#: pistol-grip tool share it, axes aligned with the palm.
OBJECT_HOME = np.array([0.0565, 0.005, 0.1684])
#: Where an object waits on the table while the other one is in use (m).
PARKING: dict[str, NDArray[np.float64]] = {
    "rod": np.array([0.20, -0.08, 0.048]),
    "pistol": np.array([0.20, 0.08, 0.048]),
}
#: The pistol-grip tool's handle (a rod like the other object, shorter, off-centre):
#: centre y (m) and half-length in the tool frame.
HANDLE_Y = -0.010
HANDLE_HALF_LENGTH = 0.035
#: The trigger travel the link can command (m) (``handyman.core.link.codec``: PG 0..15 mm).
TRIGGER_TRAVEL = 0.015


@dataclass(frozen=True)
class Grasp:
    """Where each finger of a mode touches its object.

    Attributes:
        object: the object's body name in ``scene.xml``.
        fingers: indices into :data:`FINGERS` of the fingers that touch it.
        points: ``(n, 3)`` contact points on the object's surface, object frame (m).
        normals: ``(n, 3)`` outward surface normals at the points.
        squeeze: ``(n,)`` how far (m) each fingertip is aimed inside the surface, so the
            contact carries a little force.
        trigger: index into ``fingers`` of the finger on the trigger, or None. It presses
            along ``-normal``.
    """

    object: str
    fingers: tuple[int, ...]
    points: NDArray[np.float64]
    normals: NDArray[np.float64]
    squeeze: NDArray[np.float64]
    trigger: int | None = None

    @property
    def tips(self) -> NDArray[np.float64]:
        """``(n, 3)`` fingertip-site targets in the object frame: the point, pushed out by
        the fingertip radius and in by the squeeze."""
        return self.points + self.normals * (TIP_RADIUS - self.squeeze)[:, None]

    @property
    def centre(self) -> NDArray[np.float64]:
        """``(3,)`` the grasp frame's origin in the object frame: the contact centroid. The
        task rotations turn the object about it."""
        out: NDArray[np.float64] = self.points.mean(axis=0)
        return out


#: Fingertips are aimed this far (m) inside the surface: a light touch.
SQUEEZE = 0.0002


def _grasp(obj: str, contacts: dict[int, tuple[float, float]], trigger: int | None = None) -> Grasp:
    """A grasp on the rod's surface from (angle about the rod axis from +x towards +z,
    position along the axis) per finger."""
    fingers = tuple(contacts)
    phi = np.array([contacts[f][0] for f in fingers])
    y = np.array([contacts[f][1] for f in fingers])
    normals = np.stack([np.cos(phi), np.zeros_like(phi), np.sin(phi)], axis=-1)
    points = normals * ROD_RADIUS + np.stack([np.zeros_like(y), y, np.zeros_like(y)], axis=-1)
    squeeze = np.full(len(fingers), SQUEEZE)
    index = None if trigger is None else fingers.index(trigger)
    if index is not None:
        squeeze[index] = 0.0  # the trigger finger rests on it; pressing is the task
    return Grasp(obj, fingers, points, normals, squeeze, index)


#: Contact points per mode (the :class:`~handyman.core.vocabulary.Mode` value), as (angle about
#: the rod axis, rad; position along it, m) per finger: the thumb in front, the fingers
#: over the top. Chosen for collision-free range of motion by
#: ``scripts/design_grasps.py``; the reached ranges are in ``docs/range-of-motion.md``.
GRASPS: dict[str, Grasp] = {
    "2": _grasp("rod", {0: (0.337, 0.0225), 1: (1.920, 0.0295)}),
    "3": _grasp("rod", {0: (0.214, 0.0185), 1: (1.923, 0.0288), 2: (1.787, 0.0054)}),
    "5": _grasp(
        "rod",
        {
            0: (0.196, 0.0183),
            1: (1.999, 0.0360),
            2: (1.549, 0.0126),
            3: (1.877, -0.0098),
            4: (2.379, -0.0341),
        },
    ),
    # The pistol grip: thumb, middle, ring and little finger on the handle as in the
    # five-finger grasp, the index finger on the trigger, which sits just past the handle.
    "pistol": _grasp(
        "pistol",
        {
            0: (0.196, 0.0183),
            1: (1.999, 0.0360),
            2: (1.549, 0.0126),
            3: (1.877, -0.0098),
            4: (2.379, -0.0341),
        },
        trigger=1,
    ),
}
