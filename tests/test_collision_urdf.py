"""A collision scene from a URDF's <collision> elements, against pinocchio and coal.

* pybullet_data's kuka_iiwa/model.urdf (8 STL meshes): every body's world pose through our
  DH frames equals pinocchio's own geometry placement (updateGeometryPlacements) at random
  configurations to 1e-9 m; the collision-free set of one pose's GC agrees with dense
  sampling every 0.01 deg of coal's collide on the same convex hulls
  (tests/collision_oracle.py), and no arm angle reported free is in collision for the meshes
  themselves (pinocchio's BVH models, sampled every 0.1 deg: a hull contains its mesh).
* A URDF written here (the iiwa14 preset's chain) with a box, a cylinder, a sphere and a mesh:
  the shapes map to our Box / Capsule / Convex with the placements pinocchio gives; bad
  input (a missing mesh, a negative or non-finite size) raises URDFError naming the link.
"""

from __future__ import annotations

import os
import re

import coal
import numpy as np
import pytest

import armangle
from armangle import presets
from armangle.arm.kinematics import dh_frames
from armangle.bench.dh_urdf import write_urdf
from armangle.collision.free import collision_free_arm_angles
from armangle.collision.shapes import Box, Capsule, Convex
from armangle.collision.urdf import urdf_scene
from armangle.exceptions import InvalidArgumentError, URDFError

from .collision_oracle import check_against_dense

pin = pytest.importorskip("pinocchio", reason="pinocchio reads the URDF's collision geometry")
pybullet_data = pytest.importorskip("pybullet_data", reason="pybullet provides kuka_iiwa/model.urdf")
KUKA = os.path.join(pybullet_data.getDataPath(), "kuka_iiwa", "model.urdf")


def _pinocchio_placements(path, q):
    model = pin.buildModelFromUrdf(path)
    geoms = pin.buildGeomFromUrdf(model, path, pin.GeometryType.COLLISION,
                                  package_dirs=[os.path.dirname(path)])
    data, gdata = model.createData(), geoms.createData()
    pin.updateGeometryPlacements(model, data, geoms, gdata, q)
    return geoms, [m.homogeneous for m in gdata.oMg]


def _our_placements(scene, q):
    frames = scene.arm.dh0_transform @ dh_frames(scene.arm, q)
    return [frames[b.frame] @ (b.shape.pose if not isinstance(b.shape, Capsule) else np.eye(4))
            for b in scene.bodies]


@pytest.fixture(scope="module")
def kuka():
    return urdf_scene(KUKA)


def test_kuka_bodies_follow_pinocchio(kuka):
    assert len(kuka.bodies) == 8 and all(isinstance(b.shape, Convex) for b in kuka.bodies)
    assert [b.frame for b in kuka.bodies] == list(range(8))
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(kuka.arm.lower, kuka.arm.upper)
        _, theirs = _pinocchio_placements(KUKA, q)
        for mine, ref in zip(_our_placements(kuka, q), theirs, strict=True):
            assert np.abs(mine - ref).max() < 1e-9


def test_kuka_collision_free_set_against_dense_coal(kuka):
    q = np.radians([10, 50, 0, -80, 0, 40, 0])
    pose = armangle.fk(kuka.arm, q)
    gc = tuple(int(s) for s in armangle.ik_nearest(kuka.arm, pose, q).gc)
    free = collision_free_arm_angles(kuka.arm, pose, kuka, gc)
    assert 0 < free.measure < free.feasible.measure  # the meshes cut the set
    samples, colliding = check_against_dense(kuka, pose, gc, free)
    assert samples > 10_000 and colliding > 0
    # the meshes themselves (pinocchio's BVH models) at the reported free arm angles
    geoms, _ = _pinocchio_placements(KUKA, q)
    model = pin.buildModelFromUrdf(KUKA)
    data = model.createData()
    for psi in free.grid(np.radians(0.1)):
        qs = armangle.ik(kuka.arm, pose, psi, gc).q
        gdata = geoms.createData()
        pin.updateGeometryPlacements(model, data, geoms, gdata, qs)
        for i, j in kuka.pairs:
            req, res = coal.CollisionRequest(), coal.CollisionResult()
            hit = coal.collide(geoms.geometryObjects[i].geometry, coal.Transform3s(gdata.oMg[i]),
                               geoms.geometryObjects[j].geometry, coal.Transform3s(gdata.oMg[j]), req, res)
            assert not hit, (np.degrees(psi), kuka.bodies[i].name, kuka.bodies[j].name)


