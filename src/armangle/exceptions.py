"""Every exception armangle raises (all derive from :class:`ArmAngleError`), and the
per-pose status codes that batched calls report instead of raising."""

from __future__ import annotations

from collections.abc import Sequence
from enum import IntEnum

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "IKStatus",
    "STATUS_REASONS",
    "ArmAngleError",
    "AttitudeBoundError",
    "EmptyFeasibleSetError",
    "InvalidArgumentError",
    "InvalidArmError",
    "InvalidInertiaError",
    "InvalidMassError",
    "InvalidPoseError",
    "InvalidRotationError",
    "MissingDependencyError",
    "NonFiniteInputError",
    "ShapeError",
    "UnreachablePoseError",
    "URDFError",
    "NotSRSError",
    "PortInUseError",
]


class IKStatus(IntEnum):
    """Per-pose outcome codes of the batched IK and feasible-set calls (the compiled
    kernels write these values).

    Examples:
        >>> from armangle import IKStatus
        >>> print(IKStatus.OK.value, IKStatus(1).name)
        0 UNREACHABLE
    """

    OK = 0
    UNREACHABLE = 1
    NONFINITE = 2
    INVALID_ROTATION = 3
    INVALID_LAST_ROW = 4

    @property
    def reason(self) -> str:
        """A human-readable explanation."""
        return STATUS_REASONS[int(self)]


#: Text of each :class:`IKStatus` code, indexed by the code.
STATUS_REASONS: tuple[str, ...] = (
    "ok",
    "wrist centre outside the reachable shoulder-to-wrist range",
    "pose contains NaN or inf",
    "rotation block is not proper orthonormal",
    "last row is not (0, 0, 0, 1)",
)


class ArmAngleError(Exception):
    """Root of armangle's exception hierarchy.

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> pose = armangle.fk(arm, q)
        >>> far = pose.copy(); far[:3, 3] = 5.0
        >>> try:
        ...     armangle.feasible_arm_angles(arm, far)
        ... except armangle.ArmAngleError as exc:
        ...     print(type(exc).__name__)
        UnreachablePoseError
    """


class ShapeError(ArmAngleError, ValueError):
    """An array has the wrong shape.

    Attributes:
        name: Name of the argument.
        shape: Shape that was passed.
        expected: Human-readable description of the accepted shapes.
    """

    def __init__(self, name: str, shape: tuple[int, ...], expected: str) -> None:
        self.name = name
        self.shape = tuple(shape)
        self.expected = expected
        super().__init__(f"{name} has shape {self.shape}; expected {expected}")


class NonFiniteInputError(ArmAngleError, ValueError):
    """An input holds NaN or infinity.

    Attributes:
        name: Name of the argument.
        count: Number of non-finite entries.
    """

    def __init__(self, name: str, count: int) -> None:
        self.name = name
        self.count = int(count)
        super().__init__(f"{name} contains {self.count} NaN or infinite value(s)")


class InvalidRotationError(ArmAngleError, ValueError):
    """A rotation block is not a proper orthonormal matrix.

    Attributes:
        deviation: max ``|R^T R - I|`` of the offending matrix.
        determinant: det(R).
        tolerance: The tolerance that was exceeded.
    """

    def __init__(self, name: str, deviation: float, determinant: float, tolerance: float,
                 detail: str | None = None) -> None:
        self.name = name
        self.deviation = float(deviation)
        self.determinant = float(determinant)
        self.tolerance = float(tolerance)
        hint = detail or "use armangle.rotation_from_matrix() to project it onto SO(3) if that is intended"
        super().__init__(
            f"{name}: rotation block is not orthonormal (max |R^T R - I| = {self.deviation:.3g}, "
            f"det = {self.determinant:.6g}, tolerance {self.tolerance:.0e}); {hint}"
        )


