"""armangle.viz.plots (``armangle figures``, the scripts in figures/): every file is written,
headless, and what each figure plots is the library's output. The plotted arrays are
read back from the matplotlib artists (tagged with a gid) of each module's ``make()``
and compared with fresh library calls made here, on a robot instance of the test's own."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from armangle import GCS, disturbance_curve, feasible_arm_angles, fk, ik, presets, solve
from armangle.bench import common as bench_common
from armangle.cli.commands import main as cli_main
from armangle.space.baseline import ipopt_full
from armangle.space.disturbance import attitude_history
from armangle.space.dynamics import make_kinematics_function
from armangle.space.motion import rpy_from_quaternion
from armangle.viz.plots import arm_3d as fig_arm_3d
from armangle.viz.plots import attitude as fig_attitude
from armangle.viz.plots import benchmark as fig_benchmark
from armangle.viz.plots import data as plot_data
from armangle.viz.plots import disturbance as fig_disturbance
from armangle.viz.plots import feasible_sets as fig_feasible_sets
from armangle.viz.plots import joint_curves as fig_joint_curves
from armangle.viz.plots import profile_search, regenerate, style
from armangle.viz.plots import profile_types as fig_profile_types

ROOT = Path(__file__).resolve().parents[1]
FIGURES = ROOT / "figures"

#: Plotted values against fresh library values [deg or 1]: the same computation, so
#: only round-off differs (degrees conversion, float64 through matplotlib).
PLOT_TOL = 1e-9
#: The IPOPT solution against a rerun: deterministic, but its iterates pass through
#: a sparse factorization; its objective is reproduced to far better than this.
IPOPT_TOL = 1e-6
#: What Zhou et al. 2015 print for their example (section 6), typed in from the paper.
PAPER_PSI_OPT_DEG = -96.452
PAPER_DELTA_Q = 0.1556
PAPER_ATTITUDE_DEG = (17.029, 5.658, 1.632)
PAPER_FEASIBLE_DEG = [(-159.454, -38.216), (32.143, 116.769)]
PAPER_PER_JOINT_DEG = [
    [(-180.0, 180.0)],
    [(-180.0, 180.0)],
    [(-159.454, 159.454)],
    [(-180.0, 180.0)],
    [(-180.0, 116.769)],
    [(-180.0, 180.0)],
    [(-180.0, -38.236), (32.140, 180.0)],
]
EVERY_FIGURE = (
    "fig5a_joint_curves",
    "fig5b_feasible_sets",
    "fig5c_disturbance",
    "fig3_profile_types",
    "base_attitude",
    "arm_3d",
    "benchmark",
)


@lru_cache(maxsize=1)
def fresh():
    """The paper's example on a robot instance of the tests' own, and its optima."""
    robot, pose, q_start = presets.zhou2015_space(), presets.zhou2015_target(), presets.zhou2015_q_start()
    best = solve(robot, pose, q_start)
    best3 = solve(robot, pose, q_start, gcs=[(1, 1, 1)])
    limits = solve(robot, pose, q_start, "joint_limits")
    return robot, pose, q_start, best, best3, limits


def artist(fig, gid):
    """The one artist of the figure with this gid."""
    found = [a for a in fig.findobj() if a.get_gid() == gid]
    assert len(found) == 1, f"{len(found)} artists with gid {gid!r}"
    return found[0]


def finite(line):
    """(x, y) of a 2-D line without the NaN breaks."""
    x, y = (np.asarray(v, dtype=float) for v in line.get_data())
    keep = np.isfinite(x) & np.isfinite(y)
    return x[keep], y[keep]


def grid_deg(step):
    return np.linspace(-180.0, 180.0, int(round(360 / step)) + 1)


def synthetic_benchmark(path: Path) -> Path:
    """A two-task benchmark.json with the schema of benchmarks/run.py."""

    def mode(t, gap, reached):
        return {
            "single_time_s": t,
            "single_objective": 0.1 + gap,
            "single_status": "Solve_Succeeded",
            "single_success": True,
            "single_gap": gap,
            "reached": reached,
            "starts_used": 3,
            "time_to_target_s": 3 * t if reached else None,
            "time_all_starts_s": 3 * t,
            "best_objective": 0.1,
            "best_gap": gap / 10,
            "successes": 3,
            "infeasible": 0,
        }

    tasks = [
        {
            "task": f"t{i}",
            "arm_angle": {"time_s": 0.01 * (i + 1), "objective": 0.1},
            "exact": mode(0.05 * (i + 1), 1e-3 * (i + 1), i == 0),
            "limited-memory": mode(0.07 * (i + 1), 2e-3, False),
        }
        for i in range(2)
    ]
    path.write_text(
        json.dumps(
            {"summary": {"headline_speedup_vs_multistart": 12.0, "stronger_mode": "exact"}, "tasks": tasks}
        )
    )
    return path


# -- files ----------------------------------------------------------------------------


def test_armangle_figures_writes_every_file(tmp_path):
    results = synthetic_benchmark(tmp_path / "benchmark.json")
    out = tmp_path / "figs"
    assert cli_main(["figures", "--out", str(out), "--results", str(results)]) == 0
    for name in EVERY_FIGURE:
        png, svg = out / f"{name}.png", out / f"{name}.svg"
        assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert svg.stat().st_size > 10_000 and b"<svg" in svg.read_bytes()[:2000], name
    assert len(list(out.iterdir())) == 2 * len(EVERY_FIGURE)


def test_regenerate_lists_every_figure():
    assert regenerate.FIGURES == EVERY_FIGURE


def test_script_runs_headless(tmp_path):
    """The checkout's figures/fig_*.py calls its module of armangle.viz.plots, with no display
    (and a GUI backend asked for: the figures select Agg themselves)."""
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"} | {"MPLBACKEND": "TkAgg"}
    cmd = [sys.executable, str(FIGURES / "fig_feasible_sets.py"), "--out", str(tmp_path), "--formats", "png"]
    run = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=120)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "fig5b_feasible_sets.png").stat().st_size > 10_000


def test_default_directories(tmp_path, monkeypatch):
    """In the source checkout the defaults are figures/out/ and benchmarks/results/;
    installed (no checkout) they are ./armangle-figures/ and ./armangle-bench/."""
    if bench_common.checkout_root() is not None:
        assert bench_common.checkout_root() == ROOT
        assert style.default_out() == ROOT / "figures" / "out"
        assert bench_common.results_dir() == ROOT / "benchmarks" / "results"
        assert plot_data.benchmark_json() == ROOT / "benchmarks" / "results" / "benchmark.json"
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(bench_common, "checkout_root", lambda: None)
    assert style.default_out() == tmp_path / "armangle-figures"
    assert bench_common.results_dir() == tmp_path / "armangle-bench"
    assert plot_data.benchmark_json() == tmp_path / "armangle-bench" / "benchmark.json"


def test_benchmark_figure_skipped_without_results(tmp_path, capsys):
    written = regenerate.regenerate(tmp_path, ("png",), results=tmp_path / "missing.json", verbose=False)
    assert written["benchmark"] == []
    assert "benchmark figure skipped" in capsys.readouterr().out
    assert not (tmp_path / "benchmark.png").exists()


@pytest.mark.slow
def test_benchmark_figure_from_a_real_quick_run(tmp_path):
    """The checkout's benchmarks/run.py (armangle.bench.run) in its smoke mode, pictured."""
    run = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "run.py"), "--quick", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr
    assert "| quantity |" in run.stdout
    data = json.loads((tmp_path / "benchmark.json").read_text())
    fig = fig_benchmark.make(data)
    _, y = finite(artist(fig, "time-arm-angle"))
    np.testing.assert_allclose(y, [t["arm_angle"]["time_s"] for t in data["tasks"]], rtol=PLOT_TOL)


