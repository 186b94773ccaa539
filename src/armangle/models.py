"""Preset arms: the paper's space arm and the KUKA LBR iiwa 14 R820."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .robots import SRSArm
from .space_robot import zhou2015_space
from .validation import rotation_from_matrix

__all__ = ["iiwa14", "zhou2015", "zhou2015_q0", "zhou2015_space", "zhou2015_target"]


def zhou2015() -> SRSArm:
    """The 7-DOF space arm of Zhou et al. 2015, Tables 1-2.

    d_bs = 0.13, d_se = 1.62, d_ew = 1.46, d_wt = 0.08 m; limits (deg)
    (-170, -150, -150, 30, -170, -170, -170) to (170, 150, 150, 150, 170, 170, 170).
    DH frame 0 is the arm's base frame; the target of the paper's example is given
    relative to the satellite's centre of mass, see :func:`zhou2015_target`.
    """
    lo = np.radians([-170, -150, -150, 30, -170, -170, -170])
    hi = np.radians([170, 150, 150, 150, 170, 170, 170])
    return SRSArm("zhou2015", 0.13, 1.62, 1.46, 0.08, lo, hi)


#: Mount of the arm's frame 0 relative to the satellite's centre of mass [m]
#: (paper section 6; DESIGN.md section 4).
ZHOU2015_MOUNT = np.array([0.0, 0.850, 0.476])


def zhou2015_target(frame: str = "arm") -> NDArray[np.float64]:
    """The paper's target pose T_d, with its rotation projected onto SO(3).

    The printed matrix is rounded to 3 decimals (|R^T R - I| ~ 1e-3), so it is
    replaced by the nearest rotation (SVD).

    Args:
        frame: "satellite" for the pose relative to the satellite's centre of mass,
            as printed; "arm" (default) for the same pose in the arm's frame 0,
            i.e. with the mount offset (0, 0.850, 0.476) m subtracted
            (DESIGN.md section 4).
    """
    printed = np.array(
        [
            [0.105, 0.824, 0.557, 1.500],
            [0.653, 0.365, -0.663, 1.200],
            [-0.750, 0.433, -0.500, 0.700],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )
    pose = rotation_from_matrix(printed)
    if frame == "satellite":
        return pose
    if frame == "arm":
        pose[:3, 3] -= ZHOU2015_MOUNT
        return pose
    raise ValueError(f"frame must be 'arm' or 'satellite', got {frame!r}")


def zhou2015_q0() -> NDArray[np.float64]:
    """Start configuration of the paper's example: mid-range, (0, 0, 0, 90, 0, 0, 0) deg."""
    return zhou2015().mid_range.copy()


def iiwa14() -> SRSArm:
    """KUKA LBR iiwa 14 R820 on the SRS DH core.

    d_bs 0.360, d_se 0.420, d_ew 0.400, d_wt 0.126 m; limits +-170, +-120, +-170,
    +-120, +-170, +-120, +-175 deg. Joint signs and zeros are those of the DH core
    (the real controller's frames map on with :meth:`SRSArm.from_urdf`, later).
    """
    lim = np.radians([170, 120, 170, 120, 170, 120, 175])
    return SRSArm("iiwa14", 0.360, 0.420, 0.400, 0.126, -lim, lim)

