"""Finger kinematics of a hand: forward kinematics, Jacobian, inverse kinematics.

Pure numpy, no MuJoCo: every finger is a planar chain on a 2-DoF base joint
(``docs/hand.md``, "Model"), so its fingertip position has a closed form. In the finger's
base frame (x along the extended finger, z the abduction axis), with abduction ``a``, MCP
flexion ``b`` and PIP flexion ``c`` (the DIP is coupled, q_DIP = q_PIP)::

    u = L1 cos b + L2 cos(b + c) + L3 cos(b + 2c)
    w = L1 sin b + L2 sin(b + c) + L3 sin(b + 2c)
    p = (u cos a, u sin a, w)

and the palm-frame fingertip is ``origin + R · p``. A finger whose abduction axis lies
along it (``roll``, :class:`~handyman.core.hand.spec.Abduction`) has the base frame's x as
that axis instead: ``p = (u, -w sin a, w cos a)``. A finger without a coupled DIP may have
``L3 = 0``. ``L3`` reaches the fingertip site (the
centre of the fingertip's hemisphere), not the extremity. The base frames, link lengths
and limits of each finger come from the hand's :class:`~handyman.core.hand.spec.HandSpec`;
``tests/test_hand_model.py`` checks these formulas against MuJoCo's forward kinematics of
the shipped MJCF files.

Shapes, for a hand of ``n`` fingers: ``q`` is ``(..., n, 3)`` (finger, [abd, mcp, pip]);
positions are ``(..., n, 3)`` in metres in the palm frame; Jacobians are
``(..., n, 3, 3)`` (finger, xyz, joint).

Inverse kinematics is damped least squares per finger with joint limits and a backtracking
step: every iteration either lowers a finger's fingertip error or leaves the finger where
it is, so the error never increases (tested). It is not a general solver: it assumes the
chain above, which is what makes it cheap enough to run many times per 1 ms tick. A tick
solves one pose of a few fingers, where numpy's per-call overhead would be most of the
cost, so the solver runs on plain floats per finger (the same formulas as
:meth:`FingerKinematics.jacobian`, ``tests/test_hand_controller.py`` checks they agree);
the forward kinematics of many poses at once stay in numpy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .default import default_hand
from .spec import Abduction, HandSpec

__all__ = ["LINK_SPACING", "FingerKinematics", "IKResult", "link_weights", "rpy_matrix"]

Array = NDArray[np.float64]

#: Largest spacing (m) of the points :meth:`FingerKinematics.link_points` puts along a link.
LINK_SPACING = 0.007


def link_weights(links: Array) -> Array:
    """Interpolation weights ``(K, 4)`` over [MCP, PIP, DIP, tip]: points at most
    :data:`LINK_SPACING` apart along the proximal, medial and distal links (of the longest
    finger, ``links (n, 3)``), both ends of the proximal one, the fingertip site last."""
    longest = np.max(np.asarray(links, dtype=float).reshape(-1, 3), axis=0)
    n1, n2, n3 = (max(1, math.ceil(x / LINK_SPACING - 1e-9)) for x in longest)
    rows = []
    for i in range(n1 + 1):  # proximal, both ends
        rows.append([1 - i / n1, i / n1, 0.0, 0.0])
    for i in range(1, n2 + 1):  # medial
        rows.append([0.0, 1 - i / n2, i / n2, 0.0])
    for i in range(1, n3):  # distal up to, not including, the fingertip site
        rows.append([0.0, 0.0, 1 - i / n3, i / n3])
    rows.append([0.0, 0.0, 0.0, 1.0])
    return np.array(rows)


# [abd, mcp, pip] → [a, b, b + c, b + 2c]: the abduction and the three link directions in
# the flexion plane (the DIP adds its coupled c to the last).
_EYE3 = np.eye(3)
_ANGLES = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 1.0, 1.0], [0.0, 0.0, 1.0, 2.0]])
# One sine call gives everything the link vectors need: sin of [π/2, a + π/2, a, the three
# link directions + π/2, the three link directions] = [1, cos a, sin a, cos θ₁₂₃, sin θ₁₂₃].
_TRIG = np.array(
    [
        [0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
        [0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 0.0, 1.0, 2.0],
    ]
)
_TRIG_OFFSET = np.array([1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0]) * (math.pi / 2)
# Point weights over the three link vectors: [MCP, PIP, DIP, tip] = cumulative sums.
_SKELETON = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [1.0, 1.0, 1.0]])


def _per_finger(x: Array, weights: Array) -> Array:
    """``(..., n)``: each finger's row of ``x (..., n, k)`` dotted with its ``weights (n, k)``."""
    out: Array = np.einsum("...fk,fk->...f", x, weights)
    return out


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


