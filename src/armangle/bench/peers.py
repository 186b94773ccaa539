"""armangle against the IK solvers that install from PyPI, on one real iiwa URDF.

Every solver gets the same 1,000 seeded random reachable poses of pybullet's
``kuka_iiwa/model.urdf`` (joints drawn uniformly within the limits, poses from that
URDF's FK) and, for the iterative ones, the same seeded random initial guess within the limits.
Peers: roboticstoolbox-python's C++ ``ik_LM`` on a prebuilt ETS (its default restarts,
``slimit=100``, within limits), ikpy (scipy least squares), a CasADi/IPOPT IK
(least-squares pose error, joints bounded, exact Hessian, adaptive barrier, SX graph;
a constrained form, min |q - q_guess|^2 s.t. FK(q) = T, was tried and reported local
infeasibility more often) and pybullet's
``calculateInverseKinematics`` (with limits and 1,000 iterations). A solution counts
only if its pose error in the URDF's own FK is below 1e-9 m and 1e-9 rad and its joints
are within the limits; the 1e-6 column shows which solvers merely stop early. Each
iterative call returns one solution of some unknown family; armangle returns all 8
global-configuration (GC) families of a pose, each a 1-D continuum in the arm angle:
it is timed per solution in a batched ``ik_all`` at 8 arm angles, per single call, and
as exact feasible sets plus one solution inside each non-empty family. Install the peers
with ``pip install "armangle[peers]"`` (``-e ".[peers]"`` in a checkout); they are not
dependencies of armangle nor of its tests, and each is imported only when it runs: a
missing one is skipped with a message, and a missing pybullet (whose iiwa URDF every
solver uses) stops the run with one. Writes <out>/peers.{json,md} (default
``common.results_dir``). One thread: the BLAS thread variables must be 1 before Python
starts (``benchmarks/peers.py`` sets them), e.g.
``OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 python -m armangle.bench.peers``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from importlib.metadata import version
from pathlib import Path
from typing import Any

import numpy as np

import armangle
from armangle import SRSArm, arm_angles_from_joints, feasible_batch, ik, ik_all, urdf

from .common import timeit, write

#: How to install the optional peers.
INSTALL_HINT = "pip install 'armangle[peers]'"

SEED = 2024
N_POSES = 1000
TOL = 1e-9  # [m] and [rad]
LOOSE = 1e-6
TIP = "lbr_iiwa_link_7"


def iiwa_urdf() -> Path:
    """pybullet's kuka_iiwa/model.urdf (pybullet is an optional peer)."""
    try:
        import pybullet_data
    except ImportError as exc:
        raise PeerMissingError(f"the peers benchmark reads pybullet's iiwa URDF: {INSTALL_HINT}") from exc
    return Path(pybullet_data.getDataPath()) / "kuka_iiwa" / "model.urdf"


class PeerMissingError(ImportError):
    """An optional peer that the benchmark cannot run without is not installed."""


