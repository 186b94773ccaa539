r"""Capability maps of an arm, and base-disturbance maps of a space robot, over the workspace,
computed in chunks on dask.distributed and stored chunk by chunk in zarr (``armangle map``).

**What is computed.** A grid of tool positions (``resolution`` [m], ``bounds``; by default the
cube around the reach ball: centre at the shoulder, radius ``d_se + d_ew + d_wt`` plus the tool
offset) times a set of tool orientations (:func:`orientations`: a super-Fibonacci spiral on the
unit quaternions, a deterministic, nearly uniform set on SO(3) of any size). For every
(position, orientation) the exact feasible sets of all 8 GCs (one batched call per chunk) give

* ``families``: a bit mask of the GCs with a non-empty set (bit g for ``GCS[g]``),
* ``measure``: the total feasible measure over the GCs [rad] (0 to 16 pi),
* ``largest``: the longest feasible arc of any GC [rad] (an arc through +-pi counted whole);

and per position, over the orientations: ``reachability`` (share of orientations with some
feasible GC), ``mean_measure``, ``max_measure`` [rad] and ``families_mean``.
:func:`disturbance_map` stores, per target, the least base disturbance of the motion from a
start (:func:`disturbance_values`).

**How it runs.** Positions are flattened (C order over x, y, z) and cut into blocks of
``block`` positions; a block is one task, which computes its rows and writes them into its own
zarr chunks, then sets its ``done`` flag (one chunk per block). Blocks that are done are never
computed again: a run that was interrupted, crashed or lost a worker resumes where it stopped,
and no chunk is written twice with different values (a block's writes are idempotent). By
default an embedded ``distributed.LocalCluster`` runs one single-threaded worker process per
core, with scheduler, workers and dashboard on 127.0.0.1 only; ``scheduler="tcp://HOST:PORT"``
uses an existing cluster (its workers must see the store's path), ``scheduler="serial"`` runs in
this process without dask. Tasks are retried ``retries`` times when a worker dies.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .configurations import gc_index
from .exceptions import ArmAngleError, InvalidArgumentError
from .feasible import feasible_batch
from .intervals import TWO_PI
from .robots import SpaceRobot, SRSArm

if TYPE_CHECKING:
    from xarray import Dataset

__all__ = ["BLOCK", "KINDS", "MapRun", "block_values", "capability_map", "disturbance_map",
           "disturbance_values", "map_bounds", "open_map", "orientations", "position_axes", "run_block"]

#: Positions per block (one task, one chunk of every array).
BLOCK = 512
_PHI = np.sqrt(2.0)
_PSI = 1.533751168755204288118041  # the super-Fibonacci constant: psi^4 = psi + 4
#: Per kind of map: its (position, orientation) fields and its per-position fields.
KINDS = {
    "capability": (("families", "measure", "largest"),
                   ("reachability", "mean_measure", "max_measure", "families_mean")),
    "disturbance": (("delta_q", "gc", "arm_angle", "attitude_measure"),
                    ("min_delta_q", "solved_share", "mean_attitude_measure")),
}
_UNITS = {"families": "bit mask of GCS", "measure": "rad", "largest": "rad", "reachability": "1",
          "mean_measure": "rad", "max_measure": "rad", "families_mean": "1",
          "delta_q": "1 (|delta_q|, the attitude error quaternion's vector part)",
          "gc": "index into GCS (-1: none)",
          "arm_angle": "rad", "attitude_measure": "rad", "min_delta_q": "1", "solved_share": "1",
          "mean_attitude_measure": "rad"}
_DTYPES = {"families": np.uint8, "gc": np.int8}


class MapRun(NamedTuple):
    """What one :func:`capability_map` call did.

    Attributes:
        path: The store.
        blocks: Blocks of the map.
        computed: The blocks this call computed (the others were done already).
        evaluations: (position, orientation) pairs this call computed.
    """

    path: Path
    blocks: int
    computed: tuple[int, ...]
    evaluations: int


def orientations(n: int) -> NDArray[np.float64]:
    """``n`` rotation matrices (n, 3, 3) nearly uniform on SO(3): the super-Fibonacci spiral
    of unit quaternions (point i at s = i + 1/2: radius sqrt(s / n) in the first plane and
    sqrt(1 - s / n) in the second, angles 2 pi s / sqrt(2) and 2 pi s / psi)."""
    if int(n) != n or n < 1:
        raise InvalidArgumentError("orientations", n, "a positive whole number")
    s = np.arange(int(n)) + 0.5
    r, big_r = np.sqrt(s / n), np.sqrt(1.0 - s / n)
    a, b = TWO_PI * s / _PHI, TWO_PI * s / _PSI
    w, x, y, z = r * np.sin(a), r * np.cos(a), big_r * np.sin(b), big_r * np.cos(b)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def map_bounds(arm: SRSArm) -> NDArray[np.float64]:
    """The default bounds [m], shape (3, 2): the cube around the reach ball (module docstring)."""
    centre = (arm.dh0_transform @ np.array([0.0, 0.0, arm.d_bs, 1.0]))[:3]
    radius = arm.d_se + arm.d_ew + arm.d_wt + float(np.linalg.norm(arm.tool_transform[:3, 3]))
    return np.stack([centre - radius, centre + radius], axis=1)


def position_axes(resolution: float, bounds: ArrayLike) -> tuple[NDArray[np.float64], ...]:
    """Cell centres along x, y, z [m] at ``resolution`` [m] within ``bounds`` (3, 2) [m]."""
    if not (np.isfinite(resolution) and resolution > 0):
        raise InvalidArgumentError("resolution", resolution, "a positive number of metres")
    b = np.asarray(bounds, dtype=float)
    if b.shape != (3, 2) or not np.isfinite(b).all() or not (b[:, 1] > b[:, 0]).all():
        raise InvalidArgumentError("bounds", np.asarray(bounds).tolist(),
                                   "(3, 2) finite [low, high] per axis with high > low [m]")
    axes = tuple(np.arange(lo + 0.5 * resolution, hi, resolution) for lo, hi in b)
    if any(a.size == 0 for a in axes):
        raise InvalidArgumentError("bounds", b.tolist(), f"at least one cell of {resolution} m per axis")
    return axes


def _spec_digest(spec: dict[str, object]) -> str:
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:16]


def _spec(arm: SRSArm, resolution: float, bounds: NDArray[np.float64], n_orient: int,
          block: int) -> dict[str, object]:
    arm_numbers = [arm.d_bs, arm.d_se, arm.d_ew, arm.d_wt, *arm.lower, *arm.upper, *arm.joint_sign,
                   *arm.joint_offset, *arm.dh0_transform.ravel(), *arm.tool_transform.ravel()]
    return {"arm": arm.name, "arm_numbers": [float(v) for v in arm_numbers],
            "resolution": float(resolution), "bounds": bounds.tolist(), "orientations": int(n_orient),
            "block": int(block)}


def block_values(arm: SRSArm, positions: NDArray[np.float64], rotations: NDArray[np.float64],
                 margin: float = 0.0) -> dict[str, NDArray[np.float64]]:
    """The per-(position, orientation) and per-position values of positions (P, 3) [m] and
    rotations (O, 3, 3) (module docstring). Positions farther from the shoulder than the reach
    radius of :func:`map_bounds` (the triangle inequality along the chain: no orientation
    reaches them) get zeros without a feasible-set call. ``margin`` [rad] moves every joint
    limit inward first."""
    bounds = map_bounds(arm)
    centre, radius = bounds.mean(axis=1), 0.5 * (bounds[0, 1] - bounds[0, 0])
    inside = np.linalg.norm(positions - centre, axis=1) <= radius * (1 + 1e-12)
    if not inside.all():
        part = block_values(arm, positions[inside], rotations, margin) if inside.any() else None
        out = {}
        for name in (*KINDS["capability"][0], *KINDS["capability"][1]):
            dtype = _DTYPES.get(name, np.float32)
            shape = (len(positions), len(rotations)) if name in KINDS["capability"][0] else (len(positions),)
            full = np.zeros(shape, dtype=dtype)
            if part is not None:
                full[inside] = part[name]
            out[name] = full
        return out
    p, o = len(positions), len(rotations)
    poses = np.zeros((p, o, 4, 4))
    poses[..., :3, :3] = rotations[None]
    poses[..., :3, 3] = positions[:, None]
    poses[..., 3, 3] = 1.0
    sets = feasible_batch(arm, poses, arm.joint_limits.inward(margin) if margin else None)
    iv = sets.intervals  # (P, O, 8, K, 2)
    width = np.nan_to_num(iv[..., 1] - iv[..., 0])
    measure = width.sum(axis=(-1, -2))
    k = np.arange(iv.shape[-2])
    first = width[..., 0]
    last = np.take_along_axis(width, np.maximum(sets.count - 1, 0)[..., None], -1)[..., 0]
    wraps = (sets.count >= 2) & (iv[..., 0, 0] <= -np.pi) & (
        np.take_along_axis(iv[..., 1], np.maximum(sets.count - 1, 0)[..., None], -1)[..., 0] >= np.pi)
    largest = np.maximum(np.where(k < sets.count[..., None], width, 0.0).max(axis=-1, initial=0.0),
                         np.where(wraps, first + last, 0.0)).max(axis=-1)
    feasible = sets.count > 0  # (P, O, 8)
    families = (feasible * (1 << np.arange(8))).sum(axis=-1).astype(np.uint8)
    any_gc = feasible.any(axis=-1)
    return {"families": families, "measure": measure.astype(np.float32),
            "largest": largest.astype(np.float32),
            "reachability": any_gc.mean(axis=1).astype(np.float32),
            "mean_measure": measure.mean(axis=1).astype(np.float32),
            "max_measure": measure.max(axis=1).astype(np.float32),
            "families_mean": feasible.sum(axis=-1).mean(axis=1).astype(np.float32)}


def _positions(axes: Sequence[NDArray[np.float64]], lo: int, hi: int) -> NDArray[np.float64]:
    """Flat positions lo..hi-1 (C order over x, y, z) [m]."""
    shape = tuple(a.size for a in axes)
    ix, iy, iz = np.unravel_index(np.arange(lo, hi), shape)
    return np.stack([axes[0][ix], axes[1][iy], axes[2][iz]], axis=1)


def disturbance_values(robot: SpaceRobot, positions: NDArray[np.float64], rotations: NDArray[np.float64],
                       q_start: NDArray[np.float64], bound: float | None) -> dict[str, NDArray[np.float64]]:
    """Per (position, orientation): the least |delta_q| from ``q_start`` over all GCs
    (:func:`armangle.solve`), its GC and arm angle, and with a ``bound`` the measure of the arm
    angles whose |delta_q| is within it; per position the least |delta_q|, the share of
    orientations solved and the mean attitude-feasible measure. One solve per pair (a few
    milliseconds each), so the loop over the block's pairs is not the cost."""
    from .solver import attitude_feasible_arm_angles, solve

    p, o = len(positions), len(rotations)
    dq = np.full((p, o), np.nan)
    gc = np.full((p, o), -1, dtype=np.int8)
    psi = np.full((p, o), np.nan)
    att = np.zeros((p, o))
    for i in range(p):
        for j in range(o):
            pose = np.eye(4)
            pose[:3, :3], pose[:3, 3] = rotations[j], positions[i]
            try:
                sol = solve(robot, pose, q_start)
            except ArmAngleError:  # no feasible GC, out of reach, or an attitude bound unmet
                continue
            dq[i, j], gc[i, j], psi[i, j] = sol.objective, gc_index(sol.gc), sol.arm_angle
            if bound is not None:
                sets = attitude_feasible_arm_angles(robot, pose, q_start, bound)
                att[i, j] = sum(s.measure for s in sets.values())
    solved = np.isfinite(dq)
    least = np.where(solved.any(axis=1), np.where(solved, dq, np.inf).min(axis=1), np.nan)
    return {"delta_q": dq.astype(np.float32), "gc": gc, "arm_angle": psi.astype(np.float32),
            "attitude_measure": att.astype(np.float32), "min_delta_q": least.astype(np.float32),
            "solved_share": solved.mean(axis=1).astype(np.float32),
            "mean_attitude_measure": att.mean(axis=1).astype(np.float32)}


