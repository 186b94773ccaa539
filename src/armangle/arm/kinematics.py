r"""Forward kinematics and the closed-form inverse kinematics of the SRS arm at given
arm angles, for any global configuration (docs/conventions.md).

IK evaluates the coefficients of :mod:`armangle.arm.plane` at psi and turns them into
joints with :func:`armangle.arm.plane.joint_angles`; the exact feasible sets
(:mod:`armangle.arm.feasible`) evaluate the same coefficients, so the two cannot disagree.
"""

from __future__ import annotations

import weakref
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle import _core
from armangle._parallel import THREADS, check_threads, in_threads
from armangle._validation import check_arm_angle, check_joints, check_pose, raise_for_pose
from armangle.arm._core_args import JointArgs, pack_args
from armangle.arm.configurations import gc_index
from armangle.arm.dh import DH_COS_ALPHA, DH_SIN_ALPHA, dh_rotation
from armangle.arm.plane import ArmPlane, arm_plane, plane_args, pose_stack
from armangle.arm.window import own_planes, window_solutions
from armangle.exceptions import STATUS_REASONS, IKStatus, ShapeError, UnreachablePoseError
from armangle.robots import JointLimits, SRSArm

__all__ = ["LIMIT_TOL", "NEAR_SINGULAR", "SPLIT_TOL", "THREADS", "IKSolutions", "arm_angle_batch",
           "arm_angles_from_joints", "dh_frames", "dh_rotations", "fk", "ik", "ik_all", "ik_from_plane",
           "in_threads", "joint_args"]

_IK_CONSTANTS = _core.ik_constants()
#: The native IK's tolerances (cpp/ik.hpp): near-singular window of theta_2 / theta_6 [rad],
#: limit-check slack [rad] and split-selection slack [rad].
NEAR_SINGULAR = float(_IK_CONSTANTS["NEAR_SINGULAR"])
LIMIT_TOL = float(_IK_CONSTANTS["LIMIT_TOL"])
SPLIT_TOL = float(_IK_CONSTANTS["SPLIT_TOL"])

class IKSolutions(NamedTuple):
    """Joint solutions with their validity.

    Attributes:
        q: Joint vectors in the arm's coordinates [rad], shape (..., 7) or (..., 8, 7);
            NaN where not valid.
        valid: The pose was solvable (reachable, well formed), shape (...) or (..., 8).
        within_limits: Valid and every joint inside its limits.
        status: :class:`~armangle.exceptions.IKStatus` code per pose, shape (...)
            (broadcast over GCs).

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> sol = armangle.ik(arm, armangle.fk(arm, q), 0.0, (1, 1, 1))
        >>> print(type(sol).__name__, sol.q.shape, int(sol.status), sol.within_limits)
        IKSolutions (7,) 0 False
    """

    q: NDArray[np.float64]
    valid: NDArray[np.bool_]
    within_limits: NDArray[np.bool_]
    status: NDArray[np.int8]

    def reasons(self) -> NDArray[np.str_]:
        """The status codes as text, same shape as ``status``."""
        return np.array(STATUS_REASONS)[self.status]


def dh_rotations(theta: NDArray[np.float64], joints: Sequence[int]) -> NDArray[np.float64]:
    """``Rz(theta_i) Rx(alpha_i)`` of the given 0-based joints, shape (..., k, 3, 3), for
    DH angles theta of shape (..., k) (numpy form of :func:`armangle.arm.dh.dh_rotation`)."""
    idx = list(joints)
    rows = dh_rotation(np.cos(theta), np.sin(theta), DH_COS_ALPHA[idx], DH_SIN_ALPHA[idx])
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def _theta_stack(arm: SRSArm, q: ArrayLike) -> tuple[NDArray[np.float64], tuple[int, ...]]:
    q = check_joints(q)
    return np.ascontiguousarray(arm.dh_from_joints(q).reshape(-1, 7)), q.shape[:-1]


