r"""Exact feasible arm angles under joint limits (docs/conventions.md).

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
native loop over the poses (``armangle._core``, cpp/sweep.hpp), which also does the
validation and arm-plane work of :func:`armangle.arm.plane.arm_plane` with the same
code; :func:`feasible_from_plane` runs the sweep alone on planes already computed, so
that other joint limits (:class:`~armangle.robots.JointLimits`) cost no plane work.
"""

from __future__ import annotations

import weakref
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle import _core
from armangle._deprecation import deprecated_alias
from armangle._parallel import check_threads
from armangle._validation import check_pose, raise_for_pose
from armangle.arm._core_args import FeasibleArrays, LimitArgs
from armangle.arm.configurations import COS_TYPE, GC, GC4_INDEX, PSI_JOINTS, gc_index
from armangle.arm.feasible_results import (
    FeasibleArmAngles,
    FeasibleBatch,
    FeasibleSets,
    batch_from_flat,
    select_flat,
)
from armangle.arm.kinematics import arm_pack, joint_args
from armangle.arm.plane import ArmPlane, arm_plane, plane_args, pose_stack
from armangle.arm.window import WINDOW_BIT, cached_window, window_of
from armangle.exceptions import IKStatus, InvalidArgumentError, ShapeError, UnreachablePoseError
from armangle.robots import JointLimits, SRSArm

__all__ = [
    "FeasibleArmAngles",
    "FeasibleBatch",
    "FeasibleSets",
    "GAP_TOL",
    "feasible_arm_angles",
    "feasible_arm_angles_all",
    "feasible_arm_angles_batch",
    "feasible_batch",
    "feasible_from_plane",
    "limit_args",
    "limits_pack",
]

def limit_args(arm: SRSArm, limits: JointLimits | None = None,
               singularity_margin: ArrayLike | None = None) -> LimitArgs:
    """Joint limits (default the arm's, cached per arm) as arcs of DH angle for the
    feasible-set kernels: each joint's arc starts at the smaller of ``joint_sign * lower
    + joint_offset`` and ``joint_sign * upper + joint_offset`` and is ``upper - lower`` wide.

    Args:
        arm: The arm.
        limits: Joint limits (default the arm's).
        singularity_margin: How far [rad] theta_2 and theta_6 (DH angles) must keep from
            their singular values 0 and +-pi, and theta_4 from 0 and pi (the paper's
            section 5): one number for the three, or 7 (one per joint; entries of
            joints 1, 3, 5, 7 are ignored: they have no singular value). None or 0: none.

    Raises:
        InvalidArgumentError: A margin that is negative, not finite, at least pi / 2, or
            not one or 7 numbers.
    """
    margins = _margins(singularity_margin)
    own = margins is None and arm.has_own_limits(limits)
    if own and arm in _LIMIT_ARGS:
        return _LIMIT_ARGS[arm]
    arcs = joint_args(arm, limits)  # the one place the limits become arcs of DH angle
    start, width = arcs.start, arcs.width
    js, jw = start[_PSI_JOINTS], width[_PSI_JOINTS]
    # Limits inside [-pi, pi] and theta in [-pi, pi]: a plain comparison is the arc test.
    plain = bool(((js >= -np.pi) & (js + jw <= np.pi)).all())
    ends = np.stack([js, js + jw], axis=-1)  # (6, 2)
    m = np.zeros(7) if margins is None else margins
    psi_margin = np.where(COS_TYPE, m[_PSI_JOINTS], 0.0)
    # theta_a + theta_b in [s_a + s_b, s_a + s_b + w_a + w_b], theta_a - theta_b in
    # [s_a - s_b - w_b, s_a + w_a - s_b]: per side (joints 1, 3 and 5, 7).
    split_start = np.array([[start[a] + start[b], start[a] - start[b] - width[b]]
                            for a, b in ((0, 2), (4, 6))])
    split_width = np.array([[width[a] + width[b]] * 2 for a, b in ((0, 2), (4, 6))])
    js, jw = np.ascontiguousarray(js), np.ascontiguousarray(jw)
    args = LimitArgs(js, jw, np.cos(ends), np.sin(ends), plain,
                     float(start[3]), float(width[3]), psi_margin, np.cos(psi_margin), float(m[3]),
                     split_start, split_width, _core.midpoint_bounds(js, jw, psi_margin, plain, MIDPOINT_TOL))
    if own:
        _LIMIT_ARGS[arm] = args
    return args


