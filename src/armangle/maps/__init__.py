"""Workspace maps on dask, stored as zarr datasets that xarray opens: :func:`capability_map`,
:func:`disturbance_map` and :func:`open_map` (defined in :mod:`armangle.maps.store`, imported on
first use so that ``armangle.maps.values`` stays light)."""

from __future__ import annotations

import importlib

__all__ = ["capability_map", "disturbance_map", "open_map"]


def __getattr__(name: str) -> object:
    if name in __all__:
        return getattr(importlib.import_module("armangle.maps.store"), name)
    raise AttributeError(f"module 'armangle.maps' has no attribute {name!r}")
