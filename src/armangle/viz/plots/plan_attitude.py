"""The paper's case planned end to end, and the satellite's attitude along the plan.

``armangle.plan_path`` takes the arm from the paper's q_start (theta_2 = theta_6 = 0, a double
singularity) to T_d along a straight line of 40 tool poses, each joint moving at most 0.1 rad
a step, by the shortest joint path ("length"); from the singular start it first redistributes
the coaxial joint pairs along the start pose's own self-motion (the tool held still). The
joints are spread over 20 s (equal time per row of the joint path) and the satellite's attitude
along them is :func:`armangle.space.disturbance.attitude_history` of the sampled path. Beside it,
the direct 20 s trapezoidal move from q_start to the same final joints: the same end joints, a
different attitude, because the base's rotation depends on the path, not only on its ends.

Not part of ``armangle figures`` by default (the plan takes several seconds):
``python -m armangle.viz.plots.plan_attitude --out DIR``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from armangle import presets
from armangle.arm.kinematics import fk
from armangle.paths.plan import plan_path
from armangle.paths.tracking import interpolate_poses
from armangle.space.disturbance import attitude_history
from armangle.space.motion import rpy_from_quaternion
from armangle.viz.plots import style as st

NAME = "plan_attitude"
#: Tool poses on the line from q_start's pose to T_d, the joint-step bound [rad] and the time
#: the joint path is spread over [s].
POSES, MAX_STEP, DURATION = 40, 0.1, 20.0


def make() -> Figure:
    """Joints of the plan over time (left) and the satellite's roll, pitch and yaw along it,
    against the direct trapezoidal move to the same final joints (right)."""
    robot, q0 = presets.zhou2015_space(), presets.zhou2015_q_start()
    arm = robot.arm
    poses = interpolate_poses(fk(arm, q0), presets.zhou2015_target(), POSES)
    plan = plan_path(robot, poses, q0, max_step=MAX_STEP, cost="length")
    path = plan.joint_path
    times = np.linspace(0.0, DURATION, len(path))
    along = attitude_history(robot, path, times)
    direct = attitude_history(robot, q0, path[-1])
    fig, (ax_q, ax_a) = plt.subplots(1, 2, figsize=(13, 4.8), layout="constrained")
    moving = len(plan.start_motion) if plan.start_motion is not None else 0
    for j in range(7):
        ax_q.plot(times, st.deg(path[:, j]), lw=1.6, label=f"$\\theta_{j + 1}$")
    if moving > 1:
        ax_q.axvspan(0, times[moving - 1], color="0.9", zorder=0, label="self-motion at the start")
    ax_q.set_xlabel("time [s]")
    ax_q.set_ylabel("joint [deg]")
    state = "reaches T_d" if plan.complete else f"stops: {plan.stop}"
    ax_q.set_title(f"plan_path, {POSES} poses, step <= {MAX_STEP} rad ({state})", loc="left")
    ax_q.legend(ncol=4, fontsize="small", loc="best")
    names = ("roll", "pitch", "yaw")
    rpy_along, rpy_direct = rpy_from_quaternion(along.quaternions), rpy_from_quaternion(direct.quaternions)
    for k, name in enumerate(names):
        colour = f"C{k}"
        ax_a.plot(along.times, st.deg(rpy_along[:, k]), color=colour, lw=2, label=f"{name}, along the plan")
        ax_a.plot(direct.times, st.deg(rpy_direct[:, k]), color=colour, lw=1.4, ls="--",
                  label=f"{name}, direct trapezoidal move")
    ax_a.axhline(0, color="0.3", lw=0.6)
    ax_a.set_xlabel("time [s]")
    ax_a.set_ylabel("satellite attitude [deg]")
    ax_a.set_title(f"|delta_q| at the end: plan {along.delta_q_norm:.4f}, direct {direct.delta_q_norm:.4f}",
                   loc="left")
    ax_a.legend(ncol=2, fontsize="small", loc="best")
    fig.suptitle("The paper's case planned from its singular q_start to T_d, and the satellite along it")
    return fig


def main(argv: list[str] | None = None, default_out: Path | None = None) -> int:
    """Make this figure and save it to ``--out`` (default ``default_out``, else style.default_out)."""
    return st.cli(NAME, __doc__, lambda args: make(), argv, default=default_out)


if __name__ == "__main__":
    sys.exit(main())