def pack_limits(lim: LimitArgs) -> NDArray[np.float64]:
    """LimitArgs as one float64 array of LIMIT_PACK_SIZE (84) entries, the layout the native
    kernels read after the plane's entries: start, width, cos_end, sin_end, plain, start4,
    width4, margin, cos_margin, margin4, split_start, split_width, mid_bounds."""
    return np.concatenate([
        lim.start, lim.width, np.ravel(lim.cos_end), np.ravel(lim.sin_end),
        [float(lim.plain), lim.start4, lim.width4],
        lim.margin, lim.cos_margin, [lim.margin4], np.ravel(lim.split_start), np.ravel(lim.split_width),
        np.ravel(lim.mid_bounds),
    ]).astype(np.float64)


_LIMIT_PACKS: weakref.WeakKeyDictionary[SRSArm, dict[bool, NDArray[np.float64]]] = weakref.WeakKeyDictionary()


def limits_pack(arm: SRSArm, limits: JointLimits | None = None, *, full: bool = False) -> NDArray[np.float64]:
    """The arm's constants and the limits (default the arm's, then cached per arm) packed for
    the native one-call kernels: the plane's constants (``full``: the whole arm pack of
    :func:`~armangle.arm.kinematics.arm_pack`, as the nearest-solution kernels read it), then the
    limits' arcs (:func:`pack_limits` of :func:`limit_args`). Every pack of limits the native
    kernels take is made here."""
    own = arm.has_own_limits(limits)
    cached = _LIMIT_PACKS.setdefault(arm, {}) if own else {}
    pack = cached.get(full)
    if pack is None:
        head = arm_pack(arm, limits) if full else arm_pack(arm)[:PLANE_PACK_SIZE]
        pack = cached[full] = np.concatenate([head, pack_limits(limit_args(arm, limits))])
    return pack


def feasible_pack(arm: SRSArm) -> NDArray[np.float64]:
    """The arm's plane constants and own limits packed for the one-call feasible-set kernel
    (``armangle._core.feasible_flat``), cached per arm."""
    return limits_pack(arm)


def _margins(singularity_margin: ArrayLike | None) -> NDArray[np.float64] | None:
    """The margins as 7 numbers (None where there are none), or raise."""
    if singularity_margin is None:
        return None
    raw = np.asarray(singularity_margin)
    expected = "one number of radians, or 7, each in [0, pi / 2)"
    if raw.dtype.kind not in "biuf" or raw.shape not in ((), (7,)):
        raise InvalidArgumentError("singularity_margin", singularity_margin, expected)
    m = np.broadcast_to(raw.astype(float), (7,)).copy()
    if not (np.isfinite(m) & (m >= 0) & (m < np.pi / 2)).all():
        raise InvalidArgumentError("singularity_margin", singularity_margin, expected)
    return None if not m.any() else m


#: The native sweep's tolerances (cpp/sweep.hpp, cpp/bounds.hpp) and the plane's share of the
#: arm's pack (cpp/ik.hpp).
MIDPOINT_TOL = float(_core.sweep_constants()["MIDPOINT_TOL"])
GAP_TOL = float(_core.bounds_constants()["GAP_TOL"])
PLANE_PACK_SIZE = int(_core.ik_constants()["PLANE_PACK_SIZE"])
_PSI_JOINTS = np.array(PSI_JOINTS, dtype=np.int64)
_LIMIT_ARGS: weakref.WeakKeyDictionary[SRSArm, LimitArgs] = weakref.WeakKeyDictionary()


def _feasible_arrays(n: int) -> FeasibleArrays:
    """Zeroed :class:`FeasibleArrays` for n poses (the native sweep writes every row)."""
    return FeasibleArrays(*_core.feasible_arrays(n))


def _intervals(out: FeasibleArrays, threads: int = 0
               ) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
    """(intervals, binding, merged count) of arrays the native sweep wrote (feasible_intervals
    without its check of the masks, which the sweep makes consistent)."""
    return _core.sweep_intervals(out, threads)


def _batch_from(out: FeasibleArrays, iv: NDArray[np.float64], binding: NDArray[np.int64],
                count: NDArray[np.int64], batch: tuple[int, ...]) -> FeasibleBatch:
    k = iv.shape[2]
    return FeasibleBatch(
        iv.reshape(batch + (8, k, 2)),
        count.reshape(batch + (8,)),
        binding.reshape(batch + (8, k, 2)),
        out.status.reshape(batch),
        out.theta4_ok.reshape(batch + (8,)),
        out.roots.reshape(batch + (2, 6, 8)),
        out.bits.reshape(batch + (2, 2, 6)),
        out.singular.reshape(batch + (2, 4)),
        out.degenerate.reshape(batch + (2, 2)),
    )


