"""The robot side's hand (numpy): a 15-DoF hand after the DLR/HIT Hand II and its
task-space controller.

* :mod:`~handyman.core.hand.model`: names, dimensions, grasp contact points, the MJCF paths.
* :mod:`~handyman.core.hand.kinematics`: closed-form finger kinematics and inverse kinematics.
* :mod:`~handyman.core.hand.pose`: rigid transforms and the task displacement.
* :mod:`~handyman.core.hand.controller`: task targets at 90 Hz → joint targets at 1 kHz.

The MuJoCo simulation, snapshots and live view are at the edge, in
:mod:`handyman.edges.mujoco` (the ``sim`` extra).
"""

from __future__ import annotations

from .controller import ControllerConfig, HandCommand, HandController, Phase
from .kinematics import FingerKinematics, IKResult
from .pose import Pose

__all__ = [
    "ControllerConfig",
    "FingerKinematics",
    "HandCommand",
    "HandController",
    "IKResult",
    "Phase",
    "Pose",
]