# -- plotted data against the library -------------------------------------------------


@pytest.mark.parametrize("gc", [(1, 1, 1), (-1, 1, -1)])
def test_joint_curves_are_ik(gc):
    robot, pose, *_ = fresh()
    fig = fig_joint_curves.make(gc)
    psi = grid_deg(0.1)
    q = np.degrees(ik(robot.arm, pose, np.radians(psi), gc).q)
    outside = 0
    for j in range(7):
        x, y = finite(artist(fig, f"theta{j + 1}"))
        np.testing.assert_allclose(x, psi, atol=PLOT_TOL)
        np.testing.assert_allclose(y, q[:, j], atol=PLOT_TOL)
        _, out = finite(artist(fig, f"theta{j + 1}-outside"))
        lo, hi = np.degrees(robot.arm.lower[j]), np.degrees(robot.arm.upper[j])
        beyond = q[:, j][(q[:, j] < lo) | (q[:, j] > hi)]
        assert out.size == beyond.size
        np.testing.assert_allclose(out, beyond, atol=PLOT_TOL)
        outside += out.size
    assert outside > 0  # some joint leaves its limits in both GCs
    fs = feasible_arm_angles(robot.arm, pose, gc)
    ax = fig.axes[0]
    spans = sorted(
        (p.get_x(), p.get_x() + p.get_width()) for p in ax.patches if str(p.get_gid()).startswith("feasible")
    )
    np.testing.assert_allclose(spans, fs.degrees(), atol=PLOT_TOL)