def pose_errors(chain: urdf.URDFChain, q: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position [m] and rotation-angle [rad] errors of FK(q) against target, in the URDF's FK."""
    pose = urdf.chain_fk(chain, q)
    dp = np.linalg.norm(pose[..., :3, 3] - target[..., :3, 3], axis=-1)
    rel = np.swapaxes(target[..., :3, :3], -1, -2) @ pose[..., :3, :3]
    # The skew part gives the angle accurately near zero (acos of the trace would not).
    skew = np.stack([rel[..., 2, 1] - rel[..., 1, 2], rel[..., 0, 2] - rel[..., 2, 0]], -1)
    skew = np.concatenate([skew, (rel[..., 1, 0] - rel[..., 0, 1])[..., None]], -1)
    cos = 0.5 * (np.trace(rel, axis1=-2, axis2=-1) - 1.0)
    angle = np.arctan2(0.5 * np.linalg.norm(skew, axis=-1), cos)
    return dp, angle


def accepted(arm: SRSArm, chain: urdf.URDFChain, q: np.ndarray, target: np.ndarray, tol: float) -> np.ndarray:
    """Whether each q is finite, within the limits, and reaches its target within ``tol``."""
    dp, dr = pose_errors(chain, q, target)
    finite = np.isfinite(q).all(axis=-1)
    return finite & (dp < tol) & (dr < tol) & arm.within_limits(np.where(np.isfinite(q), q, 0.0), tol=0.0)


# -- peers: each returns a callable (target (4,4), initial guess (7,)) -> q (7,) ------


def make_rtb(path: Path) -> tuple[Callable[[np.ndarray, np.ndarray], np.ndarray], str]:
    """roboticstoolbox-python's ``ik_LM`` and its version."""
    import roboticstoolbox as rtb

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        robot = rtb.Robot.URDF(str(path))
    ets = robot.ets(end=TIP)

    def solve(target: np.ndarray, guess: np.ndarray) -> np.ndarray:
        # tol is on E = 1/2 e^T e; 1e-20 asks for |e| ~ 1e-10.
        sol = ets.ik_LM(target, q0=guess, ilimit=100, slimit=100, tol=1e-20, joint_limits=True)
        return np.asarray(sol.q, dtype=float) if sol.success else np.full(7, np.nan)

    return solve, f"roboticstoolbox-python {rtb.__version__}"


def make_ikpy(path: Path) -> tuple[Callable[[np.ndarray, np.ndarray], np.ndarray], str]:
    """ikpy's ``inverse_kinematics`` and its version."""
    import ikpy
    import ikpy.chain

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chain = ikpy.chain.Chain.from_urdf_file(
            str(path), base_elements=["lbr_iiwa_link_0"], active_links_mask=[False] + [True] * 7
        )

    def solve(target: np.ndarray, guess: np.ndarray) -> np.ndarray:
        q = chain.inverse_kinematics(
            target[:3, 3], target[:3, :3], orientation_mode="all", initial_position=np.r_[0.0, guess],
            tol=1e-15,
        )
        return np.asarray(q[1:], dtype=float)

    return solve, f"ikpy {ikpy.__version__}"


def make_ipopt(chain: urdf.URDFChain) -> tuple[Callable[[np.ndarray, np.ndarray], np.ndarray], str]:
    """A CasADi/IPOPT least-squares IK of the URDF chain and its description."""
    import casadi as ca

    q = ca.SX.sym("q", 7)
    target = ca.SX.sym("target", 12)  # R (row-major) and p
    pose = ca.SX.eye(4)
    for i in range(7):
        a = chain.axes[i]
        k = ca.SX(np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]]))
        rot = ca.SX.eye(3) + ca.sin(q[i]) * k + (1 - ca.cos(q[i])) * (k @ k)
        step = ca.vertcat(ca.horzcat(rot, ca.SX.zeros(3, 1)), ca.SX([[0, 0, 0, 1]]))
        pose = pose @ ca.SX(chain.placements[i]) @ step
    pose = pose @ ca.SX(chain.tip_placement)
    r_d = ca.reshape(target[:9], 3, 3).T
    p_d = target[9:]
    # Least-squares pose error: |p - p_d|^2 + |R - R_d|_F^2 (zero only at the target).
    cost = ca.sumsqr(pose[:3, 3] - p_d) + ca.sumsqr(pose[:3, :3] - r_d)
    opts = {
        "print_time": False,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.tol": 1e-14,
        "ipopt.acceptable_tol": 1e-14,
        "ipopt.mu_strategy": "adaptive",
        "ipopt.bound_relax_factor": 0.0,  # the answer must lie within the limits exactly
    }
    solver = ca.nlpsol("ipopt_ik", "ipopt", {"x": q, "p": target, "f": 0.5 * cost}, opts)
    lower, upper = chain.lower, chain.upper

    def solve(target_pose: np.ndarray, guess: np.ndarray) -> np.ndarray:
        par = np.r_[target_pose[:3, :3].reshape(-1), target_pose[:3, 3]]
        res = solver(x0=guess, p=par, lbx=lower, ubx=upper)
        return np.asarray(res["x"].full(), dtype=float).reshape(-1)

    return solve, f"CasADi {ca.__version__} / IPOPT (exact Hessian, adaptive mu, SX)"


def make_pybullet(path: Path, arm: SRSArm) -> tuple[Callable[[np.ndarray, np.ndarray], np.ndarray], str]:
    """pybullet's ``calculateInverseKinematics`` and its version."""
    import pybullet

    client = pybullet.connect(pybullet.DIRECT)
    robot = pybullet.loadURDF(str(path), useFixedBase=True, physicsClientId=client)
    lower, upper = list(arm.lower), list(arm.upper)
    ranges = list(arm.upper - arm.lower)

    def solve(target: np.ndarray, guess: np.ndarray) -> np.ndarray:
        from scipy.spatial.transform import Rotation

        for j in range(7):
            pybullet.resetJointState(robot, j, guess[j], physicsClientId=client)
        quat = Rotation.from_matrix(target[:3, :3]).as_quat()  # x, y, z, w
        q = pybullet.calculateInverseKinematics(
            robot, 6, list(target[:3, 3]), list(quat),
            lowerLimits=lower, upperLimits=upper, jointRanges=ranges, restPoses=list(guess),
            maxNumIterations=1000, residualThreshold=1e-12, physicsClientId=client,
        )  # fmt: skip
        return np.asarray(q, dtype=float)

    return solve, f"pybullet {version('pybullet')}"


