"""armangle: exact arm-angle inverse kinematics of 7-DOF SRS arms."""

from . import dynamics, models, motion, urdf
from .dynamics import AttitudeHistory, DisturbanceCurve, base_disturbance, disturbance_curve
from .exceptions import (
    ArmAngleError,
    AttitudeBoundError,
    EmptyFeasibleSetError,
    InvalidArmError,
    InvalidInertiaError,
    InvalidMassError,
    InvalidRotationError,
    NonFiniteInputError,
    NotSRSError,
    ShapeError,
    UnreachablePoseError,
    URDFError,
)
from .feasible import FeasibleArmAngles, feasible_arm_angles
from .intervals import IntervalSet
from .kinematics import IKSolutions, IKStatus, fk, ik, ik_all
from .motion import TrapezoidalProfile, error_quaternion
from .optimize import ArmAngleSolution, solve
from .robots import GCS, SRSArm, gc_label, parse_gc
from .space_robot import SpaceRobot
from .tracking import TrackResult, interpolate_poses, track
from .urdf import space_robot_from_urdf
from .validation import rotation_from_matrix

__version__ = "0.1.0"

__all__ = [
    "GCS",
    "ArmAngleSolution",
    "AttitudeBoundError",
    "FeasibleArmAngles",
    "IntervalSet",
    "TrackResult",
    "feasible_arm_angles",
    "interpolate_poses",
    "solve",
    "track",
    "AttitudeHistory",
    "DisturbanceCurve",
    "InvalidInertiaError",
    "InvalidMassError",
    "SpaceRobot",
    "TrapezoidalProfile",
    "base_disturbance",
    "disturbance_curve",
    "dynamics",
    "error_quaternion",
    "motion",
    "parse_gc",
    "ArmAngleError",
    "EmptyFeasibleSetError",
    "IKSolutions",
    "IKStatus",
    "InvalidArmError",
    "InvalidRotationError",
    "NonFiniteInputError",
    "SRSArm",
    "ShapeError",
    "UnreachablePoseError",
    "__version__",
    "fk",
    "gc_label",
    "ik",
    "ik_all",
    "models",
    "rotation_from_matrix",
    "NotSRSError",
    "URDFError",
    "space_robot_from_urdf",
    "urdf",
]
