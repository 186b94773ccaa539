"""Collision-free arm angles: collision scenes (the arm's capsules or a URDF's geometry, the
satellite's body, obstacles), closed-form distances, speed bounds in the arm angle and the
certified collision-free sets (docs/collision.md).

The names a user needs are here (``from armangle.collision import collision_free_arm_angles_all,
scene_for``); they are not in ``armangle``'s own short list, which this namespace extends.
"""

from armangle.collision.free import (
           CollisionFreeArmAngles,
           collision_free_arm_angles,
           collision_free_arm_angles_all,
)
from armangle.collision.nearest import ik_nearest_collision_free
from armangle.collision.scene import CollisionScene, arm_capsules, obstacle_box, satellite_body, scene_for
from armangle.collision.shapes import WORLD, Body, Box, Capsule, Convex, Sphere
from armangle.collision.urdf import urdf_scene

__all__ = ["WORLD", "Body", "Box", "Capsule", "CollisionFreeArmAngles", "CollisionScene", "Convex", "Sphere",
           "arm_capsules", "collision_free_arm_angles", "collision_free_arm_angles_all",
           "ik_nearest_collision_free", "obstacle_box", "satellite_body", "scene_for", "urdf_scene"]
