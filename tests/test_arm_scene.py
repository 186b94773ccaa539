"""armangle.viz.scene: the frames, elbow circles and snapping rule the viewer and the
animation draw by, checked against FK, the arm's geometry and the exact feasible sets."""

from __future__ import annotations

import numpy as np
import pytest

import armangle
from armangle import presets
from armangle.arm.configurations import GCS
from armangle.viz.scene import arm_pose_at, elbow_circles, frames_in_world, satellite_box, snap

TOL = 1e-9  # poses and lengths [m]: products of a few 4x4 matrices


def random_base(rng):
    base = np.eye(4)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    base[:3, :3] = q * np.sign(np.linalg.det(q))
    base[:3, 3] = rng.normal(size=3)
    return base


def test_frames_in_world_end_at_fk(arm) -> None:
    rng = np.random.default_rng(1)
    q = rng.uniform(arm.lower, arm.upper, size=(5, 7))
    base = random_base(rng)
    frames = frames_in_world(arm, q, base)
    assert frames.shape == (5, 8, 4, 4)
    assert np.abs(frames[:, 7] @ arm.tool_transform - base @ armangle.fk(arm, q)).max() < TOL
    assert np.abs(frames_in_world(arm, q)[:, 0] - arm.dh0_transform).max() < TOL


def test_arm_pose_at_is_ik(arm) -> None:
    rng = np.random.default_rng(2)
    q = rng.uniform(arm.lower, arm.upper)
    pose = armangle.fk(arm, q)
    psi, gc = armangle.arm_angles_from_joints(arm, q)
    shown = arm_pose_at(arm, pose, float(psi), tuple(int(g) for g in gc))
    assert np.abs(shown.q - q).max() < 1e-8 and shown.within_limits
    assert np.abs(shown.tool - pose).max() < TOL


def test_elbow_circles_lie_on_the_self_motion_circle(arm) -> None:
    rng = np.random.default_rng(3)
    pose = armangle.fk(arm, rng.uniform(arm.lower, arm.upper))
    sets = armangle.feasible_arm_angles_all(arm, pose)
    circles = elbow_circles(arm, pose, sets)
    assert set(circles) == set(GCS)
    frames = frames_in_world(arm, armangle.ik(arm, pose, 0.0).q)
    shoulder, wrist = frames[1, :3, 3], frames[5, :3, 3]
    for gc, circle in circles.items():
        assert np.abs(np.linalg.norm(circle.points - shoulder, axis=1) - arm.d_se).max() < TOL
        assert np.abs(np.linalg.norm(circle.points - wrist, axis=1) - arm.d_ew).max() < TOL
        axis = (wrist - shoulder) / np.linalg.norm(wrist - shoulder)
        assert np.linalg.norm(np.cross(circle.centre - shoulder, axis)) < TOL  # the centre is on the axis
        assert np.abs((circle.points - circle.centre) @ axis).max() < TOL  # the circle is square to it
        assert np.ptp(np.linalg.norm(circle.points - circle.centre, axis=1)) < TOL
        assert np.array_equal(circle.feasible, sets[gc].contains(circle.arm_angles))


def test_snap_keeps_feasible_choices_and_moves_the_rest() -> None:
    arm = presets.zhou2015()
    sets = armangle.feasible_arm_angles_all(arm, presets.zhou2015_target())
    fs = sets[(1, 1, 1)]
    inside = float(fs.grid(0.1)[3])
    assert snap(sets, inside, (1, 1, 1)) == (inside, (1, 1, 1))
    outside = float(fs.complement().grid(0.01)[1])
    psi, gc = snap(sets, outside, (1, 1, 1))
    assert gc == (1, 1, 1) and psi == fs.nearest(outside) and psi != outside
    emptied = dict(sets)
    emptied[(1, 1, 1)] = armangle.IntervalSet.empty()
    psi, gc = snap(emptied, inside, (1, 1, 1))
    others = [g for g in GCS if g != (1, 1, 1) and not sets[g].is_empty]
    dist = {g: abs(np.angle(np.exp(1j * (sets[g].nearest(inside) - inside)))) for g in others}
    assert gc == min(dist, key=dist.get) and psi in sets[gc]
    assert snap({g: armangle.IntervalSet.empty() for g in GCS}, 0.0, (1, 1, 1)) is None


def test_satellite_box_has_the_satellite_inertia() -> None:
    robot = presets.zhou2015_space()
    edges, axes = satellite_box(robot)
    assert np.linalg.det(axes) == pytest.approx(1.0, abs=1e-12)
    a2 = edges**2
    box = robot.satellite_mass / 12.0 * np.diag([a2[1] + a2[2], a2[0] + a2[2], a2[0] + a2[1]])
    scale = np.abs(robot.satellite_inertia).max()
    assert np.abs(axes @ box @ axes.T - robot.satellite_inertia).max() < 1e-9 * scale