def run_peer(
    solve: Callable[[np.ndarray, np.ndarray], np.ndarray],
    arm: SRSArm,
    chain: urdf.URDFChain,
    targets: np.ndarray,
    guesses: np.ndarray,
) -> dict[str, Any]:
    """Time and check one iterative peer, one call per target from its initial guess."""
    for i in range(3):  # warm-up (JIT, first-call set-up)
        solve(targets[i], guesses[i])
    times, sols = [], []
    for target, guess in zip(targets, guesses, strict=True):
        t0 = time.perf_counter()
        sols.append(solve(target, guess))
        times.append(time.perf_counter() - t0)
    q = np.array(sols)
    ok = accepted(arm, chain, q, targets, TOL)
    loose = accepted(arm, chain, q, targets, LOOSE)
    dp, dr = pose_errors(chain, np.where(np.isfinite(q), q, 0.0), targets)
    fam = set()
    if ok.any():
        _, gc = arm_angles_from_joints(arm, q[ok])
        fam = {tuple(int(s) for s in g) for g in gc}
    return {
        "time_per_solution_s": statistics.median(times),
        "time_mean_s": statistics.fmean(times),
        "time_median_successful_s": statistics.median(np.asarray(times)[ok]) if ok.any() else None,
        "time_q1_s": float(np.quantile(times, 0.25)),
        "time_q3_s": float(np.quantile(times, 0.75)),
        "success_rate": float(ok.mean()),
        "success_rate_1e-6": float(loose.mean()),
        "median_position_error_m": float(np.median(dp)),
        "median_rotation_error_rad": float(np.median(dr)),
        "solutions_per_call": 1,
        "families_per_call": 1,
        "distinct_families_over_all_poses": len(fam),
    }


def run_armangle(arm: SRSArm, chain: urdf.URDFChain, targets: np.ndarray, repeats: int) -> dict[str, Any]:
    """Time and check armangle: batched ``ik_all``, one ``ik`` call, and exact feasible sets."""
    n = len(targets)
    arm_angles = np.linspace(-np.pi, np.pi, 8, endpoint=False)
    batch = targets[:, None]
    t_batch = timeit(lambda: ik_all(arm, batch, arm_angles), repeats=repeats)
    sol = ik_all(arm, batch, arm_angles)  # q (n, 8 psi, 8 GC, 7)
    good = sol.valid & sol.within_limits
    q = sol.q
    hit = good & accepted(arm, chain, np.where(np.isfinite(q), q, 0.0), targets[:, None, None], TOL)
    miss = good & ~hit

    t_single = timeit(lambda: ik(arm, targets[0], 0.3, (1, 1, 1)), repeats=repeats, inner=200)

    # Exact feasible sets of all 8 families, then one solution at the middle of each
    # non-empty family's widest interval.
    def exact() -> tuple[Any, list[Any]]:
        feas = feasible_batch(arm, targets)
        width = feas.intervals[..., 1] - feas.intervals[..., 0]
        widest = np.nanargmax(np.where(np.isfinite(width), width, -1.0), axis=-1)
        mid = np.take_along_axis(feas.intervals.mean(axis=-1), widest[..., None], axis=-1)[..., 0]
        mid = np.where(feas.count > 0, mid, 0.0)
        return feas, [ik(arm, targets, mid[:, k], gc) for k, gc in enumerate(armangle.GCS)]

    t_exact = timeit(exact, repeats=repeats)
    feas, per_gc = exact()
    nonempty = feas.count > 0  # (n, 8)
    q_mid = np.stack([s.q for s in per_gc], axis=1)  # (n, 8, 7)
    okf = accepted(arm, chain, np.where(np.isfinite(q_mid), q_mid, 0.0), targets[:, None], TOL)
    fam_ok = (okf | ~nonempty).all(axis=1) & nonempty.any(axis=1)
    families = nonempty.sum(axis=1)
    return {
        "ik_all_batch": {
            "arm_angles": 8,
            "time_per_call_s": t_batch["median"],
            "time_per_solution_s": t_batch["median"] / (n * 8 * 8),
            "solutions_within_limits": int(good.sum()),
            "solutions_within_limits_missing_1e-9": int(miss.sum()),
            "success_rate": float(hit.any(axis=(1, 2)).mean()),
            "families_hit_per_pose_mean": float(hit.any(axis=1).sum(axis=1).mean()),
        },
        "ik_single_call": {"time_per_solution_s": t_single["median"]},
        "exact_feasible_sets": {
            "time_per_pose_s": t_exact["median"] / n,
            "time_per_solution_s": t_exact["median"] / max(int(nonempty.sum()), 1),
            "success_rate": float(fam_ok.mean()),
            "nonempty_families_per_pose_mean": float(families.mean()),
            "nonempty_families_per_pose_min": int(families.min()),
            "nonempty_families_per_pose_max": int(families.max()),
            "solutions_checked": int(nonempty.sum()),
            "solutions_missing_1e-9": int((nonempty & ~okf).sum()),
        },
    }


