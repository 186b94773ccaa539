r"""Exact feasible arm angles under joint limits (DESIGN.md section 2).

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

Everything is computed for a batch of poses and all 8 global configurations by a
compiled loop over the poses (:mod:`armangle.kernels.sweep`), which also does the
validation and arm-plane work of :func:`armangle.arm_plane.arm_plane` with the same
code; :func:`feasible_from_plane` runs the sweep alone on planes already computed, so
that other joint limits (:class:`~armangle.robots.JointLimits`) cost no plane work.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .arm_plane import ArmPlane, arm_plane, plane_args, pose_stack
from .configurations import GC, GC4_INDEX, GCS, PSI_JOINTS, gc_index, gc_label
from .exceptions import IKStatus, ShapeError, UnreachablePoseError
from .intervals import IntervalSet, member
from .kernels.sweep import (
    FeasibleArrays,
    LimitArgs,
    feasible_arrays,
    feasible_intervals,
    feasible_range,
    feasible_sets,
    sweep_range,
)
from .robots import JointLimits, SRSArm
from .validation import check_pose, raise_for_pose

__all__ = [
    "FeasibleArmAngles",
    "FeasibleBatch",
    "feasible_arm_angles",
    "feasible_arm_angles_all",
    "feasible_batch",
    "feasible_from_plane",
    "limit_args",
]

class FeasibleBatch(NamedTuple):
    """Feasible arm angles of a batch of poses, all 8 GCs (order of ``armangle.GCS``).

    Interval arrays are NaN-padded along the interval axis. The per-joint sets are
    kept in raw form (sorted boundary candidates and piece flags) and expanded by
    :meth:`select`, which is what a caller inspecting one pose needs.

    Attributes:
        intervals: Total feasible set per GC [rad], shape (..., 8, K, 2).
        count: Number of intervals, shape (..., 8).
        binding: 1-based joint whose limit makes each endpoint, 0 where the endpoint
            is +-pi (the set continues through the wrap), shape (..., 8, K, 2).
        status: :class:`armangle.IKStatus` per pose, shape (...).
        theta4_ok: Whether the elbow angle of each GC is within its limits, (..., 8).
        joint_roots: Sorted boundary candidates per GC4 and psi-dependent joint
            [rad], padded with pi, shape (..., 2, 6, 4).
        joint_ok_bits: Bit p set when piece p (between consecutive candidates,
            from -pi) is within the limits, for sign +1 / -1 of the joint's GC
            entry, shape (..., 2, 2, 6).
        singular: Algorithmic singular points per GC4 (N = D = 0 of a tan-type
            joint) [rad], NaN-padded, shape (..., 2, 8).
    """

    intervals: NDArray[np.float64]
    count: NDArray[np.int64]  # type: ignore[assignment]  # the field shadows tuple.count by design
    binding: NDArray[np.int64]
    status: NDArray[np.int8]
    theta4_ok: NDArray[np.bool_]
    joint_roots: NDArray[np.float64]
    joint_ok_bits: NDArray[np.int64]
    singular: NDArray[np.float64]

    @property
    def measure(self) -> NDArray[np.float64]:
        """Total length of each feasible set [rad], shape (..., 8)."""
        return np.nansum(self.intervals[..., 1] - self.intervals[..., 0], axis=-1)

    @property
    def excluded(self) -> NDArray[np.float64]:
        """Singular points that lie inside each GC's set [rad], NaN-padded, (..., 8, 8)."""
        pts = self.singular[..., GC4_INDEX, :]
        p = pts[..., None]
        iv = self.intervals[..., None, :, :]
        inside = ((p >= iv[..., 0] - 1e-12) & (p <= iv[..., 1] + 1e-12)).any(axis=-1)
        return np.where(inside, pts, np.nan)

    def contains(self, arm_angle: ArrayLike, tol: float = 1e-9) -> NDArray[np.bool_]:
        """Membership of psi (shape broadcastable to (..., 8)) in each GC's set."""
        psi = np.asarray(arm_angle, dtype=float)
        inside = member(self.intervals, psi, tol)
        near_ex = (np.abs(psi[..., None] - self.singular[..., GC4_INDEX, :]) <= tol).any(axis=-1)
        return inside & ~near_ex

    def joint_sets(self, index: tuple[int, ...] | int, gc: GC) -> tuple[IntervalSet, ...]:
        """The seven per-joint feasible sets of one pose and GC."""
        idx = index if isinstance(index, tuple) else (index,)
        k = gc_index(gc)
        i4 = GC4_INDEX[k]
        ok4 = bool(self.theta4_ok[idx][k])
        return _joint_sets(self.joint_roots[idx][i4], self.joint_ok_bits[idx][i4], ok4, GCS[k])

    def select(self, index: tuple[int, ...] | int = (),
               gc: GC = (1, 1, 1)) -> FeasibleArmAngles:
        """The :class:`FeasibleArmAngles` of one pose of the batch and one GC."""
        idx = index if isinstance(index, tuple) else (index,)
        k = gc_index(gc)
        return self._select(idx, k, self.excluded[idx + (k,)])

    def _select(self, idx: tuple[int, ...], k: int,
                excluded: NDArray[np.float64] | None) -> FeasibleArmAngles:
        """select() for GC index k, given the pose's ``excluded`` row of that GC (None:
        the pose has no singular point)."""
        at = idx + (k,)
        n = int(self.count[at])
        i4 = GC4_INDEX[k]
        points = _NO_POINTS
        if excluded is not None and np.isfinite(excluded).any():
            points = _frozen(np.unique(excluded[np.isfinite(excluded)]))
        source = (self.joint_roots[idx][i4].copy(), self.joint_ok_bits[idx][i4].copy(),
                  bool(self.theta4_ok[at]))
        return FeasibleArmAngles._build(
            _frozen(self.intervals[at][:n]),
            points,
            GCS[k],
            source,
            self.binding[at][:n].copy(),
        )


