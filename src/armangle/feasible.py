r"""Exact feasible arm angles under joint limits (DESIGN.md section 2) and the
closed-form limit-avoiding arm angle (section 3).

For each psi-dependent joint and each of its two limits L, the boundary of the joint's
feasible set is a root of one equation :math:`a \sin\psi + b \cos\psi = k`:

* tan type, :math:`\theta = \mathrm{atan2}(N, D)`: :math:`N \cos L - D \sin L = 0`,
* cos type, :math:`\theta = g \arccos f`: :math:`f = \cos L`,

solved in closed form, :math:`\psi = \mathrm{atan2}(a, b) \pm \arccos(k / \sqrt{a^2+b^2})`.
These equations also hold where theta = L + pi (tan type) or theta = -L (cos type);
such spurious roots only split a piece in two and do no harm, because the membership of
every piece is decided by evaluating the joint at its midpoint. Limits are treated as an
arc of the circle, ``(theta - lower) mod 2 pi <= upper - lower``, so the wrap of atan2
at +-pi is no boundary of its own and limits in the arm's own joint coordinates (with
sign and offset) need no special case. A tan-type joint is undefined where N = D = 0
(an algorithmic singularity: it flips by pi across that psi); that psi is a root of
both limit equations, hence a piece boundary, and is reported as an excluded point.

Everything is computed for a batch of poses and all 8 global configurations in one
pass of array operations.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .exceptions import EmptyFeasibleSetError, UnreachablePoseError
from .intervals import TWO_PI, IntervalSet
from .kinematics import (
    _COS_SIGN,
    COS_TYPE,
    PSI_JOINTS,
    IKStatus,
    _dh_rotations,
    _wrist_vector,
    arm_plane,
    gc_index,
    joint_coefficients,
)
from .robots import DH_ALPHA, GCS, SRSArm
from .validation import check_pose, raise_for_pose

__all__ = [
    "FeasibleArmAngles",
    "FeasibleBatch",
    "feasible_arm_angles",
    "feasible_batch",
    "limit_avoiding_arm_angle",
    "limit_avoiding_arm_angles",
]

#: Slack of the midpoint membership test [rad]. Midpoints sit half a piece away from
#: any boundary, so only pieces narrower than ~2e-10 rad are affected.
MIDPOINT_TOL = 1e-10
#: A tangent root (k = +-sqrt(a^2 + b^2)) perturbed by round-off is still a root.
TANGENT_TOL = 1e-12
#: |D| / (|a_d| + |b_d| + |c_d|) below this at a root of N marks a singular point.
SINGULAR_REL_TOL = 1e-9


class FeasibleBatch(NamedTuple):
    """Feasible arm angles of a batch of poses, all 8 GCs (order of ``armangle.GCS``).

    Interval arrays are NaN-padded along the interval axis.

    Attributes:
        intervals: Total feasible set per GC [rad], shape (..., 8, K, 2).
        count: Number of intervals, shape (..., 8).
        binding: 1-based joint whose limit makes each endpoint, 0 where the endpoint
            is +-pi with the set continuing through the wrap, shape (..., 8, K, 2).
        joint_intervals: Per-joint sets [rad], shape (..., 8, 7, 3, 2).
        joint_count: Shape (..., 8, 7).
        excluded: Singular points inside the total set [rad], NaN-padded, (..., 8, 8).
        status: :class:`armangle.IKStatus` per pose, shape (...).
        theta4_ok: Whether the elbow angle of each GC is within its limits, (..., 8).
    """

    intervals: NDArray[np.float64]
    count: NDArray[np.int64]
    binding: NDArray[np.int64]
    joint_intervals: NDArray[np.float64]
    joint_count: NDArray[np.int64]
    excluded: NDArray[np.float64]
    status: NDArray[np.int8]
    theta4_ok: NDArray[np.bool_]

    @property
    def measure(self) -> NDArray[np.float64]:
        """Total length of each feasible set [rad], shape (..., 8)."""
        return np.nansum(self.intervals[..., 1] - self.intervals[..., 0], axis=-1)

    def contains(self, arm_angle: ArrayLike, tol: float = 1e-9) -> NDArray[np.bool_]:
        """Membership of psi (shape broadcastable to (..., 8)) in each GC's set."""
        psi = np.asarray(arm_angle, dtype=float)[..., None]
        iv = self.intervals
        inside = ((psi >= iv[..., 0] - tol) & (psi <= iv[..., 1] + tol)).any(axis=-1)
        alt = np.where(psi > 0, psi - TWO_PI, psi + TWO_PI)
        inside |= ((alt >= iv[..., 0] - tol) & (alt <= iv[..., 1] + tol)).any(axis=-1)
        near_ex = (np.abs(psi - self.excluded) <= tol).any(axis=-1)
        return inside & ~near_ex

    def select(self, index: tuple[int, ...] | int = (), gc: tuple[int, int, int] = (1, 1, 1)) -> FeasibleArmAngles:
        """The :class:`FeasibleArmAngles` of one pose of the batch and one GC."""
        idx = (index if isinstance(index, tuple) else (index,)) + (gc_index(gc),)
        n = int(self.count[idx])
        per_joint = tuple(
            IntervalSet._trusted(_frozen(self.joint_intervals[idx][j, : self.joint_count[idx][j]]), _EMPTY)
            for j in range(7)
        )
        ex = self.excluded[idx]
        return FeasibleArmAngles._build(
            _frozen(self.intervals[idx][:n]),
            _frozen(ex[np.isfinite(ex)]),
            tuple(GCS[idx[-1]]),  # type: ignore[arg-type]
            per_joint,
            self.binding[idx][:n].copy(),
        )


