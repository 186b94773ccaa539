"""The feasible-set kernel of one call with the arm's constants and limits packed in one
float64 array (see :mod:`armangle.kernels`): one argument to unbox instead of two named
tuples of 21 fields, for the one-pose hot path."""

from __future__ import annotations

import numpy as np

from .ik import PLANE_PACK_SIZE, unpack_plane
from .plane import jit
from .sweep import LimitArgs, feasible_sets

__all__ = ["LIMIT_PACK_SIZE", "feasible_packed", "pack_limits"]

#: Entries of the packed LimitArgs after the plane's.
LIMIT_PACK_SIZE = 60


def pack_limits(lim: LimitArgs) -> np.ndarray:
    """LimitArgs as one float64 array (the layout :func:`_unpack_limits` reads)."""
    return np.concatenate([
        lim.start, lim.width, np.ravel(lim.cos_end), np.ravel(lim.sin_end),
        [float(lim.plain), lim.start4, lim.width4],
        lim.margin, lim.cos_margin, [lim.margin4], np.ravel(lim.split_start), np.ravel(lim.split_width),
    ]).astype(np.float64)


@jit
def _unpack_limits(p):
    return LimitArgs(p[0:6], p[6:12], p[12:24].reshape((6, 2)), p[24:36].reshape((6, 2)), p[36] != 0.0,
                     p[37], p[38], p[39:45], p[45:51], p[51], p[52:56].reshape((2, 2)),
                     p[56:60].reshape((2, 2)))


@jit
def feasible_packed(pose, pack):
    """:func:`armangle.kernels.sweep.feasible_sets` of poses (n, 4, 4), ``pack`` the plane's
    packed constants (:func:`armangle.kernels.ik.pack_args`, first PLANE_PACK_SIZE entries)
    followed by :func:`pack_limits`."""
    args = unpack_plane(pack)
    lim = _unpack_limits(pack[PLANE_PACK_SIZE:PLANE_PACK_SIZE + LIMIT_PACK_SIZE])
    return feasible_sets(pose, args, lim)
