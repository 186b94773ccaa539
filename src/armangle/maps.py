r"""Capability maps of an arm, and base-disturbance maps of a space robot, over the workspace,
computed in chunks on dask.distributed and stored chunk by chunk in zarr (``armangle map``).

The values per (position, orientation) and per position are those of
:mod:`armangle.map_values`.

**The store** is a plain Zarr (format 3) group that ``xarray.open_zarr`` opens lazily: every
array names its dimensions, (x, y, z, orientation) for the per-pair fields and (x, y, z) for
the per-position ones; x, y, z are coordinates in metres, ``orientation`` an index with the
orientations' unit quaternions as the coordinates ``qw``, ``qx``, ``qy``, ``qz``; every field
has CF-style ``units`` and ``long_name`` attributes and its own dtype (the GC bit mask
``families`` is int16, ``gc`` int8). Entries not computed yet read as NaN (the float fields)
or as the integer fields' fill value (:data:`~armangle.map_values.NOT_COMPUTED`, never a value
a computed entry takes); a disturbance map computed without an attitude bound has no
attitude fields. :func:`open_map` is ``xarray.open_zarr`` with the ``complete`` attribute.

**How it runs.** The (x, y, z) grid is cut into blocks of about ``block`` positions (one chunk
of every array each); a block is one task, which computes its positions and writes its chunks,
then sets its ``done`` flag. Blocks that are done are never computed again: a run that was
interrupted, crashed or lost a worker resumes where it stopped, and no chunk is written twice
with different values (a block's writes are idempotent). By default an embedded
``distributed.LocalCluster`` runs one single-threaded worker process per core, with
scheduler, workers and dashboard on 127.0.0.1 only; ``scheduler="tcp://HOST:PORT"`` uses an
existing cluster (its workers must see the store's path), ``scheduler="serial"`` runs in this
process without dask. Tasks are retried ``retries`` times when a worker dies. Ctrl-C raises
:class:`MapInterrupted`, which says how many blocks are done.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .exceptions import ArmAngleError, InvalidArgumentError
from .map_values import (
    BOUND_FIELDS,
    DTYPES,
    KINDS,
    NOT_COMPUTED,
    block_values,
    disturbance_values,
    field_attrs,
    map_bounds,
    orientation_quaternions,
    orientations,
    position_axes,
)
from .robots import SpaceRobot, SRSArm

if TYPE_CHECKING:
    from xarray import Dataset

__all__ = ["BLOCK", "KINDS", "MapInterrupted", "MapRun", "block_values", "capability_map", "disturbance_map",
           "disturbance_values", "map_bounds", "map_fields", "open_map", "orientations", "position_axes",
           "run_block"]

#: Positions per block (one task, one chunk of every array), about.
BLOCK = 512
#: The store layout (part of a store's identity: a store of another layout is another map).
LAYOUT = 2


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


class MapInterrupted(KeyboardInterrupt):
    """Ctrl-C during a map run: the message says how many blocks are done and that the same
    call resumes. Attributes ``done`` and ``blocks``."""

    def __init__(self, path: Path, done: int, blocks: int) -> None:
        super().__init__(f"interrupted with {done} of {blocks} blocks of {path} done; "
                         "rerun the same command to resume")
        self.done, self.blocks = done, blocks


def map_fields(kind: str, bound: float | None = None) -> tuple[str, ...]:
    """The fields a map of ``kind`` stores (a disturbance map's attitude fields need a bound)."""
    fields, reduced = KINDS[kind]
    return tuple(n for n in (*fields, *reduced) if bound is not None or n not in BOUND_FIELDS)


def _spec_digest(spec: dict[str, object]) -> str:
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:16]


def _spec(arm: SRSArm, resolution: float, bounds: NDArray[np.float64], n_orient: int,
          block: int) -> dict[str, object]:
    arm_numbers = [arm.d_bs, arm.d_se, arm.d_ew, arm.d_wt, *arm.lower, *arm.upper, *arm.joint_sign,
                   *arm.joint_offset, *arm.dh0_transform.ravel(), *arm.tool_transform.ravel()]
    return {"arm": arm.name, "arm_numbers": [float(v) for v in arm_numbers],
            "resolution": float(resolution), "bounds": bounds.tolist(), "orientations": int(n_orient),
            "block": int(block), "layout": LAYOUT}