def dh_frames(arm: SRSArm, q: ArrayLike) -> NDArray[np.float64]:
    """Poses of DH frames 0..7 in DH frame 0 (the arm's DH chain), shape (..., 8, 4, 4)
    (translations [m]).

    Args:
        arm: The arm.
        q: Joint coordinates [rad], shape (..., 7).
    """
    theta, batch = _theta_stack(arm, q)
    return _core.dh_frames(theta, arm.dh_d, DH_COS_ALPHA, DH_SIN_ALPHA).reshape(batch + (8, 4, 4))


def fk(arm: SRSArm, q: ArrayLike) -> NDArray[np.float64]:
    """Forward kinematics: ``dh0_transform @ T_07 @ tool_transform``.

    Args:
        arm: The arm.
        q: Joint coordinates [rad], shape (..., 7).

    Returns:
        Tool pose in the arm's world frame, shape (..., 4, 4) (translation [m]).

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> pose = armangle.fk(arm, q)
        >>> print(pose.shape, pose[:3, 3].round(4))
        (4, 4) [0.7228 0.0044 0.5683]
        >>> print(armangle.fk(arm, np.stack([q, q])).shape)
        (2, 4, 4)
    """
    # One finite float64 vector (7,) of any strides: one native call; None for anything else.
    pose = _fk_one(arm, q)
    if pose is not None:
        return pose
    pack = arm_pack(arm)
    pose = _core.fk_single(q, pack)
    if pose is not None:
        return pose
    q = check_joints(q)
    return _core.fk_packed(q.reshape(-1, 7), pack).reshape(q.shape[:-1] + (4, 4))


def arm_angle_batch(pose_batch: tuple[int, ...], psi_shape: tuple[int, ...]) -> tuple[int, ...]:
    """The batch shape of IK at arm angles of shape ``psi_shape`` for poses of batch shape
    ``pose_batch``: numpy broadcasting, where the arm angles may not have more axes than
    the pose batch (one pose excepted, which takes arm angles of any shape).

    So N poses take () (one psi for all), (N,) (one psi per pose) or, as poses (N, 1),
    (M,) for every pose at every arm angle; arm angles (N, 1) with N poses (N,) would
    silently make N x N solutions and are refused.

    Raises:
        ShapeError: The shapes do not broadcast, or the arm angles add axes.
    """
    expected = (f"a shape broadcasting against the pose batch {pose_batch} with at most {len(pose_batch)} "
                "axes (for every pose at every arm angle, give poses of shape (N, 1, 4, 4))")
    if pose_batch and len(psi_shape) > len(pose_batch):
        raise ShapeError("arm_angle", psi_shape, expected)
    try:
        return np.broadcast_shapes(pose_batch, psi_shape)
    except ValueError:
        raise ShapeError("arm_angle", psi_shape, expected) from None


_JOINT_ARGS: weakref.WeakKeyDictionary[SRSArm, JointArgs] = weakref.WeakKeyDictionary()
#: The instance-dict entry of an arm holding the pack of its own limits (arms are immutable,
#: so it is made once, as functools.cached_property would), where the one-call native entries
#: read it (_core.ik_one, _core.fk_one); it leaves with its arm.
_PACK_ATTR = "_armangle_own_pack"


def arm_pack(arm: SRSArm, limits: JointLimits | None = None) -> NDArray[np.float64]:
    """The arm's constants and limits (default the arm's, cached per arm) packed into one
    float64 array for the one-call kernels (:func:`armangle.arm._core_args.pack_args`)."""
    own = arm.has_own_limits(limits)
    if own:
        cached = arm.__dict__.get(_PACK_ATTR)
        if cached is not None:
            return cached
    pack = pack_args(plane_args(arm), joint_args(arm, limits), np.asarray(arm.dh_d, dtype=float),
                     arm.dh0_transform, arm.tool_transform)
    if own:
        pack.setflags(write=False)
        arm.__dict__[_PACK_ATTR] = pack
    return pack
_NO_SEED = np.zeros((1, 7))