def _frozen(a: NDArray[np.float64]) -> NDArray[np.float64]:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


_NO_POINTS = _frozen(np.empty(0))
_EMPTY_SET = IntervalSet.from_sorted(_frozen(np.empty((0, 2))), _NO_POINTS)
_FULL_SET = IntervalSet.from_sorted(_frozen(np.array([[-np.pi, np.pi]])), _NO_POINTS)


def _joint_sets(roots: NDArray[np.float64], bits: NDArray[np.int64], theta4_ok: bool,
                gc: GC) -> tuple[IntervalSet, ...]:
    """The seven per-joint sets of one GC from its GC4's boundaries (6, 4) and piece
    bits (2, 6): the pieces whose bit is set, touching ones merged (as IntervalSet
    would), built without IntervalSet's checks."""
    g2, _, g6 = gc
    out: list[IntervalSet] = []
    for j in range(6):
        sign = g2 if j < 3 else g6
        mask = int(bits[0 if sign > 0 else 1, j])
        edges = [-np.pi, *roots[j].tolist(), np.pi]
        pieces: list[list[float]] = []
        for p in range(5):
            lo, hi = edges[p], edges[p + 1]
            if mask >> p & 1 and hi > lo:
                if pieces and lo <= pieces[-1][1]:
                    pieces[-1][1] = max(pieces[-1][1], hi)
                else:
                    pieces.append([lo, hi])
        out.append(IntervalSet.from_sorted(_frozen(np.array(pieces)), _NO_POINTS) if pieces else _EMPTY_SET)
    elbow = _FULL_SET if theta4_ok else _EMPTY_SET
    return tuple(out[:3]) + (elbow,) + tuple(out[3:])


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

    __slots__ = ("gc", "binding", "_per_joint", "_joint_source")

    gc: GC
    binding: NDArray[np.int64]
    _per_joint: tuple[IntervalSet, ...] | None
    _joint_source: tuple[NDArray[np.float64], NDArray[np.int64], bool]

    @classmethod
    def _build(cls, iv: NDArray[np.float64], ex: NDArray[np.float64], gc: GC,
               joint_source: tuple[NDArray[np.float64], NDArray[np.int64], bool],
               binding: NDArray[np.int64]) -> FeasibleArmAngles:
        """From trusted arrays; ``joint_source`` (boundaries (6, 4), piece bits (2, 6),
        theta_4 within limits) builds :attr:`per_joint` when it is first read."""
        obj = cls.from_sorted(iv, ex)
        obj.gc = gc
        obj.binding = binding
        obj._per_joint = None
        obj._joint_source = joint_source
        return obj

    @property
    def per_joint(self) -> tuple[IntervalSet, ...]:
        """Seven IntervalSets, the psi for which joint i alone is in limits."""
        if self._per_joint is None:
            self._per_joint = _joint_sets(*self._joint_source, self.gc)
        return self._per_joint

    def blocking_joints(self) -> tuple[int, ...]:
        """1-based joints whose own set is empty, or, when each is non-empty but
        their intersection is, every joint whose set is not the full circle."""
        empty = tuple(j + 1 for j, s in enumerate(self.per_joint) if s.is_empty)
        if empty or not self.is_empty:
            return empty
        return tuple(j + 1 for j, s in enumerate(self.per_joint) if not s.is_full)

    def __repr__(self) -> str:
        gc = gc_label(self.gc)
        base = IntervalSet.__repr__(self)
        return base.replace(type(self).__name__ + "(", f"{type(self).__name__}(gc {gc}, ", 1)


