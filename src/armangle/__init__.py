"""armangle: exact arm-angle inverse kinematics of 7-DOF SRS arms, and the arm angle that
disturbs a free-floating satellite least.

The package is layered; each module imports only modules below it (docs/design.md):

1. ``configurations``, ``exceptions``, ``intervals``, ``dh``, ``motion``, ``core_args``, ``native``
   (and ``_core``, the compiled native core)
2. ``validation``
3. ``robots`` (the data: :class:`SRSArm`, :class:`SpaceRobot`, :class:`JointLimits`)
4. ``arm_plane``; ``kinematics``, ``feasible``, ``limit_avoidance``, ``nearest``, ``urdf_chain``,
   ``urdf``, ``presets``
5. ``dynamics`` (the momentum model), ``disturbance`` (the objective in every form)
6. ``search`` (the 1-D search), ``baseline`` (IPOPT), ``solver``, ``tracking``; ``arm_scene`` and
   ``manoeuvre`` (what the viewer and the animation draw)
7. ``cli``, ``cli_view``, ``plots``, ``bench``, ``viewer`` (the extra ``armangle[viewer]``)
"""

from . import arm_plane, configurations, disturbance, dynamics, motion, presets, urdf
from .arm_plane import ArmPlane
from .band import FeasibleBand, feasible_band
from .baseline import ipopt_full
from .batch import BatchSolution, solve_batch
from .configurations import GCS, gc_index, gc_label, parse_gc
from .disturbance import (
    AttitudeHistory,
    DisturbanceCurve,
    attitude_disturbance,
    attitude_history,
    disturbance_curve,
)
from .exceptions import (
    ArmAngleError,
    AttitudeBoundError,
    EmptyFeasibleSetError,
    IKStatus,
    InvalidArgumentError,
    InvalidArmError,
    InvalidInertiaError,
    InvalidMassError,
    InvalidPoseError,
    InvalidRotationError,
    MissingDependencyError,
    NonFiniteInputError,
    NotSRSError,
    PortInUseError,
    ShapeError,
    UnreachablePoseError,
    URDFError,
)
from .feasible import (
    FeasibleArmAngles,
    FeasibleBatch,
    feasible_arm_angles,
    feasible_arm_angles_all,
    feasible_batch,
)
from .intervals import IntervalSet
from .kinematics import IKSolutions, arm_angles_from_joints, dh_frames, fk, ik, ik_all
from .limit_avoidance import limit_avoiding_arm_angle, limit_avoiding_arm_angles
from .motion import TrapezoidalProfile, error_quaternion
from .nearest import NearestSolution, ik_nearest
from .path_costs import PathCost
from .paths import PathBreak, PathPlan, plan_path
from .robots import JointLimits, SpaceRobot, SRSArm
from .solver import ArmAngleSolution, solve
from .tracking import TrackResult, interpolate_poses, track
from .urdf import arm_from_urdf, space_robot_from_urdf
from .validation import rotation_from_matrix

__version__ = "0.2.0"

__all__ = [
    "GCS",
    "ArmAngleError",
    "ArmAngleSolution",
    "BatchSolution",
    "ArmPlane",
    "AttitudeBoundError",
    "AttitudeHistory",
    "DisturbanceCurve",
    "EmptyFeasibleSetError",
    "FeasibleArmAngles",
    "FeasibleBand",
    "FeasibleBatch",
    "IKSolutions",
    "NearestSolution",
    "IKStatus",
    "IntervalSet",
    "InvalidArgumentError",
    "InvalidArmError",
    "InvalidInertiaError",
    "InvalidMassError",
    "InvalidPoseError",
    "InvalidRotationError",
    "JointLimits",
    "MissingDependencyError",
    "NonFiniteInputError",
    "NotSRSError",
    "PathBreak",
    "PathCost",
    "PathPlan",
    "PortInUseError",
    "SRSArm",
    "ShapeError",
    "SpaceRobot",
    "TrackResult",
    "TrapezoidalProfile",
    "URDFError",
    "UnreachablePoseError",
    "__version__",
    "arm_angles_from_joints",
    "arm_from_urdf",
    "arm_plane",
    "attitude_disturbance",
    "attitude_history",
    "configurations",
    "dh_frames",
    "disturbance",
    "disturbance_curve",
    "dynamics",
    "error_quaternion",
    "feasible_arm_angles",
    "feasible_arm_angles_all",
    "feasible_band",
    "feasible_batch",
    "fk",
    "gc_index",
    "gc_label",
    "ik",
    "ik_all",
    "interpolate_poses",
    "ipopt_full",
    "ik_nearest",
    "limit_avoiding_arm_angle",
    "limit_avoiding_arm_angles",
    "motion",
    "parse_gc",
    "plan_path",
    "presets",
    "rotation_from_matrix",
    "solve",
    "solve_batch",
    "space_robot_from_urdf",
    "track",
    "urdf",
]
