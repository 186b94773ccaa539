r"""Capability maps of an arm, and base-disturbance maps of a space robot, over the workspace,
computed in chunks on dask.distributed and stored chunk by chunk in zarr (``armangle map``).

The values per (position, orientation) and per position are those of
:mod:`armangle.maps.values`.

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
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle.exceptions import ArmAngleError, InvalidArgumentError
from armangle.maps.values import (
    DTYPES,
    KINDS,
    UNITS,
    block_values,
    disturbance_values,
    map_bounds,
    orientations,
    position_axes,
)
from armangle.objectives import get_objective
from armangle.robots import SpaceRobot, SRSArm

if TYPE_CHECKING:
    from xarray import Dataset

__all__ = ["BLOCK", "KINDS", "MapRun", "block_values", "capability_map", "disturbance_map",
           "disturbance_values", "map_bounds", "open_map", "orientations", "position_axes", "run_block"]

#: Positions per block (one task, one chunk of every array).
BLOCK = 512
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


def _spec_digest(spec: dict[str, object]) -> str:
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:16]


def _spec(arm: SRSArm, resolution: float, bounds: NDArray[np.float64], n_orient: int,
          block: int) -> dict[str, object]:
    arm_numbers = [arm.d_bs, arm.d_se, arm.d_ew, arm.d_wt, *arm.lower, *arm.upper, *arm.joint_sign,
                   *arm.joint_offset, *arm.dh0_transform.ravel(), *arm.tool_transform.ravel()]
    return {"arm": arm.name, "arm_numbers": [float(v) for v in arm_numbers],
            "resolution": float(resolution), "bounds": bounds.tolist(), "orientations": int(n_orient),
            "block": int(block)}


def _positions(axes: Sequence[NDArray[np.float64]], lo: int, hi: int) -> NDArray[np.float64]:
    """Flat positions lo..hi-1 (C order over x, y, z) [m]."""
    shape = tuple(a.size for a in axes)
    ix, iy, iz = np.unravel_index(np.arange(lo, hi), shape)
    return np.stack([axes[0][ix], axes[1][iy], axes[2][iz]], axis=1)


class _Store(NamedTuple):
    """A store opened by :func:`run_block`: its spec, axes, orientations and arrays."""

    spec: dict[str, Any]
    axes: tuple[NDArray[np.float64], ...]
    rotations: NDArray[np.float64]
    arrays: dict[str, Any]


#: Stores opened in this process by (path, spec digest): opening a store and its ten arrays
#: costs about 12 ms, a twentieth of a block. A store removed and created again with the
#: same digest has the same arrays, so its handles stay valid.
_OPENED: dict[tuple[str, str], _Store] = {}


def _open_store(path: str, digest: str | None) -> _Store:
    import zarr

    if digest is not None and (path, digest) in _OPENED:
        return _OPENED[(path, digest)]
    g = zarr.open_group(path, mode="r+")
    spec = json.loads(g.attrs["spec"])
    if digest is not None and g.attrs.get("digest") != digest:
        raise ArmAngleError(f"{path} holds a different map than the one this task belongs to")
    axes = tuple(np.asarray(g[name][:]) for name in ("x", "y", "z"))
    fields, reduced = KINDS[spec["kind"]]
    store = _Store(spec, axes, orientations(spec["orientations"]),
                   {name: g[name] for name in (*fields, *reduced, "done")})
    if digest is not None:
        if len(_OPENED) >= 8:
            _OPENED.clear()
        _OPENED[(path, digest)] = store
    return store


def run_block(robot: SRSArm | SpaceRobot, path: str, b: int, digest: str | None = None,
              threads: int | None = None) -> int:
    """Compute block b of the map at ``path`` and write it, then its done flag (a worker's
    task). With the store's spec ``digest``, the opened store is kept for the next block
    of the same map in this process. ``threads``: of the capability values' native loop
    (:func:`armangle.maps.values.block_values`; dask's workers, one per core, take 1)."""
    store = _open_store(path, digest)
    spec, axes, rot = store.spec, store.axes, store.rotations
    n_pos = int(np.prod([a.size for a in axes]))
    lo, hi = b * spec["block"], min((b + 1) * spec["block"], n_pos)
    positions = _positions(axes, lo, hi)
    if spec["kind"] == "disturbance":
        assert isinstance(robot, SpaceRobot)
        values = disturbance_values(robot, positions, rot, np.asarray(spec["q_start"]), spec["bound"],
                                    spec.get("objective", "disturbance"))
    else:
        values = block_values(robot.arm if isinstance(robot, SpaceRobot) else robot, positions, rot,
                              float(spec.get("margin", 0.0)), threads)
    for name, v in values.items():
        store.arrays[name][lo:hi] = v
    store.arrays["done"][b] = True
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
        g.create_array(name, shape=(n_pos, n_o), chunks=(block, n_o), dtype=DTYPES.get(name, np.float32),
                       fill_value=0).attrs["units"] = UNITS[name]
    for name in reduced:
        g.create_array(name, shape=(n_pos,), chunks=(block,), dtype=np.float32,
                       fill_value=0).attrs["units"] = UNITS[name]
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


def _preload_forkserver() -> None:
    """Make the forkserver of dask's worker processes import distributed and this module
    (replacing dask's own list, which it sets on its first use; the server starts with
    the first worker)."""
    from distributed.utils import get_mp_context

    ctx = get_mp_context()
    if hasattr(ctx, "set_forkserver_preload"):
        ctx.set_forkserver_preload(["distributed", __name__])


def _client(scheduler: str | None, workers: int | None, dashboard: bool) -> tuple[object, Callable[[], None]]:
    """A dask client: an embedded LocalCluster on 127.0.0.1 (scheduler None) or an existing one."""
    import dask
    from distributed import Client, LocalCluster

    if scheduler is None:
        # Workers forked from a server that has imported this module start without the 0.4 s
        # import and exit in 0.1 s instead of 0.9 s (measured with spawn, dask's default).
        with dask.config.set({"distributed.worker.multiprocessing-method": "forkserver"}):
            _preload_forkserver()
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
                    progress: bool = False, objective: str = "disturbance") -> MapRun:
    """Compute (or finish) the base-disturbance map of a SpaceRobot into ``out``: per target
    (position grid x ``n_orientations`` orientations) the least |delta_q| of the motion from
    ``q_start`` (:func:`disturbance_values`); the other arguments as in :func:`capability_map`,
    ``bound`` the attitude bound whose feasible measure is stored (None: not computed).
    ``objective``: another registered objective (:mod:`armangle.objectives`) whose least value
    the ``delta_q`` fields then hold."""
    if not isinstance(robot, SpaceRobot):
        raise InvalidArgumentError("robot", type(robot).__name__, "a SpaceRobot")
    get_objective(objective).check_robot(robot)
    axes, spec = _grid(robot.arm, resolution, bounds, n_orientations, block)
    q0 = np.asarray(q_start, dtype=float)
    if q0.shape != (7,) or not np.isfinite(q0).all():
        raise InvalidArgumentError("q_start", np.asarray(q_start).tolist(), "7 finite joint values [rad]")
    if bound is not None and not (np.isfinite(bound) and bound >= 0):
        raise InvalidArgumentError("bound", bound, "a non-negative attitude bound, or None")
    spec = {**spec, "kind": "disturbance", "q_start": q0.tolist(),
            "bound": None if bound is None else float(bound), "robot": _robot_numbers(robot),
            **({} if objective == "disturbance" else {"objective": objective})}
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
    from armangle.space.dynamics import model_parameters

    return hashlib.sha256(np.ascontiguousarray(model_parameters(robot)).tobytes()).hexdigest()[:16]


def _run(robot: SRSArm | SpaceRobot, path: Path, spec: dict[str, object], axes: Sequence[NDArray[np.float64]],
         scheduler: str | None, workers: int | None, dashboard: bool, retries: int, progress: bool) -> MapRun:
    """Create or resume the store and compute its pending blocks."""
    block = int(str(spec["block"]))
    n_pos = int(np.prod([a.size for a in axes]))
    n_blocks = -(-n_pos // block)
    todo = _pending(path, spec, axes, n_blocks)
    digest = _spec_digest(spec)
    if scheduler == "serial":
        done = [run_block(robot, str(path), i, digest) for i in todo]
    else:
        client, close = _client(scheduler, workers, dashboard)
        try:
            futures = client.map(run_block, [robot] * len(todo), [str(path)] * len(todo),  # type: ignore[attr-defined]
                                 todo, [digest] * len(todo), [1] * len(todo), retries=retries, pure=False)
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
        data[name] = (dims, v.reshape(shape + v.shape[1:]), {"units": UNITS[name]})
    coords = {k: (k, v, {"units": "m"}) for k, v in axes.items()}
    return xr.Dataset(data, coords=coords, attrs={"spec": g.attrs["spec"], "complete": bool(done.all())})
