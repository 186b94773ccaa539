"""Compiled seeds of ``armangle.nearest.ik_nearest`` (see :mod:`armangle.kernels`): whether
a seed is within its limits and reaches its pose (:func:`seed_solves`), its arm angle and GC
(:func:`seed_arm_angle`, the arithmetic of ``armangle.kinematics.arm_angles_from_joints``
for one joint vector), such seeds as their own answers (:func:`own_seeds`), and the one-call
nearest solution of one pose and seed (:func:`nearest_packed`)."""

from __future__ import annotations

import math

import numpy as np

from ..configurations import GC_SIGNS
from .ik import D_AT, OFFSET_AT, PACK_SIZE, fk_packed, unpack_args
from .nearest import nearest_range
from .packed import LIMIT_PACK_SIZE, unpack_limits
from .plane import dh_chain, jit, plane_one, plane_work, wrap_mod

__all__ = ["SEED_TOL", "nearest_packed", "own_seeds", "seed_arm_angle", "seed_solves"]

#: A seed solves its pose when its tool pose equals the pose to this: each rotation entry,
#: and each translation entry relative to max(1 m, the pose's largest coordinate): far
#: below the 1e-10 to which IK's own answers reach a pose.
SEED_TOL = 1e-12

_GC_SIGNS = GC_SIGNS.copy()
_TWO_PI = 2.0 * math.pi


@jit
def seed_solves(pose, q, pack, lower, upper):
    """Whether joints q (7,) [rad] are within [lower, upper] (7,) and reach ``pose`` (4, 4)
    to :data:`SEED_TOL`, the arm's constants packed by ``armangle.kernels.ik.pack_args``."""
    for j in range(7):
        if not lower[j] <= q[j] <= upper[j]:
            return False
    t = fk_packed(q.reshape((1, 7)), pack)[0]
    scale = SEED_TOL * max(1.0, abs(pose[0, 3]), abs(pose[1, 3]), abs(pose[2, 3]))
    for r in range(3):
        for c in range(4):
            if not abs(t[r, c] - pose[r, c]) <= (scale if c == 3 else SEED_TOL):
                return False
    return True


@jit
def seed_arm_angle(pose, theta, args, d):
    """(psi [rad], GC index) of DH angles theta (7,) that reach ``pose`` (4, 4): the rotation
    about the shoulder-wrist axis u that takes the pose's reference shoulder rotation R_s0
    to the joints' own R_s = R1 R2 R3, ``R(u, psi) = R_s R_s0^T`` (a zero angle counts as
    +); ``args`` the arm's PlaneArgs, d its DH offsets (7,) [m]."""
    x_sw, theta4 = np.empty(3), np.empty(2)
    shoulder, wrist = np.empty((2, 3, 3, 3)), np.empty((2, 3, 3, 3))
    _, dist = plane_one(pose, args, x_sw, theta4, shoulder, wrist, plane_work())
    frames = np.empty((8, 4, 4))
    dh_chain(theta, d, args.cos_alpha, args.sin_alpha, frames)
    signs = np.empty(3, dtype=np.int64)
    for k in range(3):
        signs[k] = -1 if wrap_mod(theta[2 * k + 1] + math.pi, _TWO_PI) - math.pi < 0.0 else 1
    gc = 0
    for g in range(8):
        if _GC_SIGNS[g, 0] == signs[0] and _GC_SIGNS[g, 1] == signs[1] and _GC_SIGNS[g, 2] == signs[2]:
            gc = g
    i4 = 1 if signs[1] < 0 else 0
    rs0 = shoulder[i4, 1] + shoulder[i4, 2]
    m = np.empty((3, 3))  # R_s R_s0^T
    for i in range(3):
        for j in range(3):
            m[i, j] = frames[3, i, 0] * rs0[j, 0] + frames[3, i, 1] * rs0[j, 1] + frames[3, i, 2] * rs0[j, 2]
    # The wrist on the shoulder (distance 0): u is the joint-1 axis, as in the plane.
    u = np.array([0.0, 0.0, 1.0]) if dist == 0.0 else x_sw / dist
    s = 0.5 * ((m[2, 1] - m[1, 2]) * u[0] + (m[0, 2] - m[2, 0]) * u[1] + (m[1, 0] - m[0, 1]) * u[2])
    c = 0.5 * (m[0, 0] + m[1, 1] + m[2, 2] - 1.0)
    return math.atan2(s, c), gc


@jit
def own_seeds(poses, seeds, thetas, pack, q, gc, psi, d2):
    """Where a seed of (n, 7) [rad] solves its pose of (n, 4, 4) (:func:`seed_solves`, the
    limits of ``pack``): the seed itself, at distance 0, with its arm angle and GC index,
    written over rows of q (n, 7), gc (n,), psi (n,) and d2 (n,); thetas (n, 7) are the
    seeds' DH angles."""
    args, ja = unpack_args(pack)
    d = pack[D_AT:D_AT + 7]
    for i in range(poses.shape[0]):
        if seed_solves(poses[i], seeds[i], pack, ja.lower, ja.upper):
            psi[i], gc[i] = seed_arm_angle(poses[i], thetas[i], args, d)
            q[i, :] = seeds[i]
            d2[i] = 0.0


@jit
def nearest_packed(pose, seed_q, pack, max_d2):
    """:func:`nearest_range` of one pose (4, 4) and seed (7,) [rad] with the arm's constants
    packed (``armangle.kernels.ik.pack_args`` followed by
    ``armangle.kernels.packed.pack_limits``), the seed's DH angles computed here:
    (q (7,), GC index, psi, squared distance); GC index -2 for a seed that is not finite. A
    seed that solves the pose is its own answer (:func:`own_seeds`)."""
    args, ja = unpack_args(pack)
    lim = unpack_limits(pack[PACK_SIZE:PACK_SIZE + LIMIT_PACK_SIZE])
    q, gc = np.empty((1, 7)), np.empty(1, dtype=np.int64)
    psi, d2 = np.empty(1), np.empty(1)
    seed_dh = np.empty((1, 7))
    for j in range(7):
        if not math.isfinite(seed_q[j]):
            return np.full(7, math.nan), -2, math.nan, math.inf
        seed_dh[0, j] = ja.sign[j] * seed_q[j] + pack[OFFSET_AT + j]
    nearest_range(pose.reshape((1, 4, 4)), seed_q.reshape((1, 7)), seed_dh, args, lim, ja,
                  max_d2, q, gc, psi, d2, 0, 1)
    own_seeds(pose.reshape((1, 4, 4)), seed_q.reshape((1, 7)), seed_dh, pack, q, gc, psi, d2)
    return q[0], gc[0], psi[0], d2[0]
