"""Capability maps on dask.distributed (armangle.maps.store): values against per-pose feasible sets,
the distributed map against the serial one, a killed run resumed, a killed worker survived,
bad arguments. Every cluster here is a LocalCluster on 127.0.0.1 started by the test (or by
``capability_map`` itself) and closed afterwards."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import armangle
import armangle.arm.kinematics
from armangle import GCS, presets
from armangle.maps import store as maps

ARM = presets.iiwa14()
SMALL = {"resolution": 0.3, "n_orientations": 8, "block": 16}


def test_orientations_are_rotations_spread_over_so3():
    r = maps.orientations(256)
    np.testing.assert_allclose(r @ np.swapaxes(r, -1, -2), np.broadcast_to(np.eye(3), r.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(r), 1.0, atol=1e-12)
    # Uniform on SO(3): E[R] = 0 (a set of 256 random rotations has |mean| ~ 1/sqrt(256 * 3) ~ 0.04).
    assert np.abs(r.mean(axis=0)).max() < 0.03
    # No two orientations coincide: the least angle between any pair is well above 0.
    rel = np.einsum("aji,bjk->abik", r, r)
    ang = np.arccos(np.clip((np.trace(rel, axis1=-2, axis2=-1) - 1) / 2, -1, 1))
    assert ang[~np.eye(256, dtype=bool)].min() > 0.05


def test_block_values_match_the_per_pose_sets():
    rng = np.random.default_rng(4)
    positions = rng.uniform(-0.6, 0.6, (12, 3)) + np.array([0.0, 0.0, 0.36])
    rot = maps.orientations(5)
    v = maps.block_values(ARM, positions, rot)
    for i in range(12):
        for j in range(5):
            pose = np.eye(4)
            pose[:3, :3], pose[:3, 3] = rot[j], positions[i]
            try:
                sets = armangle.feasible_arm_angles_all(ARM, pose)
            except armangle.UnreachablePoseError:
                assert v["families"][i, j] == 0 and v["measure"][i, j] == 0
                continue
            bits = sum(1 << g for g, gc in enumerate(GCS) if not sets[gc].is_empty)
            assert v["families"][i, j] == bits
            assert v["measure"][i, j] == pytest.approx(sum(s.measure for s in sets.values()), abs=1e-6)
            arcs = [b - a if b >= a else b - a + 2 * np.pi for s in sets.values() for a, b in s.arcs()]
            assert v["largest"][i, j] == pytest.approx(max(arcs, default=0.0), abs=1e-6)
        assert v["reachability"][i] == pytest.approx(np.mean(v["families"][i] > 0))


def _trace_objective(arm, pose, psi, gc):
    """The mean of trace(R_s R_s^dT) and trace(R_w R_w^dT) from the IK joints themselves
    (NaN where a joint leaves its limits)."""
    sol = armangle.ik(arm, pose, psi, gc)
    r = armangle.arm.kinematics.dh_rotations(arm.dh_from_joints(sol.q), range(7))
    rd = armangle.arm.kinematics.dh_rotations(arm.dh_from_joints(arm.mid_range), range(7))
    rs = r[..., 0, :, :] @ r[..., 1, :, :] @ r[..., 2, :, :]
    rw = r[..., 4, :, :] @ r[..., 5, :, :] @ r[..., 6, :, :]
    shoulder = (rs * (rd[0] @ rd[1] @ rd[2])).sum(axis=(-1, -2))
    value = 0.5 * (shoulder + (rw * (rd[4] @ rd[5] @ rd[6])).sum(axis=(-1, -2)))
    return np.where(sol.within_limits, value, np.nan)


def test_avoidance_is_the_best_trace_objective_over_the_feasible_sets():
    """The stored limit avoidance is the largest trace objective over every GC's in-limit
    arm angles, found by dense sampling through IK: never below the sampled best (to float32
    storage, 1e-6 relative), and above it by at most the objective's change over one step
    (the sinusoid's amplitude is at most 2, its range being [-1, 3]: 2 * 2 pi / 20,000 ~
    6.3e-4), where the best lies on an interval's end between two samples."""
    rng = np.random.default_rng(5)
    positions = rng.uniform(-0.5, 0.5, (8, 3)) + np.array([0.0, 0.0, 0.36])
    rot = maps.orientations(4)
    v = maps.block_values(ARM, positions, rot)
    psi = np.linspace(-np.pi, np.pi, 20_001)
    seen = 0
    for i in range(8):
        for j in range(4):
            pose = np.eye(4)
            pose[:3, :3], pose[:3, 3] = rot[j], positions[i]
            if v["families"][i, j] == 0:
                assert np.isnan(v["avoidance"][i, j])
                continue
            best = max(np.nanmax(_trace_objective(ARM, pose, psi, gc), initial=-np.inf) for gc in GCS)
            assert best - 1e-6 <= v["avoidance"][i, j] <= 3.0 + 1e-6
            assert v["avoidance"][i, j] <= best + 2 * (psi[1] - psi[0]) + 1e-6
            seen += 1
        row = v["avoidance"][i]
        assert v["max_avoidance"][i] == pytest.approx(np.nanmax(row)) if np.isfinite(row).any() else np.isnan(
            v["max_avoidance"][i])
    assert seen > 5


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    path = tmp_path_factory.mktemp("maps") / "serial.zarr"
    run = maps.capability_map(ARM, path, scheduler="serial", **SMALL)
    assert run.computed == tuple(range(run.blocks)) and run.blocks > 10
    return maps.open_map(path)