def limit_args(arm: SRSArm, limits: JointLimits | None = None) -> LimitArgs:
    """Joint limits (default the arm's, cached per arm) as arcs of DH angle for the
    feasible-set kernels: each joint's arc starts at the smaller of ``joint_sign * lower
    + joint_offset`` and ``joint_sign * upper + joint_offset`` and is ``upper - lower`` wide."""
    if limits is None:
        args = _LIMIT_ARGS.get(arm)
        if args is None:
            args = _LIMIT_ARGS[arm] = limit_args(arm, arm.joint_limits)
        return args
    a = arm.joint_sign * limits.lower + arm.joint_offset
    b = arm.joint_sign * limits.upper + arm.joint_offset
    start, width = np.minimum(a, b), np.asarray(limits.upper - limits.lower, dtype=float)
    js, jw = start[_PSI_JOINTS], width[_PSI_JOINTS]
    # Limits inside [-pi, pi] and theta in [-pi, pi]: a plain comparison is the arc test.
    plain = bool(((js >= -np.pi) & (js + jw <= np.pi)).all())
    ends = np.stack([js, js + jw], axis=-1)  # (6, 2)
    return LimitArgs(np.ascontiguousarray(js), np.ascontiguousarray(jw), np.cos(ends), np.sin(ends), plain,
                     float(start[3]), float(width[3]))


#: Poses per thread, at least, when a batch is split over threads (a thread costs
#: ~0.1 ms to start, 500 poses take ~5 ms).
PARALLEL_MIN_POSES = 500
#: Threads for a large batch: numba's thread count (the NUMBA_NUM_THREADS environment
#: variable, by default the number of CPUs). Plain threads rather than numba's
#: parallel=True: its OpenMP layer here (GNU libgomp) is not fork-safe.
# numba.config sets its attributes from the environment at run time; its stubs omit them
_THREADS = max(int(numba.config.NUMBA_NUM_THREADS), 1)  # type: ignore[attr-defined]
_PSI_JOINTS = np.array(PSI_JOINTS, dtype=np.int64)
_LIMIT_ARGS: weakref.WeakKeyDictionary[SRSArm, LimitArgs] = weakref.WeakKeyDictionary()