def _chunk_shape(shape: Sequence[int], block: int) -> tuple[int, int, int]:
    """The (x, y, z) chunk of a block of about ``block`` positions: whole z columns first."""
    cz = min(shape[2], block)
    cy = min(shape[1], max(1, block // cz))
    cx = min(shape[0], max(1, block // (cz * cy)))
    return cx, cy, cz


def _grid_of_blocks(shape: Sequence[int], chunks: Sequence[int]) -> tuple[int, ...]:
    return tuple(-(-n // c) for n, c in zip(shape, chunks, strict=True))


def _block_slices(shape: Sequence[int], chunks: Sequence[int], b: int) -> tuple[slice, ...]:
    """The (x, y, z) index ranges of block b (C order over the grid of chunks)."""
    index = np.unravel_index(b, _grid_of_blocks(shape, chunks))
    return tuple(slice(int(i) * c, min((int(i) + 1) * c, n)) for i, c, n in zip(index, chunks, shape, strict=True))


class _Store(NamedTuple):
    """A store opened by :func:`run_block`: its spec, axes, orientations and arrays."""

    spec: dict[str, Any]
    axes: tuple[NDArray[np.float64], ...]
    rotations: NDArray[np.float64]
    arrays: dict[str, Any]


#: Stores opened in this process by (path, spec digest): opening a store and its arrays
#: costs about 12 ms, a twentieth of a block. A store removed and created again with the
#: same digest has the same arrays, so its handles stay valid.
_OPENED: dict[tuple[str, str], _Store] = {}


def _open_store(path: str, digest: str | None) -> _Store:
    import zarr

    if digest is not None and (path, digest) in _OPENED:
        return _OPENED[(path, digest)]
    g = zarr.open_group(path, mode="r+", use_consolidated=False)
    spec = json.loads(str(g.attrs["spec"]))
    if digest is not None and g.attrs.get("digest") != digest:
        raise ArmAngleError(f"{path} holds a different map than the one this task belongs to")
    axes = tuple(np.asarray(g[name][:]) for name in ("x", "y", "z"))
    names = map_fields(spec["kind"], spec.get("bound"))
    store = _Store(spec, axes, orientations(spec["orientations"]), {name: g[name] for name in (*names, "done")})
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
    (:func:`armangle.map_values.block_values`; dask's workers, one per core, take 1)."""
    store = _open_store(path, digest)
    spec, axes, rot = store.spec, store.axes, store.rotations
    shape = tuple(a.size for a in axes)
    where = _block_slices(shape, spec["chunks"], b)
    sub = [a[s] for a, s in zip(axes, where, strict=True)]
    grid = np.meshgrid(*sub, indexing="ij")
    positions = np.stack([g.ravel() for g in grid], axis=1)  # C order over x, y, z
    if spec["kind"] == "disturbance":
        assert isinstance(robot, SpaceRobot)
        values = disturbance_values(robot, positions, rot, np.asarray(spec["q_start"]), spec["bound"])
    else:
        values = block_values(robot.arm if isinstance(robot, SpaceRobot) else robot, positions, rot,
                              float(spec.get("margin", 0.0)), threads)
    block_shape = tuple(a.size for a in sub)
    for name, array in store.arrays.items():
        if name != "done":
            v = values[name]
            array[where] = v.reshape(block_shape + v.shape[1:])
    store.arrays["done"][b] = True
    return b


def _create(path: Path, spec: dict[str, Any], axes: Sequence[NDArray[np.float64]], n_blocks: int) -> None:
    import zarr

    g = zarr.open_group(str(path), mode="w-")
    g.attrs.update({"spec": json.dumps(spec, sort_keys=True), "Conventions": "CF-1.10",
                    "title": f"armangle {spec['kind']} map of {spec['arm']}"})
    chunks, n_o = tuple(spec["chunks"]), int(spec["orientations"])
    for name, a in zip(("x", "y", "z"), axes, strict=True):
        g.create_array(name, data=a, chunks=(a.size,), dimension_names=[name]).attrs.update(
            {"units": "m", "long_name": f"tool position {name} in the arm's base frame", "axis": name.upper()})
    g.create_array("orientation", data=np.arange(n_o, dtype=np.int32), dimension_names=["orientation"]
                   ).attrs.update({"units": "1", "long_name": "index of the tool orientation"})
    quats = orientation_quaternions(n_o)
    for k, name in enumerate(("qw", "qx", "qy", "qz")):
        g.create_array(name, data=quats[:, k], dimension_names=["orientation"]).attrs.update(
            {"units": "1", "long_name": f"tool orientation, unit quaternion component {name[1]}"})
    fields = KINDS[str(spec["kind"])][0]
    for name in map_fields(str(spec["kind"]), spec.get("bound")):
        dtype = DTYPES.get(name, np.float32)
        fill = NOT_COMPUTED.get(name, np.nan)
        per_pair = name in fields
        arr = g.create_array(name, shape=tuple(a.size for a in axes) + ((n_o,) if per_pair else ()),
                             chunks=chunks + ((n_o,) if per_pair else ()), dtype=dtype, fill_value=fill,
                             dimension_names=["x", "y", "z", "orientation"] if per_pair else ["x", "y", "z"])
        arr.attrs.update(field_attrs(name) | ({"coordinates": "qw qx qy qz"} if per_pair else {}))
    g.create_array("done", shape=(n_blocks,), chunks=(1,), dtype=bool, fill_value=False,
                   dimension_names=["block"]).attrs["long_name"] = "the block is computed"
    g.attrs["digest"] = _spec_digest(spec)  # after every array: a store with a digest has them all
    with warnings.catch_warnings():  # zarr's note that format 3 has no consolidated metadata yet
        warnings.simplefilter("ignore")
        zarr.consolidate_metadata(str(path))  # what xarray.open_zarr reads first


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
    g = zarr.open_group(str(path), mode="r", use_consolidated=False)
    if "digest" not in g.attrs:
        raise ArmAngleError(f"{path} is an unfinished store (its creation was interrupted); remove it")
    if g.attrs.get("digest") != _spec_digest(spec):
        raise ArmAngleError(f"{path} holds a different map (another arm, grid, orientation set, block "
                            "size or store layout); choose another --out or remove it")
    return [int(b) for b in np.flatnonzero(~np.asarray(g["done"][:]))]


def _preload_forkserver() -> None:
    """Make the forkserver of dask's worker processes import distributed and this module
    (replacing dask's own list, which it sets on its first use; the server starts with
    the first worker)."""
    from distributed.utils import get_mp_context

    ctx = get_mp_context()
    if hasattr(ctx, "set_forkserver_preload"):
        ctx.set_forkserver_preload(["distributed", __name__])


def _ctrl_c_stays_here() -> Any:
    """A worker plugin that makes the embedded cluster's workers ignore SIGINT: Ctrl-C in a
    terminal reaches the whole process group, and this process alone stops the run (its
    workers would each print a traceback). Pickled by value (cloudpickle), so a worker
    needs nothing but distributed to run it."""
    from distributed.diagnostics.plugin import WorkerPlugin

    class IgnoreCtrlC(WorkerPlugin):
        name = "armangle-ignore-ctrl-c"

        def setup(self, worker: object) -> None:
            import signal
            import threading

            if threading.current_thread() is threading.main_thread():
                signal.signal(signal.SIGINT, signal.SIG_IGN)

    return IgnoreCtrlC()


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
        client.register_plugin(_ctrl_c_stays_here())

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
    spec = _spec(arm, resolution, b, len(orientations(n_orientations)), int(block))
    return axes, {**spec, "chunks": list(_chunk_shape([a.size for a in axes], int(block)))}


def _robot_numbers(robot: SpaceRobot) -> str:
    """A digest of everything that sets a SpaceRobot's dynamics (for the store's identity)."""
    from .dynamics import model_parameters

    return hashlib.sha256(np.ascontiguousarray(model_parameters(robot)).tobytes()).hexdigest()[:16]


def _say(progress: bool, text: str) -> None:
    if progress:
        print(text, file=sys.stderr, flush=True)


def _blocks_done(path: Path) -> int:
    import zarr

    try:
        return int(np.asarray(zarr.open_group(str(path), mode="r", use_consolidated=False)["done"][:]).sum())
    except Exception:  # noqa: BLE001 - the store is being created: nothing is done
        return 0


def _run(robot: SRSArm | SpaceRobot, path: Path, spec: dict[str, Any], axes: Sequence[NDArray[np.float64]],
         scheduler: str | None, workers: int | None, dashboard: bool, retries: int, progress: bool) -> MapRun:
    """Create or resume the store and compute its pending blocks; Ctrl-C raises
    :class:`MapInterrupted`."""
    shape = tuple(a.size for a in axes)
    n_blocks = int(np.prod(_grid_of_blocks(shape, spec["chunks"])))
    try:
        todo = _pending(path, spec, axes, n_blocks)
        digest = _spec_digest(spec)
        _say(progress, f"{path}: {n_blocks} blocks, {n_blocks - len(todo)} done before, {len(todo)} to compute")
        if scheduler == "serial" or not todo:
            done = []
            for k, i in enumerate(todo):
                done.append(run_block(robot, str(path), i, digest))
                _say(progress and (k + 1) % max(1, len(todo) // 20) == 0, f"  {k + 1} of {len(todo)} blocks")
        else:
            _say(progress, "starting the dask workers (a few seconds)" if scheduler is None
                 else f"connecting to the dask scheduler at {scheduler}")
            client, close = _client(scheduler, workers, dashboard)
            try:
                futures = client.map(run_block, [robot] * len(todo), [str(path)] * len(todo),  # type: ignore[attr-defined]
                                     todo, [digest] * len(todo), [1] * len(todo), retries=retries, pure=False)
                if progress:
                    from distributed import progress as show

                    _say(progress, f"computing on {len(client.nthreads())} workers")  # type: ignore[attr-defined]
                    show(futures)
                    print(file=sys.stderr)
                done = client.gather(futures)  # type: ignore[attr-defined]
            finally:
                close()
    except KeyboardInterrupt:
        raise MapInterrupted(path, _blocks_done(path), n_blocks) from None
    n_orient, per_block = int(spec["orientations"]), [
        int(np.prod([s.stop - s.start for s in _block_slices(shape, spec["chunks"], i)])) for i in done]
    return MapRun(path, n_blocks, tuple(sorted(done)), sum(per_block) * n_orient)


def open_map(path: str | os.PathLike[str]) -> Dataset:
    """The map at ``path``: ``xarray.open_zarr`` (lazy, on dask) with the attribute ``complete``
    (every block done). Dims (x, y, z[, orientation]), coordinates in metres and the
    orientations' quaternions ``qw``, ``qx``, ``qy``, ``qz``; entries not computed yet are NaN
    (or the integer fields' fill value, module docstring).

    Raises:
        InvalidArgumentError: No map store at ``path``.
    """
    import xarray as xr

    p = Path(path)
    if not (p / "zarr.json").is_file():
        raise InvalidArgumentError("store", str(path), "the path of a map store (written by armangle map)")
    attrs = json.loads((p / "zarr.json").read_text()).get("attributes", {})
    if "spec" not in attrs:
        raise InvalidArgumentError("store", str(path), "a map store (it is another zarr store)")
    if json.loads(attrs["spec"]).get("layout") != LAYOUT:
        raise ArmAngleError(f"{path} was written by an older armangle (another store layout); compute it again")
    ds = xr.open_zarr(p)
    ds.attrs["complete"] = bool(ds["done"].values.all())
    return ds
