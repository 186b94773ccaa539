"""``armangle map capability --collision``: the capability values over the certified
collision-free sets of the preset's capsule scene, never above the plain ones, below them
somewhere, and zero at a target inside the base."""

from __future__ import annotations

import numpy as np
import pytest

from armangle import presets
from armangle.collision.free import collision_free_arm_angles_all
from armangle.collision.scene import scene_for
from armangle.maps import store as maps
from armangle.maps.values import orientations

pytest.importorskip("zarr", reason="the maps extra (zarr) is not installed")

ARM = presets.iiwa14()
#: A tiny map: 0.3 m grid, 4 orientations, 3 x 3 x 4 cell centres around the base (the origin,
#: inside the base column, among them).
TINY = {"resolution": 0.3, "n_orientations": 4, "block": 32,
        "bounds": [[-0.45, 0.45], [-0.45, 0.45], [-0.45, 0.75]], "scheduler": "serial"}


def _popcount(families):
    f = np.asarray(families).astype(np.int64)
    return sum((f >> g) & 1 for g in range(8))


@pytest.fixture(scope="module")
def both(tmp_path_factory):
    root = tmp_path_factory.mktemp("cmaps")
    plain = maps.capability_map(ARM, root / "plain.zarr", **TINY)
    free = maps.capability_map(ARM, root / "free.zarr", collision=True, **TINY)
    assert plain.computed and free.computed
    return maps.open_map(root / "plain.zarr"), maps.open_map(root / "free.zarr")


def test_collision_counts_never_exceed_plain_and_fall_somewhere(both):
    plain, free = both
    fp, ff = _popcount(plain["families"].values), _popcount(free["families"].values)
    assert (ff <= fp).all()
    # every GC counted collision-free is counted by the plain map (bits, not only their number)
    bits_free = free["families"].values.astype(np.int64)
    bits_plain = plain["families"].values.astype(np.int64)
    assert ((bits_free & ~bits_plain) == 0).all()
    mp, mf = plain["measure"].values, free["measure"].values
    assert (mf <= mp + 1e-5).all()  # float32 storage of sets cut from the same feasible sets
    assert (mf < mp - 1e-3).any() and (ff < fp).any()
    assert (free["reachability"].values <= plain["reachability"].values).all()


def test_target_inside_the_base_counts_zero(both):
    plain, free = both
    at = {"x": 0.0, "y": 0.0, "z": 0.0}
    p0, f0 = plain.sel(at, method="nearest"), free.sel(at, method="nearest")
    assert np.allclose([float(p0.x), float(p0.y), float(p0.z)], 0.0, atol=1e-9)
    assert (p0["families"].values != 0).any()  # the plain map counts solutions there
    assert (f0["families"].values == 0).all() and float(f0["reachability"]) == 0.0


def test_collision_values_match_the_sets_at_one_target(both):
    """One stored (position, orientation): the families bits and the measure are those of
    collision_free_arm_angles_all at that pose (an independent call)."""
    _, free = both
    rot = orientations(4)
    pos = np.array([0.3, 0.0, 0.3])
    cell = free.sel({"x": pos[0], "y": pos[1], "z": pos[2]}, method="nearest")
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rot[0], pos
    sets = collision_free_arm_angles_all(ARM, pose, scene_for(ARM))
    bits = sum(1 << g for g, s in enumerate(sets.values()) if not s.is_empty)
    assert int(cell["families"].values[0]) == bits
    assert float(cell["measure"].values[0]) == pytest.approx(sum(s.measure for s in sets.values()), abs=1e-5)


def test_cli_collision_map(tmp_path, capsys):
    from armangle.cli.commands import main

    out = tmp_path / "cli.zarr"
    args = ["map", "capability", "--out", str(out), "--resolution", "0.3", "--orientations", "4",
            "--scheduler", "serial", "--quiet"]
    assert main([*args, "--collision"]) == 0
    m = maps.open_map(out)
    assert (np.asarray(m["families"].values) >= 0).all() and bool(m["done"].values.all())
    assert main([*args[:3], str(tmp_path / "bad.zarr"), *args[4:], "--collision", "--clearance", "-1"]) == 2
    assert "clearance" in capsys.readouterr().err


def test_a_block_out_of_reach_has_the_plain_values():
    """A block whose targets no GC reaches (all outside the reach ball): no covering runs and
    every value is the plain map's (zeros, NaN avoidance)."""
    from armangle.maps.values import block_values, collision_block_values

    pos = np.array([[2.0, 2.0, 2.0], [1.9, -1.9, 1.9], [0.0, 0.0, 1.7]])
    rot = orientations(4)
    free, plain = collision_block_values(ARM, pos, rot), block_values(ARM, pos, rot)
    assert set(free) == set(plain)
    for name in plain:
        assert np.array_equal(free[name], plain[name], equal_nan=True), name
    assert (free["families"] == 0).all()
