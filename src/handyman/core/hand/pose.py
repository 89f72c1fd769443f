"""Rigid transforms and the task displacement, in numpy (no MuJoCo).

A :class:`Pose` maps a frame's coordinates to its parent's; ``a @ b`` composes. The task
displacement of a :class:`~handyman.core.vocabulary.TaskPosition` (deg, mm) becomes a pose by
:func:`task_pose`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..vocabulary import Dof

__all__ = ["DOFS", "Pose", "matrix_rotvec", "rotvec_matrix", "task_pose", "task_vector"]

Array = NDArray[np.float64]

#: Task vectors are ``(7,)`` arrays in this order (deg for rotations, mm otherwise).
DOFS: tuple[Dof, ...] = tuple(Dof)
_ROT = [DOFS.index(d) for d in (Dof.XR, Dof.YR, Dof.ZR)]
_TRANS = [DOFS.index(d) for d in (Dof.XT, Dof.YT, Dof.ZT)]


def rotvec_matrix(v: Array) -> Array:
    """Rotation matrix ``(3, 3)`` of a rotation vector ``v (3,)`` (axis × angle, rad)."""
    x, y, z = (float(c) for c in v)
    return _rotvec_matrix(x, y, z)


def _rotvec_matrix(x: float, y: float, z: float) -> Array:
    # Rodrigues, R = cos θ I + sin θ [a]× + (1 - cos θ) a aᵀ, on floats: the controller
    # makes one a tick, where numpy's per-call overhead would be most of the cost.
    angle = math.sqrt(x * x + y * y + z * z)
    if angle < 1e-12:
        return np.eye(3)
    x, y, z = x / angle, y / angle, z / angle
    c, s = math.cos(angle), math.sin(angle)
    k = 1.0 - c
    return np.array(
        [
            [c + x * x * k, x * y * k - z * s, x * z * k + y * s],
            [y * x * k + z * s, c + y * y * k, y * z * k - x * s],
            [z * x * k - y * s, z * y * k + x * s, c + z * z * k],
        ]
    )


def matrix_rotvec(r: Array) -> Array:
    """Rotation vector ``(3,)`` of a rotation matrix (angles below π)."""
    cos = min(1.0, max(-1.0, (float(np.trace(r)) - 1.0) / 2.0))
    angle = math.acos(cos)
    axis = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    scale = 0.5 if angle < 1e-9 else angle / (2.0 * math.sin(angle))
    out: Array = axis * scale
    return out


@dataclass(frozen=True)
class Pose:
    """A rigid transform ``x ↦ rot @ x + pos`` (metres)."""

    pos: Array  # (3,)
    rot: Array  # (3, 3)

    @staticmethod
    def identity() -> Pose:
        """The identity transform."""
        return Pose(np.zeros(3), np.eye(3))

    def __matmul__(self, other: Pose) -> Pose:
        return Pose(self.rot @ other.pos + self.pos, self.rot @ other.rot)

    def inverse(self) -> Pose:
        """The inverse transform."""
        rt = self.rot.T
        return Pose(-rt @ self.pos, rt)

    def apply(self, points: Array) -> Array:
        """Transform ``points (..., 3)``."""
        return np.asarray(points) @ self.rot.T + self.pos


def task_pose(task: Array) -> Pose:
    """The displacement of a task vector ``(7,)`` (:data:`DOFS` order; deg, mm).

    The translation is (XT, YT, ZT); the rotation is the rotation vector (XR, YR, ZR). For
    one DoF that is the plain rotation about its axis; unlike Euler angles it needs no axis
    order when several DoFs move at once.
    """
    values = task.tolist()
    pos = np.array([values[i] * 1e-3 for i in _TRANS])
    return Pose(pos, _rotvec_matrix(*(math.radians(values[i]) for i in _ROT)))


def task_vector(pose: Pose) -> Array:
    """The task vector ``(7,)`` of a displacement (inverse of :func:`task_pose`; PG 0)."""
    out = np.zeros(len(DOFS))
    out[_TRANS] = pose.pos * 1e3
    out[_ROT] = np.degrees(matrix_rotvec(pose.rot))
    return out