_EMPTY = np.empty(0)
_EMPTY.setflags(write=False)


def _frozen(a: NDArray[np.float64]) -> NDArray[np.float64]:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


class FeasibleArmAngles(IntervalSet):
    """The feasible arm angles of one pose and one GC: an :class:`IntervalSet` with
    the per-joint sets and the joints that bind.

    Attributes:
        gc: The global configuration (GC2, GC4, GC6).
        per_joint: Seven IntervalSets, the psi for which joint i alone is in limits
            (theta_4 does not depend on psi: its set is full or empty).
        binding: Shape (k, 2): the 1-based joint whose limit makes each endpoint
            (0: the endpoint is +-pi and the set continues through the wrap).
    """

    __slots__ = ("gc", "per_joint", "binding")

    gc: tuple[int, int, int]
    per_joint: tuple[IntervalSet, ...]
    binding: NDArray[np.int64]

    @classmethod
    def _build(cls, iv: NDArray[np.float64], ex: NDArray[np.float64], gc: tuple[int, int, int],
               per_joint: tuple[IntervalSet, ...], binding: NDArray[np.int64]) -> FeasibleArmAngles:
        obj = cls._trusted(iv, ex)
        obj.gc = gc
        obj.per_joint = per_joint
        obj.binding = binding
        return obj

    def blocking_joints(self) -> tuple[int, ...]:
        """1-based joints whose own set is empty, or, when each is non-empty but
        their intersection is, every joint whose set is not the full circle."""
        empty = tuple(j + 1 for j, s in enumerate(self.per_joint) if s.is_empty)
        if empty or not self.is_empty:
            return empty
        return tuple(j + 1 for j, s in enumerate(self.per_joint) if not s.is_full)

    def __repr__(self) -> str:
        gc = "(" + ",".join("+" if g > 0 else "-" for g in self.gc) + ")"
        base = IntervalSet.__repr__(self)
        return base.replace(type(self).__name__ + "(", f"{type(self).__name__}(gc {gc}, ", 1)


