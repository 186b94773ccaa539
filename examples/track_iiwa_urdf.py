"""Track and plan a straight line with the iiwa's URDF.
======================================================

A planner's use of armangle: load the KUKA iiwa from an independently written URDF
(pybullet's ``kuka_iiwa/model.urdf``), follow a straight-line Cartesian path with a bounded
joint step, once online (``armangle.track``) and once planned over the whole path
(``armangle.plan_path``), print where and why each stops, and plot both arm-angle profiles
over the feasible band of every pose and GC, with the joints beneath.

Run ``python examples/track_iiwa_urdf.py [--urdf PATH] [--out DIR]`` after
``pip install -e ".[urdf]" pybullet`` (pybullet only provides the URDF file).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

import armangle.arm.configurations
import armangle.paths.tracking

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import armangle  # noqa: E402


def default_urdf() -> Path:
    """pybullet's kuka_iiwa/model.urdf."""
    import pybullet_data

    return Path(pybullet_data.getDataPath()) / "kuka_iiwa" / "model.urdf"


def report(name: str, res: armangle.TrackResult | armangle.PathPlan, n_poses: int) -> None:
    """Print how far a walk or plan got and why it stopped."""
    print(f"{name}: reached {len(res.q)} of {n_poses} poses, largest joint step "
          f"{np.degrees(res.max_joint_step):.2f} deg, joint path length {res.cost:.4f} rad, "
          f"GC switches {[(k, a, b) for k, a, b in res.switches]}")
    if res.stop is not None:
        s = res.stop
        print(f"  stops at pose {s.index} ({s.kind}): {s.message}")
        if np.all(np.isfinite(s.min_step)):
            print(f"  a joint step of {np.degrees(np.max(s.min_step)):.3f} deg would admit it")


def main() -> None:
    """Walk and plan the path, print where and why they stop, and plot them."""
    parser = argparse.ArgumentParser(description="Track and plan a straight line with the iiwa's URDF.")
    parser.add_argument("--urdf", type=Path, default=None,
                        help="URDF of a 7R SRS arm (default: pybullet's iiwa)")
    parser.add_argument("--tip", default="lbr_iiwa_link_7", help="tip link (default lbr_iiwa_link_7)")
    parser.add_argument("--out", type=Path, default=None, help="output directory (default: examples/out)")
    args = parser.parse_args()
    arm = armangle.arm_from_urdf(args.urdf or default_urdf(), tip_link=args.tip)
    print(arm)

    # Start in a comfortable configuration and drive the tool 0.58 m along a straight line
    # towards the root link (the mounting), folding the elbow.
    q_start = np.array([0.3, 0.7, -0.2, -1.2, 0.4, 0.8, 0.0])
    start = armangle.fk(arm, q_start)
    end = start.copy()
    end[:3, 3] += (-0.5, 0.0, -0.3)
    poses = armangle.paths.tracking.interpolate_poses(start, end, 120)
    step = np.radians(3.0)
    walk = armangle.track(arm, poses, q_start, cost="nearest", max_step=step)
    plan = armangle.plan_path(arm, poses, q_start, cost="length", max_step=step)
    report("track (online, nearest step)", walk, len(poses))
    report("plan_path (whole path, least joint path length)", plan, len(poses))

    band = plan.band
    fig, (ax_psi, ax_n, ax_q) = plt.subplots(3, 1, figsize=(10, 9), sharex=True, constrained_layout=True,
                                             gridspec_kw={"height_ratios": [3, 1, 3]})
    colours = plt.get_cmap("tab10")
    gcs = np.vstack([plan.gc, walk.gc])
    used = sorted(set(int(armangle.arm.configurations.gc_index(tuple(g))) for g in gcs))
    for g in used:
        iv, cnt = band.sets.intervals[:, g], band.sets.count[:, g]
        for i in range(len(poses)):
            for lo, hi in iv[i, : cnt[i]]:
                ax_psi.fill_between([i - 0.5, i + 0.5], np.degrees(lo), np.degrees(hi), color=colours(g),
                                    alpha=0.25, lw=0)
        ax_psi.fill_between([], [], [], color=colours(g), alpha=0.4, lw=0,
                            label=f"feasible $\\psi$ of GC {armangle.gc_label(armangle.GCS[g])}")
    for res, style, label in ((walk, "k.", "track"), (plan, "r+", "plan_path")):
        psi = np.degrees(res.arm_angle)
        ax_psi.plot(np.arange(len(res.q)), psi, style, ms=4, label=f"{label} $\\psi$")
    for res in (walk, plan):
        if res.stop is not None:
            for ax in (ax_psi, ax_n, ax_q):
                ax.axvline(res.stop.index, color="tab:red", ls="--")
    ax_psi.set(ylabel="arm angle $\\psi$ [deg]", ylim=(-180, 180),
               title="iiwa (URDF), straight 0.58 m line, joint step <= 3 deg")
    ax_psi.legend(loc="lower left", fontsize=8, framealpha=0.95)
    ax_n.bar(np.arange(len(poses)), (band.sets.count > 0).sum(axis=1), color="0.6", width=0.9)
    ax_n.set(ylabel="GCs with\nin-limit $\\psi$", ylim=(0, 8.5), yticks=[0, 4, 8])
    for j in range(7):
        ax_q.plot(np.arange(len(plan.q)), np.degrees(plan.q[:, j]), color=colours(j), label=f"$q_{j + 1}$")
        ax_q.plot(np.arange(len(walk.q)), np.degrees(walk.q[:, j]), color=colours(j), ls=":", lw=1)
    stop = plan.stop
    if stop is not None and stop.kind == "joint_limits":
        for j, side in zip(stop.joints, stop.limits, strict=True):
            limit = arm.upper[j - 1] if side == "upper" else arm.lower[j - 1]
            ax_q.axhline(np.degrees(limit), color="0.3", ls=":", label=f"$q_{j}$ {side} limit")
    ax_q.set(xlabel="pose index along the path", ylabel="joint [deg] (solid: plan_path, dotted: track)")
    ax_q.legend(ncol=4, fontsize=8, loc="center left", framealpha=0.95)
    out = args.out or Path(__file__).resolve().parent / "out"
    out.mkdir(parents=True, exist_ok=True)
    path = out / "track_iiwa_urdf.png"
    fig.savefig(path, dpi=100)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
