"""The zarr store of a workspace map (:mod:`armangle.maps.store` computes it): its layout, its blocks,
and opening it as an xarray Dataset.

The store is a plain Zarr (format 3) group that ``xarray.open_zarr`` opens lazily: every
array names its dimensions, (x, y, z, orientation) for the per-pair fields and (x, y, z) for
the per-position ones; x, y, z are coordinates in metres, ``orientation`` an index with the
orientations' unit quaternions as the coordinates ``qw``, ``qx``, ``qy``, ``qz``; every field
has CF-style ``units`` and ``long_name`` attributes and its own dtype (the GC bit mask
``families`` is int16, ``gc`` int8). Entries not computed yet read as NaN (the float fields)
or as the integer fields' fill value (:data:`~armangle.maps.values.NOT_COMPUTED`, never a value
a computed entry takes); a disturbance map computed without an attitude bound has no
attitude fields. The group's attributes hold the map's identity (``spec``, and its
``digest``), and ``done`` (dim ``block``) flags the finished blocks.

A block is one chunk of every array: :func:`chunk_shape` positions of the (x, y, z) grid,
whole z columns first, numbered in C order over the grid of chunks (:func:`block_slices`).
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from armangle.exceptions import ArmAngleError, InvalidArgumentError, MissingDependencyError
from armangle.maps.values import (
    BOUND_FIELDS,
    DTYPES,
    KINDS,
    NOT_COMPUTED,
    field_attrs,
    orientation_quaternions,
)

if TYPE_CHECKING:
    from xarray import Dataset

__all__ = ["LAYOUT", "block_grid", "block_slices", "blocks_done", "chunk_shape", "create_store", "map_fields",
           "open_map", "pending_blocks", "spec_digest"]

#: The store layout (part of a store's identity: a store of another layout is another map).
LAYOUT = 2


def map_fields(kind: str, bound: float | None = None) -> tuple[str, ...]:
    """The fields a map of ``kind`` stores (a disturbance map's attitude fields need a bound)."""
    fields, reduced = KINDS[kind]
    return tuple(n for n in (*fields, *reduced) if bound is not None or n not in BOUND_FIELDS)


def spec_digest(spec: dict[str, object]) -> str:
    """A map's identity: a digest of its spec."""
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:16]


def chunk_shape(shape: Sequence[int], block: int) -> tuple[int, int, int]:
    """The (x, y, z) chunk of a block of about ``block`` positions: whole z columns first."""
    cz = min(shape[2], block)
    cy = min(shape[1], max(1, block // cz))
    cx = min(shape[0], max(1, block // (cz * cy)))
    return cx, cy, cz


def block_grid(shape: Sequence[int], chunks: Sequence[int]) -> tuple[int, ...]:
    """Blocks along x, y, z."""
    return tuple(-(-n // c) for n, c in zip(shape, chunks, strict=True))


def block_slices(shape: Sequence[int], chunks: Sequence[int], b: int) -> tuple[slice, ...]:
    """The (x, y, z) index ranges of block b (C order over the grid of chunks)."""
    index = np.unravel_index(b, block_grid(shape, chunks))
    return tuple(slice(int(i) * c, min((int(i) + 1) * c, n))
                 for i, c, n in zip(index, chunks, shape, strict=True))


def create_store(path: Path, identity: dict[str, object], axes: Sequence[NDArray[np.float64]],
                 n_blocks: int) -> None:
    """Create the store of a map of spec ``identity``: every array, then its digest (module
    docstring)."""
    spec: dict[str, Any] = dict(identity)
    import zarr

    g = zarr.open_group(str(path), mode="w-")
    g.attrs.update({"spec": json.dumps(spec, sort_keys=True), "Conventions": "CF-1.10",
                    "title": f"armangle {spec['kind']} map of {spec['arm']}"})
    chunks, n_o = tuple(spec["chunks"]), int(spec["orientations"])
    for name, a in zip(("x", "y", "z"), axes, strict=True):
        g.create_array(name, data=a, chunks=(a.size,), dimension_names=[name]).attrs.update(
            {"units": "m", "long_name": f"tool position {name} in the arm's base frame",
             "axis": name.upper()})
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
        attrs = field_attrs(name) | ({"coordinates": "qw qx qy qz"} if per_pair else {})
        if name in ("delta_q", "min_delta_q") and "objective" in spec:  # another registered objective
            attrs["long_name"] = f"least value of the objective {spec['objective']} over the GCs" + (
                " and orientations" if name == "min_delta_q" else "")
        arr.attrs.update(attrs)
    g.create_array("done", shape=(n_blocks,), chunks=(1,), dtype=bool, fill_value=False,
                   dimension_names=["block"]).attrs["long_name"] = "the block is computed"
    g.attrs["digest"] = spec_digest(spec)  # after every array: a store with a digest has them all
    with warnings.catch_warnings():  # zarr's note that format 3 has no consolidated metadata yet
        warnings.simplefilter("ignore")
        zarr.consolidate_metadata(str(path))  # what xarray.open_zarr reads first


def pending_blocks(path: Path, spec: dict[str, object], axes: Sequence[NDArray[np.float64]],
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
        create_store(path, spec, axes, n_blocks)
        return list(range(n_blocks))
    g = zarr.open_group(str(path), mode="r", use_consolidated=False)
    if "digest" not in g.attrs:
        raise ArmAngleError(f"{path} is an unfinished store (its creation was interrupted); remove it")
    if g.attrs.get("digest") != spec_digest(spec):
        raise ArmAngleError(f"{path} holds a different map (another arm, grid, orientation set, block "
                            "size or store layout); choose another --out or remove it")
    return [int(b) for b in np.flatnonzero(~np.asarray(g["done"][:]))]


def blocks_done(path: Path) -> int:
    """How many blocks of the store at ``path`` are done (0 while it is being created)."""
    import zarr

    try:
        return int(np.asarray(zarr.open_group(str(path), mode="r", use_consolidated=False)["done"][:]).sum())
    except Exception:  # noqa: BLE001 - the store is being created: nothing is done
        return 0


def open_map(path: str | os.PathLike[str]) -> Dataset:
    """The map at ``path``: ``xarray.open_zarr`` (lazy, on dask) with the attribute ``complete``
    (every block done). Dims (x, y, z[, orientation]), coordinates in metres and the
    orientations' quaternions ``qw``, ``qx``, ``qy``, ``qz``; entries not computed yet are NaN
    (or the integer fields' fill value, module docstring).

    Raises:
        InvalidArgumentError: No map store at ``path``.
    """
    try:
        import xarray as xr
    except ImportError as err:
        raise MissingDependencyError(err.name or "xarray", "maps") from None

    p = Path(path)
    if not (p / "zarr.json").is_file():
        raise InvalidArgumentError("store", str(path), "the path of a map store (written by armangle map)")
    attrs = json.loads((p / "zarr.json").read_text()).get("attributes", {})
    if "spec" not in attrs:
        raise InvalidArgumentError("store", str(path), "a map store (it is another zarr store)")
    if json.loads(attrs["spec"]).get("layout") != LAYOUT:
        raise ArmAngleError(f"{path} was written by an older armangle (another store layout); "
                            "compute it again")
    ds = xr.open_zarr(p)
    ds.attrs["complete"] = bool(ds["done"].values.all())
    return ds
