"""solve(..., collision=scene) against dense sampling of the objective with coal (the iiwa14
cases below; the space robot's disturbance case is described at its test).

iiwa14 poses with a wall beside the elbow (the poses of tests/test_collision_nearest.py);
objectives whose unconstrained best arm angle the wall removes: "joint_limits" (closed form)
and a user's callable (the Chebyshev search), |q - c|^2 with c the joints at an arm angle in
the wall. Dense sampling every 0.01 deg of every GC (armangle.ik, in-limit samples only): the
answer is free by coal and within the limits, and no sample free by coal has an objective
below the answer's by more than ``tol * L`` (L: the objective's largest slope in psi over the
samples, finite differences times 1.5; the certified sets lose at most tol = 1e-4 rad at each
boundary) plus 1e-9 (round-off of the closed form, the search's tolerance on values at an
interval's end, where these minima sit). Only samples below that bound need coal.
"""

from __future__ import annotations

import numpy as np
import pytest

import armangle
from armangle import presets
from armangle.arm.configurations import GCS
from armangle.arm.kinematics import dh_frames
from armangle.collision.free import collision_free_arm_angles
from armangle.collision.scene import obstacle_box
from armangle.exceptions import EmptyFeasibleSetError
from armangle.objectives import builtin_objective

from .collision_oracle import DENSE_STEP, coal_free_q
from .test_collision_nearest import IIWA, POSES, _scene, _within_limits

TOL = 1e-4


def _dense_check(pose, scene, objective, sol):
    assert coal_free_q(scene, sol.q[None])[0], "answer in collision by coal"
    assert _within_limits(sol.q)
    assert np.abs(armangle.fk(IIWA, sol.q) - pose).max() < 1e-9
    value = float(objective(sol.q[None])[0])
    assert abs(value - sol.objective) < 1e-9
    grid = np.arange(-np.pi, np.pi, DENSE_STEP)
    rows, slope = [], 0.0
    for g in GCS:
        q = armangle.ik(IIWA, pose, grid, g).q
        ok = _within_limits(q) & np.isfinite(q).all(axis=-1)
        f0 = objective(np.where(ok[:, None], q, 0.0))
        both = ok[1:] & ok[:-1]
        if both.any():
            slope = max(slope, float(np.abs(np.diff(f0)[both]).max()) / DENSE_STEP)
        f = np.where(ok, f0, np.inf)
        rows.append((q, f))
    bound = TOL * 1.5 * slope + 1e-9
    below = 0
    for q, f in rows:
        better = f < value - bound
        below += int(better.sum())
        if better.any():
            free = coal_free_q(scene, q[better])
            assert not free.any(), (f"a free in-limit sample has objective {f[better][free].min():.9g}, "
                                    f"below the answer {value:.9g} by more than {bound:.3g}")
    return below


@pytest.mark.parametrize("deg", POSES)
def test_solve_joint_limits_collision_free_against_dense(deg):
    q0 = np.radians(deg)
    pose = armangle.fk(IIWA, q0)
    scene = _scene(q0)
    plain = armangle.solve(IIWA, pose, objective="joint_limits")
    sol = armangle.solve(IIWA, pose, objective="joint_limits", collision=scene)
    below = _dense_check(pose, scene, builtin_objective(IIWA, "joint_limits"), sol)
    assert sol.objective >= plain.objective - 1e-12
    if not coal_free_q(scene, plain.q[None])[0]:  # the wall decides: nearer samples exist and collide
        assert below > 0 and sol.objective > plain.objective


@pytest.mark.parametrize("deg", POSES)
def test_solve_user_objective_collision_free_against_dense(deg):
    q0 = np.radians(deg)
    pose = armangle.fk(IIWA, q0)
    scene = _scene(q0)
    gc = tuple(int(s) for s in armangle.ik_nearest(IIWA, pose, q0).gc)
    free = collision_free_arm_angles(IIWA, pose, scene, gc, tol=TOL)
    lost = free.feasible.intersection(free.complement())
    lo, hi = max(lost.intervals, key=lambda r: r[1] - r[0])
    c = armangle.ik(IIWA, pose, 0.5 * (lo + hi), gc).q

    def near_wall(q):
        return np.sum((np.asarray(q) - c) ** 2, axis=-1)

    plain = armangle.solve(IIWA, pose, objective=near_wall)
    assert not coal_free_q(scene, plain.q[None])[0]
    sol = armangle.solve(IIWA, pose, objective=near_wall, collision=scene)
    below = _dense_check(pose, scene, near_wall, sol)
    assert below > 0 and sol.objective > plain.objective


def test_solve_collision_nothing_free():
    q0 = np.radians(POSES[0])
    pose = armangle.fk(IIWA, q0)
    room = _scene(q0).add(obstacle_box("room", [2.0, 2.0, 2.0], np.eye(4)))
    with pytest.raises(EmptyFeasibleSetError, match="collision"):
        armangle.solve(IIWA, pose, objective="joint_limits", collision=room)


def test_solve_disturbance_with_the_satellite_and_a_ball():
    """The zhou2015 space robot (its satellite box in the scene) and the paper's target, with
    a ball of 0.05 m at the elbow of the plain optimum: the answer is free by coal, and no
    in-limit sample of every GC every 0.1 deg that coal finds free has a disturbance below
    the answer's by more than tol * L + 1e-6 (L its slope in psi over the samples; 1e-6 for
    the search's value tolerance; the objective is CasADi's own Function of the joints, 0.1
    deg keeps it to ~30,000 evaluations)."""
    from armangle.collision.scene import scene_for
    from armangle.collision.shapes import WORLD, Body, Sphere

    robot, target, q0 = presets.zhou2015_space(), presets.zhou2015_target(), presets.zhou2015_q_start()
    arm = robot.arm
    plain = armangle.solve(robot, target, q0)
    elbow = (arm.dh0_transform @ dh_frames(arm, plain.q)[3])[:3, 3]
    scene = scene_for(robot).add(Body("ball", WORLD, Sphere(elbow, 0.05)))
    assert not coal_free_q(scene, plain.q[None])[0]
    sol = armangle.solve(robot, target, q0, collision=scene)
    assert coal_free_q(scene, sol.q[None])[0]
    assert sol.objective > plain.objective
    assert np.abs(armangle.fk(arm, sol.q) - target).max() < 1e-9
    lim = arm.joint_limits
    fun = builtin_objective(robot, "disturbance")
    grid = np.arange(-np.pi, np.pi, np.radians(0.1))
    slope, rows = 0.0, []
    for g in GCS:
        q = armangle.ik(arm, target, grid, g).q
        ok = ((q >= lim.lower) & (q <= lim.upper)).all(axis=-1) & np.isfinite(q).all(axis=-1)
        if not ok.any():
            continue
        f = np.full(len(grid), np.nan)
        f[ok] = np.array(fun.map(int(ok.sum()))(np.tile(q0, (int(ok.sum()), 1)).T, q[ok].T)).ravel()
        both = ok[1:] & ok[:-1]
        if both.any():
            slope = max(slope, float(np.abs(np.diff(f)[both]).max()) / np.radians(0.1))
        rows.append((q[ok], f[ok]))
    assert abs(float(fun(q0, sol.q)) - sol.objective) < 1e-9
    bound = TOL * 1.5 * slope + 1e-6
    below = 0
    for q, f in rows:
        better = f < sol.objective - bound
        below += int(better.sum())
        if better.any():
            assert not coal_free_q(scene, q[better]).any()
    assert below > 0
