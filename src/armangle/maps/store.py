r"""Capability maps of an arm, and base-disturbance maps of a space robot, over the workspace,
computed in chunks on dask.distributed and stored chunk by chunk in zarr (``armangle map``).

The values per (position, orientation) and per position are those of
:mod:`armangle.maps.values`.

**The store** is a standard Zarr dataset that ``xarray.open_zarr`` opens lazily, with dims
(x, y, z, orientation), coordinates, CF-style units and native dtypes; entries not computed yet
are NaN or a fill value no computed entry takes (:mod:`armangle.maps.layout`; :func:`open_map`).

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
import logging
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armangle.collision.shapes import check_clearance
from armangle.exceptions import ArmAngleError, InvalidArgumentError
from armangle.maps.layout import (
    LAYOUT,
    block_grid,
    block_slices,
    blocks_done,
    chunk_shape,
    map_fields,
    open_map,
    pending_blocks,
    spec_digest,
)
from armangle.maps.values import (
    KINDS,
    block_values,
    collision_block_values,
    disturbance_values,
    map_bounds,
    orientations,
    position_axes,
)
from armangle.objectives import get_objective
from armangle.robots import SpaceRobot, SRSArm

__all__ = ["BLOCK", "KINDS", "MapInterrupted", "MapRun", "block_values", "capability_map", "disturbance_map",
           "disturbance_values", "map_bounds", "map_fields", "open_map", "orientations", "position_axes",
           "run_block"]

#: Positions per block (one task, one chunk of every array), about.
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


class MapInterrupted(KeyboardInterrupt):
    """Ctrl-C during a map run: the message says how many blocks are done and that the same
    call resumes. Attributes ``done`` and ``blocks``."""

    def __init__(self, path: Path, done: int, blocks: int) -> None:
        super().__init__(f"interrupted with {done} of {blocks} blocks of {path} done; "
                         "rerun the same command to resume")
        self.done, self.blocks = done, blocks


def _spec(arm: SRSArm, resolution: float, bounds: NDArray[np.float64], n_orient: int,
          block: int) -> dict[str, object]:
    arm_numbers = [arm.d_bs, arm.d_se, arm.d_ew, arm.d_wt, *arm.lower, *arm.upper, *arm.joint_sign,
                   *arm.joint_offset, *arm.dh0_transform.ravel(), *arm.tool_transform.ravel()]
    return {"arm": arm.name, "arm_numbers": [float(v) for v in arm_numbers],
            "resolution": float(resolution), "bounds": bounds.tolist(), "orientations": int(n_orient),
            "block": int(block), "layout": LAYOUT}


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
    arrays = {name: g[name] for name in (*names, "done")}
    store = _Store(spec, axes, orientations(spec["orientations"]), arrays)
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
    shape = tuple(a.size for a in axes)
    where = block_slices(shape, spec["chunks"], b)
    sub = [a[s] for a, s in zip(axes, where, strict=True)]
    grid = np.meshgrid(*sub, indexing="ij")
    positions = np.stack([g.ravel() for g in grid], axis=1)  # C order over x, y, z
    if spec["kind"] == "disturbance":
        assert isinstance(robot, SpaceRobot)
        values = disturbance_values(robot, positions, rot, np.asarray(spec["q_start"]), spec["bound"],
                                    spec.get("objective", "disturbance"))
    elif spec.get("collision"):
        values = collision_block_values(robot.arm if isinstance(robot, SpaceRobot) else robot, positions, rot,
                                        float(spec.get("margin", 0.0)), float(spec.get("clearance", 0.0)),
                                        threads=threads)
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
                   retries: int = 3, progress: bool = False, margin: float = 0.0, collision: bool = False,
                   clearance: float = 0.0) -> MapRun:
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
        collision: Count only collision-free solutions of the arm's capsule scene
            (:func:`armangle.maps.values.collision_block_values`, the native covering; slower).
        clearance: The least distance of every checked pair with ``collision`` [m].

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
    if collision:
        spec = {**spec, "collision": True, "clearance": check_clearance(clearance)}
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
    spec = _spec(arm, resolution, b, len(orientations(n_orientations)), int(block))
    return axes, {**spec, "chunks": list(chunk_shape([a.size for a in axes], int(block)))}


def _robot_numbers(robot: SpaceRobot) -> str:
    """A digest of everything that sets a SpaceRobot's dynamics (for the store's identity)."""
    from armangle.space.dynamics import model_parameters

    return hashlib.sha256(np.ascontiguousarray(model_parameters(robot)).tobytes()).hexdigest()[:16]


def _say(progress: bool, text: str) -> None:
    if progress:
        print(text, file=sys.stderr, flush=True)


def _run(robot: SRSArm | SpaceRobot, path: Path, spec: dict[str, Any], axes: Sequence[NDArray[np.float64]],
         scheduler: str | None, workers: int | None, dashboard: bool, retries: int, progress: bool) -> MapRun:
    """Create or resume the store and compute its pending blocks; Ctrl-C raises
    :class:`MapInterrupted`."""
    shape = tuple(a.size for a in axes)
    n_blocks = int(np.prod(block_grid(shape, spec["chunks"])))
    try:
        todo = pending_blocks(path, spec, axes, n_blocks)
        digest = spec_digest(spec)
        _say(progress, f"{path}: {n_blocks} blocks, {n_blocks - len(todo)} done before, "
                       f"{len(todo)} to compute")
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
            except KeyboardInterrupt:
                # the embedded scheduler's coroutines are cancelled mid-sleep as it closes and it
                # logs each CancelledError with a traceback; the interruption is reported in one line
                logging.getLogger("distributed").setLevel(logging.CRITICAL)
                raise
            finally:
                close()
    except KeyboardInterrupt:
        raise MapInterrupted(path, blocks_done(path), n_blocks) from None
    n_orient, per_block = int(spec["orientations"]), [
        int(np.prod([s.stop - s.start for s in block_slices(shape, spec["chunks"], i)])) for i in done]
    return MapRun(path, n_blocks, tuple(sorted(done)), sum(per_block) * n_orient)