def joint_args(arm: SRSArm, limits: JointLimits | None = None) -> JointArgs:
    """The arm's joint map and limits (default the arm's, cached per arm) for the IK kernels:
    each joint's arc of DH angle starts at the smaller of ``joint_sign * lower + joint_offset``
    and ``joint_sign * upper + joint_offset`` and is ``upper - lower`` wide."""
    own = arm.has_own_limits(limits)
    if own and arm in _JOINT_ARGS:
        return _JOINT_ARGS[arm]
    if limits is None:
        limits = arm.joint_limits
    lo = arm.joint_sign * limits.lower + arm.joint_offset
    hi = arm.joint_sign * limits.upper + arm.joint_offset
    f = np.ascontiguousarray
    out = JointArgs(f(arm.joint_sign, dtype=float), f(arm.joint_offset, dtype=float),
                    f(limits.lower, dtype=float), f(limits.upper, dtype=float), np.minimum(lo, hi),
                    f(limits.upper - limits.lower, dtype=float), arm.joints_are_dh(limits))
    if own:
        _JOINT_ARGS[arm] = out
    return out


def _entries(pose_batch: tuple[int, ...], arm_angle: ArrayLike, seed: ArrayLike | None, arm: SRSArm
             ) -> tuple[tuple[int, ...], NDArray[np.int64], NDArray[np.float64], NDArray[np.float64], bool]:
    """The (pose, arm angle) entries of a call: batch shape, pose index and psi per entry,
    and the seeds' DH angles per entry."""
    psi = check_arm_angle(arm_angle)
    batch = arm_angle_batch(pose_batch, psi.shape)
    n = int(np.prod(pose_batch, dtype=np.int64))
    m = int(np.prod(batch, dtype=np.int64))
    # broadcast_to costs ~9 us a call: skipped where the shapes need none.
    if pose_batch == batch:
        idx = np.arange(n)
    elif n == 1:
        idx = np.zeros(m, dtype=np.int64)
    else:
        idx = np.ascontiguousarray(np.broadcast_to(np.arange(n).reshape(pose_batch), batch).ravel())
    psi_flat = (np.ascontiguousarray(psi.ravel()) if psi.shape == batch
                else np.ascontiguousarray(np.broadcast_to(psi, batch).ravel()))
    if seed is None:
        return batch, idx, psi_flat, _NO_SEED, False
    seed_dh = arm.dh_from_joints(check_joints(seed, "seed"))
    try:
        seeds = np.ascontiguousarray(np.broadcast_to(seed_dh, batch + (7,)).reshape(-1, 7))
    except ValueError:
        raise ShapeError("seed", seed_dh.shape, f"(..., 7) broadcasting against the batch {batch}") from None
    return batch, idx, psi_flat, seeds, True


def _solutions(q: NDArray[np.float64], status: NDArray[np.int8], within: NDArray[np.bool_],
               batch: tuple[int, ...], ng: int) -> IKSolutions:
    st = status.reshape(batch)
    valid = np.empty(batch + (ng,), dtype=np.bool_)
    valid[...] = (st == IKStatus.OK)[..., None]
    return IKSolutions(q.reshape(batch + (ng, 7)), valid, within.reshape(batch + (ng,)), st)