def test_feasible_bars_are_the_exact_sets_and_the_papers():
    robot, pose, *_ = fresh()
    fig = fig_feasible_sets.make((1, 1, 1))
    fs = feasible_arm_angles(robot.arm, pose, (1, 1, 1))
    ours = [s.degrees() for s in fs.per_joint] + [fs.degrees()]
    paper = PAPER_PER_JOINT_DEG + [PAPER_FEASIBLE_DEG]
    for k in range(8):
        for who, sets in (("ours", ours), ("paper", paper)):
            bars = [artist(fig, f"{who}-{k + 1}-{n}") for n in range(len(sets[k]))]
            got = [(b.get_x(), b.get_x() + b.get_width()) for b in bars]
            np.testing.assert_allclose(got, sets[k], atol=PLOT_TOL)
    # The number of pieces, independently of the feasible-set code: runs of in-limit IK
    # on a dense grid (around the circle). Joint 5 keeps [131, 180] deg: a third piece
    # that the paper lacks.
    psi = np.linspace(-np.pi, np.pi, 100_000, endpoint=False)
    inside = ik(robot.arm, pose, psi, (1, 1, 1)).within_limits
    runs = int((inside & ~np.roll(inside, 1)).sum()) if not inside.all() else 1
    wraps = len(fs) > 1 and fs.intervals[0, 0] == -np.pi and fs.intervals[-1, 1] == np.pi
    assert runs == len(fs) - wraps == 3


def test_disturbance_curve_and_markers_are_the_librarys():
    robot, pose, q_start, best, best3, _ = fresh()
    fig = fig_disturbance.make()
    psi = np.radians(grid_deg(0.25))
    for gid, gc in (("curve-paper-gc", (1, 1, 1)), ("curve-best-gc", best.gc)):
        x, y = artist(fig, gid).get_data()
        ref = disturbance_curve(robot, pose, q_start, psi, gc).delta_q_norm
        np.testing.assert_allclose(x, np.degrees(psi), atol=PLOT_TOL)
        np.testing.assert_allclose(y, ref, atol=PLOT_TOL, equal_nan=True)
    for gid, sol in (("opt-global", best), ("opt-paper-gc", best3)):
        x, y = artist(fig, gid).get_data()
        np.testing.assert_allclose([x[0], y[0]], [np.degrees(sol.arm_angle), sol.objective], atol=1e-9)
    # The global optimum's GC, independently of the search: the GC whose dense (0.1 deg)
    # samples reach the lowest |delta_q|; no sample of any GC is below the optimum.
    dense = np.radians(grid_deg(0.1))
    lowest = {}
    for gc in GCS:
        values = disturbance_curve(robot, pose, q_start, dense, gc).delta_q_norm
        if np.isfinite(values).any():
            lowest[gc] = float(np.nanmin(values))
    assert min(lowest, key=lowest.get) == best.gc
    assert best.objective <= min(lowest.values()) + 1e-12
    assert best3.objective <= lowest[(1, 1, 1)] + 1e-12 and best.objective < best3.objective
    paper_psi = np.radians(PAPER_PSI_OPT_DEG)
    x, y = artist(fig, "ours-at-paper-psi").get_data()
    ref = disturbance_curve(robot, pose, q_start, [paper_psi], (1, 1, 1)).delta_q_norm[0]
    np.testing.assert_allclose([x[0], y[0]], [PAPER_PSI_OPT_DEG, ref], atol=PLOT_TOL)
    x, y = artist(fig, "paper-value").get_data()
    np.testing.assert_allclose([x[0], y[0]], [PAPER_PSI_OPT_DEG, PAPER_DELTA_Q], atol=PLOT_TOL)


def test_profile_panels_show_their_types():
    """Each panel's curve is ik of its pose, and the type it is named after shows in
    that curve (checked on the curve itself, not on the search's coefficients)."""
    arm = presets.zhou2015()
    fig = fig_profile_types.make()
    psi = grid_deg(0.1)
    panels = profile_search.profile_panels()
    assert [p.letter for p in panels] == list("abcdefgh")
    for p in panels:
        pose = fk(arm, p.q_source)
        np.testing.assert_allclose(pose, p.pose, atol=1e-12)
        theta = ik(arm, pose, np.radians(psi), p.gc).q[:, p.joint]
        x, y = finite(artist(fig, f"profile-{p.letter}"))
        # A tan-singular panel's curve leaves out the singular point itself (drawn alone).
        keep = ~((p.kind == "tan singular") & (np.abs(psi - np.degrees(p.singular_psi)) < 1e-9))
        np.testing.assert_allclose(x, psi[keep], atol=PLOT_TOL)
        np.testing.assert_allclose(y, np.degrees(theta[keep]), atol=PLOT_TOL)
        turn = np.unwrap(theta)
        eps = 1e-7
        near = ik(arm, pose, p.singular_psi + np.array([-eps, eps]), p.gc).q[:, p.joint]
        if p.kind == "monotonic":
            assert abs(abs(turn[-1] - turn[0]) - 2 * np.pi) < 1e-6
            assert (np.sign(np.diff(turn)) == np.sign(turn[-1] - turn[0])).all()
        elif p.kind == "cyclic":
            assert abs(turn[-1] - turn[0]) < 1e-6 and np.ptp(theta) > np.radians(5)
        elif p.kind == "tan singular":
            flip = np.angle(np.exp(1j * (near[1] - near[0])))
            assert abs(abs(flip) - np.pi) < 1e-4, np.degrees(flip)
        else:
            assert p.kind == "cos singular" and (np.abs(near) < 1e-4).all()
        if p.kind in ("monotonic", "tan singular"):
            assert p.joint in (0, 2, 4, 6)  # tan-type joints


