"""``armangle.ik_nearest``: :func:`armangle.arm.nearest.ik_nearest` with ``collision=``.

The arm layer knows no scene (tests/test_architecture.py), so the name the package exports is
this function: without a scene it is the arm layer's search, unchanged; with one it answers
each pose by :func:`armangle.collision.nearest.ik_nearest_collision_free` (certified over the
collision-free sets), a batch pose by pose with a status per pose as the plain search has.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from armangle._validation import check_joints, check_pose
from armangle.arm import nearest as plain
from armangle.arm.nearest import DEFAULT_GAP, NearestSolution
from armangle.arm.plane import arm_plane
from armangle.collision.nearest import ik_nearest_collision_free
from armangle.collision.scene import CollisionScene
from armangle.exceptions import EmptyFeasibleSetError, IKStatus, ShapeError
from armangle.robots import JointLimits, SRSArm

__all__ = ["ik_nearest"]


def ik_nearest(arm: SRSArm, pose: ArrayLike, q_seed: ArrayLike, max_distance: ArrayLike | None = None,
               limits: JointLimits | None = None, gap: float = DEFAULT_GAP, *,
               collision: CollisionScene | None = None, clearance: float = 0.0,
               tol: float = 1e-4) -> NearestSolution:
    """The in-limit solution of each pose nearest its seed, certified, and with ``collision=``
    the collision-free one.

    Without ``collision`` this is :func:`armangle.arm.nearest.ik_nearest` (arguments, result,
    certificate and errors as there). With a scene, each pose's answer is
    :func:`armangle.collision.nearest.ik_nearest_collision_free`'s: collision-free (every
    checked pair at least ``clearance`` [m] apart), within the limits, its ``gap`` bounding
    its distance less the least over the certified collision-free sets (boundaries within
    ``tol`` [rad] of the true ones); ``max_distance`` (one number, Euclidean) is applied to it.
    A batch is answered pose by pose (each pose's covering is milliseconds of native work);
    a pose with no answer gets ``found`` False and its status instead of an exception.

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> from armangle.collision import scene_for
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> near = armangle.ik_nearest(arm, armangle.fk(arm, q), q + 0.05, collision=scene_for(arm))
        >>> print(bool(near.found), f'{float(near.distance):.6f}')
        True 0.130110
    """
    if collision is None:
        return plain.ik_nearest(arm, pose, q_seed, max_distance, limits, gap)
    pose_arr, seed = check_pose(pose), check_joints(q_seed, "q_seed")
    try:
        batch = np.broadcast_shapes(pose_arr.shape[:-2], seed.shape[:-1])
    except ValueError:
        raise ShapeError("q_seed", seed.shape,
                         f"(..., 7) broadcasting against the poses {pose_arr.shape[:-2]}") from None
    limit = None if max_distance is None else float(np.asarray(max_distance, dtype=float))
    if not batch:
        out = ik_nearest_collision_free(arm, pose_arr, seed, collision, clearance, tol, limits, gap)
        if limit is not None and float(out.distance) > limit:
            raise EmptyFeasibleSetError([], [], f"the nearest collision-free solution is "
                                        f"{float(out.distance):.6g} rad away, beyond max_distance {limit:g}")
        return out
    poses = np.broadcast_to(pose_arr, batch + (4, 4)).reshape(-1, 4, 4)
    seeds = np.broadcast_to(seed, batch + (7,)).reshape(-1, 7)
    n = len(poses)
    q, gc = np.full((n, 7), np.nan), np.zeros((n, 3), np.int64)
    psi, dist, gaps = np.full(n, np.nan), np.full(n, np.inf), np.full(n, np.inf)
    found = np.zeros(n, bool)
    status = np.asarray(arm_plane(arm, poses).status, dtype=np.int8).reshape(n)  # as the plain batch's
    for i in np.flatnonzero(status == IKStatus.OK):
        try:
            one = ik_nearest_collision_free(arm, poses[i], seeds[i], collision, clearance, tol, limits, gap)
        except EmptyFeasibleSetError:
            continue  # reachable, but nothing in the limits is free: found stays False
        if limit is not None and float(one.distance) > limit:
            continue
        q[i], gc[i], psi[i], dist[i], gaps[i] = one.q, one.gc, one.arm_angle, one.distance, one.gap
        found[i] = True
    return NearestSolution(q.reshape(batch + (7,)), gc.reshape(batch + (3,)), psi.reshape(batch),
                           dist.reshape(batch), found.reshape(batch), status.reshape(batch),
                           gaps.reshape(batch))
