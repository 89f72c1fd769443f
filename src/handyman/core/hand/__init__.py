"""The robot side's hand (numpy): a hand described as data and its task-space controller.

* :mod:`~handyman.core.hand.spec`: :class:`HandSpec`, a hand file parsed (fingers, limits,
  grasps, objects, task-space limits).
* :mod:`~handyman.core.hand.default`: which hand is meant when none is given (the shipped
  15-DoF ``hand15``, after the DLR/HIT Hand II), provided by :mod:`handyman.edges.hands`.
* :mod:`~handyman.core.hand.model`: that hand's values as constants, for older callers.
* :mod:`~handyman.core.hand.kinematics`: closed-form finger kinematics and inverse kinematics.
* :mod:`~handyman.core.hand.pose`: rigid transforms and the task displacement.
* :mod:`~handyman.core.hand.controller`: task targets at 90 Hz → joint targets at 1 kHz.

The MuJoCo simulation, snapshots and live view are at the edge, in
:mod:`handyman.edges.mujoco` (the ``sim`` extra).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .controller import ControllerConfig, HandCommand, HandController, Phase
    from .kinematics import FingerKinematics, IKResult
    from .pose import Pose
    from .spec import FingerSpec, Grasp, HandSpec, ObjectSpec, Role, TaskLimits, loads_hand

# Imported on first use: ``import handyman`` reads the default hand's spec (through
# :mod:`handyman.edges.hands`), and a command that drives no hand should not pay for the
# controller and the kinematics as well.
_WHERE = {
    **dict.fromkeys(("ControllerConfig", "HandCommand", "HandController", "Phase"), "controller"),
    **dict.fromkeys(("FingerKinematics", "IKResult"), "kinematics"),
    "Pose": "pose",
    **dict.fromkeys(
        ("FingerSpec", "Grasp", "HandSpec", "ObjectSpec", "Role", "TaskLimits", "loads_hand"),
        "spec",
    ),
}


def __getattr__(name: str) -> Any:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


__all__ = [
    "ControllerConfig",
    "FingerKinematics",
    "FingerSpec",
    "Grasp",
    "HandCommand",
    "HandController",
    "HandSpec",
    "IKResult",
    "ObjectSpec",
    "Phase",
    "Pose",
    "Role",
    "TaskLimits",
    "loads_hand",
]