def test_attitude_histories_are_the_librarys():
    robot, pose, q_start, best, _, limits = fresh()
    fig = fig_attitude.make()
    ipopt = ipopt_full(robot, pose, q_start, 0, hessian="exact").runs[0]
    assert ipopt.success
    for n, q_end in enumerate((best.q, limits.q, ipopt.q)):
        hist = attitude_history(robot, q_start, q_end)
        rpy = np.degrees(rpy_from_quaternion(hist.quaternions))
        tol = IPOPT_TOL if n == 2 else PLOT_TOL
        for k, name in enumerate(("roll", "pitch", "yaw")):
            t, y = artist(fig, f"run{n}-{name}").get_data()
            np.testing.assert_allclose(t, hist.times, atol=PLOT_TOL)
            np.testing.assert_allclose(y, rpy[:, k], atol=tol)
    for k, name in enumerate(("roll", "pitch", "yaw")):
        t, y = artist(fig, f"paper-{name}").get_data()
        np.testing.assert_allclose([t[0], y[0]], [20.0, PAPER_ATTITUDE_DEG[k]], atol=PLOT_TOL)


def test_arm_drawing_is_the_kinematics():
    robot, pose, _, best, *_ = fresh()
    fig = fig_arm_3d.make()
    kin = make_kinematics_function(robot)
    arm = robot.arm
    target = robot.mount @ pose
    for n, psi in enumerate((best.arm_angle, 0.0)):
        q = ik(arm, pose, psi, best.gc).q
        origins = np.asarray(kin(q, np.zeros(7), np.zeros(6))[0]).T  # (8, 3)
        got = np.stack(artist(fig, f"arm-{n}").get_data_3d(), -1)
        np.testing.assert_allclose(got, origins[[0, 1, 3, 5, 7]], atol=PLOT_TOL)
        # Independent of the kinematics function: link lengths and the target.
        np.testing.assert_allclose(
            np.linalg.norm(np.diff(got, axis=0), axis=1), [arm.d_bs, arm.d_se, arm.d_ew, arm.d_wt], atol=1e-12
        )
        np.testing.assert_allclose(got[-1], target[:3, 3], atol=1e-12)
    fs = feasible_arm_angles(arm, pose, best.gc)
    circle = np.radians(grid_deg(0.5))
    inside = fs.contains(circle)
    elbows = np.stack(artist(fig, "circle-in-0").get_data_3d(), -1)
    assert np.isfinite(elbows[:, 0]).sum() == inside.sum()
    q = ik(arm, pose, circle[inside], best.gc).q
    ref = (
        np.asarray(kin.map(len(q))(q.T, np.zeros((7, len(q))), np.zeros((6, len(q))))[0])
        .reshape(3, -1, 8)[:, :, 3]
        .T
    )
    np.testing.assert_allclose(elbows[np.isfinite(elbows[:, 0])], ref, atol=PLOT_TOL)


def test_benchmark_figure_plots_the_json(tmp_path):
    data = json.loads(synthetic_benchmark(tmp_path / "b.json").read_text())
    fig = fig_benchmark.make(data)
    _, y = finite(artist(fig, "time-arm-angle"))
    np.testing.assert_allclose(y, [t["arm_angle"]["time_s"] for t in data["tasks"]], rtol=PLOT_TOL)
    for mode in ("exact", "limited-memory"):
        _, y = finite(artist(fig, f"time-single-{mode}"))
        np.testing.assert_allclose(y, [t[mode]["single_time_s"] for t in data["tasks"]], rtol=PLOT_TOL)
        _, y = artist(fig, f"gap-best-{mode}").get_data()
        ref = [max(t[mode]["best_gap"], fig_benchmark.GAP_FLOOR) for t in data["tasks"]]
        np.testing.assert_allclose(y, ref, rtol=PLOT_TOL)
    _, y = artist(fig, "time-target-exact").get_data()
    assert np.isfinite(y[0]) and np.isnan(y[1])