def _chain(
    q: list[float], links: tuple[float, float, float], roll: bool, jacobian: bool
) -> tuple[list[float], list[float] | None]:
    """One finger's fingertip in its base frame, and its Jacobian (row-major ``(3, 3)``)
    if asked: the formulas of :meth:`FingerKinematics._local` on floats. The solver runs
    on these: a tick's few small solves cost far less in plain floats than in numpy
    calls on ``(n, 3)`` arrays, whose per-call overhead is most of the cost at this size."""
    a, b, c = q
    l1, l2, l3 = links
    b1, b2 = b + c, b + 2.0 * c
    cb, c1, c2 = math.cos(b), math.cos(b1), math.cos(b2)
    sb, s1, s2 = math.sin(b), math.sin(b1), math.sin(b2)
    ca, sa = math.cos(a), math.sin(a)
    u = l1 * cb + l2 * c1 + l3 * c2
    w = l1 * sb + l2 * s1 + l3 * s2
    p = [u, -w * sa, w * ca] if roll else [u * ca, u * sa, w]
    if not jacobian:
        return p, None
    uc = -(l2 * s1 + 2.0 * l3 * s2)
    wc = l2 * c1 + 2.0 * l3 * c2
    if roll:
        jac = [0.0, -w, uc, -w * ca, -u * sa, -wc * sa, -w * sa, u * ca, wc * ca]
    else:
        jac = [-u * sa, -w * ca, uc * ca, u * ca, -w * sa, uc * sa, 0.0, u, wc]
    return p, jac


_KEEP = [False, False, False]  # _dls_step's drop: every joint solved


def _dls_step(jac: list[float], err: list[float], drop: list[bool], lam2: float) -> list[float]:
    """The damped least-squares step ``(JᵀJ + λ² I)⁻¹ Jᵀ e`` with the ``drop`` joints'
    columns left out (their step is 0), by Cramer's rule on the symmetric 3×3 system."""
    j00, j01, j02, j10, j11, j12, j20, j21, j22 = jac
    if drop[0]:
        j00 = j10 = j20 = 0.0
    if drop[1]:
        j01 = j11 = j21 = 0.0
    if drop[2]:
        j02 = j12 = j22 = 0.0
    e0, e1, e2 = err
    g = (j00 * e0 + j10 * e1 + j20 * e2, j01 * e0 + j11 * e1 + j21 * e2,
         j02 * e0 + j12 * e1 + j22 * e2)  # fmt: skip
    a = j00 * j00 + j10 * j10 + j20 * j20 + lam2
    b = j00 * j01 + j10 * j11 + j20 * j21
    c = j00 * j02 + j10 * j12 + j20 * j22
    d = j01 * j01 + j11 * j11 + j21 * j21 + lam2
    e = j01 * j02 + j11 * j12 + j21 * j22
    f = j02 * j02 + j12 * j12 + j22 * j22 + lam2
    # The adjugate of the symmetric [[a b c] [b d e] [c e f]].
    i00, i01, i02 = d * f - e * e, c * e - b * f, b * e - c * d
    i11, i12, i22 = a * f - c * c, b * c - a * e, a * d - b * b
    det = a * i00 + b * i01 + c * i02  # >= λ⁶ > 0: the matrix is positive definite
    return [
        (i00 * g[0] + i01 * g[1] + i02 * g[2]) / det,
        (i01 * g[0] + i11 * g[1] + i12 * g[2]) / det,
        (i02 * g[0] + i12 * g[1] + i22 * g[2]) / det,
    ]