def _urdf_with(tmp_path, elements):
    """The iiwa14 preset's URDF with <collision> elements: {link: geometry xml}."""
    path = write_urdf(presets.iiwa14(), tmp_path / "iiwa.urdf")
    text = path.read_text()
    for link, geometry in elements.items():
        col = (f'<collision><origin xyz="0.01 0.02 0.03" rpy="0.1 0.2 0.3"/><geometry>{geometry}</geometry>'
               '</collision>')
        text, n = re.subn(f'<link name="{link}">', f'<link name="{link}">{col}', text)
        assert n == 1
    path.write_text(text)
    return str(path)


def test_primitives_and_a_mesh(tmp_path):
    mesh = os.path.join(pybullet_data.getDataPath(), "kuka_iiwa", "meshes", "link_4.stl")
    path = _urdf_with(tmp_path, {"base_link": '<box size="0.2 0.3 0.1"/>',
                                 "link_3": '<cylinder radius="0.05" length="0.3"/>',
                                 "link_5": '<sphere radius="0.06"/>',
                                 "link_4": f'<mesh filename="{mesh}" scale="0.5 0.5 0.5"/>'})
    scene = urdf_scene(path)
    kinds = {b.name.rsplit("_", 1)[0]: (b.frame, type(b.shape)) for b in scene.bodies}
    assert kinds == {"base_link": (0, Box), "link_3": (3, Convex), "link_5": (5, Capsule),
                     "link_4": (4, Convex)}
    sphere = next(b for b in scene.bodies if b.name.startswith("link_5")).shape
    assert sphere.radius == 0.06 and np.array_equal(sphere.a, sphere.b)
    q = np.radians([20, 40, -30, 80, 10, -50, 30])
    _, theirs = _pinocchio_placements(path, q)
    frames = scene.arm.dh0_transform @ dh_frames(scene.arm, q)
    for b, ref in zip(scene.bodies, theirs, strict=True):
        if isinstance(b.shape, Capsule):
            centre = frames[b.frame][:3, :3] @ b.shape.a + frames[b.frame][:3, 3]
            assert np.abs(centre - ref[:3, 3]).max() < 1e-9
        else:
            assert np.abs(frames[b.frame] @ b.shape.pose - ref).max() < 1e-9
    # the scaled mesh's hull is half the unscaled one's size
    hull = next(b for b in scene.bodies if b.name.startswith("link_4")).shape
    full = urdf_scene(KUKA).bodies[4].shape
    assert np.allclose(np.ptp(hull.corners, axis=0), 0.5 * np.ptp(full.corners, axis=0), rtol=1e-6)


@pytest.mark.parametrize("geometry, message", [
    ('<mesh filename="nowhere/link.stl"/>', "mesh file 'nowhere/link.stl' not found"),
    ('<box size="0.1 -0.2 0.1"/>', "box size"),
    ('<cylinder radius="nan" length="0.2"/>', "cylinder radius"),
    ('<sphere radius="0"/>', "sphere radius"),
    ('<capsule radius="0.05" length="0.3"/>', "<capsule> is not a URDF geometry"),
    ('<cylinder radius="0.1" length="inf"/>', "cylinder length"),
])
def test_bad_collision_input_names_the_link(tmp_path, geometry, message):
    path = _urdf_with(tmp_path, {"link_2": geometry})
    with pytest.raises(URDFError, match=f"link 'link_2'.*{re.escape(message)}"):
        urdf_scene(path)


def test_a_scene_for_another_arm(tmp_path):
    path = _urdf_with(tmp_path, {"link_2": '<sphere radius="0.05"/>'})
    with pytest.raises(InvalidArgumentError, match="arm"):
        urdf_scene(path, arm=presets.zhou2015_space().arm)