class UnreachablePoseError(ArmAngleError):
    """The wrist centre of the target lies outside the arm's reach.

    Attributes:
        distance: Shoulder-to-wrist distance demanded by the pose [m].
        reach: (min, max) reachable shoulder-to-wrist distance [m].

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> pose = armangle.fk(arm, q)
        >>> far = pose.copy(); far[:3, 3] = 5.0
        >>> try:
        ...     armangle.ik(arm, far, 0.0, (1, 1, 1)).q
        ... except armangle.UnreachablePoseError as exc:
        ...     print(str(exc)[:19])
        pose is unreachable
    """

    def __init__(self, distance: float, reach: tuple[float, float]) -> None:
        self.distance = float(distance)
        self.reach = (float(reach[0]), float(reach[1]))
        lo, hi = self.reach
        miss = lo - self.distance if self.distance < lo else self.distance - hi
        super().__init__(
            f"pose is unreachable: shoulder-to-wrist distance {self.distance!r} m is outside "
            f"the reachable range [{lo!r}, {hi!r}] m by {miss:.3g} m"
        )


class EmptyFeasibleSetError(ArmAngleError):
    """No arm angle satisfies the joint limits (or the constraint asked for).

    Attributes:
        gcs: The global configurations that were searched.
        blocking: For each GC, the 1-based joints whose limits block it.
        detail: Free-text explanation.

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> arm, q = presets.iiwa14(), np.radians([20, 40, -30, 80, 10, -50, 30])
        >>> pose = armangle.fk(arm, q)
        >>> narrow = arm.joint_limits.inward(1.0)
        >>> try:
        ...     armangle.solve(arm, pose, objective='joint_limits', margin=1.0)
        ... except armangle.EmptyFeasibleSetError as exc:
        ...     print(type(exc).__name__)
        EmptyFeasibleSetError
    """

    def __init__(
        self,
        gcs: Sequence[tuple[int, int, int]],
        blocking: Sequence[Sequence[int]],
        detail: str = "",
    ) -> None:
        self.gcs = [tuple(g) for g in gcs]
        self.blocking = [tuple(b) for b in blocking]
        parts = [
            f"GC ({','.join('+' if v > 0 else '-' for v in g)}): joints {', '.join(map(str, b)) or '?'}"
            for g, b in zip(self.gcs, self.blocking, strict=False)
        ]
        msg = "no feasible arm angle; blocking " + ("; ".join(parts) if parts else "(no GC was searched)")
        if detail:
            msg += f" ({detail})"
        self.detail = detail
        super().__init__(msg)


class InvalidArgumentError(ArmAngleError, ValueError, TypeError):
    """An argument outside its domain or of the wrong kind: a global configuration that
    is not three signs, an empty list of GCs, a non-positive step or tolerance, a
    non-integer step count, arm angles that are not real numbers, an index out of range,
    an SRSArm where a SpaceRobot is needed. It is both a ValueError and a TypeError, so
    code that caught either before keeps working.

    Attributes:
        name: Name of the argument.
        value: What was passed (its repr, shortened).
        expected: What is accepted.

    Examples:
        >>> import armangle
        >>> from armangle import presets
        >>> try:
        ...     armangle.solve(presets.iiwa14(), presets.zhou2015_target(), objective="nope")
        ... except armangle.InvalidArgumentError as exc:
        ...     print(str(exc).split(":")[0])
        objective = 'nope'
    """

    def __init__(self, name: str, value: object, expected: str) -> None:
        self.name = name
        text = repr(value)
        self.value = text if len(text) <= 80 else text[:77] + "..."
        self.expected = expected
        super().__init__(f"{name} = {self.value}: expected {expected}")


class InvalidPoseError(ArmAngleError, ValueError):
    """A 4x4 pose whose last row is not (0, 0, 0, 1) (within the rotation tolerance).

    Attributes:
        name: Name of the argument.
        last_row: The row that was passed.
    """

    def __init__(self, name: str, last_row: Sequence[float]) -> None:
        self.name = name
        self.last_row = tuple(float(v) for v in last_row)
        super().__init__(f"{name}: the last row of a pose must be (0, 0, 0, 1), got {self.last_row}")


class InvalidArmError(ArmAngleError, ValueError):
    """Arm or robot parameters that cannot describe a physical arm."""


class InvalidMassError(InvalidArmError):
    """A body mass that is not a positive finite number.

    Attributes:
        body: Which body ("satellite" or "link i").
        mass: The value that was passed [kg].
    """

    def __init__(self, body: str, mass: float) -> None:
        self.body = body
        self.mass = float(mass)
        super().__init__(f"{body}: mass must be positive and finite, got {self.mass!r} kg")


