"""Command-line interface: ``armangle ik``, ``armangle paper``, ``armangle bench``, ``armangle figures``,
``armangle map``, and ``armangle view`` and ``armangle animate`` (:mod:`armangle.cli.view`).

Every subcommand parses its arguments, calls the public API and prints. An error is one
line on stderr with exit status 2, Ctrl-C one line with status 130 (:func:`armangle.cli.support.run`).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from armangle import __version__, presets
from armangle._validation import rotation_from_matrix
from armangle.arm.configurations import GC, GCS, gc_label, parse_gc
from armangle.arm.feasible import FeasibleArmAngles, feasible_arm_angles, feasible_arm_angles_all
from armangle.arm.kinematics import ik
from armangle.arm.limit_avoidance import limit_avoidance_coefficients
from armangle.cli.support import HelpFormatter, count, example, positive, require, run
from armangle.cli.view import add_parsers as add_view_parsers
from armangle.exceptions import InvalidArgumentError
from armangle.presets import ZHOU2015_PRINTED
from armangle.robots import SRSArm
from armangle.search.solver import solve
from armangle.space.baseline import HESSIAN_MODES, build_nlp, ipopt_full
from armangle.space.disturbance import attitude_history
from armangle.space.motion import matrix_from_quaternion, rpy_from_quaternion

__all__ = ["main"]

#: The description of ``armangle --help``.
DESCRIPTION = """Exact arm-angle inverse kinematics of 7-DOF SRS arms, and the arm angle that disturbs a
free-floating satellite least. Each command below has its own help, for example armangle ik --help."""


def _gc_text(gc: Sequence[int]) -> str:
    return gc_label(gc, compact=True)


def _parse_gc(text: str) -> tuple[int, int, int]:
    try:
        return parse_gc(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def _rotation_from_args(args: argparse.Namespace) -> NDArray[np.float64]:
    if args.quat is not None:
        w, x, y, z = args.quat
        n = np.sqrt(w * w + x * x + y * y + z * z)
        if n == 0:
            raise InvalidArgumentError("--quat", args.quat, "a non-zero quaternion (w, x, y, z)")
        return matrix_from_quaternion(np.array([w, x, y, z]) / n)
    if args.rpy_deg is not None:
        r, p, y = np.radians(args.rpy_deg)
        cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
        rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
        ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
        rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
        return rz @ ry @ rx
    return np.eye(3)


def _pose_from_args(args: argparse.Namespace) -> NDArray[np.float64]:
    if args.pose is not None:
        pose = np.array(args.pose, dtype=float).reshape(4, 4)
    elif args.xyz is not None:
        pose = np.eye(4)
        pose[:3, :3] = _rotation_from_args(args)
        pose[:3, 3] = args.xyz
    elif args.model == "zhou2015":
        pose = presets.zhou2015_target("arm")
    else:
        raise InvalidArgumentError("--model", args.model,
                                   "a pose (--pose or --xyz) for a model without a default pose")
    if args.project:
        pose = rotation_from_matrix(pose)
    return pose


def _set_json(fs: FeasibleArmAngles) -> dict[str, Any]:
    return {
        "feasible": [list(p) for p in fs],
        "feasible_deg": [list(p) for p in fs.degrees()],
        "measure": fs.measure,
        "excluded": fs.excluded.tolist(),
        "binding": fs.binding.tolist(),
        "per_joint": [[list(p) for p in s] for s in fs.per_joint],
        "blocking": list(fs.blocking_joints()) if fs.is_empty else [],
    }


def _cmd_ik(args: argparse.Namespace) -> int:
    arm: SRSArm = presets.get(args.model).arm()
    pose = _pose_from_args(args)
    margin = None if args.singularity_margin_deg is None else np.radians(args.singularity_margin_deg)
    sets = feasible_arm_angles_all(arm, pose, singularity_margin=margin)
    coef = limit_avoidance_coefficients(arm, pose)
    psi_avoid = np.arctan2(coef[:, 0], coef[:, 1])
    gcs = [args.gc] if args.gc else list(GCS)
    rows = []
    for gc in gcs:
        fs = sets[gc]
        if args.psi is not None:
            psi, source = float(np.radians(args.psi)), "given"
        elif not fs.is_empty:
            psi, source = fs.nearest(float(psi_avoid[GCS.index(gc)])), "limit_avoiding"
        else:
            psi, source = None, "none"
        entry: dict[str, Any] = {"gc": list(gc), **_set_json(fs), "arm_angle": psi,
                                 "arm_angle_source": source}
        if psi is not None:
            sol = ik(arm, pose, psi, gc)
            entry["joints"] = sol.q.tolist()
            entry["joints_deg"] = np.degrees(sol.q).tolist()
            entry["within_limits"] = bool(sol.within_limits)
            entry["arm_angle_feasible"] = bool(psi in fs)
        else:
            entry.update(joints=None, joints_deg=None, within_limits=None, arm_angle_feasible=None)
        rows.append(entry)
    if args.json:
        out = {"armangle_version": __version__, "model": arm.name, "pose": pose.tolist(),
               "configurations": rows}
        print(json.dumps(out, indent=2))
        return 0
    np.set_printoptions(precision=4, suppress=True)
    print(f"model {arm.name}; pose (arm base frame):\n{pose}")
    for entry, gc in zip(rows, gcs, strict=True):
        fs = sets[gc]
        text = " U ".join(f"[{lo:.3f}, {hi:.3f}]" for lo, hi in fs.degrees()) or "empty"
        print(f"\nGC {_gc_text(gc)}: feasible psi (deg) {text}")
        if fs.is_empty:
            print(f"  blocked by joint(s) {', '.join(map(str, fs.blocking_joints()))}")
        else:
            bind = ", ".join(f"{a}/{b}" for a, b in fs.binding.tolist())
            print(f"  measure {np.degrees(fs.measure):.3f} deg; binding joints (lo/hi, 0 = wrap): {bind}")
            if fs.excluded.size:
                print(f"  excluded singular points (deg): {np.degrees(fs.excluded).round(4).tolist()}")
        if entry["joints"] is not None:
            flag = "within limits" if entry["within_limits"] else "OUTSIDE limits"
            print(f"  psi = {np.degrees(entry['arm_angle']):.4f} deg ({entry['arm_angle_source']}): "
                  f"joints (deg) {np.round(entry['joints_deg'], 4).tolist()} [{flag}]")
    return 0


def _json_scalar(value: Any) -> Any:
    """numpy scalars as Python numbers in JSON output."""
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON serializable: {type(value).__name__}")


def _fmt_set(pairs: Any) -> str:
    return " U ".join(f"[{lo:.3f}, {hi:.3f}]" for lo, hi in pairs) or "empty"


def _paper_report(n_guesses: int, repeats: int) -> dict[str, Any]:
    """Everything ``armangle paper`` prints, as data."""
    import statistics
    import time

    robot = presets.zhou2015_space()
    arm, pose, q0 = robot.arm, presets.zhou2015_target(), presets.zhou2015_q_start()
    fs = feasible_arm_angles(arm, pose, (1, 1, 1))
    best = solve(robot, pose, q0)
    best_ppp = solve(robot, pose, q0, gcs=[(1, 1, 1)])
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        solve(robot, pose, q0)
        times.append(time.perf_counter() - t0)
    psi_paper = np.radians(ZHOU2015_PRINTED.psi_opt_deg)

    def at(psi: float, gc: GC) -> dict[str, Any]:
        q = ik(arm, pose, psi, gc).q
        hist = attitude_history(robot, q0, q)
        return {
            "arm_angle_deg": float(np.degrees(psi)),
            "gc": list(gc),
            "joints_deg": np.degrees(q).tolist(),
            "within_limits": bool(arm.within_limits(q, tol=1e-9)),
            "delta_q": float(hist.delta_q_norm),
            "attitude_rpy_deg": np.degrees(rpy_from_quaternion(hist.quaternions[-1])).tolist(),
            "rotation_deg": float(np.degrees(2 * np.arcsin(min(1.0, hist.delta_q_norm)))),
        }

    ipopt: dict[str, Any] = {}
    rng = np.random.default_rng(2015)
    guesses = rng.uniform(arm.lower, arm.upper, size=(n_guesses, 7))
    for mode in HESSIAN_MODES:
        build_nlp(mode, robot=robot)
        res = ipopt_full(robot, pose, q0, guesses, hessian=mode)
        first = res.runs[0]
        reach = res.time_to(best.objective + 1e-6)
        b = res.best_run
        ipopt[mode] = {
            "from_q_start": {"objective": first.objective, "status": first.status, "time_s": first.wall_time,
                             "iterations": first.iterations, "violation": first.constraint_violation},
            "initial_guesses": len(res.runs),
            "successes": sum(r.success for r in res.runs),
            "best_objective": b.objective if b else None,
            "time_to_arm_angle_objective_s": reach,
            "time_all_guesses_s": res.total_time,
        }
    return {
        "model": robot.name,
        "pose_arm_frame": pose.tolist(),
        "q_start_deg": np.degrees(q0).tolist(),
        "per_joint_deg": [s.degrees() for s in fs.per_joint],
        "feasible_deg": fs.degrees(),
        "binding": fs.binding.tolist(),
        "psi0": at(0.0, (1, 1, 1)),
        "optimum": at(best.arm_angle, best.gc) | {"objective": best.objective},
        "optimum_gc_ppp": at(best_ppp.arm_angle, (1, 1, 1)) | {"objective": best_ppp.objective},
        "at_paper_psi": at(psi_paper, (1, 1, 1)),
        "arm_angle_time_s": statistics.median(times),
        "arm_angle_stats": best.stats._asdict(),
        "ipopt": ipopt,
        "paper": ZHOU2015_PRINTED._asdict(),
    }


def _cmd_paper(args: argparse.Namespace) -> int:
    rep = _paper_report(args.guesses, args.repeats)
    if args.json:
        print(json.dumps({"armangle_version": __version__, **rep}, indent=2, default=_json_scalar))
        return 0
    pap = rep["paper"]
    w = 64
    print(f"The paper's example (Zhou et al. 2015, section 6): {rep['model']}, start q_start = mid-range.")
    print("Ours is computed from the printed T_d projected onto SO(3); the paper's values are as printed.\n")
    print(f"{'':24}{'ours':{w}}paper")
    for j in range(7):
        print(f"{'psi set, joint ' + str(j + 1):24}{_fmt_set(rep['per_joint_deg'][j]):{w}}"
              f"{_fmt_set(pap['per_joint_deg'][j])}")
    print(f"{'feasible psi, GC +++':24}{_fmt_set(rep['feasible_deg']):{w}}{_fmt_set(pap['feasible_deg'])}")
    o, o3, p0, pp = rep["optimum"], rep["optimum_gc_ppp"], rep["psi0"], rep["at_paper_psi"]
    gc = _gc_text(o["gc"])
    opt_txt = f"{o['arm_angle_deg']:.3f} (GC {gc}, all 8 GCs searched)"
    print(f"{'psi_opt [deg]':24}{opt_txt:{w}}{pap['psi_opt_deg']:.3f} (GC +++)")
    print(f"{'psi_opt, GC +++ [deg]':24}{o3['arm_angle_deg']:<{w}.3f}{pap['psi_opt_deg']:.3f}")
    fmt = lambda v: "(" + ", ".join(f"{x:.3f}" for x in v) + ")"  # noqa: E731
    print(f"{'joints, psi = 0 [deg]':24}{fmt(p0['joints_deg']):{w}}{fmt(pap['q_psi0_deg'])}")
    print(f"{'joints, psi_opt [deg]':24}{fmt(o['joints_deg']):{w}}{fmt(pap['q_opt_deg'])}")
    print(f"{'joints, psi = ' + str(pap['psi_opt_deg']):24}{fmt(pp['joints_deg']):{w}}"
          f"{fmt(pap['q_opt_deg'])}")
    print(f"{'|delta_q| at psi_opt':24}{o['delta_q']:<{w}.4f}{pap['delta_q']}")
    print(f"{'|delta_q|, GC +++ opt':24}{o3['delta_q']:<{w}.4f}{pap['delta_q']}")
    print(f"{'|delta_q| at ' + str(pap['psi_opt_deg']):24}{pp['delta_q']:<{w}.4f}{pap['delta_q']}")
    print(f"{'satellite rpy [deg]':24}{fmt(o['attitude_rpy_deg']):{w}}"
          f"{fmt(pap['attitude_deg'])} (convention unstated)")
    t = rep["arm_angle_time_s"]
    t_txt = f"{1e3 * t:.1f} ms (median of {args.repeats})"
    print(f"{'time, arm-angle method':24}{t_txt:{w}}{pap['time']}")
    for mode, r in rep["ipopt"].items():
        s = r["from_q_start"]
        reach = r["time_to_arm_angle_objective_s"]
        reach_txt = (f"reached ours after {reach:.2f} s" if reach is not None
                     else f"never reached ours in {r['time_all_guesses_s']:.2f} s")
        best_txt = "none succeeded" if r["best_objective"] is None else f"{r['best_objective']:.4f}"
        print(f"{'IPOPT ' + mode:24}from q_start: {s['objective']:.4f} ({s['status']}) "
              f"in {1e3 * s['time_s']:.0f} ms "
              f"({1e3 * s['time_s'] / (1e3 * t):.1f}x ours); {r['initial_guesses']} initial guesses: best "
              f"{best_txt}, {reach_txt}")
    print("\nWhy ours differs: the paper's joint-5 set misses [131.075, 180] deg (dense sampling "
          "confirms joint 5 is within its limits there), the rounded T_d shifts every endpoint by "
          "~0.1-0.5 deg, and |delta_q| depends on centres of mass, inertia axes and the start pose "
          "that the paper does not give (docs/paper.md).")
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    # Imported here, not at the top: the benchmark loads IPOPT's baseline (and, with the
    # figures, matplotlib), which the other commands do not need.
    from armangle.bench.common import INSTALLED_RESULTS
    from armangle.bench.run import main as bench_main

    # Never over the committed results of a checkout unless --out says so: the default is
    # ./armangle-bench/ wherever the command runs (python benchmarks/run.py, the
    # maintainers' script, writes benchmarks/results/).
    return int(bench_main(list(args.rest), default_out=Path.cwd() / INSTALLED_RESULTS))


def _cmd_figures(args: argparse.Namespace) -> int:
    # Imported here: the figure code loads matplotlib, which the other commands do not need.
    from armangle.viz.plots.regenerate import regenerate

    try:
        regenerate(args.out, args.formats, args.gc, args.results)
    except OSError as err:  # e.g. an output directory that cannot be written
        print(f"error: cannot write the figures: {err}", file=sys.stderr)
        return 2
    return 0


def _cmd_map(args: argparse.Namespace) -> int:
    require("maps", "zarr", "xarray", *(() if args.map_command == "plot" or args.scheduler == "serial"
                                       else ("dask", "distributed")))
    from armangle.maps import store as maps

    if args.map_command in ("capability", "disturbance"):
        common = {"resolution": args.resolution, "n_orientations": args.orientations, "block": args.block,
                  "scheduler": args.scheduler, "workers": args.workers, "dashboard": args.dashboard,
                  "progress": not args.quiet}
        if args.map_command == "capability":
            run = maps.capability_map(presets.get(args.model).arm(), args.out, margin=args.margin,
                                      collision=args.collision, clearance=args.clearance, **common)
        else:
            model = presets.get(args.model)
            assert model.space_robot is not None and model.q_start is not None
            run = maps.disturbance_map(model.space_robot(), args.out, model.q_start(), bound=args.bound,
                                       **common)
        print(f"{run.path}: {run.blocks} blocks, {len(run.computed)} computed now "
              f"({run.evaluations} position-orientation pairs)")
        return 0
    from armangle.viz.plots.maps import plot_slice

    axis, _, value = args.slice.partition("=")
    try:
        coordinate = float(value)
    except ValueError:
        raise InvalidArgumentError("--slice", args.slice, "AXIS=VALUE, for example z=0.4 [m]") from None
    fig = plot_slice(args.store, axis, coordinate, args.field)
    fig.savefig(args.out, dpi=100)
    print(f"wrote {args.out}")
    return 0


def _add(sub: Any, name: str, text: str, description: str | None = None,
         **kw: Any) -> argparse.ArgumentParser:
    """A subcommand with its one-line help, its description (default the help) and its example."""
    return sub.add_parser(name.split()[-1], help=text, description=description or text, epilog=example(name),
                          formatter_class=HelpFormatter, **kw)


def _map_parser(sub: Any, name: str, text: str, models: Sequence[str], default: str, resolution: float,
                orientations: int, block: int) -> argparse.ArgumentParser:
    """``map capability`` or ``map disturbance``: the options they share."""
    m = _add(sub, name, text, text + " A run that stops (Ctrl-C, a crash) resumes when run again.")
    m.add_argument("--model", choices=models, default=default, help=f"The preset (default {default}).")
    m.add_argument("--resolution", type=positive, default=resolution,
                   help=f"The position grid spacing in metres (default {resolution}).")
    m.add_argument("--orientations", type=count(1), default=orientations,
                   help=f"The number of tool orientations per position (default {orientations}).")
    m.add_argument("--out", required=True, help="The zarr store; a store holding this map is resumed.")
    m.add_argument("--block", type=count(1), default=block,
                   help=f"About this many positions per task and chunk (default {block}).")
    m.add_argument("--scheduler", help="The address tcp://HOST:PORT of a running dask scheduler, or serial "
                                       "to run in this process (default: a dask cluster on 127.0.0.1, one "
                                       "worker per core).")
    m.add_argument("--workers", type=count(1), help="The number of worker processes of that cluster.")
    m.add_argument("--dashboard", action="store_true", help="Serve the cluster's dashboard on 127.0.0.1.")
    m.add_argument("--quiet", action="store_true", help="Print no progress.")
    return m


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``armangle`` command."""
    parser = argparse.ArgumentParser(prog="armangle", description=DESCRIPTION, epilog=example("armangle"),
                                     formatter_class=HelpFormatter)
    parser.add_argument("--version", action="version", version=f"armangle {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    p = _add(sub, "ik", "Print the feasible arm angles and the joints of one tool pose.")
    p.add_argument("--model", choices=presets.names(), default="zhou2015", help="The arm (default zhou2015).")
    p.add_argument("--pose", type=float, nargs=16, metavar="M",
                   help="The 4x4 tool pose as 16 numbers, row by row, in metres.")
    p.add_argument("--xyz", type=float, nargs=3, metavar=("X", "Y", "Z"), help="The tool position in metres.")
    rot = p.add_mutually_exclusive_group()
    rot.add_argument("--quat", type=float, nargs=4, metavar=("W", "X", "Y", "Z"),
                     help="The tool rotation as a quaternion (w, x, y, z).")
    rot.add_argument("--rpy-deg", type=float, nargs=3, metavar=("R", "P", "Y"),
                     help="The tool rotation Rz(yaw) Ry(pitch) Rx(roll) in degrees.")
    p.add_argument("--project", action="store_true", help="Project a rounded rotation onto SO(3) first.")
    p.add_argument("--psi", type=float, metavar="DEG",
                   help="The arm angle in degrees (default: the limit-avoiding arm angle).")
    p.add_argument("--gc", type=_parse_gc, help="One global configuration, such as +++ (default: all 8).")
    p.add_argument("--singularity-margin-deg", type=float, metavar="DEG",
                   help="Keep theta_2, theta_4 and theta_6 this far from their singular values.")
    p.add_argument("--json", action="store_true", help="Print JSON (its fields are listed in docs/cli.md).")
    p.set_defaults(func=_cmd_ik)
    pp = _add(sub, "paper", "Run the paper's example end to end and print it beside the paper's numbers.")
    pp.add_argument("--guesses", type=count(0), default=10,
                    help="The number of random IPOPT initial guesses besides q_start (default 10).")
    pp.add_argument("--repeats", type=count(1), default=5,
                    help="The number of timed repeats of the arm-angle method (default 5).")
    pp.add_argument("--json", action="store_true", help="Print JSON.")
    pp.set_defaults(func=_cmd_paper)
    # add_help=False: --help, like every further argument, goes to armangle.bench.run.
    pb = sub.add_parser("bench", add_help=False, help="Measure the arm-angle method against IPOPT; "
                        "armangle bench --help lists its options.")
    pb.set_defaults(func=_cmd_bench, rest=[])
    pf = _add(sub, "figures", "Draw the paper's figures and ours as PNG and SVG files.")
    pf.add_argument("--out", help="The output directory (default figures/out/ in a source checkout, "
                                  "else ./armangle-figures/).")
    pf.add_argument("--formats", nargs="+", choices=("png", "svg"), help="The formats (default both).")
    pf.add_argument("--gc", type=_parse_gc, help="The GC of Fig. 5a and 5b, such as +++ (the default).")
    pf.add_argument("--results", help="The benchmark JSON (default the benchmark.json that armangle bench "
                                      "writes: benchmarks/results/ in a checkout, else ./armangle-bench/).")
    pf.set_defaults(func=_cmd_figures)
    pm = _add(sub, "map", "Compute workspace maps on dask into zarr stores, and plot them.",
              "Compute workspace maps on dask into zarr stores, and plot them. They need the maps "
              "extra: pip install 'armangle[maps]'.")
    msub = pm.add_subparsers(dest="map_command", required=True, metavar="MAP_COMMAND")
    mc = _map_parser(msub, "map capability", "Compute (or resume) an arm's capability map.",
                     presets.names(), "iiwa14", 0.05, 64, 512)
    mc.add_argument("--margin", type=float, default=0.0,
                    help="Move every joint limit inward by this many radians first (default 0).")
    mc.add_argument("--collision", action="store_true", help="Count only collision-free solutions (the "
                    "preset's capsule scene; certified sets, far slower than the plain map).")
    mc.add_argument("--clearance", type=float, default=0.0, help="With --collision: the least distance [m].")
    md = _map_parser(msub, "map disturbance", "Compute (or resume) a space robot's least base disturbance "
                     "per target.", presets.names(space_robot=True), "zhou2015", 0.1, 4, 16)
    md.add_argument("--bound", type=float, help="An attitude bound; the measure of the arm angles within it "
                                                "is stored (default: not computed).")
    mp = _add(msub, "map plot", "Plot one per-position field of a map on a plane as a PNG.")
    mp.add_argument("store", help="The zarr store of a map.")
    mp.add_argument("--slice", required=True, help="The plane as AXIS=VALUE in metres, such as z=0.4.")
    mp.add_argument("--field", help="The field: reachability, mean_measure, max_measure or families_mean of "
                                    "a capability map, min_delta_q or solved_share of a disturbance map "
                                    "(default the first).")
    mp.add_argument("--out", required=True, help="The PNG file to write.")
    pm.set_defaults(func=_cmd_map)
    add_view_parsers(sub)  # armangle view, armangle animate
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``armangle`` console script (errors: :func:`armangle.cli.support.run`)."""
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:
        if args.command != "bench":
            parser.error(f"unrecognized arguments: {' '.join(extra)}")
        args.rest = extra
    return run(args.func, args)


if __name__ == "__main__":
    sys.exit(main())