def _equal(a, b):
    for name in ("families", "measure", "largest", "reachability", "mean_measure", "max_measure",
                 "families_mean", "avoidance", "max_avoidance"):
        np.testing.assert_array_equal(a[name].values, b[name].values)


def test_distributed_map_equals_the_serial_one(serial, tmp_path):
    run = maps.capability_map(ARM, tmp_path / "d.zarr", workers=2, **SMALL)
    assert len(run.computed) == run.blocks
    out = maps.open_map(tmp_path / "d.zarr")
    assert out.attrs["complete"] and out["measure"].attrs["units"] == "rad" and out["x"].attrs["units"] == "m"
    _equal(out, serial)
    assert 0 < float(serial["reachability"].max()) <= 1.0


def _done(path):
    import zarr

    return np.asarray(zarr.open_group(str(path), mode="r")["done"][:])


def test_a_killed_run_resumes_without_recomputing(serial, tmp_path):
    path = tmp_path / "k.zarr"
    # Each block is followed by 0.2 s of sleep, so that the poll below (every 0.05 s) sees
    # 3 finished blocks and kills the run well before its 14th: with cached kernels the
    # whole small map otherwise takes less than a poll or two, and the kill came too late.
    code = ("import time, armangle.maps.store as m, armangle.presets as p; run = m.run_block; "
            "m.run_block = lambda *a: (run(*a), time.sleep(0.2))[0]; "
            f"m.capability_map(p.iiwa14(), {str(path)!r}, scheduler='serial', "
            f"resolution={SMALL['resolution']}, n_orientations={SMALL['n_orientations']}, "
            f"block={SMALL['block']})")
    proc = subprocess.Popen([sys.executable, "-c", code])
    try:
        deadline = time.time() + 120
        while time.time() < deadline:
            time.sleep(0.05)
            if (path / "done").exists() and _done(path).sum() >= 3:
                break
        proc.send_signal(signal.SIGKILL)
        proc.wait(30)
    finally:
        if proc.poll() is None:
            proc.kill()
    before = _done(path)
    assert 3 <= before.sum() < before.size  # killed midway
    run = maps.capability_map(ARM, path, scheduler="serial", **SMALL)
    assert set(run.computed) == set(np.flatnonzero(~before).tolist())  # only the unfinished blocks
    _equal(maps.open_map(path), serial)


def test_a_killed_worker_does_not_change_the_map(tmp_path):
    """One of two worker processes is killed (SIGKILL) while blocks are pending; its nanny
    restarts it, dask retries its task, and the map equals the serial one."""
    from distributed import Client, LocalCluster

    params = {"resolution": 0.15, "n_orientations": 32, "block": 16}
    maps.capability_map(ARM, tmp_path / "s.zarr", scheduler="serial", **params)
    killed_at = []

    with LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as client:
        pids = list(client.run(os.getpid).values())
        path = tmp_path / "w.zarr"

        def kill_one() -> None:
            for _ in range(2000):
                time.sleep(0.01)
                try:
                    done = int(_done(path).sum())
                    if done >= 2:
                        break
                except Exception:  # the store is being created
                    continue
            killed_at.append(done)
            os.kill(pids[0], signal.SIGKILL)

        killer = threading.Thread(target=kill_one)
        killer.start()
        run = maps.capability_map(ARM, path, scheduler=cluster.scheduler_address, **params)
        killer.join()
        assert len(run.computed) == run.blocks
        assert killed_at and killed_at[0] < run.blocks  # the worker died mid-run
    _equal(maps.open_map(path), maps.open_map(tmp_path / "s.zarr"))