def run_block(robot: SRSArm | SpaceRobot, path: str, b: int) -> int:
    """Compute block b of the map at ``path`` and write it, then its done flag (a worker's task)."""
    import zarr

    g = zarr.open_group(path, mode="r+")
    spec = json.loads(g.attrs["spec"])
    axes = tuple(np.asarray(g[name][:]) for name in ("x", "y", "z"))
    n_pos = int(np.prod([a.size for a in axes]))
    lo, hi = b * spec["block"], min((b + 1) * spec["block"], n_pos)
    positions, rot = _positions(axes, lo, hi), orientations(spec["orientations"])
    if spec["kind"] == "disturbance":
        assert isinstance(robot, SpaceRobot)
        values = disturbance_values(robot, positions, rot, np.asarray(spec["q_start"]), spec["bound"])
    else:
        values = block_values(robot.arm if isinstance(robot, SpaceRobot) else robot, positions, rot,
                              float(spec.get("margin", 0.0)))
    for name, v in values.items():
        g[name][lo:hi] = v
    g["done"][b] = True
    return b


def _create(path: Path, spec: dict[str, object], axes: Sequence[NDArray[np.float64]], n_blocks: int) -> None:
    import zarr

    g = zarr.open_group(str(path), mode="w-")
    g.attrs["spec"] = json.dumps(spec, sort_keys=True)
    n_pos = int(np.prod([a.size for a in axes]))
    n_o, block = int(str(spec["orientations"])), int(str(spec["block"]))
    for name, a in zip(("x", "y", "z"), axes, strict=True):
        g.create_array(name, data=a, chunks=(a.size,)).attrs["units"] = "m"
    fields, reduced = KINDS[str(spec["kind"])]
    for name in fields:
        g.create_array(name, shape=(n_pos, n_o), chunks=(block, n_o), dtype=_DTYPES.get(name, np.float32),
                       fill_value=0).attrs["units"] = _UNITS[name]
    for name in reduced:
        g.create_array(name, shape=(n_pos,), chunks=(block,), dtype=np.float32,
                       fill_value=0).attrs["units"] = _UNITS[name]
    g.create_array("done", shape=(n_blocks,), chunks=(1,), dtype=bool, fill_value=False)
    g.attrs["digest"] = _spec_digest(spec)  # last: a store with a digest has every array