def ik_from_plane(arm: SRSArm, plane: ArmPlane, arm_angle: ArrayLike, gcs: Sequence[int],
                  limits: JointLimits | None = None, seed: ArrayLike | None = None,
                  threads: int | None = None) -> IKSolutions:
    """Closed-form IK of the GCs with indices ``gcs`` at arm angles broadcasting
    against the plane's batch, from a computed :class:`~armangle.arm.plane.ArmPlane`.

    The joints are the psi joints' ``atan2``/``acos`` of their coefficients at psi
    (:func:`armangle.arm.plane.joint_angles` states them), with two changes where those lose
    precision. Near sin(theta_2) = 0 (within NEAR_SINGULAR): theta_2 is ``atan2(|sin|, cos)``
    with its GC sign, from the tilt (cpp/singular.hpp), not acos(cos), which
    loses half the digits there; and theta_3 (theta_7) comes from the well-conditioned sum
    (near 0) or difference (near pi) with theta_1 (theta_5), where the atan2 of each joint
    alone divides tiny terms. Likewise for the wrist.

    Where theta_2 (theta_6) is 0 or pi (an algorithmic singular point, its singular window,
    or a degenerate side) only theta_1 + theta_3 or theta_1 - theta_3 (theta_5 +- theta_7)
    is fixed, and the split is chosen within ``limits`` when one exists: the one nearest
    ``seed`` if given; else the one continuous with the lower arm angles (theta_1 there is
    the limit from below), else with the higher, else the in-limit split nearest the one
    from below; on a degenerate side (no side to come from) the one nearest theta_1 = 0
    (theta_5 = 0), DH angles. One native kernel (``armangle._core``, cpp/ik.hpp) does all of
    this for every entry, so single and batched calls agree bit for bit.

    Args:
        arm: The arm.
        plane: :func:`armangle.arm.plane.arm_plane` of the poses.
        arm_angle: psi [rad], broadcasting against the plane's batch (:func:`arm_angle_batch`).
        gcs: Indices of the GCs into :data:`~armangle.arm.configurations.GCS`.
        limits: Joint limits of the test and of the split (default the arm's).
        seed: Joint vectors [rad] broadcasting against the batch, shape (..., 7), that
            pick the split at singular points (None: the rule above).
        threads: Threads of the native loop (None: :data:`~armangle._parallel.THREADS`), as
            :func:`ik`'s.

    Returns:
        :class:`IKSolutions` with ``q`` of shape (batch..., G, 7); ``within_limits``
        tests ``limits`` (default the arm's), which also pick each joint's 2 pi
        representative.
    """
    nt = check_threads(threads)
    batch, idx, psi, seeds, has_seed = _entries(plane.status.shape, arm_angle, seed, arm)
    g = np.array(list(gcs), dtype=np.int64)
    f = np.ascontiguousarray
    q, status, within = _core.ik_from_planes(
        f(plane.coefficients).reshape(-1, 2, 6, 2, 3), f(plane.split_coefficients).reshape(-1, 2, 6, 2, 3),
        f(plane.singular).reshape(-1, 2, 4), f(plane.degenerate).reshape(-1, 2, 2),
        f(plane.theta4).reshape(-1, 2), f(plane.status).reshape(-1), idx, psi, g,
        *joint_args(arm, limits), seeds, has_seed, nt)
    return _solutions(q, status, within, batch, len(g))


def _solve(arm: SRSArm, pose: ArrayLike, arm_angle: ArrayLike, gcs: NDArray[np.int64],
           limits: JointLimits | None, seed: ArrayLike | None, threads: int | None) -> IKSolutions:
    nt = check_threads(threads)
    pose_arr = check_pose(pose)
    batch, idx, psi, seeds, has_seed = _entries(pose_arr.shape[:-2], arm_angle, seed, arm)
    m, ng = len(psi), len(gcs)
    q, status, within = np.empty((m, ng, 7)), np.empty(m, dtype=np.int8), np.empty((m, ng), dtype=bool)
    stack, pack = pose_stack(pose_arr), arm_pack(arm, limits)
    _core.ik_packed(stack, idx, psi, gcs, pack, seeds, has_seed, q, status, within, 0, m, nt)
    if pose_arr.ndim == 2 and np.ndim(arm_angle) == 0 and status[0] != IKStatus.OK:
        raise_for_pose(pose_arr)
        raise UnreachablePoseError(float(arm_plane(arm, pose_arr).distance), arm.reach)
    window_solutions(arm, stack, idx, psi, gcs, joint_args(arm, limits), q, within)  # the elbow window
    return _solutions(q, status, within, batch, len(gcs))


