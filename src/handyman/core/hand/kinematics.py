"""Finger kinematics of the 15-DoF hand: forward kinematics, Jacobian, inverse kinematics.

Pure numpy, no MuJoCo: every finger is the same planar chain on a 2-DoF base joint
(``docs/hand.md``, "Model"), so its fingertip position has a closed form. In the finger's
base frame (x along the extended finger, z the abduction axis), with abduction ``a``, MCP
flexion ``b`` and PIP flexion ``c`` (the DIP is coupled, q_DIP = q_PIP)::

    u = L1 cos b + L2 cos(b + c) + L3 cos(b + 2c)
    w = L1 sin b + L2 sin(b + c) + L3 sin(b + 2c)
    p = (u cos a, u sin a, w)

and the palm-frame fingertip is ``origin + R · p``. ``L3`` reaches the fingertip site (the
centre of the fingertip's hemisphere), not the extremity. ``tests/test_hand_model.py``
checks these formulas against MuJoCo's forward kinematics of the shipped MJCF.

Shapes: ``q`` is ``(..., 5, 3)`` (finger, [abd, mcp, pip]); positions are ``(..., 5, 3)``
in metres in the palm frame; Jacobians are ``(..., 5, 3, 3)`` (finger, xyz, joint).

Inverse kinematics is damped least squares per finger with joint limits and a backtracking
step: every iteration either lowers a finger's fingertip error or leaves the finger where
it is, so the error never increases (tested). It is not a general solver: it assumes the
chain above, which is what makes it cheap enough to run many times per 1 ms tick.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .model import BASE_POS, BASE_RPY, JOINT_LOWER, JOINT_UPPER, LINKS

__all__ = ["LINK_DISTAL", "LINK_WEIGHTS", "FingerKinematics", "IKResult", "rpy_matrix"]

Array = NDArray[np.float64]


def _link_weights() -> Array:
    """Interpolation weights ``(K, 4)`` over [MCP, PIP, DIP, tip]: points every ≤ 7 mm
    along the proximal, medial and distal links, the fingertip site last."""
    rows = []
    for i in range(9):  # proximal, 55 mm
        rows.append([1 - i / 8, i / 8, 0.0, 0.0])
    for i in range(1, 5):  # medial, 25 mm
        rows.append([0.0, 1 - i / 4, i / 4, 0.0])
    for i in range(1, 4):  # distal up to, not including, the fingertip site
        rows.append([0.0, 0.0, 1 - i / 4, i / 4])
    rows.append([0.0, 0.0, 0.0, 1.0])
    return np.array(rows)


#: ``(K, 4)`` weights that place :meth:`FingerKinematics.link_points` on the skeleton.
LINK_WEIGHTS = _link_weights()
#: ``(K,)`` which link points lie on the distal phalanx (the fingertip site included).
LINK_DISTAL = LINK_WEIGHTS[:, 3] > 0

# [abd, mcp, pip] → [a, b, b + c, b + 2c]: the abduction and the three link directions in
# the flexion plane (the DIP adds its coupled c to the last).
_EYE3 = np.eye(3)
_ANGLES = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 1.0, 1.0], [0.0, 0.0, 1.0, 2.0]])


def rpy_matrix(rpy: Array) -> Array:
    """Rotation matrices of URDF roll-pitch-yaw angles: R = Rz(yaw) Ry(pitch) Rx(roll).

    Args:
        rpy: ``(..., 3)`` angles in radians.

    Returns:
        ``(..., 3, 3)`` rotation matrices.
    """
    r, p, y = np.moveaxis(np.asarray(rpy, dtype=float), -1, 0)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    out = np.empty((*np.shape(r), 3, 3))
    out[..., 0, 0] = cy * cp
    out[..., 0, 1] = cy * sp * sr - sy * cr
    out[..., 0, 2] = cy * sp * cr + sy * sr
    out[..., 1, 0] = sy * cp
    out[..., 1, 1] = sy * sp * sr + cy * cr
    out[..., 1, 2] = sy * sp * cr - cy * sr
    out[..., 2, 0] = -sp
    out[..., 2, 1] = cp * sr
    out[..., 2, 2] = cp * cr
    return out


@dataclass(frozen=True)
class IKResult:
    """The outcome of :meth:`FingerKinematics.solve`.

    Attributes:
        q: ``(..., 5, 3)`` joint angles within the limits.
        error: ``(..., 5)`` fingertip position error (m) at ``q``.
        iterations: iterations run.
    """

    q: Array
    error: Array
    iterations: int


class FingerKinematics:
    """Closed-form fingertip kinematics of the five identical fingers.

    Args:
        base_pos: ``(5, 3)`` finger base origins in the palm frame (m).
        base_rot: ``(5, 3, 3)`` finger base orientations in the palm frame (default: from
            :data:`~handyman.core.hand.model.BASE_RPY`).
        links: ``(L1, L2, L3)``: MCP→PIP, PIP→DIP and DIP→fingertip site (m).
        lower, upper: ``(3,)`` joint limits of [abd, mcp, pip] (rad), the same for every
            finger.
    """

    def __init__(
        self,
        base_pos: Array = BASE_POS,
        base_rot: Array | None = None,
        links: tuple[float, float, float] = LINKS,
        lower: Array = JOINT_LOWER,
        upper: Array = JOINT_UPPER,
    ) -> None:
        self.base_pos = np.asarray(base_pos, dtype=float)  # (5, 3)
        self.base_rot = rpy_matrix(BASE_RPY) if base_rot is None else np.asarray(base_rot)
        self.links = links
        self.lower = np.asarray(lower, dtype=float)  # (3,)
        self.upper = np.asarray(upper, dtype=float)
        self._l = np.array(links)  # (3,)
        self._lc = np.array([links[1], 2.0 * links[2]])  # d/dc weights of the last two links
        self._rot_t = np.swapaxes(self.base_rot, -1, -2)  # (5, 3, 3) palm → finger base

    def clip(self, q: Array) -> Array:
        """``q`` clipped to the joint limits."""
        return np.clip(q, self.lower, self.upper)

    def to_base(self, points: Array) -> Array:
        """Palm-frame points ``(..., 5, 3)`` in each finger's base frame."""
        out: Array = (self._rot_t @ (np.asarray(points) - self.base_pos)[..., None])[..., 0]
        return out

    def _local(self, q: Array, jacobian: bool) -> tuple[Array, Array | None]:
        """Fingertips ``(..., 5, 3)`` (and Jacobians) in the finger base frames."""
        ang = q @ _ANGLES  # (..., 5, 4): a, b, b + c, b + 2c
        cs, sn = np.cos(ang), np.sin(ang)
        u = cs[..., 1:] @ self._l  # (..., 5): reach in the flexion plane
        w = sn[..., 1:] @ self._l  # (..., 5): height along the abduction axis
        ca, sa = cs[..., 0], sn[..., 0]
        p = np.empty(q.shape)
        p[..., 0] = u * ca
        p[..., 1] = u * sa
        p[..., 2] = w
        if not jacobian:
            return p, None
        uc = -(sn[..., 2:] @ self._lc)
        wc = cs[..., 2:] @ self._lc
        j = np.empty((*q.shape, 3))
        j[..., 0, 0] = -p[..., 1]
        j[..., 1, 0] = p[..., 0]
        j[..., 2, 0] = 0.0
        j[..., 0, 1] = -w * ca
        j[..., 1, 1] = -w * sa
        j[..., 2, 1] = u
        j[..., 0, 2] = uc * ca
        j[..., 1, 2] = uc * sa
        j[..., 2, 2] = wc
        return p, j

    def skeleton(self, q: Array) -> Array:
        """Joint centres and fingertip site ``(..., 5, 4, 3)``: [MCP, PIP, DIP, tip], palm frame."""
        ang = np.asarray(q, dtype=float) @ _ANGLES  # (..., 5, 4)
        cs, sn = np.cos(ang), np.sin(ang)
        u = np.cumsum(cs[..., 1:] * self._l, axis=-1)  # (..., 5, 3): PIP, DIP, tip
        w = np.cumsum(sn[..., 1:] * self._l, axis=-1)
        local = np.zeros((*u.shape[:-1], 4, 3))  # MCP at the base origin
        local[..., 1:, 0] = u * cs[..., :1]
        local[..., 1:, 1] = u * sn[..., :1]
        local[..., 1:, 2] = w
        out: Array = self.base_pos[:, None, :] + local @ self._rot_t
        return out

    def link_points(self, q: Array) -> Array:
        """Points along each finger's links ``(..., 5, K, 3)`` (palm frame), in the order
        of :data:`LINK_SAMPLES`; a link is a capsule of radius ``TIP_RADIUS`` around them."""
        return LINK_WEIGHTS @ self.skeleton(q)

    def fingertips(self, q: Array) -> Array:
        """Fingertip site positions ``(..., 5, 3)`` in the palm frame for ``q (..., 5, 3)``."""
        p, _ = self._local(np.asarray(q, dtype=float), jacobian=False)
        out: Array = self.base_pos + (self.base_rot @ p[..., None])[..., 0]
        return out

    def jacobian(self, q: Array) -> tuple[Array, Array]:
        """Fingertips ``(..., 5, 3)`` and their Jacobians ``(..., 5, 3, 3)`` w.r.t. ``q``.

        Column k of finger f's Jacobian is the fingertip velocity per unit rate of joint k
        (abd, mcp, pip); the pip column includes the coupled DIP.
        """
        p, j = self._local(np.asarray(q, dtype=float), jacobian=True)
        assert j is not None  # jacobian=True always returns it
        tips = self.base_pos + (self.base_rot @ p[..., None])[..., 0]
        return tips, self.base_rot @ j

    def solve(
        self,
        target: Array,
        q0: Array,
        *,
        iterations: int = 20,
        tol: float = 1e-5,
        damping: float = 2e-3,
        max_step: float = 0.3,
        mask: NDArray[np.bool_] | None = None,
    ) -> IKResult:
        """Joint angles that put the fingertips on ``target``, starting from ``q0``.

        Damped least squares per finger, ``dq = (JᵀJ + λ² I)⁻¹ Jᵀ e`` (a joint held on a
        limit by the step is left out of it), each step scaled so no joint moves more than
        ``max_step`` rad, clipped to the limits and halved up to three times until the
        error falls; a finger whose error does not fall keeps its angles. So the error of
        every finger is non-increasing over iterations. The work is done in the finger
        base frames (distances do not change).

        Args:
            target: ``(..., 5, 3)`` fingertip site targets in the palm frame (m).
            q0: ``(..., 5, 3)`` start angles (clipped to the limits first).
            iterations: most iterations.
            tol: stop when every solved finger's error is below this (m).
            damping: λ (m); larger is steadier near singular poses, slower to converge.
            max_step: largest joint change per iteration (rad).
            mask: ``(5,)`` booleans: fingers to solve; the others keep ``q0``.

        Returns:
            The angles, the per-finger error and the number of iterations run.
        """
        goal = self.to_base(target)  # (..., 5, 3)
        q = self.clip(np.array(q0, dtype=float))
        shape = q.shape[:-1]
        active = np.ones(shape, dtype=bool) if mask is None else np.broadcast_to(mask, shape)
        damp = _EYE3 * damping**2
        p, jac = self._local(q, jacobian=True)
        assert jac is not None
        err = goal - p
        norm = np.linalg.norm(err, axis=-1)  # (..., 5)
        done = 0
        while done < iterations and np.any(active & (norm >= tol)):
            done += 1
            jt = np.swapaxes(jac, -1, -2)
            dq = np.linalg.solve(jt @ jac + damp, (jt @ err[..., None]))[..., 0]
            # A joint on a limit that the step pushes further out is dropped from the
            # solve, so the others make the progress (clipping alone would stall).
            push = ((q <= self.lower) & (dq < 0.0)) | ((q >= self.upper) & (dq > 0.0))
            if np.any(push):
                jm = jac * ~push[..., None, :]
                jt = np.swapaxes(jm, -1, -2)
                dq = np.linalg.solve(jt @ jm + damp, (jt @ err[..., None]))[..., 0]
            biggest = np.max(np.abs(dq), axis=-1)
            dq *= (np.minimum(1.0, max_step / np.maximum(biggest, 1e-12)) * active)[..., None]
            step = np.ones(shape)
            improved = ~active  # inactive fingers never move
            for _ in range(4):
                trial = self.clip(q + dq * step[..., None])
                t_p, t_jac = self._local(trial, jacobian=True)
                assert t_jac is not None
                t_err = goal - t_p
                t_norm = np.linalg.norm(t_err, axis=-1)
                better = ~improved & (t_norm < norm)
                if np.all(better | improved):  # the common case: one full step for all
                    q, jac, err, norm = (
                        np.where(better[..., None], trial, q),
                        np.where(better[..., None, None], t_jac, jac),
                        np.where(better[..., None], t_err, err),
                        np.where(better, t_norm, norm),
                    )
                    improved = improved | better
                    break
                q = np.where(better[..., None], trial, q)
                jac = np.where(better[..., None, None], t_jac, jac)
                err = np.where(better[..., None], t_err, err)
                norm = np.where(better, t_norm, norm)
                improved = improved | better
                step = np.where(improved, step, step * 0.5)
            if not np.any(improved & active):
                break
        return IKResult(q=q, error=norm, iterations=done)