def fmt_t(seconds: float) -> str:
    """Seconds as us or ms."""
    return f"{seconds * 1e6:.3g} us" if seconds < 1e-3 else f"{seconds * 1e3:.3g} ms"


def main(argv: Sequence[str] | None = None, default_out: Path | None = None) -> int:
    """Run, print the table and write it to ``--out`` (default ``default_out``, else
    ``common.results_dir``); exit status 2 with a message when pybullet is missing."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=N_POSES)
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--out", type=Path, default=default_out, help="directory for the results")
    parser.add_argument("--only", nargs="*", default=None, help="peers to run (rtb ikpy ipopt pybullet)")
    args = parser.parse_args(argv)

    try:
        path = iiwa_urdf()
    except PeerMissingError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    arm = armangle.arm_from_urdf(path, tip_link=TIP)
    chain = urdf.chain_from_urdf(path, tip_link=TIP)
    rng = np.random.default_rng(SEED)
    q_true = rng.uniform(arm.lower, arm.upper, size=(args.poses, 7))
    targets = urdf.chain_fk(chain, q_true)
    guesses = rng.uniform(arm.lower, arm.upper, size=(args.poses, 7))

    results: dict[str, Any] = {"armangle": run_armangle(arm, chain, targets, args.repeats)}
    versions = {"armangle": f"armangle {armangle.__version__}"}
    makers = {
        "rtb": lambda: make_rtb(path),
        "ikpy": lambda: make_ikpy(path),
        "ipopt": lambda: make_ipopt(chain),
        "pybullet": lambda: make_pybullet(path, arm),
    }
    for name, make in makers.items():
        if args.only is not None and name not in args.only:
            continue
        try:
            solve, version = make()
        except ImportError as exc:
            print(f"skipping {name}, not installed ({INSTALL_HINT}): {exc}")
            continue
        print(f"running {version} ...", flush=True)
        results[name] = run_peer(solve, arm, chain, targets, guesses)
        versions[name] = version

    a = results["armangle"]
    rows = [
        "| solver | time per solution (median) | success within limits at 1e-9 m / 1e-9 rad | "
        "(at 1e-6) | solution families per call |",
        "|---|---|---|---|---|",
        f"| armangle `ik_all`, batch of {args.poses} poses x 8 arm angles | "
        f"{fmt_t(a['ik_all_batch']['time_per_solution_s'])} | {a['ik_all_batch']['success_rate']:.1%} | | "
        "all 8 GC families, each a 1-D continuum in psi |",
        "| armangle `ik`, one pose, one arm angle, one GC | "
        f"{fmt_t(a['ik_single_call']['time_per_solution_s'])} | | | 1 chosen family and psi |",
        f"| armangle exact feasible sets + 1 solution per non-empty family | "
        f"{fmt_t(a['exact_feasible_sets']['time_per_solution_s'])} "
        f"({fmt_t(a['exact_feasible_sets']['time_per_pose_s'])} per pose) | "
        f"{a['exact_feasible_sets']['success_rate']:.1%} | | "
        f"{a['exact_feasible_sets']['nonempty_families_per_pose_mean']:.2f} of 8 non-empty on average "
        f"({a['exact_feasible_sets']['nonempty_families_per_pose_min']}-"
        f"{a['exact_feasible_sets']['nonempty_families_per_pose_max']}) |",
    ]
    for name in ("rtb", "ikpy", "ipopt", "pybullet"):
        if name not in results:
            continue
        r = results[name]
        rows.append(
            f"| {versions[name]} | {fmt_t(r['time_per_solution_s'])} "
            f"(quartiles {fmt_t(r['time_q1_s'])}-{fmt_t(r['time_q3_s'])}) | {r['success_rate']:.1%} | "
            f"{r['success_rate_1e-6']:.1%} | 1 (of unknown family; {r['distinct_families_over_all_poses']} "
            "distinct GCs over all poses) |"
        )
    note = (
        f"\n{args.poses} random reachable poses of pybullet's kuka_iiwa/model.urdf (seed {SEED}); "
        "iterative solvers start from one seeded random initial guess within the limits per pose. "
        "Success: pose error in the URDF's FK < 1e-9 m and < 1e-9 rad and joints within the limits; "
        "armangle's batch counts a pose as solved when one of its 64 answers is. "
        f"Of armangle's {a['ik_all_batch']['solutions_within_limits']} in-limit batch answers, "
        f"{a['ik_all_batch']['solutions_within_limits_missing_1e-9']} miss 1e-9. One thread."
    )
    markdown = "\n".join(rows) + "\n" + note
    write("peers", {"poses": args.poses, "seed": SEED, "tolerance": TOL, "versions": versions,
                    "results": results}, markdown, args.out)  # fmt: skip
    print(markdown)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