def _dh_arcs(arm: SRSArm) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Joint limits as arcs of DH angle: start [rad] and width [rad], shape (7,)."""
    a = arm.joint_sign * arm.lower + arm.joint_offset
    b = arm.joint_sign * arm.upper + arm.joint_offset
    return np.minimum(a, b), arm.upper - arm.lower


def _in_arc(theta: NDArray[np.float64], start: NDArray[np.float64], width: NDArray[np.float64], tol: float) -> NDArray[np.bool_]:
    d = np.mod(theta - start, TWO_PI)
    return (d <= width + tol) | (d >= TWO_PI - tol) | (width >= TWO_PI)


def _roots(a: NDArray[np.float64], b: NDArray[np.float64], k: NDArray[np.float64]) -> NDArray[np.float64]:
    """Both roots of a sin(psi) + b cos(psi) = k in (-pi, pi], NaN where none; shape (..., 2)."""
    r = np.hypot(a, b)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = k / r
    ratio = np.where(np.abs(ratio) <= 1.0 + TANGENT_TOL, np.clip(ratio, -1.0, 1.0), np.nan)
    phi = np.arctan2(a, b)
    delta = np.arccos(ratio)
    roots = np.stack([phi + delta, phi - delta], axis=-1)
    return np.mod(roots + np.pi, TWO_PI) - np.pi


def _values_at(coef: NDArray[np.float64], psi: NDArray[np.float64]) -> NDArray[np.float64]:
    """coef (..., J, 2, 3) at psi (..., J, P): (..., J, P, 2)."""
    s, c = np.sin(psi)[..., None], np.cos(psi)[..., None]
    cf = coef[..., None, :, :]
    return cf[..., 0] * s + cf[..., 1] * c + cf[..., 2]


def feasible_batch(arm: SRSArm, pose: ArrayLike) -> FeasibleBatch:
    """Exact feasible arm-angle sets of a batch of poses for all 8 GCs.

    Args:
        arm: The arm.
        pose: Tool poses in the world frame, shape (..., 4, 4).

    Returns:
        A :class:`FeasibleBatch`; invalid poses have ``status`` != 0 and empty sets.
    """
    pose = check_pose(pose)
    plane = arm_plane(arm, pose)
    coef = joint_coefficients(plane)  # (..., 8, 6, 2, 3)
    batch = coef.shape[:-4]
    start, width = _dh_arcs(arm)
    js, jw = start[list(PSI_JOINTS)], width[list(PSI_JOINTS)]
    full = jw >= TWO_PI

    # Boundary equations a s + b c = k for L = start and L = start + width.
    lim = np.stack([js, js + jw], axis=-1)  # (6, 2)
    cl, sl = np.cos(lim), np.sin(lim)
    num, den = coef[..., 0, :], coef[..., 1, :]  # (..., 8, 6, 3)
    tan_eq = num[..., None, :] * cl[..., None] - den[..., None, :] * sl[..., None]  # (..., 8, 6, 2, 3)
    cos_eq = num[..., None, :] - np.stack([np.zeros_like(cl), np.zeros_like(cl), cl], axis=-1)
    eq = np.where(COS_TYPE[:, None, None], cos_eq, tan_eq)
    roots = _roots(eq[..., 0], eq[..., 1], -eq[..., 2]).reshape(batch + (8, 6, 4))
    roots = np.where(full[:, None], np.nan, roots)

    # Pieces between sorted boundaries; membership at each piece's midpoint.
    b = np.sort(np.nan_to_num(roots, nan=np.pi), axis=-1)
    edge = np.broadcast_to(np.pi, b.shape[:-1] + (1,))
    b = np.concatenate([-edge, b, edge], axis=-1)  # (..., 8, 6, 6)
    mid = 0.5 * (b[..., 1:] + b[..., :-1])  # (..., 8, 6, 5)
    val = _values_at(coef, mid)  # (..., 8, 6, 5, 2)
    cos_sign = _COS_SIGN[:, :, None]  # (8, 6, 1)
    theta = np.where(
        COS_TYPE[:, None],
        cos_sign * np.arccos(np.clip(val[..., 0], -1.0, 1.0)),
        np.arctan2(val[..., 0], val[..., 1]),
    )
    ok = _in_arc(theta, js[:, None], jw[:, None], MIDPOINT_TOL)  # (..., 8, 6, 5)
    # Zero-width pieces (double roots, coincident roots, padding at pi) do not split
    # a run of feasible pieces and never form one of their own.
    nz = b[..., 1:] > b[..., :-1]
    idx = np.arange(5)
    prev_nz = np.maximum.accumulate(np.where(nz, idx, -1), axis=-1)
    next_nz = 4 - np.maximum.accumulate(np.where(nz, 4 - idx, -1)[..., ::-1], axis=-1)[..., ::-1]
    okp = np.take_along_axis(ok, np.clip(prev_nz, 0, 4), -1) & (prev_nz >= 0)
    okn = np.take_along_axis(ok, np.clip(next_nz, 0, 4), -1) & (next_nz <= 4)
    ok = np.where(nz, ok, okp & okn & (prev_nz >= 0) & (next_nz <= 4))
    before = np.concatenate([np.zeros_like(ok[..., :1]), ok[..., :-1]], axis=-1)
    after = np.concatenate([ok[..., 1:], np.zeros_like(ok[..., :1])], axis=-1)
    starts = np.sort(np.where(ok & ~before, b[..., :-1], np.inf), axis=-1)[..., :3]  # (..., 8, 6, 3)
    ends = np.sort(np.where(ok & ~after, b[..., 1:], np.inf), axis=-1)[..., :3]
    jcount = np.isfinite(starts).sum(axis=-1)

    # Elbow and pose validity gate whole GCs.
    i4 = np.array([0 if g4 > 0 else 1 for _, g4, _ in GCS])
    theta4 = plane.theta4[..., i4]  # (..., 8)
    ok4 = _in_arc(theta4, start[3], width[3], 0.0) & (plane.status == IKStatus.OK)[..., None]

    # Intersection of the six joint sets: sweep over start (+1) and end (-1) events.
    pos = np.concatenate([starts.reshape(batch + (8, 18)), ends.reshape(batch + (8, 18))], axis=-1)
    delta = np.concatenate([np.ones(18), -np.ones(18)])
    joint_of = np.tile(np.repeat(np.array(PSI_JOINTS) + 1, 3), 2)
    order = np.argsort(pos, axis=-1, kind="stable")
    pos_s = np.take_along_axis(pos, order, -1)
    cnt = np.cumsum(np.where(np.isfinite(pos_s), delta[order], 0.0), axis=-1)
    inside = (cnt == 6) & ok4[..., None]
    nxt = np.concatenate([pos_s[..., 1:], np.full(pos_s.shape[:-1] + (1,), np.inf)], axis=-1)
    inside &= nxt > pos_s  # drop degenerate single-point intersections
    count = inside.sum(axis=-1)
    kmax = max(int(count.max(initial=0)), 1)
    sel = np.argsort(~inside, axis=-1, kind="stable")[..., :kmax]
    valid_k = np.arange(kmax) < count[..., None]
    lo = np.where(valid_k, np.take_along_axis(pos_s, sel, -1), np.nan)
    hi = np.where(valid_k, np.take_along_axis(nxt, sel, -1), np.nan)
    jo = joint_of[order]
    nxt_j = np.concatenate([jo[..., 1:], np.zeros(jo.shape[:-1] + (1,), dtype=jo.dtype)], axis=-1)
    b_lo = np.where(valid_k, np.take_along_axis(jo, sel, -1), 0)
    b_hi = np.where(valid_k, np.take_along_axis(nxt_j, sel, -1), 0)
    b_lo = np.where(lo == -np.pi, 0, b_lo)
    b_hi = np.where(hi == np.pi, 0, b_hi)
    intervals = np.stack([lo, hi], axis=-1)
    binding = np.stack([b_lo, b_hi], axis=-1)

    # Per-joint sets in 7-joint layout; theta_4 full or empty.
    jiv = np.full(batch + (8, 7, 3, 2), np.nan)
    st = np.where(np.isfinite(starts), starts, np.nan)
    en = np.where(np.isfinite(ends), ends, np.nan)
    jiv[..., list(PSI_JOINTS), :, :] = np.stack([st, en], axis=-1)
    jiv[..., 3, 0, :] = np.where(ok4[..., None], [-np.pi, np.pi], np.nan)
    jc = np.zeros(batch + (8, 7), dtype=np.int64)
    jc[..., list(PSI_JOINTS)] = jcount
    jc[..., 3] = ok4
    bad_pose = plane.status != IKStatus.OK
    jiv[bad_pose] = np.nan
    jc[bad_pose] = 0

    excluded = _singular_points(coef, intervals)
    return FeasibleBatch(intervals, count, binding, jiv, jc, excluded, plane.status, ok4)


def _singular_points(coef: NDArray[np.float64], intervals: NDArray[np.float64]) -> NDArray[np.float64]:
    """Arm angles where a tan-type joint has N = D = 0, inside the total set."""
    tan = ~COS_TYPE
    c = coef[..., tan, :, :]  # (..., 8, 4, 2, 3)
    r = _roots(c[..., 0, 0], c[..., 0, 1], -c[..., 0, 2])  # (..., 8, 4, 2)
    s, co = np.sin(r), np.cos(r)
    d = c[..., 1, 0, None] * s + c[..., 1, 1, None] * co + c[..., 1, 2, None]
    scale = np.abs(c[..., 1, :]).sum(axis=-1)[..., None]
    sing = np.abs(d) <= SINGULAR_REL_TOL * np.maximum(scale, 1e-300)
    pts = np.where(sing, r, np.nan).reshape(r.shape[:-2] + (8,))
    p = pts[..., None]
    inside = ((p >= intervals[..., None, :, 0] - 1e-12) & (p <= intervals[..., None, :, 1] + 1e-12)).any(-1)
    return np.sort(np.where(inside, pts, np.nan), axis=-1)


def feasible_arm_angles(
    arm: SRSArm, pose: ArrayLike, gc: tuple[int, int, int] | None = None
) -> FeasibleArmAngles | dict[tuple[int, int, int], FeasibleArmAngles] | FeasibleBatch:
    """Exact feasible arm angles of a pose.

    Args:
        arm: The arm.
        pose: One tool pose (4, 4), or a batch (..., 4, 4).
        gc: For one pose: a GC gives its :class:`FeasibleArmAngles`; None gives a
            dict of all 8 (order of ``armangle.GCS``). Ignored for a batch.

    Returns:
        For one pose, :class:`FeasibleArmAngles` (or a dict of them); for a batch, a
        :class:`FeasibleBatch` of arrays with a status per pose.

    Raises:
        UnreachablePoseError, InvalidRotationError, NonFiniteInputError: One pose only.
        ShapeError: Wrong shape.
    """
    pose_arr = check_pose(pose)
    if pose_arr.ndim > 2:
        return feasible_batch(arm, pose_arr)
    raise_for_pose(pose_arr)
    res = feasible_batch(arm, pose_arr)
    if res.status != IKStatus.OK:
        raise UnreachablePoseError(float(np.linalg.norm(_wrist_vector(arm, pose_arr))), arm.reach)
    if gc is not None:
        return res.select((), gc)
    return {g: res.select((), g) for g in GCS}


def _nearest_in(intervals: NDArray[np.float64], psi: NDArray[np.float64]) -> NDArray[np.float64]:
    """Nearest member (circular distance) of NaN-padded intervals (..., K, 2); NaN if empty."""
    p = psi[..., None]
    inside = ((p >= intervals[..., 0]) & (p <= intervals[..., 1])).any(axis=-1)
    ends = intervals.reshape(intervals.shape[:-2] + (-1,))
    dist = np.abs(np.mod(ends - p + np.pi, TWO_PI) - np.pi)
    dist = np.where(np.isnan(dist), np.inf, dist)
    k = np.argmin(dist, axis=-1)
    best = np.take_along_axis(ends, k[..., None], -1)[..., 0]
    return np.where(inside, psi, best)


def limit_avoiding_arm_angles(arm: SRSArm, pose: ArrayLike, feasible: FeasibleBatch | None = None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""Closed-form joint-limit-avoiding arm angle of every pose and GC (Eqns. 3.5-3.7).

    With the mid-range joints' shoulder and wrist rotations :math:`R_s^d, R_w^d`,
    :math:`\mathrm{tr}(R_s(\psi) R_s^{dT}) = a_s \sin\psi + b_s \cos\psi + c_s` (Eqn. 3.5)
    and the same for the wrist; their mean is largest at
    :math:`\psi^* = \mathrm{atan2}(a, b)`, :math:`a = (a_s + a_w)/2, b = (b_s + b_w)/2`
    (Eqn. 3.7, whose half-angle form 3.6 has the same maximizer). When psi* is not
    feasible, the nearest feasible arm angle (along the circle) is taken.

    Returns:
        (psi_star, psi_feasible), each of shape (..., 8) [rad]; psi_feasible is NaN
        where the GC has no feasible arm angle.
    """
    pose_arr = check_pose(pose)
    plane = arm_plane(arm, pose_arr)
    if feasible is None:
        feasible = feasible_batch(arm, pose_arr)
    theta_d = arm.dh_from_joints(arm.mid_range)
    r = _dh_rotations(theta_d, DH_ALPHA)
    rs_d = r[0] @ r[1] @ r[2]
    rw_d = r[4] @ r[5] @ r[6]
    # trace(X Y^T) = sum(X * Y); shoulder/wrist arrays (..., 2[GC4], 3[ABC], 3, 3).
    ts = (plane.shoulder * rs_d).sum(axis=(-1, -2))
    tw = (plane.wrist * rw_d).sum(axis=(-1, -2))
    a = 0.5 * (ts[..., 0] + tw[..., 0])
    b = 0.5 * (ts[..., 1] + tw[..., 1])
    i4 = np.array([0 if g4 > 0 else 1 for _, g4, _ in GCS])
    psi_star = np.arctan2(a, b)[..., i4]  # (..., 8)
    psi_feas = _nearest_in(feasible.intervals, psi_star)
    psi_feas = np.where(feasible.count > 0, psi_feas, np.nan)
    return psi_star, psi_feas


def limit_avoiding_arm_angle(arm: SRSArm, pose: ArrayLike, gc: tuple[int, int, int] = (1, 1, 1)) -> float:
    """The limit-avoiding arm angle of one pose and GC, moved to the nearest feasible
    psi when needed (see :func:`limit_avoiding_arm_angles`).

    Raises:
        EmptyFeasibleSetError: The GC has no feasible arm angle (names the joints).
    """
    fs = feasible_arm_angles(arm, pose, gc)
    assert isinstance(fs, FeasibleArmAngles)
    if fs.is_empty:
        raise EmptyFeasibleSetError([gc], [fs.blocking_joints()])
    _, psi = limit_avoiding_arm_angles(arm, np.asarray(pose, dtype=float))
    value = float(psi[gc_index(gc)])
    return fs.nearest(value)
