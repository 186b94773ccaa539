"""The debugging surface: what the public API (``armangle``) is built from, for a user who
checks a result step by step or compares with another method. Nothing here is needed to
use armangle, and these names may change between minor versions.

* the psi parameterization of one pose: :func:`arm_plane` and :class:`ArmPlane` (x_sw,
  theta_4, the shoulder's and wrist's coefficients), :func:`dh_frames` (every DH frame);
* the feasible-set kernels' limit arcs: :func:`limit_args` (:class:`LimitArgs`);
* the satellite along a motion: :func:`attitude_history` (:class:`AttitudeHistory`), the
  trapezoidal joint profile (:class:`TrapezoidalProfile`) and :func:`error_quaternion`;
* the full 7-joint IPOPT problem the arm-angle search is compared with: :func:`ipopt_full`
  (:class:`BaselineResult`);
* the work and evidence of one solve: :class:`SolveStats`, :class:`IntervalBest`.
"""

from __future__ import annotations

from armangle.arm.feasible import LimitArgs, limit_args
from armangle.arm.kinematics import dh_frames
from armangle.arm.plane import ArmPlane, arm_plane
from armangle.search.grid import IntervalBest
from armangle.search.solver import SolveStats
from armangle.space.baseline import BaselineResult, ipopt_full
from armangle.space.disturbance import AttitudeHistory, attitude_history
from armangle.space.motion import TrapezoidalProfile, error_quaternion

__all__ = ["ArmPlane", "AttitudeHistory", "BaselineResult", "IntervalBest", "LimitArgs", "SolveStats",
           "TrapezoidalProfile", "arm_plane", "attitude_history", "dh_frames", "error_quaternion",
           "ipopt_full", "limit_args"]
