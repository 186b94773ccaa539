"""The independent check of the collision-free sets: dense sampling of the arm angle with
coal's own collision and distance queries on coal shapes built from the scene's bodies.

Shared with the certificate only the kinematics (armangle.ik, armangle.dh_frames) and the
scene's definition (its bodies and checked pairs); the distances are coal's (GJK/EPA on its
own capsule and box primitives), and nothing of the speed bounds is used.
"""

from __future__ import annotations

import coal
import numpy as np

import armangle
from armangle.arm.intervals import wrap_angle
from armangle.arm.kinematics import dh_frames
from armangle.collision.shapes import WORLD, Box, Capsule, Convex

#: Dense step of the arm angle: 0.01 deg (36,000 samples over a full turn).
DENSE_STEP = np.radians(0.01)


def coal_shape(shape):
    """(coal geometry, its pose in the body's frame) of one of our shapes (a Convex: its own
    coal geometry, e.g. a mesh's convex hull)."""
    if isinstance(shape, Convex):
        return shape.geometry, np.array(shape.pose)
    if isinstance(shape, Box):
        return coal.Box(*(2.0 * shape.half)), np.array(shape.pose)
    assert isinstance(shape, Capsule)
    a, b = shape.a, shape.b
    axis = b - a
    length = float(np.linalg.norm(axis))
    pose = np.eye(4)
    pose[:3, 3] = 0.5 * (a + b)
    if length > 0:
        z = axis / length
        x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
        x /= np.linalg.norm(x)
        pose[:3, :3] = np.stack([x, np.cross(z, x), z], axis=1)
        return coal.Capsule(shape.radius, length), pose
    return coal.Sphere(shape.radius), pose


def dense_free(scene, pose, gc, psi, clearance=0.0):
    """Whether each arm angle of ``psi`` is collision-free by coal (every checked pair at least
    ``clearance`` apart; touching counts as a collision at clearance 0), shape psi.shape."""
    return coal_free_q(scene, armangle.ik(scene.arm, pose, psi, gc).q, clearance)


def coal_free_q(scene, q, clearance=0.0):
    """Whether each joint vector of ``q`` (n, 7) is collision-free by coal, shape (n,)."""
    arm = scene.arm
    frames = arm.dh0_transform @ dh_frames(arm, q)
    geoms = [coal_shape(b.shape) for b in scene.bodies]
    free = np.ones(len(q), dtype=bool)
    req = coal.CollisionRequest()
    req.security_margin = clearance
    used = sorted({k for pair in scene.pairs for k in pair})
    for n in range(len(q)):
        tf = {}
        for k in used:
            b = scene.bodies[k]
            m = (np.eye(4) if b.frame == WORLD else frames[n, b.frame]) @ geoms[k][1]
            tf[k] = coal.Transform3s(m[:3, :3], m[:3, 3])
        for i, j in scene.pairs:
            if coal.collide(geoms[i][0], tf[i], geoms[j][0], tf[j], req, coal.CollisionResult()):
                free[n] = False
                break
    return free


def check_against_dense(scene, pose, gc, result, clearance=0.0, step=DENSE_STEP):
    """Dense sampling of the GC's feasible set at ``step``: no sample reported free is in
    collision by coal, and every truly free sample the result leaves out lies within
    ``tol + step`` of a dense transition or of the feasible set's boundary. Returns
    (samples, samples in collision)."""
    feasible = result.feasible
    grid = np.arange(-np.pi, np.pi, step)
    inside = feasible.contains(grid, tol=0.0)
    psi = grid[inside]
    if not len(psi):
        assert result.is_empty
        return 0, 0
    truth = dense_free(scene, pose, gc, psi, clearance)
    reported = result.contains(psi, tol=0.0)
    wrong = psi[reported & ~truth]
    assert not len(wrong), f"reported free but in collision by coal at psi (deg) {np.degrees(wrong[:5])}"
    # events: dense transitions (midway between samples), the feasible boundaries and excluded points
    change = np.flatnonzero(truth[1:] != truth[:-1])
    events = np.concatenate([0.5 * (psi[change] + psi[change + 1]), feasible.intervals.ravel(),
                             feasible.excluded])
    missed = psi[truth & ~reported]
    if len(missed):
        gap = np.abs(wrap_angle(missed[:, None] - events[None, :])).min(axis=1)
        worst = gap.max()
        assert worst <= result.tol + step + 1e-9, (
            f"free by coal at psi {np.degrees(missed[gap.argmax()]):.4f} deg, {np.degrees(worst):.4f} deg "
            f"from any transition, beyond tol + step")
    return len(psi), int((~truth).sum())