def test_a_margin_shrinks_the_map(serial, tmp_path):
    """Limits moved inward by 0.2 rad: no pair gains a family, and the measure only shrinks."""
    maps.capability_map(ARM, tmp_path / "m.zarr", scheduler="serial", margin=0.2, **SMALL)
    m = maps.open_map(tmp_path / "m.zarr")
    fam, fam0 = m["families"].values.astype(int), serial["families"].values.astype(int)
    assert ((fam & ~fam0) == 0).all() and (fam != fam0).any()
    assert (m["measure"].values <= serial["measure"].values + 1e-6).all()


def test_bad_arguments(tmp_path):
    with pytest.raises(armangle.InvalidArgumentError, match="resolution"):
        maps.capability_map(ARM, tmp_path / "a.zarr", resolution=0.0, scheduler="serial")
    with pytest.raises(armangle.InvalidArgumentError, match="bounds"):
        maps.capability_map(ARM, tmp_path / "a.zarr", bounds=[[0, 0], [0, 1], [0, 1]], scheduler="serial")
    with pytest.raises(armangle.InvalidArgumentError, match="orientations"):
        maps.capability_map(ARM, tmp_path / "a.zarr", n_orientations=0, scheduler="serial")
    with pytest.raises(armangle.InvalidArgumentError, match="scheduler"):
        maps.capability_map(ARM, tmp_path / "b.zarr", scheduler="tcp://127.0.0.1:9", **SMALL)
    maps.capability_map(ARM, tmp_path / "c.zarr", scheduler="serial", resolution=0.5, n_orientations=2)
    with pytest.raises(armangle.ArmAngleError, match="different map"):
        maps.capability_map(ARM, tmp_path / "c.zarr", scheduler="serial", resolution=0.4, n_orientations=2)


def test_command_line_map_and_plot(tmp_path):
    from armangle.cli import commands as cli

    store, png = tmp_path / "cli.zarr", tmp_path / "slice.png"
    assert cli.main(["map", "capability", "--model", "iiwa14", "--resolution", "0.3", "--orientations", "4",
                     "--out", str(store), "--scheduler", "serial", "--quiet"]) == 0
    assert cli.main(["map", "plot", str(store), "--slice", "z=0.36", "--out", str(png)]) == 0
    import matplotlib.image

    img = matplotlib.image.imread(png)
    assert img.shape[0] > 300 and np.unique(img.reshape(-1, img.shape[-1]), axis=0).shape[0] > 20
    assert cli.main(["map", "plot", str(store), "--slice", "w=1", "--out", str(png)]) == 2  # a clear error


def test_disturbance_map_serial_distributed_and_per_target(tmp_path):
    """The base-disturbance map of the paper's space robot: distributed equals serial, and
    each stored value is armangle.solve's for that target (NaN where no GC is feasible)."""
    robot, q0 = presets.zhou2015_space(), presets.zhou2015_q_start()
    params = {"resolution": 1.0, "n_orientations": 2, "block": 4, "bound": 0.05}
    maps.disturbance_map(robot, tmp_path / "s.zarr", q0, scheduler="serial", **params)
    maps.disturbance_map(robot, tmp_path / "d.zarr", q0, workers=2, **params)
    s, d = maps.open_map(tmp_path / "s.zarr"), maps.open_map(tmp_path / "d.zarr")
    for name in ("delta_q", "gc", "arm_angle", "attitude_measure", "min_delta_q", "solved_share"):
        np.testing.assert_array_equal(s[name].values, d[name].values)
    rot = maps.orientations(2)
    solved = np.argwhere(np.isfinite(s["delta_q"].values))
    assert len(solved) >= 3
    for ix, iy, iz, io in solved[:3]:
        pose = np.eye(4)
        pose[:3, :3] = rot[io]
        pose[:3, 3] = (s["x"].values[ix], s["y"].values[iy], s["z"].values[iz])
        sol = armangle.solve(robot, pose, q0)
        assert s["delta_q"].values[ix, iy, iz, io] == pytest.approx(sol.objective, rel=1e-6)  # float32
        assert GCS[int(s["gc"].values[ix, iy, iz, io])] == sol.gc
    with pytest.raises(armangle.InvalidArgumentError, match="SpaceRobot"):
        maps.disturbance_map(ARM, tmp_path / "x.zarr", q0, scheduler="serial")


def test_a_directory_that_is_not_a_map_is_refused_not_wiped(tmp_path):
    target = tmp_path / "results"
    target.mkdir()
    (target / "important.txt").write_text("keep")
    with pytest.raises(armangle.InvalidArgumentError, match="holds something else"):
        maps.capability_map(ARM, target, scheduler="serial", **SMALL)
    assert (target / "important.txt").read_text() == "keep"
