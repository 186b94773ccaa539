r"""What a workspace map holds (:mod:`armangle.maps.store` computes and stores it): the values of
one block of positions.

A grid of tool positions (``resolution`` [m], ``bounds``; by default the
cube around the reach ball: centre at the shoulder, radius ``d_se + d_ew + d_wt`` plus the tool
offset) times a set of tool orientations (:func:`orientations`: a super-Fibonacci spiral on the
unit quaternions, a deterministic, nearly uniform set on SO(3) of any size). For every
(position, orientation) the exact feasible sets of all 8 GCs (one batched call per chunk) give

* ``families``: a bit mask of the GCs with a non-empty set (bit g for ``GCS[g]``),
* ``measure``: the total feasible measure over the GCs [rad] (0 to 16 pi),
* ``largest``: the longest feasible arc of any GC [rad] (an arc through +-pi counted whole);
* ``avoidance``: the best joint-limit avoidance of any GC, the largest value over its feasible
  set of the mean shoulder and wrist trace objective of :mod:`armangle.arm.limit_avoidance`
  (from -1 to 3; 3 is every joint of both spherical groups at mid-range), taken at the
  limit-avoiding feasible arm angle (a sinusoid in psi is largest at the feasible point
  nearest its maximizer); NaN where no GC is feasible;

and per position, over the orientations: ``reachability`` (share of orientations with some
feasible GC), ``mean_measure``, ``max_measure`` [rad], ``families_mean`` and ``max_avoidance``
(NaN where no orientation is feasible).
:func:`armangle.maps.store.disturbance_map` stores, per target, the least base disturbance of the
motion from a start (:func:`disturbance_values`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle import _core
from armangle._parallel import check_threads
from armangle.arm.configurations import GCS, gc_index
from armangle.arm.intervals import TWO_PI
from armangle.arm.limit_avoidance import avoidance_pack, limit_avoidance_coefficients, nearest_in
from armangle.collision.free import (
    collision_free_arm_angles_all,
    collision_free_batch_arrays,
    native_covering,
)
from armangle.collision.scene import CollisionScene, scene_for
from armangle.exceptions import ArmAngleError, InvalidArgumentError
from armangle.robots import SpaceRobot, SRSArm

__all__ = ["BOUND_FIELDS", "DTYPES", "FLAGS", "KINDS", "LONG_NAMES", "NAN_FILL", "NOT_COMPUTED", "UNITS",
           "block_values", "collision_block_values", "disturbance_values", "field_attrs", "map_bounds",
           "orientation_quaternions", "orientations", "position_axes"]

_PHI = np.sqrt(2.0)
_PSI = 1.533751168755204288118041  # the super-Fibonacci constant: psi^4 = psi + 4
#: Fields that are NaN, not 0, where nothing is feasible (positions out of reach included).
NAN_FILL = ("avoidance", "max_avoidance")
#: Per kind of map: its (position, orientation) fields and its per-position fields.
KINDS = {
    "capability": (("families", "measure", "largest", "avoidance"),
                   ("reachability", "mean_measure", "max_measure", "families_mean", "max_avoidance")),
    "disturbance": (("delta_q", "gc", "arm_angle", "attitude_measure"),
                    ("min_delta_q", "solved_share", "mean_attitude_measure")),
}
#: The disturbance fields that exist only in a map computed with an attitude bound.
BOUND_FIELDS = ("attitude_measure", "mean_attitude_measure")
#: Units of every field, as CF-style ``units`` ("1": dimensionless).
UNITS = {"families": "1", "measure": "rad", "largest": "rad", "reachability": "1",
         "mean_measure": "rad", "max_measure": "rad", "families_mean": "1", "avoidance": "1",
         "max_avoidance": "1", "delta_q": "1", "gc": "1", "arm_angle": "rad", "attitude_measure": "rad",
         "min_delta_q": "1", "solved_share": "1", "mean_attitude_measure": "rad"}
#: A CF-style ``long_name`` of every field.
LONG_NAMES = {
    "families": "bit mask of the feasible GCs (bit g for GCS[g])",
    "measure": "total feasible arm-angle measure over the GCs",
    "largest": "longest feasible arm-angle arc of any GC",
    "avoidance": "best joint-limit avoidance of any GC (mean trace objective, -1 to 3)",
    "reachability": "share of orientations with a feasible GC",
    "mean_measure": "mean feasible arm-angle measure over the orientations",
    "max_measure": "largest feasible arm-angle measure over the orientations",
    "families_mean": "mean number of feasible GCs over the orientations",
    "max_avoidance": "best joint-limit avoidance over the orientations (-1 to 3)",
    "delta_q": "least base disturbance |delta_q| over the GCs (vector part of the attitude error)",
    "gc": "index into GCS of the least-disturbance solution",
    "arm_angle": "arm angle of the least-disturbance solution",
    "attitude_measure": "measure of the arm angles whose |delta_q| is within the bound",
    "min_delta_q": "least base disturbance |delta_q| over the orientations",
    "solved_share": "share of orientations with a solution",
    "mean_attitude_measure": "mean attitude-feasible arm-angle measure over the orientations",
}
#: Fields not stored as float32.
DTYPES: dict[str, type[np.generic]] = {"families": np.int16, "gc": np.int8}
#: What a field reads where its block is not computed yet (a zarr fill value): NaN for the
#: float fields, an integer no computed entry takes for the others.
NOT_COMPUTED = {"families": -1, "gc": -2}
#: CF flag attributes of the integer fields (the not-computed value included).
FLAGS: dict[str, dict[str, object]] = {
    "families": {"valid_range": [0, 255], "comment": "-1: not computed yet; 0: no GC feasible"},
    "gc": {"flag_values": list(range(-2, 8)),
           "flag_meanings": "not_computed none " + " ".join(
               "gc_" + "".join("p" if s > 0 else "m" for s in g) for g in GCS)},
}


def field_attrs(name: str) -> dict[str, object]:
    """The CF-style attributes of field ``name`` (units, long_name, flags)."""
    return {"units": UNITS[name], "long_name": LONG_NAMES[name], **FLAGS.get(name, {})}


def orientation_quaternions(n: int) -> NDArray[np.float64]:
    """The unit quaternions (n, 4), (w, x, y, z), of :func:`orientations`: the super-Fibonacci
    spiral (point i at s = i + 1/2: radius sqrt(s / n) in the first plane and sqrt(1 - s / n)
    in the second, angles 2 pi s / sqrt(2) and 2 pi s / psi)."""
    if int(n) != n or n < 1:
        raise InvalidArgumentError("orientations", n, "a positive whole number")
    s = np.arange(int(n)) + 0.5
    r, big_r = np.sqrt(s / n), np.sqrt(1.0 - s / n)
    a, b = TWO_PI * s / _PHI, TWO_PI * s / _PSI
    return np.stack([r * np.sin(a), r * np.cos(a), big_r * np.sin(b), big_r * np.cos(b)], axis=-1)


def orientations(n: int) -> NDArray[np.float64]:
    """``n`` rotation matrices (n, 3, 3) nearly uniform on SO(3): those of the quaternions of
    :func:`orientation_quaternions`."""
    w, x, y, z = orientation_quaternions(n).T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def map_bounds(arm: SRSArm) -> NDArray[np.float64]:
    """The default bounds [m], shape (3, 2): the cube around the reach ball (module docstring)."""
    centre = (arm.dh0_transform @ np.array([0.0, 0.0, arm.d_bs, 1.0]))[:3]
    radius = arm.d_se + arm.d_ew + arm.d_wt + float(np.linalg.norm(arm.tool_transform[:3, 3]))
    return np.stack([centre - radius, centre + radius], axis=1)


def position_axes(resolution: float, bounds: ArrayLike) -> tuple[NDArray[np.float64], ...]:
    """Cell centres along x, y, z [m] at ``resolution`` [m] within ``bounds`` (3, 2) [m]."""
    if not (np.isfinite(resolution) and resolution > 0):
        raise InvalidArgumentError("resolution", resolution, "a positive number of metres")
    b = np.asarray(bounds, dtype=float)
    if b.shape != (3, 2) or not np.isfinite(b).all() or not (b[:, 1] > b[:, 0]).all():
        raise InvalidArgumentError("bounds", np.asarray(bounds).tolist(),
                                   "(3, 2) finite [low, high] per axis with high > low [m]")
    axes = tuple(np.arange(lo + 0.5 * resolution, hi, resolution) for lo, hi in b)
    if any(a.size == 0 for a in axes):
        raise InvalidArgumentError("bounds", b.tolist(), f"at least one cell of {resolution} m per axis")
    return axes


def block_values(arm: SRSArm, positions: NDArray[np.float64], rotations: NDArray[np.float64],
                 margin: float = 0.0, threads: int | None = None) -> dict[str, NDArray[np.float64]]:
    """The per-(position, orientation) and per-position values of positions (P, 3) [m] and
    rotations (O, 3, 3) (module docstring). Positions farther from the shoulder than the reach
    radius of :func:`map_bounds` (the triangle inequality along the chain: no orientation
    reaches them) get zeros without a feasible-set call. ``margin`` [rad] moves every joint
    limit inward first. The (position, orientation) pairs are one native loop
    (``armangle._core.capability_range``) split over ``threads`` threads (None or 0:
    :data:`~armangle._parallel.THREADS`; the same values, bit for bit, for any count);
    InvalidArgumentError for a count not None or a whole number >= 0."""
    nt = check_threads(threads)
    bounds = map_bounds(arm)
    centre, radius = bounds.mean(axis=1), 0.5 * (bounds[0, 1] - bounds[0, 0])
    inside = np.linalg.norm(positions - centre, axis=1) <= radius * (1 + 1e-12)
    if not inside.all():
        part = block_values(arm, positions[inside], rotations, margin, nt) if inside.any() else None
        out = {}
        for name in (*KINDS["capability"][0], *KINDS["capability"][1]):
            dtype = DTYPES.get(name, np.float32)
            shape = (len(positions), len(rotations)) if name in KINDS["capability"][0] else (len(positions),)
            full = np.full(shape, np.nan if name in NAN_FILL else 0, dtype=dtype)
            if part is not None:
                full[inside] = part[name]
            out[name] = full
        return out
    p, o = len(positions), len(rotations)
    poses = np.zeros((p, o, 4, 4))
    poses[..., :3, :3] = rotations[None]
    poses[..., :3, 3] = positions[:, None]
    poses[..., 3, 3] = 1.0
    n = p * o
    count, measure8, largest8, value = (np.empty((n, 8), dtype=np.int64), np.empty((n, 8)), np.empty((n, 8)),
                                        np.empty((n, 8)))
    pack = avoidance_pack(arm, arm.joint_limits.inward(margin) if margin else None)
    stack = np.ascontiguousarray(poses.reshape(n, 4, 4))
    _core.capability_range(stack, pack, count, measure8, largest8, value, nt)
    feasible = (count > 0).reshape(p, o, 8)
    measure = measure8.sum(axis=1).reshape(p, o)
    largest = largest8.max(axis=1).reshape(p, o)
    best = np.where(feasible, value.reshape(p, o, 8), -np.inf).max(axis=-1)  # (P, O)
    avoidance = np.where(np.isfinite(best), best, np.nan)
    families = (feasible * (1 << np.arange(8))).sum(axis=-1).astype(DTYPES["families"])
    any_gc: NDArray[np.bool_] = np.asarray(feasible.any(axis=-1))
    best_pos = np.where(any_gc, best, -np.inf).max(axis=1)
    return {"families": families, "measure": measure.astype(np.float32),
            "largest": largest.astype(np.float32),
            "reachability": any_gc.mean(axis=1).astype(np.float32),
            "mean_measure": measure.mean(axis=1).astype(np.float32),
            "max_measure": measure.max(axis=1).astype(np.float32),
            "families_mean": feasible.sum(axis=-1).mean(axis=1).astype(np.float32),
            "avoidance": avoidance.astype(np.float32),
            "max_avoidance": np.where(np.isfinite(best_pos), best_pos, np.nan).astype(np.float32)}


def _free_scene(arm: SRSArm) -> CollisionScene:
    scene = _SCENES.get(arm)
    if scene is None:
        scene = _SCENES[arm] = scene_for(arm)
    return scene


#: The presets' capsule scene per arm (built once per process).
_SCENES: dict[SRSArm, CollisionScene] = {}


def collision_block_values(arm: SRSArm, positions: NDArray[np.float64], rotations: NDArray[np.float64],
                           margin: float = 0.0, clearance: float = 0.0, scene: CollisionScene | None = None,
                           tol: float = 1e-4, threads: int | None = None) -> dict[str, NDArray[np.float64]]:
    """:func:`block_values` counting only collision-free solutions: every value is taken over
    the certified collision-free sets (:func:`armangle.collision.free.collision_free_arm_angles_all`
    with ``clearance`` [m] and ``tol`` [rad]) of ``scene`` (default the arm's capsules,
    :func:`armangle.collision.scene.scene_for`) in place of the feasible sets; the avoidance
    at the free arm angle nearest the sinusoid's maximizer, as there. Poses with no feasible
    GC are not asked (their values stay those of :func:`block_values`). The sets of all the
    block's poses are one native call (:func:`armangle.collision.free.collision_free_batch_arrays`,
    split over ``threads`` threads) unless the scene has convex pairs the core cannot take."""
    plain = block_values(arm, positions, rotations, margin, 1)
    sc = _free_scene(arm) if scene is None else scene
    limits = arm.joint_limits.inward(margin) if margin else None
    p, o = len(positions), len(rotations)
    ii, jj = np.nonzero(plain["families"] != 0)
    poses = np.zeros((len(ii), 4, 4))
    poses[:, :3, :3], poses[:, :3, 3], poses[:, 3, 3] = rotations[jj], positions[ii], 1.0
    if native_covering(sc):
        free, count, _ = collision_free_batch_arrays(arm, poses, sc, clearance, tol, limits, threads)
    else:
        rows = [collision_free_arm_angles_all(arm, pose, sc, clearance, tol, limits) for pose in poses]
        width = max([1] + [len(s.intervals) for r in rows for s in r.values()])
        free, count = np.full((len(poses), 8, width, 2), np.nan), np.zeros((len(poses), 8), dtype=np.int64)
        for n, r in enumerate(rows):
            for g, gc in enumerate(GCS):
                count[n, g] = len(r[gc].intervals)
                free[n, g, :count[n, g]] = r[gc].intervals
    length = free[..., 1] - free[..., 0]  # (n, 8, W), NaN past the count
    measure8 = np.where(np.isnan(length), 0.0, length).sum(axis=-1)
    # an arc through pi (first piece from -pi, last to pi) is one arc
    last = np.take_along_axis(free, np.maximum(count - 1, 0)[..., None, None], axis=2)[:, :, 0]
    wraps = (count >= 2) & (free[:, :, 0, 0] == -np.pi) & (last[..., 1] == np.pi)
    through = free[:, :, 0, 1] - last[..., 0] + TWO_PI
    arcs = np.where(np.isnan(length), -np.inf, length)
    width = free.shape[2]
    first_last = (np.arange(width) == 0) | (np.arange(width)[None, None] == (count - 1)[..., None])
    arcs = np.where(wraps[..., None] & first_last, -np.inf, arcs)
    largest8 = np.maximum(arcs.max(axis=-1), np.where(wraps, through, -np.inf))
    if len(poses):
        coef = limit_avoidance_coefficients(arm, poses)
        a, b, c = coef[..., 0], coef[..., 1], coef[..., 2]
        psi = nearest_in(free, np.arctan2(a, b))
        value = a * np.sin(psi) + b * np.cos(psi) + c
    else:  # no pose of the block reaches a feasible GC
        value = np.zeros((0, 8))
    ok = count > 0
    feasible = np.zeros((p, o, 8), dtype=bool)
    measure, largest, best = np.zeros((p, o)), np.zeros((p, o)), np.full((p, o), -np.inf)
    feasible[ii, jj] = ok
    total = np.zeros(len(poses))
    for g in range(8):  # GC by GC, as the sets' measures add up
        total = total + np.where(ok[:, g], measure8[:, g], 0.0)
    measure[ii, jj] = total
    largest[ii, jj] = np.where(ok, largest8, 0.0).max(axis=-1, initial=0.0)
    best[ii, jj] = np.where(ok, value, -np.inf).max(axis=-1, initial=-np.inf)
    any_gc: NDArray[np.bool_] = np.asarray(feasible.any(axis=-1))
    best_pos = best.max(axis=1)
    return {"families": (feasible * (1 << np.arange(8))).sum(axis=-1).astype(DTYPES["families"]),
            "measure": measure.astype(np.float32), "largest": largest.astype(np.float32),
            "reachability": any_gc.mean(axis=1).astype(np.float32),
            "mean_measure": measure.mean(axis=1).astype(np.float32),
            "max_measure": measure.max(axis=1).astype(np.float32),
            "families_mean": feasible.sum(axis=-1).mean(axis=1).astype(np.float32),
            "avoidance": np.where(np.isfinite(best), best, np.nan).astype(np.float32),
            "max_avoidance": np.where(np.isfinite(best_pos), best_pos, np.nan).astype(np.float32)}


def disturbance_values(robot: SpaceRobot, positions: NDArray[np.float64], rotations: NDArray[np.float64],
                       q_start: NDArray[np.float64], bound: float | None,
                       objective: str = "disturbance") -> dict[str, NDArray[np.float64]]:
    """Per (position, orientation): the least |delta_q| from ``q_start`` over all GCs
    (:func:`armangle.solve`; with another registered ``objective``, the least value of that),
    its GC and arm angle, and with a ``bound`` the measure of the arm angles whose |delta_q| is
    within it (without one NaN, and the map stores neither attitude field); per position the
    least |delta_q|, the share of
    orientations solved and the mean attitude-feasible measure. One solve per pair (a few
    milliseconds each), so the loop over the block's pairs is not the cost."""
    from armangle.search.solver import attitude_feasible_arm_angles_all, solve

    p, o = len(positions), len(rotations)
    dq = np.full((p, o), np.nan)
    gc = np.full((p, o), -1, dtype=np.int8)
    psi = np.full((p, o), np.nan)
    att = np.zeros((p, o)) if bound is not None else np.full((p, o), np.nan)  # NaN: not computed
    for i in range(p):
        for j in range(o):
            pose = np.eye(4)
            pose[:3, :3], pose[:3, 3] = rotations[j], positions[i]
            try:
                sol = solve(robot, pose, q_start, objective)
            except ArmAngleError:  # no feasible GC, out of reach, or an attitude bound unmet
                continue
            dq[i, j], gc[i, j], psi[i, j] = sol.objective, gc_index(sol.gc), sol.arm_angle
            if bound is not None:
                sets = attitude_feasible_arm_angles_all(robot, pose, q_start, bound)
                att[i, j] = sum(s.measure for s in sets.values())
    solved = np.isfinite(dq)
    least = np.where(solved.any(axis=1), np.where(solved, dq, np.inf).min(axis=1), np.nan)
    return {"delta_q": dq.astype(np.float32), "gc": gc, "arm_angle": psi.astype(np.float32),
            "attitude_measure": att.astype(np.float32), "min_delta_q": least.astype(np.float32),
            "solved_share": solved.mean(axis=1).astype(np.float32),
            "mean_attitude_measure": att.mean(axis=1).astype(np.float32)}