def feasible_arm_angles_batch(arm: SRSArm, pose: ArrayLike, limits: JointLimits | None = None,
                              singularity_margin: ArrayLike | None = None,
                              threads: int | None = None) -> FeasibleBatch:
    """Exact feasible arm-angle sets of a batch of poses for all 8 GCs.

    The boundary equations of a tan-type joint do not change when GC2 (GC6) flips
    the signs of its numerator and denominator, nor do those of a cos-type joint
    when its sign flips; so roots and midpoint values are computed once per GC4 and
    shared by the four GCs that have it, and only the limit tests differ. The
    boundaries of one GC4 are then swept in order, counting the shoulder (wrist)
    joints within limits; a piece is feasible for a GC when all three of each are.

    One native call (``armangle._core.feasible_sets``) does it all, the GIL released, with
    the poses split into contiguous parts over ``threads`` threads (at least 100 poses each).
    Each pose is computed on its own, so the result is the same, bit for bit, for any count.

    Args:
        arm: The arm.
        pose: Tool poses in the arm's world frame, shape (..., 4, 4) (translation [m]).
        limits: Joint limits (default the arm's).
        singularity_margin: See :func:`feasible_arm_angles`.
        threads: Threads of the native loop (None or 0: :data:`~armangle._parallel.THREADS`,
            ``ARMANGLE_THREADS`` or the CPUs this process may use).

    Returns:
        A :class:`FeasibleBatch`; invalid poses have ``status`` != 0 and empty sets.

    Raises:
        InvalidArgumentError: ``threads`` not None or a whole number >= 0; a bad margin.

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> pose = armangle.fk(arm, q)
        >>> batch = armangle.feasible_arm_angles_batch(arm, np.stack([pose, pose]))
        >>> print(batch.count.shape, (batch.status == 0).all())
        (2, 8) True
        >>> print(batch.select(1, (1, 1, 1)).intervals.round(4))
        [[-2.2569 -0.3381]
         [ 1.1486  2.9771]]
    """
    nt = check_threads(threads)
    if limits is None and singularity_margin is None and _one_float_pose(pose):
        f, n = _core.feasible_flat(pose, feasible_pack(arm), 0, 2)
        n[0] &= ~WINDOW_BIT  # a batch keeps bend 0 in the elbow window (armangle.arm.window)
        return batch_from_flat(f, n)
    pose = check_pose(pose)
    stack = pose_stack(pose)
    pargs, largs = plane_args(arm), limit_args(arm, limits, singularity_margin)
    iv, binding, count, arrays = _core.feasible_sets(stack, pargs, largs, nt)
    out = FeasibleArrays(*arrays)
    return _batch_from(out, iv, binding, count, pose.shape[:-2])


def feasible_from_plane(arm: SRSArm, plane: ArmPlane, limits: JointLimits | None = None,
                        singularity_margin: ArrayLike | None = None, threads: int | None = None
                        ) -> FeasibleBatch:
    """:func:`feasible_arm_angles_batch` from already computed arm planes: only the sweep runs, so
    asking about other limits (a margin, a step bound) costs no arm-plane work.

    Args:
        arm: The arm the plane was computed for.
        plane: :func:`armangle.arm.plane.arm_plane` of the poses.
        limits: Joint limits (default the arm's).
        singularity_margin: See :func:`feasible_arm_angles`.
        threads: Threads of the native sweep, as :func:`feasible_arm_angles_batch`'s.
    """
    nt = check_threads(threads)
    batch = plane.status.shape
    coef = np.ascontiguousarray(plane.coefficients).reshape(-1, 2, 6, 2, 3)
    split = np.ascontiguousarray(plane.split_coefficients).reshape(-1, 2, 6, 2, 3)
    sing = np.ascontiguousarray(plane.singular).reshape(-1, 2, 4)
    deg = np.ascontiguousarray(plane.degenerate).reshape(-1, 2, 2)
    theta4 = np.ascontiguousarray(plane.theta4).reshape(-1, 2)
    status = np.ascontiguousarray(plane.status).reshape(-1)
    n = len(status)
    largs = limit_args(arm, limits, singularity_margin)
    out = _feasible_arrays(n)
    _core.sweep_range(coef, split, sing, deg, theta4, status, largs, out, 0, n, threads=nt)
    iv, binding, count = _intervals(out, nt)
    return _batch_from(out, iv, binding, count, batch)


def _one_float_pose(pose: object) -> bool:
    """Whether ``pose`` is one float64 (4, 4) array: the case of the one-call fast path."""
    return type(pose) is np.ndarray and pose.shape == (4, 4) and pose.dtype == np.float64


