"""A slice of a workspace map (``armangle map plot``): one field over the two other axes at
the grid plane nearest a given coordinate, with a colour bar and units."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from armangle.exceptions import InvalidArgumentError
from armangle.maps.store import open_map
from armangle.viz.plots.style import plt

__all__ = ["FIELDS", "plot_slice"]

#: The per-position fields a slice can show, with their labels.
FIELDS = {"reachability": "reachability index (share of orientations with a feasible GC)",
          "mean_measure": "mean feasible arm-angle measure over orientations [rad]",
          "max_measure": "largest feasible arm-angle measure over orientations [rad]",
          "families_mean": "mean number of feasible GCs",
          "min_delta_q": "least base disturbance |delta_q| over orientations",
          "solved_share": "share of orientations with a solution",
          "mean_attitude_measure": "mean attitude-feasible measure [rad]",
          "max_avoidance": "best joint-limit avoidance over orientations (-1 to 3)"}


def plot_slice(path: str | Path, axis: str, value: float, field: str | None = None) -> Figure:
    """The figure of ``field`` (default the map's first per-position field: reachability, or
    min_delta_q of a disturbance map) on the plane ``axis = value`` [m] (the nearest grid plane).

    Raises:
        InvalidArgumentError: An axis other than x, y, z, no map store at ``path``, or a field
            the map does not have (the message lists those it has).
    """
    if axis not in ("x", "y", "z"):
        raise InvalidArgumentError("slice", axis, "x=..., y=... or z=... [m]")
    ds = open_map(path)
    kind = json.loads(ds.attrs["spec"])["kind"]
    has = [name for name in FIELDS if name in ds and ds[name].dims == ("x", "y", "z")]
    field = has[0] if field is None else field
    if field not in has:
        raise InvalidArgumentError("field", field, f"a field of this {kind} map: {', '.join(has)}")
    coords = np.asarray(ds[axis].values)
    i = int(np.argmin(np.abs(coords - value)))
    plane = ds[field].isel({axis: i})
    other = [a for a in ("x", "y", "z") if a != axis]
    fig, ax = plt.subplots(figsize=(6.4, 5.4), constrained_layout=True)
    img = ax.pcolormesh(ds[other[0]].values, ds[other[1]].values, plane.transpose(other[1], other[0]).values,
                        shading="nearest", cmap="viridis")
    fig.colorbar(img, ax=ax, label=FIELDS[field])
    ax.set(xlabel=f"{other[0]} [m]", ylabel=f"{other[1]} [m]", aspect="equal",
           title=f"{field} at {axis} = {coords[i]:.3f} m")
    return fig
