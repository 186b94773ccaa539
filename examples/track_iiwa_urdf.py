"""A planner's use of armangle: load the KUKA iiwa from an independently written URDF
(pybullet's ``kuka_iiwa/model.urdf``), follow a straight-line Cartesian path in one
global configuration with a bounded joint step, print where the path leaves the feasible
set and why, and plot the arm angle and the joints along the path over the feasible
arm-angle band of every pose.

Run ``python examples/track_iiwa_urdf.py [--urdf PATH] [--out DIR]`` after
``pip install -e ".[urdf]" pybullet`` (pybullet only provides the URDF file).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import armangle  # noqa: E402


def default_urdf() -> Path:
    """pybullet's kuka_iiwa/model.urdf."""
    import pybullet_data

    return Path(pybullet_data.getDataPath()) / "kuka_iiwa" / "model.urdf"


def main() -> None:
    """Track the path, print where and why it stops, and plot it."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--urdf", type=Path, default=None,
                        help="URDF of a 7R SRS arm (default: pybullet's iiwa)")
    parser.add_argument("--tip", default="lbr_iiwa_link_7", help="tip link (default lbr_iiwa_link_7)")
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "out")
    args = parser.parse_args()
    arm = armangle.arm_from_urdf(args.urdf or default_urdf(), tip_link=args.tip)
    print(arm)

    # Start in a comfortable configuration and drive the tool 0.58 m along a straight line
    # towards the root link (the mounting), folding the elbow.
    q_start = np.array([0.3, 0.7, -0.2, -1.2, 0.4, 0.8, 0.0])
    start = armangle.fk(arm, q_start)
    end = start.copy()
    end[:3, 3] += (-0.5, 0.0, -0.3)
    poses = armangle.interpolate_poses(start, end, 120)
    res = armangle.track(arm, poses, q_start, cost="nearest", max_step=np.radians(3.0))

    n = len(res.q)
    print(f"GC kept: {res.gc}; reached {n} of {len(poses)} poses; largest joint step "
          f"{np.degrees(res.max_joint_step):.2f} deg")
    if res.stop is not None:
        s = res.stop
        print(f"stops at pose {s.index} ({s.kind}): {s.message}")
        if s.other_gcs:
            print(f"  option: switch to GC {list(s.other_gcs)} (a jump in joint space)")
        else:
            print("  no GC has a feasible arm angle at this pose: the path itself must change")
        if np.isfinite(s.min_step):
            print(f"  option: accept a joint step of {np.degrees(s.min_step):.2f} deg")

    # The feasible psi band of the kept GC at every pose, from one batched call.
    band = armangle.feasible_batch(arm, poses)
    k = armangle.gc_index(res.gc)
    fig, (ax_psi, ax_q) = plt.subplots(2, 1, figsize=(10, 7.5), sharex=True, constrained_layout=True)
    shade = {"color": "tab:green", "alpha": 0.25, "lw": 0}
    for i in range(len(poses)):
        for lo, hi in band.intervals[i, k, : band.count[i, k]]:
            ax_psi.fill_between([i - 0.5, i + 0.5], np.degrees(lo), np.degrees(hi), **shade)
    ax_psi.fill_between([], [], [], **shade, label="feasible $\\psi$ of the GC (joint limits)")
    psi_deg = np.degrees(res.arm_angle)
    psi_deg[1:][np.abs(np.diff(psi_deg)) > 180.0] = np.nan  # do not draw the wrap at +-180 deg
    ax_psi.plot(np.arange(n), psi_deg, "k.-", ms=3, label="tracked $\\psi$ (wraps at $\\pm$180 deg)")
    if res.stop is not None:
        for ax in (ax_psi, ax_q):
            ax.axvline(res.stop.index, color="tab:red", ls="--", label=f"stop: {res.stop.kind}")
    ax_psi.set(ylabel="arm angle $\\psi$ [deg]", ylim=(-180, 180),
               title=f"iiwa (URDF) along a straight 0.58 m line, GC {res.gc}, joint step <= 3 deg")
    ax_psi.legend(loc="center left", fontsize=9, framealpha=0.95)
    for j in range(7):
        ax_q.plot(np.arange(n), np.degrees(res.q[:, j]), label=f"$q_{j + 1}$")
    if res.stop is not None and res.stop.kind == "joint_limits":
        for j, side in zip(res.stop.joints, res.stop.limits, strict=True):
            limit = arm.upper[j - 1] if side == "upper" else arm.lower[j - 1]
            ax_q.axhline(np.degrees(limit), color="0.3", ls=":", label=f"$q_{j}$ {side} limit")
    ax_q.set(xlabel="pose index along the path", ylabel="joint [deg]")
    ax_q.legend(ncol=4, fontsize=9, loc="center right", framealpha=0.95)
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "track_iiwa_urdf.png"
    fig.savefig(path, dpi=100)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