def _in_threads(n: int, run: Callable[[int, int], object], out: FeasibleArrays) -> None:
    """Run ``run(first, stop)`` over contiguous parts of n poses in threads."""
    workers = min(_THREADS, n // PARALLEL_MIN_POSES)
    cuts = [n * w // workers for w in range(workers + 1)]
    with ThreadPoolExecutor(workers) as pool:
        done = [pool.submit(run, a, b) for a, b in zip(cuts[:-1], cuts[1:], strict=True)]
    for d in done:
        d.result()  # re-raises a worker's exception


def _batch_from(out: FeasibleArrays, iv: NDArray[np.float64], binding: NDArray[np.int64],
                batch: tuple[int, ...]) -> FeasibleBatch:
    iv, count, binding = _merge_round_off_gaps(iv, out.count, binding)
    k = iv.shape[2]
    return FeasibleBatch(
        iv.reshape(batch + (8, k, 2)),
        count.reshape(batch + (8,)),
        binding.reshape(batch + (8, k, 2)),
        out.status.reshape(batch),
        out.theta4_ok.reshape(batch + (8,)),
        out.roots.reshape(batch + (2, 6, 4)),
        out.bits.reshape(batch + (2, 2, 6)),
        out.singular.reshape(batch + (2, 8)),
    )


def feasible_batch(arm: SRSArm, pose: ArrayLike, limits: JointLimits | None = None) -> FeasibleBatch:
    """Exact feasible arm-angle sets of a batch of poses for all 8 GCs.

    The boundary equations of a tan-type joint do not change when GC2 (GC6) flips
    the signs of its numerator and denominator, nor do those of a cos-type joint
    when its sign flips; so roots and midpoint values are computed once per GC4 and
    shared by the four GCs that have it, and only the limit tests differ. The
    boundaries of one GC4 are then swept in order, counting the shoulder (wrist)
    joints within limits; a piece is feasible for a GC when all three of each are.

    A batch of at least ``2 * PARALLEL_MIN_POSES`` poses is split into contiguous
    parts computed in threads (up to NUMBA_NUM_THREADS, read at import; the compiled
    loop releases the GIL). Each pose is computed on its own, so the result is the
    same, bit for bit, for any split.

    Args:
        arm: The arm.
        pose: Tool poses in the arm's world frame, shape (..., 4, 4) (translation [m]).
        limits: Joint limits (default the arm's).

    Returns:
        A :class:`FeasibleBatch`; invalid poses have ``status`` != 0 and empty sets.
    """
    pose = check_pose(pose)
    stack = pose_stack(pose)
    n = len(stack)
    pargs, largs = plane_args(arm), limit_args(arm, limits)
    if n < 2 * PARALLEL_MIN_POSES or _THREADS < 2:
        iv, binding, out = feasible_sets(stack, pargs, largs)
    else:
        out = feasible_arrays(n)
        _in_threads(n, lambda a, b: feasible_range(stack, pargs, largs, out, a, b), out)
        iv, binding = feasible_intervals(out)
    return _batch_from(out, iv, binding, pose.shape[:-2])


def feasible_from_plane(arm: SRSArm, plane: ArmPlane, limits: JointLimits | None = None) -> FeasibleBatch:
    """:func:`feasible_batch` from already computed arm planes: only the sweep runs, so
    asking about other limits (a margin, a step bound) costs no arm-plane work.

    Args:
        arm: The arm the plane was computed for.
        plane: :func:`armangle.arm_plane.arm_plane` of the poses.
        limits: Joint limits (default the arm's).
    """
    batch = plane.status.shape
    coef = np.ascontiguousarray(plane.coefficients).reshape(-1, 2, 6, 2, 3)
    theta4 = np.ascontiguousarray(plane.theta4).reshape(-1, 2)
    status = np.ascontiguousarray(plane.status).reshape(-1)
    n = len(status)
    largs = limit_args(arm, limits)
    out = feasible_arrays(n)
    if n < 2 * PARALLEL_MIN_POSES or _THREADS < 2:
        sweep_range(coef, theta4, status, largs, out, 0, n)
    else:
        _in_threads(n, lambda a, b: sweep_range(coef, theta4, status, largs, out, a, b), out)
    iv, binding = feasible_intervals(out)
    return _batch_from(out, iv, binding, batch)


#: Intervals whose gap is at most this [rad] are one interval: such a gap is round-off
#: between boundaries that coincide exactly (e.g. the roots of several equations at
#: an algorithmic singular point, which stays an excluded point).
GAP_TOL = 1e-12


def _merge_round_off_gaps(
    iv: NDArray[np.float64], count: NDArray[np.int64], binding: NDArray[np.int64],
) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """Join consecutive intervals (N, 8, K, 2) separated by at most GAP_TOL; the rare
    rows that need it are merged one by one."""
    if iv.shape[2] < 2:
        return iv, count, binding
    gap = iv[:, :, 1:, 0] - iv[:, :, :-1, 1]
    hit = (gap <= GAP_TOL) & (np.arange(1, iv.shape[2]) < count[:, :, None])
    if not hit.any():
        return iv, count, binding
    iv, count, binding = iv.copy(), count.copy(), binding.copy()
    for n, g in zip(*np.nonzero(hit.any(axis=-1)), strict=True):
        c = int(count[n, g])
        lo, hi, bl, bh = [iv[n, g, 0, 0]], [iv[n, g, 0, 1]], [binding[n, g, 0, 0]], [binding[n, g, 0, 1]]
        for j in range(1, c):
            if iv[n, g, j, 0] - hi[-1] <= GAP_TOL:
                hi[-1], bh[-1] = max(hi[-1], iv[n, g, j, 1]), binding[n, g, j, 1]
            else:
                lo.append(iv[n, g, j, 0])
                hi.append(iv[n, g, j, 1])
                bl.append(binding[n, g, j, 0])
                bh.append(binding[n, g, j, 1])
        m = len(lo)
        iv[n, g, :m, 0], iv[n, g, :m, 1] = lo, hi
        iv[n, g, m:c] = np.nan
        binding[n, g, :m, 0], binding[n, g, :m, 1] = bl, bh
        binding[n, g, m:c] = 0
        count[n, g] = m
    k = max(int(count.max(initial=0)), 1)
    return iv[:, :, :k], count, binding[:, :, :k]


def _one_pose(arm: SRSArm, pose: ArrayLike, limits: JointLimits | None) -> FeasibleBatch:
    pose_arr = check_pose(pose)
    if pose_arr.shape != (4, 4):
        raise ShapeError("pose", pose_arr.shape, "(4, 4); use feasible_batch for a batch of poses")
    res = feasible_batch(arm, pose_arr, limits)
    if res.status != IKStatus.OK:
        raise_for_pose(pose_arr)
        raise UnreachablePoseError(float(arm_plane(arm, pose_arr).distance), arm.reach)
    return res


def feasible_arm_angles(arm: SRSArm, pose: ArrayLike, gc: GC = (1, 1, 1),
                        limits: JointLimits | None = None) -> FeasibleArmAngles:
    """Exact feasible arm angles of one pose and one GC.

    Args:
        arm: The arm.
        pose: One tool pose in the arm's world frame, shape (4, 4) (translation [m]).
        gc: The global configuration (GC2, GC4, GC6).
        limits: Joint limits (default the arm's).

    Raises:
        UnreachablePoseError, InvalidRotationError, NonFiniteInputError: A pose IK
            cannot take.
        ShapeError: Not one (4, 4) pose (use :func:`feasible_batch` for many).
    """
    return _one_pose(arm, pose, limits).select((), gc)


def feasible_arm_angles_all(arm: SRSArm, pose: ArrayLike,
                            limits: JointLimits | None = None) -> dict[GC, FeasibleArmAngles]:
    """Exact feasible arm angles of one pose for all 8 GCs, keyed by GC (order of
    :data:`~armangle.configurations.GCS`); arguments and errors as :func:`feasible_arm_angles`."""
    res = _one_pose(arm, pose, limits)
    # Singular points are rare: without any, skip the per-GC membership tests.
    excluded: list[NDArray[np.float64] | None] = [None] * 8
    if np.isfinite(res.singular).any():
        excluded = list(res.excluded)
    return {g: res._select((), k, excluded[k]) for k, g in enumerate(GCS)}