def _pending(path: Path, spec: dict[str, object], axes: Sequence[NDArray[np.float64]],
             n_blocks: int) -> list[int]:
    """The blocks still to compute, creating the store when there is none."""
    import zarr

    if path.exists() and not (path / "zarr.json").exists():
        if path.is_dir() and not any(path.iterdir()):
            path.rmdir()
        else:
            raise InvalidArgumentError("out", str(path),
                                       "a new path or a map store (it holds something else)")
    if not path.exists():
        _create(path, spec, axes, n_blocks)
        return list(range(n_blocks))
    g = zarr.open_group(str(path), mode="r")
    if "digest" not in g.attrs:
        raise ArmAngleError(f"{path} is an unfinished store (its creation was interrupted); remove it")
    if g.attrs.get("digest") != _spec_digest(spec):
        raise ArmAngleError(f"{path} holds a different map (another arm, grid, orientation set or block "
                            "size); choose another --out or remove it")
    return [int(b) for b in np.flatnonzero(~np.asarray(g["done"][:]))]


def _client(scheduler: str | None, workers: int | None, dashboard: bool) -> tuple[object, Callable[[], None]]:
    """A dask client: an embedded LocalCluster on 127.0.0.1 (scheduler None) or an existing one."""
    from distributed import Client, LocalCluster

    if scheduler is None:
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                               processes=True, host="127.0.0.1",
                               dashboard_address="127.0.0.1:0" if dashboard else None, silence_logs=40)
        client = Client(cluster)

        def close() -> None:
            client.close()
            cluster.close()

        return client, close
    try:
        client = Client(scheduler, timeout="5s")
    except (OSError, TimeoutError) as exc:
        raise InvalidArgumentError("scheduler", scheduler,
                                   f"the address of a running dask scheduler ({exc})") from None
    return client, client.close


