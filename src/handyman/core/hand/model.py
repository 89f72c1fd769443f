"""The default hand (the shipped ``hand15``, after the DLR/HIT Hand II) and its values as
the module constants older callers use.

Everything about a hand is in its folder under ``data/hands/`` (the MJCF and
``hand.toml``, :mod:`~handyman.core.hand.spec`); another hand is loaded by
:func:`handyman.edges.hands.load_hand`. The kinematics and the controller take a
:class:`~handyman.core.hand.spec.HandSpec`; without one they use
:func:`~handyman.core.hand.default.default_hand`, so ``FingerKinematics()`` and
``HandController()`` keep meaning the shipped hand. The constants below are that hand's
values, kept for the callers written before hands were data (scripts, tests); new code
reads the spec. Importing this module asks for the default hand (which
:mod:`handyman.edges.hands` reads from the package's data); the kinematics and the
controller do not import it.

Conventions: the palm frame has x along the palm normal (the side the fingers flex to), y
across the palm (index side positive) and z along the extended fingers. A finger's joint
vector is [abd, mcp, pip]; joints coupled 1:1 to the PIP (the DIP) are not commanded.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..vocabulary import Mode
from .default import DEFAULT_HAND_NAME, default_hand
from .spec import Grasp, HandSpec

__all__ = [
    "ACTUATOR_NAMES",
    "BASE_POS",
    "BASE_RPY",
    "DEFAULT_HAND",
    "DEFAULT_HAND_NAME",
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

#: The folder of the default hand, under the package's ``data``.
MJCF_DIR = f"hands/{DEFAULT_HAND_NAME}"

#: The default hand (:func:`~handyman.core.hand.default.default_hand`, which
#: :mod:`handyman.edges.hands` provides: the shipped hand file, read on first use).
DEFAULT_HAND: HandSpec = default_hand()


def hand_path() -> Path:
    """Path of the default hand's MJCF (the hand alone, fixed at the world origin)."""
    return Path(DEFAULT_HAND.source).parent / DEFAULT_HAND.mjcf


def scene_path() -> Path:
    """Path of the default hand's scene (the hand, a table, its objects, cameras)."""
    return Path(DEFAULT_HAND.source).parent / DEFAULT_HAND.scene


# -- the default hand's values as constants (every finger of hand15 agrees on them) ------

#: Finger order everywhere (arrays are indexed by it).
FINGERS: tuple[str, ...] = DEFAULT_HAND.finger_names
#: The commanded joints of a finger, in array order (the kinematic chain's, any hand).
JOINTS: tuple[str, ...] = ("abd", "mcp", "pip")
#: MuJoCo names of the commanded joints (and of their position actuators), finger-major.
JOINT_NAMES: tuple[str, ...] = DEFAULT_HAND.joint_names
ACTUATOR_NAMES: tuple[str, ...] = JOINT_NAMES
#: MCP→PIP, PIP→DIP and DIP→fingertip site (m).
LINKS: tuple[float, float, float] = DEFAULT_HAND.fingers[0].links
#: Radius of every finger link's capsule and of the fingertip (m).
TIP_RADIUS = DEFAULT_HAND.tip_radius
#: Finger base origins ``(n, 3)`` in the palm frame (m).
BASE_POS = DEFAULT_HAND.base_pos
#: Finger base orientations ``(n, 3)``, URDF roll-pitch-yaw (rad).
BASE_RPY = DEFAULT_HAND.base_rpy
#: Joint limits of [abd, mcp, pip] (rad).
JOINT_LOWER = DEFAULT_HAND.fingers[0].lower
JOINT_UPPER = DEFAULT_HAND.fingers[0].upper
#: The open hand ``(n, 3)``.
STANDBY_Q = DEFAULT_HAND.standby

_ROD = DEFAULT_HAND.objects[DEFAULT_HAND.grasps[Mode.FIVE].object]
_TOOL = DEFAULT_HAND.objects[DEFAULT_HAND.grasps[Mode.PISTOL].object]
#: The rod (the object of the 2-, 3- and 5-finger grasps): radius and half-length (m).
ROD_RADIUS = _ROD.radius
ROD_HALF_LENGTH = _ROD.half_length
#: Where the presenter holds an object for grasping, in the palm frame (m).
OBJECT_HOME = DEFAULT_HAND.object_home
#: Where an object waits on the table while the other one is in use (m).
PARKING: dict[str, NDArray[np.float64]] = {
    name: obj.parking for name, obj in DEFAULT_HAND.objects.items()
}
#: The pistol-grip tool's handle: centre y (m) and half-length in the tool frame.
HANDLE_Y = _TOOL.centre
HANDLE_HALF_LENGTH = _TOOL.half_length
#: The trigger travel the link can command (m) (``handyman.core.link.codec``: PG 0..15 mm).
TRIGGER_TRAVEL = _TOOL.trigger_travel
#: Fingertips are aimed this far (m) inside the surface: a light touch.
SQUEEZE = float(DEFAULT_HAND.grasps[Mode.FIVE].squeeze[0])
#: The grasp per mode, keyed by the :class:`~handyman.core.vocabulary.Mode` value.
GRASPS: dict[str, Grasp] = {m.value: g for m, g in DEFAULT_HAND.grasps.items()}
