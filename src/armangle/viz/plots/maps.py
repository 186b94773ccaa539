"""A slice of a capability map (``armangle map plot``): one field over the two other axes at
the grid plane nearest a given coordinate, with a colour bar and units."""

from __future__ import annotations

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
          "mean_attitude_measure": "mean attitude-feasible measure [rad]"}


def plot_slice(path: str | Path, axis: str, value: float, field: str = "reachability") -> Figure:
    """The figure of ``field`` on the plane ``axis = value`` [m] (the nearest grid plane)."""
    if axis not in ("x", "y", "z"):
        raise InvalidArgumentError("slice", axis, "x=..., y=... or z=... [m]")
    if field not in FIELDS:
        raise InvalidArgumentError("field", field, f"one of {sorted(FIELDS)}")
    ds = open_map(path)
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
