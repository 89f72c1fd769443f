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

__all__ = [
    "DOFS",
    "Pose",
    "Rows",
    "compose",
    "matrix_rotvec",
    "rotvec_matrix",
    "task_pose",
    "task_pose_between",
    "task_vector",
]

Array = NDArray[np.float64]
#: A pose on plain floats: the rotation's rows (3 lists of 3) and the position (3).
Rows = tuple[list[list[float]], list[float]]

#: Task vectors are ``(7,)`` arrays in this order (deg for rotations, mm otherwise).
DOFS: tuple[Dof, ...] = tuple(Dof)
_ROT = [DOFS.index(d) for d in (Dof.XR, Dof.YR, Dof.ZR)]
_TRANS = [DOFS.index(d) for d in (Dof.XT, Dof.YT, Dof.ZT)]


def rotvec_matrix(v: Array) -> Array:
    """Rotation matrix ``(3, 3)`` of a rotation vector ``v (3,)`` (axis × angle, rad)."""
    x, y, z = (float(c) for c in v)
    return np.array(_rotvec_rows(x, y, z))


def _rotvec_rows(x: float, y: float, z: float) -> list[list[float]]:
    # Rodrigues, R = cos θ I + sin θ [a]× + (1 - cos θ) a aᵀ, on floats: the controller
    # makes one a tick, where numpy's per-call overhead would be most of the cost.
    angle = math.sqrt(x * x + y * y + z * z)
    if angle < 1e-12:
        return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    x, y, z = x / angle, y / angle, z / angle
    c, s = math.cos(angle), math.sin(angle)
    k = 1.0 - c
    return [
        [c + x * x * k, x * y * k - z * s, x * z * k + y * s],
        [y * x * k + z * s, c + y * y * k, y * z * k - x * s],
        [z * x * k - y * s, z * y * k + x * s, c + z * z * k],
    ]


def compose(a: Rows, b: Rows) -> Rows:
    """``a @ b`` on floats (:class:`Pose`'s ``@`` for a caller that composes every tick;
    written out, as a loop over rows would cost more than the arithmetic)."""
    ((a00, a01, a02), (a10, a11, a12), (a20, a21, a22)), (p0, p1, p2) = a
    ((b00, b01, b02), (b10, b11, b12), (b20, b21, b22)), (q0, q1, q2) = b
    rot = [
        [a00 * b00 + a01 * b10 + a02 * b20, a00 * b01 + a01 * b11 + a02 * b21,
         a00 * b02 + a01 * b12 + a02 * b22],
        [a10 * b00 + a11 * b10 + a12 * b20, a10 * b01 + a11 * b11 + a12 * b21,
         a10 * b02 + a11 * b12 + a12 * b22],
        [a20 * b00 + a21 * b10 + a22 * b20, a20 * b01 + a21 * b11 + a22 * b21,
         a20 * b02 + a21 * b12 + a22 * b22],
    ]  # fmt: skip
    pos = [
        a00 * q0 + a01 * q1 + a02 * q2 + p0,
        a10 * q0 + a11 * q1 + a12 * q2 + p1,
        a20 * q0 + a21 * q1 + a22 * q2 + p2,
    ]
    return rot, pos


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

    def rows(self) -> Rows:
        """The pose on plain floats."""
        return self.rot.tolist(), self.pos.tolist()

    def apply_rows(self, points: list[list[float]]) -> list[list[float]]:
        """:meth:`apply` to points given as lists of 3 floats, on floats (a caller that
        moves a few points every tick)."""
        (r0, r1, r2), (p0, p1, p2) = self.rows()
        return [
            [
                r0[0] * x + r0[1] * y + r0[2] * z + p0,
                r1[0] * x + r1[1] * y + r1[2] * z + p1,
                r2[0] * x + r2[1] * y + r2[2] * z + p2,
            ]
            for x, y, z in points
        ]


def task_pose(task: Array) -> Pose:
    """The displacement of a task vector ``(7,)`` (:data:`DOFS` order; deg, mm).

    The translation is (XT, YT, ZT); the rotation is the rotation vector (XR, YR, ZR). For
    one DoF that is the plain rotation about its axis; unlike Euler angles it needs no axis
    order when several DoFs move at once.
    """
    rot, pos = _task_rows(task.tolist())
    return Pose(np.array(pos), np.array(rot))


def _task_rows(task: list[float]) -> Rows:
    """:func:`task_pose` on floats."""
    return (
        _rotvec_rows(*(math.radians(task[i]) for i in _ROT)),
        [task[i] * 1e-3 for i in _TRANS],
    )


def task_pose_between(left: Rows, task: list[float], right: Rows) -> Pose:
    """``left @ task_pose(task) @ right`` for a task vector given as a list (:data:`DOFS`
    order; deg, mm), on floats: the hand controller makes one on every tick that moves a
    DoF, where numpy's per-call overhead on 3×3 arrays would be most of the cost."""
    rot, pos = compose(compose(left, _task_rows(task)), right)
    return Pose(np.array(pos), np.array(rot))


def task_vector(pose: Pose) -> Array:
    """The task vector ``(7,)`` of a displacement (inverse of :func:`task_pose`; PG 0)."""
    out = np.zeros(len(DOFS))
    out[_TRANS] = pose.pos * 1e3
    out[_ROT] = np.degrees(matrix_rotvec(pose.rot))
    return out
