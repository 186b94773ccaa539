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

from .deprecation import warn_renamed

if TYPE_CHECKING:
    from .band import FeasibleBand as FeasibleBand
    from .band import feasible_band as feasible_band
    from .batch import BatchSolution as BatchSolution
    from .batch import solve_batch as solve_batch
    from .configurations import GCS as GCS
    from .configurations import gc_label as gc_label
    from .disturbance import DisturbanceCurve as DisturbanceCurve
    from .disturbance import attitude_disturbance as attitude_disturbance
    from .disturbance import disturbance_curve as disturbance_curve
    from .exceptions import ArmAngleError as ArmAngleError
    from .exceptions import AttitudeBoundError as AttitudeBoundError
    from .exceptions import EmptyFeasibleSetError as EmptyFeasibleSetError
    from .exceptions import IKStatus as IKStatus
    from .exceptions import InvalidArgumentError as InvalidArgumentError
    from .exceptions import UnreachablePoseError as UnreachablePoseError
    from .feasible import feasible_arm_angles as feasible_arm_angles
    from .feasible import feasible_arm_angles_all as feasible_arm_angles_all
    from .feasible import feasible_arm_angles_batch as feasible_arm_angles_batch
    from .feasible_results import FeasibleArmAngles as FeasibleArmAngles
    from .feasible_results import FeasibleBatch as FeasibleBatch
    from .feasible_results import FeasibleSets as FeasibleSets
    from .intervals import IntervalSet as IntervalSet
    from .kinematics import IKSolutions as IKSolutions
    from .kinematics import arm_angles_from_joints as arm_angles_from_joints
    from .kinematics import fk as fk
    from .kinematics import ik as ik
    from .kinematics import ik_all as ik_all
    from .limit_avoidance import limit_avoiding_arm_angle as limit_avoiding_arm_angle
    from .limit_avoidance import limit_avoiding_arm_angle_batch as limit_avoiding_arm_angle_batch
    from .nearest import NearestSolution as NearestSolution
    from .nearest import ik_nearest as ik_nearest
    from .paths import PathPlan as PathPlan
    from .paths import plan_path as plan_path
    from .robots import JointLimits as JointLimits
    from .robots import SpaceRobot as SpaceRobot
    from .robots import SRSArm as SRSArm
    from .solver import ArmAngleSolution as ArmAngleSolution
    from .solver import attitude_feasible_arm_angles_all as attitude_feasible_arm_angles_all
    from .solver import solve as solve
    from .tracking import TrackResult as TrackResult
    from .tracking import track as track
    from .urdf import arm_from_urdf as arm_from_urdf
    from .urdf import space_robot_from_urdf as space_robot_from_urdf
    from .validation import rotation_from_matrix as rotation_from_matrix

__version__ = "0.2.0"

#: Each public name and the module that defines it.
_EXPORTS = {
    "fk": "kinematics", "ik": "kinematics", "ik_all": "kinematics", "arm_angles_from_joints": "kinematics",
    "IKSolutions": "kinematics", "ik_nearest": "nearest", "NearestSolution": "nearest",
    "feasible_arm_angles": "feasible", "feasible_arm_angles_all": "feasible",
    "feasible_arm_angles_batch": "feasible", "FeasibleArmAngles": "feasible_results",
    "FeasibleSets": "feasible_results", "FeasibleBatch": "feasible_results", "feasible_band": "band",
    "FeasibleBand": "band", "limit_avoiding_arm_angle": "limit_avoidance",
    "limit_avoiding_arm_angle_batch": "limit_avoidance", "IntervalSet": "intervals",
    "GCS": "configurations", "gc_label": "configurations", "SRSArm": "robots", "SpaceRobot": "robots",
    "JointLimits": "robots", "arm_from_urdf": "urdf", "space_robot_from_urdf": "urdf",
    "rotation_from_matrix": "validation", "attitude_disturbance": "disturbance",
    "disturbance_curve": "disturbance", "DisturbanceCurve": "disturbance", "solve": "solver",
    "ArmAngleSolution": "solver", "attitude_feasible_arm_angles_all": "solver", "solve_batch": "batch",
    "BatchSolution": "batch", "plan_path": "paths", "PathPlan": "paths", "track": "tracking",
    "TrackResult": "tracking", "ArmAngleError": "exceptions", "InvalidArgumentError": "exceptions",
    "UnreachablePoseError": "exceptions", "EmptyFeasibleSetError": "exceptions",
    "AttitudeBoundError": "exceptions", "IKStatus": "exceptions",
}
#: The 0.2 names no longer here: (module, its name there).
_MOVED = {
    "feasible_batch": ("feasible", "feasible_arm_angles_batch"),
    "limit_avoiding_arm_angles": ("limit_avoidance", "limit_avoiding_arm_angle_batch"),
    "attitude_feasible_arm_angles": ("solver", "attitude_feasible_arm_angles_all"),
    "ArmPlane": ("arm_plane", "ArmPlane"), "dh_frames": ("kinematics", "dh_frames"),
    "ipopt_full": ("baseline", "ipopt_full"), "attitude_history": ("disturbance", "attitude_history"),
    "AttitudeHistory": ("disturbance", "AttitudeHistory"),
    "TrapezoidalProfile": ("motion", "TrapezoidalProfile"),
    "error_quaternion": ("motion", "error_quaternion"), "gc_index": ("configurations", "gc_index"),
    "parse_gc": ("configurations", "parse_gc"), "PathBreak": ("paths", "PathBreak"),
    "PathCost": ("path_costs", "PathCost"), "interpolate_poses": ("tracking", "interpolate_poses"),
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
        warn_renamed(f"armangle.{name}", f"armangle.{module}.{new}")
        return getattr(importlib.import_module(f".{module}", __name__), new)
    here = Path(__file__).parent
    if not name.startswith("_") and ((here / f"{name}.py").is_file() or (here / name).is_dir()):
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'armangle' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