def capability_map(arm: SRSArm, out: str | os.PathLike[str], *, resolution: float = 0.05,
                   n_orientations: int = 64, bounds: ArrayLike | None = None, block: int = BLOCK,
                   scheduler: str | None = None, workers: int | None = None, dashboard: bool = False,
                   retries: int = 3, progress: bool = False, margin: float = 0.0) -> MapRun:
    """Compute (or finish) the capability map of ``arm`` into the zarr store ``out``
    (module docstring); ``margin`` [rad] moves every joint limit inward first.

    Args:
        arm: The arm.
        out: Path of the zarr store (created, or resumed when it holds this map).
        resolution: Position grid spacing [m].
        n_orientations: Size of the orientation set (:func:`orientations`).
        bounds: (3, 2) [low, high] per axis [m]; default :func:`map_bounds`.
        block: Positions per block (task and chunk).
        scheduler: None (embedded LocalCluster), "serial" (this process), or the address of
            a dask scheduler ("tcp://HOST:PORT").
        workers: Worker processes of the embedded cluster (default one per core).
        dashboard: Serve the embedded cluster's dashboard (on 127.0.0.1).
        retries: Times a task is retried when its worker dies.
        progress: Show dask's progress bar.
        margin: Move every joint limit inward by this much [rad] first.

    Returns:
        A :class:`MapRun`; read the map with :func:`open_map`.

    Raises:
        InvalidArgumentError: Bad resolution, bounds, sizes, or a scheduler that does not answer.
        ArmAngleError: The store holds a different map.
    """
    axes, spec = _grid(arm, resolution, bounds, n_orientations, block)
    if not (np.isfinite(margin) and margin >= 0):
        raise InvalidArgumentError("margin", margin, "a non-negative number of radians")
    arm.joint_limits.inward(margin)  # raises where the margin leaves no range
    spec = {**spec, "kind": "capability", "margin": float(margin)}
    return _run(arm, Path(out).resolve(), spec, axes, scheduler, workers, dashboard, retries, progress)


