r"""Compiled per-pose kernels of the arm-angle parameterization and the exact feasible sets.

What they compute (the math is documented where it is used:
:func:`armangle.arm_plane.arm_plane`, :func:`armangle.validation.pose_defects` and the
module docstring of :mod:`armangle.feasible`):

* :func:`pose_defects`: NaN/inf, orthonormality and bottom-row checks of each pose.
* :func:`fk` and :func:`dh_frames`: the DH chain, each step the one formula
  :func:`armangle.dh.dh_rotation` compiled here.
* :func:`arm_plane`: those checks, the map of the tool pose into the DH frame
  (``dh0^-1 @ pose @ tool^-1``), the shoulder-wrist vector, theta_4, the matrices
  (A, B, C) of ``R_s(psi)`` and ``R_w(psi)`` for both GC4, and the ``a sin + b cos + c``
  coefficients of the six psi-dependent joints picked from those matrices.
* :func:`sweep_range`: from those coefficients and a set of joint limits, per GC4 the
  roots of the boundary equations
  ``a sin(psi) + b cos(psi) = k``, each joint's pieces with their midpoint tests, the
  merged sweep over the boundaries for all 8 GCs with its zero-width pieces, and the
  algorithmic singular points. Each GC's intervals leave it as bit masks of the
  pieces that start and end one; :func:`feasible_intervals` turns those into
  endpoints and binding joints once the largest count K is known, so that no
  (n, 8, 13, 2) scratch is needed. :func:`feasible_range` runs the arm plane and the
  sweep pose by pose (no plane arrays are stored), and :func:`feasible_sets` chains
  allocation, one range over all poses and the intervals in one call (less dispatch
  for a single pose).

The arm's constants reach the kernels as two named tuples: :class:`PlaneArgs` (the
arm's geometry, built once per arm) and :class:`LimitArgs` (a set of joint limits as
arcs, built once per set of limits), so that other limits (a margin, a tracker's
step bound) never touch the arm plane.

Why compiled: the work per pose is a few hundred scalar operations, which numpy can only
express as ~150 array calls of a few microseconds each, whatever the batch size; one pose
took ~600 us and a batch ran at ~3.5e4 poses/s. A compiled loop over poses does the same
arithmetic in ~10 us per pose, and the GIL is released (``nogil``), so
:func:`armangle.feasible.feasible_batch` splits large batches over threads. Every kernel
takes a stack of poses (n, 4, 4); the callers reshape their batch axes.

The first call in a fresh environment compiles the kernels it uses: about 15 s in all
(measured: 12 s for the first feasible set, 1 s more for the threaded batch path,
1.3 s for IK's :func:`~armangle.kernels.plane.arm_plane`). ``cache=True`` stores
the machine code in ``__pycache__`` next to this file; later processes load it in
about 0.2 s. A change to any kernel module drops every kernel's cache at the next import
(:func:`drop_stale_caches`: numba itself would keep a caller's cache with an old callee inlined).

Status codes are :class:`armangle.exceptions.IKStatus`; the GC and joint tables come
from :mod:`armangle.configurations`; the tolerances of the sweep are defined here.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

__all__ = ["drop_stale_caches"]


def drop_stale_caches(directory: Path) -> bool:
    """Drop every numba cache file (``*.nbi``, ``*.nbc``) in ``directory / "__pycache__"``
    when any ``*.py`` in ``directory`` changed since the last call; returns whether it did.

    numba keys a function's cached machine code on its own file's timestamp only, not on
    the modules it calls and inlines: after one kernel module changes (an edit, or a ``git
    pull`` into an editable install), another module's cache would still carry the old
    callee. Here all kernel caches go together, at the next import after any change (a
    SHA-256 of the sources in ``__pycache__/kernels.sources``). Where the directory is not
    writable nothing is done (numba then caches elsewhere, or not at all)."""
    sources = sorted(directory.glob("*.py"))
    digest = hashlib.sha256(b"".join(p.name.encode() + p.read_bytes() for p in sources)).hexdigest()
    cache = directory / "__pycache__"
    stamp = cache / "kernels.sources"
    try:
        if stamp.read_text() == digest:
            return False
    except OSError:
        pass
    try:
        for f in [*cache.glob("*.nbi"), *cache.glob("*.nbc")]:
            f.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:
        return False
    return True


drop_stale_caches(Path(__file__).resolve().parent)