_GC_ARRAYS = [np.array([k], dtype=np.int64) for k in range(8)]
_ALL_GCS = np.arange(8, dtype=np.int64)
_TRUE0: NDArray[np.bool_] = np.array(True)
_FALSE0: NDArray[np.bool_] = np.array(False)
_OK0: NDArray[np.int8] = np.array(0, dtype=np.int8)
_VALID8: NDArray[np.bool_] = np.ones(8, dtype=bool)
for _shared in (_TRUE0, _FALSE0, _OK0, _VALID8):
    _shared.setflags(write=False)

# The one-call path of ik and ik_all (without limits or seed): one float64 pose (4, 4) at one
# finite arm angle (a float or an int), the arm's own limits, one GC (q (7,)) or, with no gc
# argument, all 8 (q (8, 7)): one native call, the batch path's kernel arithmetic. _core.ik_one
# (gc a tuple of ints +-1) builds the IKSolutions, sharing read-only arrays between results
# (valid, status, within: those registered here, one per within pattern of 8 GCs); None where
# the call does not qualify (no pack cached on the arm, other argument forms, a status other
# than OK, a pose in the elbow window): the general path then takes it (it raises, or _solve
# solves the window). _core.ik_single serves other gc forms.
_core.set_one_call(IKSolutions, _TRUE0, _FALSE0, _OK0, _VALID8, _PACK_ATTR)
_ik_one, _fk_one = _core.ik_one, _core.fk_one


def ik(arm: SRSArm, pose: ArrayLike, arm_angle: ArrayLike, gc: Sequence[int] = (1, 1, 1),
       limits: JointLimits | None = None, seed: ArrayLike | None = None, threads: int | None = None
       ) -> IKSolutions:
    """Closed-form IK of one global configuration at given arm angle(s).

    Args:
        arm: The arm.
        pose: Tool pose(s) in the arm's world frame, shape (..., 4, 4) (translation [m]).
        arm_angle: psi [rad]; its shape broadcasts against the pose batch by numpy
            rules without adding axes (:func:`arm_angle_batch`), e.g. pose (4, 4) with
            psi (1000,), pose (N, 4, 4) with psi (N,), or pose (N, 1, 4, 4) with psi
            (M,) for N x M solutions.
        gc: (GC2, GC4, GC6), the signs of theta_2, theta_4, theta_6.
        limits: Limits of the ``within_limits`` test (default the arm's), which also
            bound the split at a singular arm angle.
        seed: Joints [rad] (..., 7) broadcasting against the batch: at a singular arm
            angle (theta_2 or theta_6 is 0 or pi, where only theta_1 +- theta_3 or
            theta_5 +- theta_7 is fixed), the in-limit split nearest the seed is taken
            (see :func:`ik_from_plane` for the rule without one). No effect elsewhere.
        threads: Threads the batch is split over, in the native core (None or 0:
            :data:`~armangle._parallel.THREADS`; at least ~2,000 solutions each, so small
            batches run in one). The result is the same, bit for bit, for any count.

    Returns:
        :class:`IKSolutions` with ``q`` of shape (batch..., 7).

    Raises:
        ShapeError: Wrong shapes.
        NonFiniteInputError, InvalidRotationError, UnreachablePoseError: Only for a
            single pose with a scalar arm angle; a batch reports these per pose in
            ``status``.
        InvalidArgumentError: ``threads`` not None or a whole number >= 0.

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> pose = armangle.fk(arm, q)
        >>> psi, gc = armangle.arm_angles_from_joints(arm, q)
        >>> sol = armangle.ik(arm, pose, psi, gc)
        >>> print(np.degrees(sol.q).round(3), sol.within_limits)
        [ 20.  40. -30.  80.  10. -50.  30.] True
        >>> print(armangle.ik(arm, pose, np.radians([0, 90]), gc).q.shape)
        (2, 7)
    """
    if threads is not None:
        check_threads(threads)  # raises for a bad count (one pose runs in one thread)
    if limits is None and seed is None:  # the one-call path (above)
        sol = _ik_one(arm, pose, arm_angle, gc)
        if sol is not None:
            return sol
    k = gc_index(gc)
    if limits is None and seed is None:
        one = _core.ik_single(pose, arm_angle, k, arm_pack(arm))
        if one is not None and one[1] == 0:
            return tuple.__new__(IKSolutions, (one[0], _TRUE0, one[2], _OK0))
    res = _solve(arm, pose, arm_angle, _GC_ARRAYS[k], limits, seed, threads)
    return IKSolutions(res.q[..., 0, :], res.valid[..., 0], res.within_limits[..., 0], res.status)


