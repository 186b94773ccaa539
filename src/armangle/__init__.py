"""armangle: exact arm-angle inverse kinematics of 7-DOF SRS arms, and the arm angle that
disturbs a free-floating satellite least.

The names here are the public API (``__all__``, docs/design.md): what a user calls and every
type those calls return. Each is imported from its module when first used, so that ``import
armangle`` loads numpy and the native core only (no CasADi, SciPy's optimizers, matplotlib,
dask or viser). The modules themselves stay importable (``from armangle import presets``;
``armangle.objectives`` registers objectives, ``armangle.internals`` is the debugging
surface); none is listed here. The 0.2 names that moved still resolve, with a
DeprecationWarning naming their new place (CHANGELOG.md), until armangle 0.4.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import TYPE_CHECKING

from armangle._deprecation import warn_renamed

if TYPE_CHECKING:
    from armangle._validation import rotation_from_matrix as rotation_from_matrix
    from armangle.arm.configurations import GCS as GCS
    from armangle.arm.configurations import gc_label as gc_label
    from armangle.arm.feasible import feasible_arm_angles as feasible_arm_angles
    from armangle.arm.feasible import feasible_arm_angles_all as feasible_arm_angles_all
    from armangle.arm.feasible import feasible_arm_angles_batch as feasible_arm_angles_batch
    from armangle.arm.feasible_results import FeasibleArmAngles as FeasibleArmAngles
    from armangle.arm.feasible_results import FeasibleBatch as FeasibleBatch
    from armangle.arm.feasible_results import FeasibleSets as FeasibleSets
    from armangle.arm.intervals import IntervalSet as IntervalSet
    from armangle.arm.kinematics import IKSolutions as IKSolutions
    from armangle.arm.kinematics import arm_angles_from_joints as arm_angles_from_joints
    from armangle.arm.kinematics import fk as fk
    from armangle.arm.kinematics import ik as ik
    from armangle.arm.kinematics import ik_all as ik_all
    from armangle.arm.limit_avoidance import limit_avoiding_arm_angle as limit_avoiding_arm_angle
    from armangle.arm.limit_avoidance import limit_avoiding_arm_angle_batch as limit_avoiding_arm_angle_batch
    from armangle.arm.nearest import NearestSolution as NearestSolution
    from armangle.arm.urdf import arm_from_urdf as arm_from_urdf
    from armangle.arm.urdf import space_robot_from_urdf as space_robot_from_urdf
    from armangle.collision.nearest_api import ik_nearest as ik_nearest
    from armangle.exceptions import ArmAngleError as ArmAngleError
    from armangle.exceptions import AttitudeBoundError as AttitudeBoundError
    from armangle.exceptions import EmptyFeasibleSetError as EmptyFeasibleSetError
    from armangle.exceptions import IKStatus as IKStatus
    from armangle.exceptions import InvalidArgumentError as InvalidArgumentError
    from armangle.exceptions import UnreachablePoseError as UnreachablePoseError
    from armangle.paths.band import FeasibleBand as FeasibleBand
    from armangle.paths.band import feasible_band as feasible_band
    from armangle.paths.plan import PathPlan as PathPlan
    from armangle.paths.plan import plan_path as plan_path
    from armangle.paths.tracking import TrackResult as TrackResult
    from armangle.paths.tracking import track as track
    from armangle.robots import JointLimits as JointLimits
    from armangle.robots import SpaceRobot as SpaceRobot
    from armangle.robots import SRSArm as SRSArm
    from armangle.search.batch import BatchSolution as BatchSolution
    from armangle.search.batch import solve_batch as solve_batch
    from armangle.search.solver import ArmAngleSolution as ArmAngleSolution
    from armangle.search.solver import attitude_feasible_arm_angles_all as attitude_feasible_arm_angles_all
    from armangle.search.solver import solve as solve
    from armangle.space.disturbance import DisturbanceCurve as DisturbanceCurve
    from armangle.space.disturbance import attitude_disturbance as attitude_disturbance
    from armangle.space.disturbance import disturbance_curve as disturbance_curve

__version__ = "0.2.0"

#: Each public name and the module that defines it.
_EXPORTS = {
    "fk": "arm.kinematics", "ik": "arm.kinematics", "ik_all": "arm.kinematics",
    "arm_angles_from_joints": "arm.kinematics", "IKSolutions": "arm.kinematics",
    "ik_nearest": "collision.nearest_api", "NearestSolution": "arm.nearest",
    "feasible_arm_angles": "arm.feasible", "feasible_arm_angles_all": "arm.feasible",
    "feasible_arm_angles_batch": "arm.feasible", "FeasibleArmAngles": "arm.feasible_results",
    "FeasibleSets": "arm.feasible_results", "FeasibleBatch": "arm.feasible_results",
    "feasible_band": "paths.band", "FeasibleBand": "paths.band",
    "limit_avoiding_arm_angle": "arm.limit_avoidance",
    "limit_avoiding_arm_angle_batch": "arm.limit_avoidance", "IntervalSet": "arm.intervals",
    "GCS": "arm.configurations", "gc_label": "arm.configurations", "SRSArm": "robots",
    "SpaceRobot": "robots", "JointLimits": "robots", "arm_from_urdf": "arm.urdf",
    "space_robot_from_urdf": "arm.urdf", "rotation_from_matrix": "_validation",
    "attitude_disturbance": "space.disturbance", "disturbance_curve": "space.disturbance",
    "DisturbanceCurve": "space.disturbance", "solve": "search.solver",
    "ArmAngleSolution": "search.solver", "attitude_feasible_arm_angles_all": "search.solver",
    "solve_batch": "search.batch", "BatchSolution": "search.batch", "plan_path": "paths.plan",
    "PathPlan": "paths.plan", "track": "paths.tracking", "TrackResult": "paths.tracking",
    "ArmAngleError": "exceptions", "InvalidArgumentError": "exceptions",
    "UnreachablePoseError": "exceptions", "EmptyFeasibleSetError": "exceptions",
    "AttitudeBoundError": "exceptions", "IKStatus": "exceptions",
}
#: The 0.2 names no longer here: (module, its name there).
_MOVED = {
    "feasible_batch": ("arm.feasible", "feasible_arm_angles_batch"),
    "limit_avoiding_arm_angles": ("arm.limit_avoidance", "limit_avoiding_arm_angle_batch"),
    "attitude_feasible_arm_angles": ("search.solver", "attitude_feasible_arm_angles_all"),
    "ArmPlane": ("arm.plane", "ArmPlane"), "dh_frames": ("arm.kinematics", "dh_frames"),
    "ipopt_full": ("space.baseline", "ipopt_full"),
    "attitude_history": ("space.disturbance", "attitude_history"),
    "AttitudeHistory": ("space.disturbance", "AttitudeHistory"),
    "TrapezoidalProfile": ("space.motion", "TrapezoidalProfile"),
    "error_quaternion": ("space.motion", "error_quaternion"),
    "gc_index": ("arm.configurations", "gc_index"), "parse_gc": ("arm.configurations", "parse_gc"),
    "PathBreak": ("paths.plan", "PathBreak"), "PathCost": ("paths.costs", "PathCost"),
    "interpolate_poses": ("paths.tracking", "interpolate_poses"),
    "InvalidArmError": ("exceptions", "InvalidArmError"),
    "InvalidInertiaError": ("exceptions", "InvalidInertiaError"),
    "InvalidMassError": ("exceptions", "InvalidMassError"),
    "InvalidPoseError": ("exceptions", "InvalidPoseError"),
    "InvalidRotationError": ("exceptions", "InvalidRotationError"),
    "MissingDependencyError": ("exceptions", "MissingDependencyError"),
    "NonFiniteInputError": ("exceptions", "NonFiniteInputError"),
    "NotSRSError": ("exceptions", "NotSRSError"), "PortInUseError": ("exceptions", "PortInUseError"),
    "ShapeError": ("exceptions", "ShapeError"), "URDFError": ("exceptions", "URDFError"),
}

__all__ = [
    "__version__", "ArmAngleError", "ArmAngleSolution", "AttitudeBoundError", "BatchSolution",
    "DisturbanceCurve", "EmptyFeasibleSetError", "FeasibleArmAngles", "FeasibleBand", "FeasibleBatch",
    "FeasibleSets", "GCS", "IKSolutions", "IKStatus", "IntervalSet", "InvalidArgumentError", "JointLimits",
    "NearestSolution", "PathPlan", "SRSArm", "SpaceRobot", "TrackResult", "UnreachablePoseError",
    "arm_angles_from_joints", "arm_from_urdf", "attitude_disturbance", "attitude_feasible_arm_angles_all",
    "disturbance_curve", "feasible_arm_angles", "feasible_arm_angles_all", "feasible_arm_angles_batch",
    "feasible_band", "fk", "gc_label", "ik", "ik_all", "ik_nearest", "limit_avoiding_arm_angle",
    "limit_avoiding_arm_angle_batch", "plan_path", "rotation_from_matrix", "solve", "solve_batch",
    "space_robot_from_urdf", "track",
]


def __getattr__(name: str) -> object:
    """A public name, imported on first use; a 0.2 name, with a DeprecationWarning; a submodule."""
    module = _EXPORTS.get(name)
    if module is not None:
        value = getattr(importlib.import_module(f".{module}", __name__), name)
        globals()[name] = value
        return value
    if name in _MOVED:
        module, new = _MOVED[name]
        warn_renamed(f"armangle.{name}", f"armangle.{new}" if new in _EXPORTS else f"armangle.{module}.{new}")
        return getattr(importlib.import_module(f".{module}", __name__), new)
    here = Path(__file__).parent
    if not name.startswith("_") and ((here / f"{name}.py").is_file() or (here / name).is_dir()):
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'armangle' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