def disturbance_map(robot: SpaceRobot, out: str | os.PathLike[str], q_start: ArrayLike, *,
                    resolution: float = 0.1, n_orientations: int = 4, bound: float | None = None,
                    bounds: ArrayLike | None = None, block: int = 16, scheduler: str | None = None,
                    workers: int | None = None, dashboard: bool = False, retries: int = 3,
                    progress: bool = False) -> MapRun:
    """Compute (or finish) the base-disturbance map of a SpaceRobot into ``out``: per target
    (position grid x ``n_orientations`` orientations) the least |delta_q| of the motion from
    ``q_start`` (:func:`disturbance_values`); the other arguments as in :func:`capability_map`,
    ``bound`` the attitude bound whose feasible measure is stored (None: not computed)."""
    if not isinstance(robot, SpaceRobot):
        raise InvalidArgumentError("robot", type(robot).__name__, "a SpaceRobot")
    axes, spec = _grid(robot.arm, resolution, bounds, n_orientations, block)
    q0 = np.asarray(q_start, dtype=float)
    if q0.shape != (7,) or not np.isfinite(q0).all():
        raise InvalidArgumentError("q_start", np.asarray(q_start).tolist(), "7 finite joint values [rad]")
    if bound is not None and not (np.isfinite(bound) and bound >= 0):
        raise InvalidArgumentError("bound", bound, "a non-negative attitude bound, or None")
    spec = {**spec, "kind": "disturbance", "q_start": q0.tolist(),
            "bound": None if bound is None else float(bound), "robot": _robot_numbers(robot)}
    return _run(robot, Path(out).resolve(), spec, axes, scheduler, workers, dashboard, retries, progress)