@dataclass(frozen=True)
class IKResult:
    """The outcome of :meth:`FingerKinematics.solve`.

    Attributes:
        q: ``(..., n, 3)`` joint angles within the limits.
        error: ``(..., n)`` fingertip position error (m) at ``q``.
        iterations: iterations run.
    """

    q: Array
    error: Array
    iterations: int


class FingerKinematics:
    """Closed-form fingertip kinematics of a hand's fingers.

    Args:
        hand: the hand (default: :func:`~handyman.core.hand.default.default_hand`). Its
            fingers' base frames, links ``(L1, L2, L3)`` (MCP→PIP, PIP→DIP, DIP→fingertip
            site) and [abd, mcp, pip] limits are read once.
    """

    def __init__(self, hand: HandSpec | None = None) -> None:
        self.hand = hand or default_hand()
        self.n = len(self.hand.fingers)
        self.base_pos = self.hand.base_pos  # (n, 3)
        self.base_rot = rpy_matrix(self.hand.base_rpy)  # (n, 3, 3)
        self.links = self.hand.links  # (n, 3)
        self.lower = self.hand.lower  # (n, 3)
        self.upper = self.hand.upper
        #: ``(K, 4)`` weights that place :meth:`link_points` on the skeleton.
        self.link_weights = link_weights(self.links)
        #: ``(n, K)`` which link points lie on each finger's last phalanx (the fingertip site
        #: included): the distal one, or the medial one of a finger whose third link is 0.
        w = self.link_weights
        self.link_distal = np.where(
            (self.links[:, 2] > 0)[:, None], w[:, 3] > 0, (w[:, 2] > 0) | (w[:, 3] > 0)
        )
        lc = self.links[:, 1:] * np.array([1.0, 2.0])  # (n, 2) d/dc weights of the last two
        # Fingers of one length (the common case) take a plain matrix-vector product,
        # cheaper per tick than the per-finger contraction.
        same = bool(np.all(self.links == self.links[0]))
        self._l = self.links[0] if same else self.links  # (3,) or (n, 3)
        self._lc = lc[0] if same else lc
        self._dot = np.matmul if same else _per_finger
        self._rot_t = np.swapaxes(self.base_rot, -1, -2)  # (n, 3, 3) palm → finger base
        roll = np.array([f.abduction is Abduction.ROLL for f in self.hand.fingers])
        self._roll = roll if roll.any() else None  # (n,) the fingers with a roll abduction
        # The link vectors' palm-frame directions per finger, ``(n, 6, 3)``: the rows that
        # [cos θ, cos θ cos a, cos θ sin a, sin θ, sin θ cos a, sin θ sin a] multiply
        # (θ a link's direction in the flexion plane, a the abduction).
        flex = np.zeros((6, 3))
        flex[[1, 2, 3], [0, 1, 2]] = 1.0  # (u cos a, u sin a, w)
        rolled = np.zeros((6, 3))
        rolled[[0, 4, 5], [0, 2, 1]] = [1.0, 1.0, -1.0]  # (u, -w sin a, w cos a)
        local = np.where(roll[:, None, None], rolled, flex)  # (n, 6, 3)
        self._basis = local @ self._rot_t  # (n, 6, 3)
        self._lengths = np.tile(self.links, 2)  # (n, 6): L1..L3 twice
        self._link_sums = self.link_weights @ _SKELETON  # (K, 3) over the link vectors
        # The same, as floats per finger, for the solver.
        self._links = [tuple(row) for row in self.links.tolist()]
        self._rolls = roll.tolist()
        self._lower = self.lower.tolist()
        self._upper = self.upper.tolist()
        self._base = self.base_pos.tolist()
        self._to_base = self._rot_t.tolist()
        self._from_base = self.base_rot.tolist()

    def clip(self, q: Array) -> Array:
        """``q`` clipped to the joint limits."""
        return np.clip(q, self.lower, self.upper)

    def to_base(self, points: Array) -> Array:
        """Palm-frame points ``(..., n, 3)`` in each finger's base frame."""
        out: Array = (self._rot_t @ (np.asarray(points) - self.base_pos)[..., None])[..., 0]
        return out

    def _local(self, q: Array, jacobian: bool) -> tuple[Array, Array | None]:
        """Fingertips ``(..., n, 3)`` (and Jacobians) in the finger base frames."""
        ang = q @ _ANGLES  # (..., n, 4): a, b, b + c, b + 2c
        cs, sn = np.cos(ang), np.sin(ang)
        u = self._dot(cs[..., 1:], self._l)  # (..., n): reach in the flexion plane
        w = self._dot(sn[..., 1:], self._l)  # (..., n): height along the abduction axis
        ca, sa = cs[..., 0], sn[..., 0]
        p = np.empty(q.shape)
        p[..., 0] = u * ca
        p[..., 1] = u * sa
        p[..., 2] = w
        if not jacobian:
            if self._roll is not None:
                pr = np.stack([u, -w * sa, w * ca], axis=-1)
                p = np.where(self._roll[:, None], pr, p)
            return p, None
        uc = -self._dot(sn[..., 2:], self._lc)
        wc = self._dot(cs[..., 2:], self._lc)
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
        if self._roll is not None:
            pr = np.stack([u, -w * sa, w * ca], axis=-1)
            jr = np.empty_like(j)
            jr[..., :, 0] = np.stack([np.zeros_like(u), -w * ca, -w * sa], axis=-1)
            jr[..., :, 1] = np.stack([-w, -u * sa, u * ca], axis=-1)
            jr[..., :, 2] = np.stack([uc, -wc * sa, wc * ca], axis=-1)
            p = np.where(self._roll[:, None], pr, p)
            j = np.where(self._roll[:, None, None], jr, j)
        return p, j

    def _points(self, q: Array, sums: Array) -> Array:
        """Points ``(..., n, M, 3)`` (palm frame) at ``sums (M, 3)`` of each finger's three
        link vectors from its base origin, for ``q (..., n, 3)``: one sine call and three
        products, whatever the points (the skeleton, the link points)."""
        s = np.sin(np.asarray(q, dtype=float) @ _TRIG + _TRIG_OFFSET)  # (..., n, 9)
        lengths = s[..., 3:] * self._lengths  # (..., n, 6): L cos θ, L sin θ
        per_link = np.swapaxes(lengths.reshape(*s.shape[:-1], 2, 3), -1, -2)  # (..., n, 3, 2)
        terms = per_link[..., None] * s[..., None, None, :3]  # (..., n, 3, 2, 3)
        vectors = terms.reshape(*s.shape[:-1], 3, 6) @ self._basis  # (..., n, 3, 3)
        out: Array = self.base_pos[:, None, :] + sums @ vectors
        return out

    def skeleton(self, q: Array) -> Array:
        """Joint centres and fingertip site ``(..., n, 4, 3)``: [MCP, PIP, DIP, tip], palm frame."""
        return self._points(q, _SKELETON)

    def skeleton_rows(self, q: list[list[float]], fingers: list[int]) -> list[list[list[float]]]:
        """:meth:`skeleton` on plain floats for the ``fingers`` only: per finger its [MCP,
        PIP, DIP, tip] (lists of 3, palm frame) at ``q`` (n lists of 3), for a caller on
        the tick that needs a few fingers' joints, where numpy's per-call overhead would be
        most of the cost."""
        out = []
        for f in fingers:
            a, b, c = q[f]
            l1, l2, l3 = self._links[f]
            ca, sa = math.cos(a), math.sin(a)
            # The reach u and height w of each joint in the flexion plane, as in _chain.
            u1, w1 = l1 * math.cos(b), l1 * math.sin(b)
            b1, b2 = b + c, b + 2.0 * c
            u2, w2 = u1 + l2 * math.cos(b1), w1 + l2 * math.sin(b1)
            u3, w3 = u2 + l3 * math.cos(b2), w2 + l3 * math.sin(b2)
            (r0, r1, r2), (x0, y0, z0) = self._from_base[f], self._base[f]
            nodes = [[x0, y0, z0]]
            for u, w in ((u1, w1), (u2, w2), (u3, w3)):
                x, y, z = (u, -w * sa, w * ca) if self._rolls[f] else (u * ca, u * sa, w)
                nodes.append(
                    [
                        r0[0] * x + r0[1] * y + r0[2] * z + x0,
                        r1[0] * x + r1[1] * y + r1[2] * z + y0,
                        r2[0] * x + r2[1] * y + r2[2] * z + z0,
                    ]
                )
            out.append(nodes)
        return out

    def link_points(self, q: Array) -> Array:
        """Points along each finger's links ``(..., n, K, 3)`` (palm frame), in the order
        of :attr:`link_weights`; a link is a capsule of the hand's ``tip_radius`` around them."""
        return self._points(q, self._link_sums)

    def fingertips(self, q: Array) -> Array:
        """Fingertip site positions ``(..., n, 3)`` in the palm frame for ``q (..., n, 3)``."""
        p, _ = self._local(np.asarray(q, dtype=float), jacobian=False)
        out: Array = self.base_pos + (self.base_rot @ p[..., None])[..., 0]
        return out

    def jacobian(self, q: Array) -> tuple[Array, Array]:
        """Fingertips ``(..., n, 3)`` and their Jacobians ``(..., n, 3, 3)`` w.r.t. ``q``.

        Column k of finger f's Jacobian is the fingertip velocity per unit rate of joint k
        (abd, mcp, pip); the pip column includes the coupled DIP.
        """
        p, j = self._local(np.asarray(q, dtype=float), jacobian=True)
        assert j is not None  # jacobian=True always returns it
        tips = self.base_pos + (self.base_rot @ p[..., None])[..., 0]
        return tips, self.base_rot @ j

    def _solve_pose(
        self,
        q: list[list[float]],
        goal: list[list[float] | None],
        active: list[bool],
        iterations: int,
        tol: float,
        lam2: float,
        max_step: float,
    ) -> tuple[list[float], int]:
        """:meth:`solve` for one pose: moves ``q`` (n lists of 3) in place; the
        per-finger errors and the iterations run. A finger whose goal is None is not
        solved and its error is not computed (NaN)."""
        fingers = [f for f in range(self.n) if active[f]]
        err: list[list[float]] = []
        norm: list[float] = []
        jac: list[list[float] | None] = []
        for f in range(self.n):
            g = goal[f]
            if g is None:
                err.append([math.nan] * 3)
                norm.append(math.nan)
                jac.append(None)
                continue
            p, j = _chain(q[f], self._links[f], self._rolls[f], jacobian=f in fingers)
            e = [g[0] - p[0], g[1] - p[1], g[2] - p[2]]
            err.append(e)
            norm.append(math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]))
            jac.append(j)
        done = 0
        while done < iterations and any(norm[f] >= tol for f in fingers):
            done += 1
            moved = False
            for f in fingers:
                qf, lo, hi = q[f], self._lower[f], self._upper[f]
                j = jac[f]
                if j is None:  # the Jacobian at the last accepted step, made when needed
                    j = jac[f] = _chain(qf, self._links[f], self._rolls[f], jacobian=True)[1]
                    assert j is not None
                d0, d1, d2 = _dls_step(j, err[f], _KEEP, lam2)
                # A joint on a limit that the step pushes further out is dropped from the
                # solve, so the others make the progress (clipping alone would stall).
                q0, q1, q2 = qf
                push = [
                    (q0 <= lo[0] and d0 < 0.0) or (q0 >= hi[0] and d0 > 0.0),
                    (q1 <= lo[1] and d1 < 0.0) or (q1 >= hi[1] and d1 > 0.0),
                    (q2 <= lo[2] and d2 < 0.0) or (q2 >= hi[2] and d2 > 0.0),
                ]
                if push[0] or push[1] or push[2]:
                    d0, d1, d2 = _dls_step(j, err[f], push, lam2)
                scale = min(1.0, max_step / max(abs(d0), abs(d1), abs(d2), 1e-12))
                d0, d1, d2 = d0 * scale, d1 * scale, d2 * scale
                step = 1.0
                g = goal[f]
                assert g is not None  # a solved finger has a goal
                g0, g1, g2 = g
                for _ in range(4):  # halve the step until the error falls, three times
                    trial = [
                        min(max(q0 + d0 * step, lo[0]), hi[0]),
                        min(max(q1 + d1 * step, lo[1]), hi[1]),
                        min(max(q2 + d2 * step, lo[2]), hi[2]),
                    ]
                    p, _ = _chain(trial, self._links[f], self._rolls[f], jacobian=False)
                    e = [g0 - p[0], g1 - p[1], g2 - p[2]]
                    n_trial = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
                    if n_trial < norm[f]:
                        q[f], err[f], norm[f], jac[f] = trial, e, n_trial, None
                        moved = True
                        break
                    step *= 0.5
            if not moved:
                break
        return norm, done

    def solve_rows(
        self,
        goal: list[list[float] | None],
        q0: list[list[float]],
        *,
        iterations: int = 20,
        tol: float = 1e-5,
        damping: float = 2e-3,
        max_step: float = 0.3,
    ) -> tuple[list[list[float]], list[float | None]]:
        """:meth:`solve` for one pose on plain floats, for a caller that solves every
        tick: fingertip targets ``goal`` (n, palm frame, m; None: a finger not solved,
        which keeps its angles) from ``q0`` (n lists of 3 within the joint limits, such
        as the last solution; not clipped here).

        Returns:
            The angles (n lists of 3) and each solved finger's error (m; None for the
            others).
        """
        q = [list(row) for row in q0]  # the solver moves its rows in place
        active = [g is not None for g in goal]
        local: list[list[float] | None] = []
        for f, g in enumerate(goal):
            if g is None:
                local.append(None)  # not solved, its error not computed
                continue
            (r0, r1, r2), (b0, b1, b2) = self._to_base[f], self._base[f]
            d0, d1, d2 = g[0] - b0, g[1] - b1, g[2] - b2
            local.append(
                [
                    r0[0] * d0 + r0[1] * d1 + r0[2] * d2,
                    r1[0] * d0 + r1[1] * d1 + r1[2] * d2,
                    r2[0] * d0 + r2[1] * d1 + r2[2] * d2,
                ]
            )
        norms, _ = self._solve_pose(q, local, active, iterations, tol, damping**2, max_step)
        return q, [e if a else None for e, a in zip(norms, active, strict=True)]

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
            target: ``(..., n, 3)`` fingertip site targets in the palm frame (m).
            q0: ``(..., n, 3)`` start angles (clipped to the limits first).
            iterations: most iterations.
            tol: stop when every solved finger's error is below this (m).
            damping: λ (m); larger is steadier near singular poses, slower to converge.
            max_step: largest joint change per iteration (rad).
            mask: ``(n,)`` booleans: fingers to solve; the others keep ``q0``.

        Returns:
            The angles, the per-finger error and the number of iterations run.
        """
        goal = self.to_base(target)  # (..., n, 3)
        q = np.minimum(np.maximum(np.asarray(q0, dtype=float), self.lower), self.upper)
        shape = q.shape[:-1]
        # Every finger of every pose is its own problem; they share only the stopping rule
        # (iterate while a solved finger of the pose is off by tol or more).
        q_rows = q.reshape(-1, self.n, 3).tolist()
        goal_rows = goal.reshape(-1, self.n, 3).tolist()
        if mask is None:
            active_rows = [[True] * self.n] * len(q_rows)
        elif len(q_rows) == 1 and np.ndim(mask) == 1:
            active_rows = [np.asarray(mask, dtype=bool).tolist()]
        else:
            active_rows = np.broadcast_to(mask, shape).reshape(-1, self.n).tolist()
        error_rows, done = [], 0
        for pose_q, pose_goal, pose_active in zip(q_rows, goal_rows, active_rows, strict=True):
            norms, used = self._solve_pose(
                pose_q, pose_goal, pose_active, iterations, tol, damping**2, max_step
            )
            error_rows.append(norms)
            done = max(done, used)
        q = np.array(q_rows).reshape(q.shape)
        norm = np.array(error_rows).reshape(shape)
        return IKResult(q=q, error=norm, iterations=done)
