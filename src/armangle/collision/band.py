"""Collision-free bands and paths: the certified collision-free sets of every pose of a path
(:func:`collision_free_band`) in place of its feasible sets, for
:func:`armangle.paths.plan.plan_path` and :func:`armangle.paths.tracking.track`, and the check
of the steps between consecutive joint vectors (:func:`first_colliding_step`) with
:func:`armangle.collision.segment.segment_collision_free`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from armangle.arm.configurations import GCS
from armangle.arm.intervals import IntervalSet
from armangle.collision.free import collision_free_arm_angles_all
from armangle.collision.scene import CollisionScene
from armangle.collision.segment import segment_collision_free
from armangle.paths.band import FeasibleBand
from armangle.robots import JointLimits, SRSArm

__all__ = ["collision_free_band", "first_colliding_step"]


def collision_free_band(arm: SRSArm, band: FeasibleBand, scene: CollisionScene, clearance: float = 0.0,
                        tol: float = 1e-4, limits: JointLimits | None = None) -> FeasibleBand:
    """``band`` with each reachable pose's sets replaced by their certified collision-free
    part (:func:`armangle.collision.free.collision_free_arm_angles_all`, intersected with the
    band's own sets, which may keep a singularity margin); the result is ``restricted``."""
    sets = band.sets
    n = len(band)
    free_sets: list[list[NDArray[np.float64]]] = []
    for k in range(n):
        row = [np.zeros((0, 2)) for _ in range(8)]
        if band.reachable[k] and (sets.count[k] > 0).any():
            free = collision_free_arm_angles_all(arm, band.poses[k], scene, clearance, tol, limits)
            for g, gc in enumerate(GCS):
                own = IntervalSet(sets.intervals[k, g, : int(sets.count[k, g])])
                row[g] = (IntervalSet(free[gc].intervals) & own).intervals
        free_sets.append(row)
    width = max([1] + [len(iv) for row in free_sets for iv in row])
    intervals = np.full((n, 8, width, 2), np.nan)
    count = np.zeros((n, 8), dtype=sets.count.dtype)
    binding = np.zeros((n, 8, width, 2), dtype=sets.binding.dtype)
    for k, row in enumerate(free_sets):
        for g, iv in enumerate(row):
            intervals[k, g, : len(iv)] = iv
            count[k, g] = len(iv)
    new = sets._replace(intervals=intervals, count=count, binding=binding)
    return FeasibleBand(band.poses, band.plane, new, band.near_arm_angle, band.near_angle, True)


def first_colliding_step(arm: SRSArm, q_start: NDArray[np.float64], q: NDArray[np.float64],
                         scene: CollisionScene, clearance: float = 0.0) -> tuple[int, str] | None:
    """The first pose k whose step from the joints before it (``q_start`` for k = 0) along the
    straight joint segment is not certified free, with the reason as text; None when all are."""
    prev = q_start
    for k, qk in enumerate(q):
        check = segment_collision_free(arm, prev, qk, scene, clearance)
        if not check:
            return k, (f"pose {k}: the joint segment into it is not certified collision-free (least pair "
                       f"distance found {check.least_distance:.4g} m past the clearance, "
                       f"{check.evaluations} configurations checked)")
        prev = qk
    return None
