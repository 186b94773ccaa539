"""A map store as a standard Zarr dataset (armangle.maps.store): xarray.open_zarr opens it lazily with
named dims, coordinates (the orientations as quaternions), CF-style attributes and native dtypes;
entries not computed read as NaN or as a fill value no computed entry takes; Ctrl-C stops a run
with one line and exit status 130, and the same command resumes it to the serial map bit for
bit. Every cluster is a LocalCluster on 127.0.0.1 that the run starts and stops."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import armangle
from armangle import presets
from armangle.maps import store as maps
from armangle.maps.values import NOT_COMPUTED
from armangle.space.motion import matrix_from_quaternion

xr = pytest.importorskip("xarray", reason="the maps extra (xarray) is not installed")
ARM = presets.iiwa14()
SMALL = {"resolution": 0.3, "n_orientations": 8, "block": 16}
SRC = str(Path(armangle.__file__).resolve().parents[1])


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = tmp_path_factory.mktemp("store") / "cap.zarr"
    maps.capability_map(ARM, path, scheduler="serial", **SMALL)
    return path


def test_xarray_opens_the_store_lazily_with_dims_coordinates_units_and_dtypes(store):
    ds = xr.open_zarr(store)  # before: "Zarr object is missing the dimension_names metadata"
    assert ds["measure"].dims == ("x", "y", "z", "orientation")
    assert ds["reachability"].dims == ("x", "y", "z")
    assert ds["measure"].chunks is not None  # a dask array: nothing read yet
    for name in ("x", "y", "z", "orientation", "qw", "qx", "qy", "qz"):
        assert name in ds.coords, name
    assert ds["x"].attrs["units"] == "m" and ds["measure"].attrs["units"] == "rad"
    assert ds["reachability"].attrs["units"] == "1" and "long_name" in ds["families"].attrs
    # Native dtypes: the GC bit mask an integer (before: everything float64).
    assert ds["families"].dtype == np.int16 and ds["measure"].dtype == np.float32
    # The quaternion coordinates are the orientations the map used.
    q = np.stack([ds[c].values for c in ("qw", "qx", "qy", "qz")], axis=1)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    rot = maps.orientations(SMALL["n_orientations"])
    np.testing.assert_allclose(np.stack([matrix_from_quaternion(v) for v in q]), rot, atol=1e-12)
    # The grid coordinates are the map's axes, and a value at (x, y, z, o) is that pose's.
    axes = maps.position_axes(SMALL["resolution"], maps.map_bounds(ARM))
    for name, a in zip("xyz", axes, strict=True):
        np.testing.assert_array_equal(ds[name].values, a)
    fam = ds["families"].values
    i, j, k, o = np.argwhere(fam > 0)[len(np.argwhere(fam > 0)) // 2]
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rot[o], (axes[0][i], axes[1][j], axes[2][k])
    sets = armangle.feasible_arm_angles_all(ARM, pose)
    assert fam[i, j, k, o] == sum(1 << g for g, gc in enumerate(armangle.GCS) if not sets[gc].is_empty)
    # open_map is the same lazy dataset.
    m = maps.open_map(store)
    assert m.attrs["complete"] and m["measure"].chunks is not None
    np.testing.assert_array_equal(m["measure"].values, ds["measure"].values)


def _interrupt_after(n_blocks: int):
    """A run_block that raises KeyboardInterrupt (as Ctrl-C does) after n_blocks blocks."""
    real, seen = maps.run_block, []

    def run(*args):
        if len(seen) == n_blocks:
            raise KeyboardInterrupt
        seen.append(real(*args))
        return seen[-1]

    return run


def test_entries_not_computed_are_nan_or_the_fill_value_never_zero(store, tmp_path, monkeypatch):
    path = tmp_path / "part.zarr"
    monkeypatch.setattr(maps, "run_block", _interrupt_after(3))
    with pytest.raises(maps.MapInterrupted, match=r"3 of \d+ blocks .* rerun the same command to resume"):
        maps.capability_map(ARM, path, scheduler="serial", **SMALL)
    monkeypatch.undo()
    part, full = maps.open_map(path), maps.open_map(store)
    assert not part.attrs["complete"]
    done = part["measure"].notnull().any("orientation").values
    assert 0 < done.sum() < done.size
    # Not computed: NaN in the float fields, -1 (no computed mask is negative) in families.
    assert np.isnan(part["reachability"].values[~done]).all()
    assert (part["families"].values[~done] == NOT_COMPUTED["families"]).all()
    assert (full["families"].values >= 0).all()
    # Where computed, equal to the full map.
    np.testing.assert_array_equal(part["measure"].values[done], full["measure"].values[done])
    # The same call finishes it, bit for bit the uninterrupted map.
    run = maps.capability_map(ARM, path, scheduler="serial", **SMALL)
    assert len(run.computed) == run.blocks - 3
    for name in ("families", "measure", "largest", "avoidance", "reachability", "max_avoidance"):
        np.testing.assert_array_equal(maps.open_map(path)[name].values, full[name].values)


def test_a_disturbance_map_without_a_bound_has_no_attitude_fields(tmp_path):
    """Before, attitude_measure was stored as 0.0 everywhere without --bound (it reads as
    nothing attitude-feasible); now the field is absent, and with a bound it is there."""
    robot, q0 = presets.zhou2015_space(), presets.zhou2015_q_start()
    params = {"resolution": 1.5, "n_orientations": 1, "block": 8, "scheduler": "serial"}
    maps.disturbance_map(robot, tmp_path / "a.zarr", q0, **params)
    ds = xr.open_zarr(tmp_path / "a.zarr")
    assert "attitude_measure" not in ds and "mean_attitude_measure" not in ds
    assert ds["gc"].dtype == np.int8 and ds["delta_q"].dims == ("x", "y", "z", "orientation")
    assert ds["gc"].attrs["flag_meanings"].split()[:3] == ["not_computed", "none", "gc_ppp"]
    assert (ds["gc"].values >= -1).all()  # everything computed
    maps.disturbance_map(robot, tmp_path / "b.zarr", q0, bound=0.05, **params)
    assert "attitude_measure" in xr.open_zarr(tmp_path / "b.zarr")


def _cli(args: list[str], slow: bool = False, **kw) -> subprocess.Popen:
    """``armangle ARGS`` in a subprocess; ``slow``: each serial block followed by 0.1 s of sleep,
    so that an interrupt after 3 blocks surely comes before the last (a serial block takes
    about 30 ms otherwise)."""
    env = {**os.environ, "PYTHONPATH": SRC}
    # SIGINT back to Python's handler: a test run started in the background of a
    # non-interactive shell inherits it ignored, and so would the command.
    code = ("import signal, sys, time, armangle.maps.store as m, armangle.cli as c; run = m.run_block; "
            "signal.signal(signal.SIGINT, signal.default_int_handler); "
            + ("m.run_block = lambda *a: (run(*a), time.sleep(0.1))[0]; " if slow else "")
            + "sys.exit(c.main(sys.argv[1:]))")
    return subprocess.Popen([sys.executable, "-c", code, *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, **kw)


def _done(path: Path) -> int:
    import zarr

    try:
        return int(np.asarray(zarr.open_group(str(path), mode="r", use_consolidated=False)["done"][:]).sum())
    except Exception:  # the store is being created
        return 0


def _interrupt_when(proc: subprocess.Popen, path: Path, blocks: int, group: bool) -> tuple[int, str]:
    deadline = time.time() + 240
    while time.time() < deadline and proc.poll() is None and _done(path) < blocks:
        time.sleep(0.05)
    assert proc.poll() is None, proc.communicate()  # still running: the interrupt comes midway
    if group:  # Ctrl-C in a terminal reaches the whole process group, the workers too
        os.killpg(proc.pid, signal.SIGINT)
    else:
        proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    return proc.returncode, err


@pytest.mark.parametrize("scheduler", ["serial", "cluster"])
def test_ctrl_c_is_one_line_and_exit_130_and_the_same_command_resumes(tmp_path, scheduler):
    """Before: a 30-line KeyboardInterrupt traceback. On the cluster, the map is big enough
    (0.1 m, 32 orientations: 6,859 positions in 133 blocks, some 5 s on 2 workers) that an
    interrupt after 3 blocks lands midway; in serial, each block is slowed down."""
    path = tmp_path / "c.zarr"
    args = ["map", "capability", "--model", "iiwa14", "--resolution", "0.1", "--orientations", "32",
            "--out", str(path), "--block", "64"]
    args += ["--scheduler", "serial"] if scheduler == "serial" else ["--workers", "2"]
    proc = _cli(args, slow=scheduler == "serial", start_new_session=True)
    try:
        code, err = _interrupt_when(proc, path, 3, group=scheduler == "cluster")
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 130, err
    assert "Traceback" not in err, err
    assert "rerun the same command to resume" in lines[-1] and " blocks " in lines[-1], err
    done = _done(path)
    total = len(maps.open_map(path)["done"])
    assert f"{done} of {total} blocks" in lines[-1]
    assert 3 <= done < total
    rerun = _cli(args)
    out, err = rerun.communicate(timeout=600)
    assert rerun.returncode == 0, err
    assert f"{total - done} computed now" in out
    maps.capability_map(ARM, tmp_path / "s.zarr", scheduler="serial", resolution=0.1, n_orientations=32,
                        block=64)
    a, b = maps.open_map(path), maps.open_map(tmp_path / "s.zarr")
    for name in ("families", "measure", "largest", "avoidance", "reachability", "mean_measure"):
        np.testing.assert_array_equal(a[name].values, b[name].values)


def test_the_progress_lines_say_what_is_happening(tmp_path):
    """Before: the first run sat at 0 % with no word of starting the workers."""
    proc = _cli(["map", "capability", "--model", "iiwa14", "--resolution", "0.4", "--orientations", "2",
                 "--out", str(tmp_path / "p.zarr"), "--workers", "1"])
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert "starting the dask workers" in err and "blocks" in err and "to compute" in err
