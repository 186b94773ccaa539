"""armangle: exact arm-angle inverse kinematics of 7-DOF SRS arms, and the arm angle that
disturbs a free-floating satellite least.

Users import from here. The code lives in packages by domain (docs/design.md):
``armangle.arm`` (kinematics, feasible sets, nearest IK, URDF), ``armangle.space`` (the
free-floating model, disturbance, IPOPT baseline), ``armangle.search`` (``solve`` and its
searches), ``armangle.paths`` (planning and tracking), ``armangle.maps``, ``armangle.viz``
(figures, animation, viewer), ``armangle.cli`` and ``armangle.bench``; ``armangle._core`` is the
compiled native core.
"""

from armangle import presets
from armangle._validation import rotation_from_matrix
from armangle.arm import configurations, urdf
from armangle.arm import plane as arm_plane
from armangle.arm.configurations import GCS, gc_index, gc_label, parse_gc
from armangle.arm.feasible import (
    FeasibleArmAngles,
    FeasibleBatch,
    feasible_arm_angles,
    feasible_arm_angles_all,
    feasible_batch,
)
from armangle.arm.intervals import IntervalSet
from armangle.arm.kinematics import IKSolutions, arm_angles_from_joints, dh_frames, fk, ik, ik_all
from armangle.arm.limit_avoidance import limit_avoiding_arm_angle, limit_avoiding_arm_angles
from armangle.arm.nearest import NearestSolution, ik_nearest
from armangle.arm.plane import ArmPlane
from armangle.arm.urdf import arm_from_urdf, space_robot_from_urdf
from armangle.exceptions import (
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
from armangle.paths.band import FeasibleBand, feasible_band
from armangle.paths.costs import PathCost
from armangle.paths.plan import PathBreak, PathPlan, plan_path
from armangle.paths.tracking import TrackResult, interpolate_poses, track
from armangle.robots import JointLimits, SpaceRobot, SRSArm
from armangle.search.batch import BatchSolution, solve_batch
from armangle.search.solver import ArmAngleSolution, solve
from armangle.space import disturbance, dynamics, motion
from armangle.space.baseline import ipopt_full
from armangle.space.disturbance import (
    AttitudeHistory,
    DisturbanceCurve,
    attitude_disturbance,
    attitude_history,
    disturbance_curve,
)
from armangle.space.motion import TrapezoidalProfile, error_quaternion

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