def _flat(arm: SRSArm, pose: ArrayLike, limits: JointLimits | None, singularity_margin: ArrayLike | None,
          g_lo: int = 0, g_hi: int = 2) -> tuple[NDArray[np.float64], NDArray[np.int64]] | FeasibleBatch:
    """The sets of one pose (GC4 g_lo..g_hi-1 at least): the two flat arrays of one compiled
    call for one float64 pose under the arm's limits, else the batch path's FeasibleBatch;
    raises for a pose IK cannot take."""
    if limits is None and singularity_margin is None and _one_float_pose(pose):
        f, n = _core.feasible_flat(pose, feasible_pack(arm), g_lo, g_hi)
        if n[0] == 0:
            return f, n
        if n[0] == WINDOW_BIT:  # the elbow window: the union over bends (armangle.arm.window)
            one = cast("NDArray[np.float64]", pose)
            return cached_window(arm, one, feasible_pack(arm), tuple(joint_args(arm))).batch()
        status = int(n[0])
    else:
        pose_arr = check_pose(pose)
        if pose_arr.shape != (4, 4):
            raise ShapeError("pose", pose_arr.shape,
                             "(4, 4); use feasible_arm_angles_batch for a batch of poses")
        res = feasible_arm_angles_batch(arm, pose_arr, limits, singularity_margin)
        status = int(res.status)
        if status == IKStatus.OK:
            if singularity_margin is None and window_of(arm, pose_arr):
                lim = limits_pack(arm, limits)
                return cached_window(arm, pose_arr, lim, tuple(joint_args(arm, limits))).batch()
            return res
    pose_arr = check_pose(pose)
    raise_for_pose(pose_arr)
    raise UnreachablePoseError(float(arm_plane(arm, pose_arr).distance), arm.reach)


def feasible_arm_angles(arm: SRSArm, pose: ArrayLike, gc: GC | str = (1, 1, 1),
                        limits: JointLimits | None = None,
                        singularity_margin: ArrayLike | None = None) -> FeasibleArmAngles:
    """Exact feasible arm angles of one pose and one GC.

    Args:
        arm: The arm.
        pose: One tool pose in the arm's world frame, shape (4, 4) (translation [m]).
        gc: The global configuration (GC2, GC4, GC6), or its text such as "+-+".
        limits: Joint limits (default the arm's).
        singularity_margin: Keep theta_2 and theta_6 this far from 0 and +-pi and theta_4
            from 0 and pi [rad] (one number, or 7; see :func:`limit_args`). Each margin is
            one more pair of boundary equations of the same closed form as a limit.

    Raises:
        UnreachablePoseError, InvalidRotationError, NonFiniteInputError: A pose IK
            cannot take.
        ShapeError: Not one (4, 4) pose (use :func:`feasible_arm_angles_batch` for many).

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> pose = armangle.fk(arm, q)
        >>> psi, gc = armangle.arm_angles_from_joints(arm, q)
        >>> fs = armangle.feasible_arm_angles(arm, pose, gc)
        >>> print(fs)
        FeasibleArmAngles(gc (+,+,-), deg [-170.574, -164.782] U [-157.208, 170.574]; measure 333.574 deg)
        >>> print(psi in fs)
        True
    """
    k = gc_index(gc)
    g4 = GC4_INDEX[k]
    res = _flat(arm, pose, limits, singularity_margin, g4, g4 + 1)
    return res._select((), k, copy=False) if isinstance(res, FeasibleBatch) else select_flat(*res, k)


def feasible_arm_angles_all(arm: SRSArm, pose: ArrayLike, limits: JointLimits | None = None,
                            singularity_margin: ArrayLike | None = None) -> FeasibleSets:
    """Exact feasible arm angles of one pose for all 8 GCs: a read-only mapping from GC
    to :class:`FeasibleArmAngles` (order of :data:`~armangle.arm.configurations.GCS`) that
    builds each set when it is first looked up, with the arrays of all 8 at hand
    (:class:`FeasibleSets`); arguments and errors as :func:`feasible_arm_angles`.

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> pose = armangle.fk(arm, q)
        >>> sets = armangle.feasible_arm_angles_all(arm, pose)
        >>> print(len(sets), sum(not s.is_empty for s in sets.values()))
        8 8
        >>> print(f'{sets[(1, 1, 1)].measure:.4f}')
        3.7472
    """
    res = _flat(arm, pose, limits, singularity_margin)
    return FeasibleSets(res) if isinstance(res, FeasibleBatch) else FeasibleSets(flat=res)


#: The 0.2 name of :func:`feasible_arm_angles_batch`.
feasible_batch = deprecated_alias(feasible_arm_angles_batch, "feasible_batch", "feasible_arm_angles_batch")
