"""armangle: exact arm-angle inverse kinematics of 7-DOF SRS arms."""

from . import models
from .exceptions import (
    ArmAngleError,
    EmptyFeasibleSetError,
    InvalidArmError,
    InvalidRotationError,
    NonFiniteInputError,
    ShapeError,
    UnreachablePoseError,
)
from .kinematics import IKSolutions, IKStatus, fk, ik, ik_all
from .robots import GCS, SRSArm
from .validation import rotation_from_matrix

__version__ = "0.1.0"

__all__ = [
    "GCS",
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
    "ik",
    "ik_all",
    "models",
    "rotation_from_matrix",
]