class InvalidInertiaError(InvalidArmError):
    """An inertia tensor that no rigid body can have.

    Attributes:
        body: Which body ("satellite" or "link i").
        inertia: The 3x3 tensor that was passed [kg m^2].
        reason: What is wrong (not symmetric, not positive definite, triangle inequality).
    """

    def __init__(self, body: str, inertia: NDArray[np.float64], reason: str) -> None:
        self.body = body
        self.inertia = np.array(inertia, dtype=float)
        self.reason = reason
        super().__init__(f"{body}: invalid inertia tensor: {reason}; got {self.inertia.tolist()}")


class AttitudeBoundError(ArmAngleError):
    """No feasible arm angle keeps |delta_q| within the bound.

    Attributes:
        bound: The bound that was asked for (|delta_q| is dimensionless: the sine of
            half the satellite's rotation angle).
        smallest: The smallest |delta_q| over the feasible arm angles.
        arm_angle: Where that smallest value is reached [rad].
        gc: In which GC.

    Examples:
        >>> import numpy as np, armangle
        >>> from armangle import presets
        >>> robot, target = presets.zhou2015_space(), presets.zhou2015_target()
        >>> q0 = presets.zhou2015_q_start()
        >>> try:
        ...     armangle.solve(robot, target, q0, attitude_bound=0.01)
        ... except armangle.AttitudeBoundError as exc:
        ...     print(f'{exc.smallest:.4f}', armangle.gc_label(exc.gc))
        0.0733 (-,+,-)
    """

    def __init__(self, bound: float, smallest: float, arm_angle: float, gc: tuple[int, int, int]) -> None:
        self.bound, self.smallest = float(bound), float(smallest)
        self.arm_angle, self.gc = float(arm_angle), gc
        super().__init__(
            f"no feasible arm angle keeps |delta_q| <= {bound:.6g}; the smallest reachable is "
            f"{smallest:.6g} at psi = {np.degrees(arm_angle):.4f} deg, GC {gc}"
        )


class URDFError(ArmAngleError, ValueError):
    """A URDF that cannot be read, or whose root-to-tip chain is not a chain of 7
    revolute joints (missing link, no path, wrong joint count or type)."""


class NotSRSError(ArmAngleError, ValueError):
    """A 7R chain whose axes do not have the spherical-revolute-spherical geometry.

    Attributes:
        misses: One ``(what, axes, value, unit)`` per failed check: a description,
            the 1-based axes involved, the miss and its unit ("m" or "rad").
        length_tolerance: The distance tolerance that was exceeded [m].
        angle_tolerance: The angle tolerance that was exceeded [rad].
    """

    def __init__(
        self,
        misses: Sequence[tuple[str, tuple[int, ...], float, str]],
        length_tolerance: float,
        angle_tolerance: float,
    ) -> None:
        self.misses = [(str(w), tuple(a), float(v), str(u)) for w, a, v, u in misses]
        self.length_tolerance = float(length_tolerance)
        self.angle_tolerance = float(angle_tolerance)
        parts = [f"{w} by {v:.3g} {u}" for w, _, v, u in self.misses]
        super().__init__(
            "not an SRS arm (tolerances "
            f"{self.length_tolerance:.3g} m, {self.angle_tolerance:.3g} rad): " + "; ".join(parts)
        )




class PortInUseError(ArmAngleError, OSError):
    """The viewer's server cannot listen on the port asked for (another process holds it).

    Attributes:
        host: The interface asked for.
        port: The port asked for.
    """

    def __init__(self, host: str, port: int, reason: str = "already in use") -> None:
        self.host, self.port = str(host), int(port)
        super().__init__(f"cannot serve the viewer on {self.host}:{self.port}: port {self.port} is {reason}; "
                         "choose another with --port (0 picks a free one)")


class MissingDependencyError(ArmAngleError, ImportError):
    """An optional dependency of the feature called is not installed.

    Attributes:
        package: The missing package.
        extra: The armangle extra that installs it.
    """

    def __init__(self, package: str, extra: str) -> None:
        self.package, self.extra = str(package), str(extra)
        super().__init__(f"{self.package} is not installed; install it with: "
                         f"pip install 'armangle[{self.extra}]'")