def ik_all(arm: SRSArm, pose: ArrayLike, arm_angle: ArrayLike,
           limits: JointLimits | None = None, seed: ArrayLike | None = None, threads: int | None = None
           ) -> IKSolutions:
    """Closed-form IK of all 8 global configurations (order of
    :data:`~armangle.arm.configurations.GCS`).

    Same arguments as :func:`ik` (``threads`` included); ``q`` has shape (batch..., 8, 7).

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> pose = armangle.fk(arm, q)
        >>> sols = armangle.ik_all(arm, pose, 0.0)
        >>> print(sols.q.shape, sols.within_limits.sum())
        (8, 7) 2
    """
    if threads is not None:
        check_threads(threads)
    if limits is None and seed is None:  # the one-call path (above ik)
        every = _ik_one(arm, pose, arm_angle)
        if every is not None:
            return every
        if _PACK_ATTR not in arm.__dict__:  # the first call with this arm: pack and retry
            arm_pack(arm)
            every = _ik_one(arm, pose, arm_angle)
            if every is not None:
                return every
    return _solve(arm, pose, arm_angle, _ALL_GCS, limits, seed, threads)


def arm_angles_from_joints(arm: SRSArm, q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """The arm angle and global configuration of joint vectors (inverse of :func:`ik`).

    psi is the rotation about the shoulder-wrist axis u that takes the reference
    shoulder rotation R_s0 of the pose (in the elbow window, of the joints' own bend:
    :mod:`armangle.arm.window`) to the joints' own R_s = R1 R2 R3: ``R(u, psi) = R_s R_s0^T``.

    Args:
        arm: The arm.
        q: Joint vectors [rad], shape (..., 7).

    Returns:
        (arm_angle, gc): psi [rad] of shape (...), and the GC as signs of
        (theta_2, theta_4, theta_6), shape (..., 3) (a zero angle counts as +).

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> psi, gc = armangle.arm_angles_from_joints(arm, q)
        >>> print(f'{np.degrees(psi):.4f}', armangle.gc_label(gc))
        -19.3742 (+,+,-)
    """
    q = check_joints(q)
    theta = arm.dh_from_joints(q)
    plane = own_planes(arm, fk(arm, q), theta[..., 3])  # in a window: at the joints' own bend
    wrapped = np.mod(theta + np.pi, 2 * np.pi) - np.pi
    gc = np.where(wrapped[..., [1, 3, 5]] < 0, -1, 1)
    r = dh_rotations(theta[..., :3], (0, 1, 2))
    rs = r[..., 0, :, :] @ r[..., 1, :, :] @ r[..., 2, :, :]
    i4 = (gc[..., 1] < 0).astype(int)
    rs0 = np.take_along_axis(plane.shoulder[..., 1, :, :] + plane.shoulder[..., 2, :, :],
                             i4[..., None, None, None], axis=-3)[..., 0, :, :]
    m = rs @ np.swapaxes(rs0, -1, -2)
    # The wrist on the shoulder (distance 0): u is the joint-1 axis, as in the plane.
    on_shoulder = (plane.distance == 0)[..., None]
    safe = np.where(on_shoulder, 1.0, plane.distance[..., None])
    u = np.where(on_shoulder, np.array([0.0, 0.0, 1.0]), plane.x_sw / safe)
    vee = np.stack([m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0],
                    m[..., 1, 0] - m[..., 0, 1]], -1)
    sin_psi = 0.5 * (vee * u).sum(axis=-1)
    cos_psi = 0.5 * (np.trace(m, axis1=-2, axis2=-1) - 1.0)
    return np.arctan2(sin_psi, cos_psi), gc