def _grid(arm: SRSArm, resolution: float, bounds: ArrayLike | None, n_orientations: int,
          block: int) -> tuple[tuple[NDArray[np.float64], ...], dict[str, object]]:
    """The position axes and the store's identity of a map, every size checked."""
    if int(block) != block or block < 1:
        raise InvalidArgumentError("block", block, "a positive whole number of positions")
    b = map_bounds(arm) if bounds is None else np.asarray(bounds, dtype=float)
    axes = position_axes(resolution, b)
    return axes, _spec(arm, resolution, b, len(orientations(n_orientations)), int(block))


def _robot_numbers(robot: SpaceRobot) -> str:
    """A digest of everything that sets a SpaceRobot's dynamics (for the store's identity)."""
    from .dynamics import model_parameters

    return hashlib.sha256(np.ascontiguousarray(model_parameters(robot)).tobytes()).hexdigest()[:16]


def _run(robot: SRSArm | SpaceRobot, path: Path, spec: dict[str, object], axes: Sequence[NDArray[np.float64]],
         scheduler: str | None, workers: int | None, dashboard: bool, retries: int, progress: bool) -> MapRun:
    """Create or resume the store and compute its pending blocks."""
    block = int(str(spec["block"]))
    n_pos = int(np.prod([a.size for a in axes]))
    n_blocks = -(-n_pos // block)
    todo = _pending(path, spec, axes, n_blocks)
    if scheduler == "serial":
        done = [run_block(robot, str(path), i) for i in todo]
    else:
        client, close = _client(scheduler, workers, dashboard)
        try:
            futures = client.map(run_block, [robot] * len(todo), [str(path)] * len(todo),  # type: ignore[attr-defined]
                                 todo, retries=retries, pure=False)
            if progress:
                from distributed import progress as show

                show(futures)
            done = client.gather(futures)  # type: ignore[attr-defined]
        finally:
            close()
    n_orient = int(str(spec["orientations"]))
    evaluations = sum(min((i + 1) * block, n_pos) - i * block for i in done) * n_orient
    return MapRun(path, n_blocks, tuple(sorted(done)), evaluations)


def open_map(path: str | os.PathLike[str]) -> Dataset:
    """The map at ``path`` as an xarray Dataset with dims (x, y, z[, orientation]), coordinates
    in metres and each variable's units in its attributes; positions of unfinished blocks are
    NaN (``done`` says which blocks are finished)."""
    import xarray as xr
    import zarr

    g = zarr.open_group(str(path), mode="r")
    spec = json.loads(g.attrs["spec"])
    axes = {name: np.asarray(g[name][:]) for name in ("x", "y", "z")}
    shape = tuple(a.size for a in axes.values())
    done = np.repeat(np.asarray(g["done"][:]), spec["block"])[: int(np.prod(shape))]
    data = {}
    for name in (*KINDS[spec["kind"]][0], *KINDS[spec["kind"]][1]):
        v = np.asarray(g[name][:]).astype(float)
        v[~done] = np.nan
        dims = ("x", "y", "z", "orientation") if v.ndim == 2 else ("x", "y", "z")
        data[name] = (dims, v.reshape(shape + v.shape[1:]), {"units": _UNITS[name]})
    coords = {k: (k, v, {"units": "m"}) for k, v in axes.items()}
    return xr.Dataset(data, coords=coords, attrs={"spec": g.attrs["spec"], "complete": bool(done.all())})
