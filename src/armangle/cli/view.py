"""The ``armangle view`` and ``armangle animate`` subcommands (added to the parser of
:mod:`armangle.cli.commands` by :func:`add_parsers`).

``view`` serves the interactive page (:mod:`armangle.viz.viewer`) until interrupted;
``animate`` writes the manoeuvre's animation (:mod:`armangle.viz.plots.animation`). Both need
the extra ``armangle[viewer]``.
"""

from __future__ import annotations

import argparse
import signal
import time
import webbrowser
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from armangle import presets
from armangle.arm.configurations import GC
from armangle.arm.kinematics import arm_angles_from_joints, fk
from armangle.cli.support import HelpFormatter, count, example, positive
from armangle.collision.shapes import check_clearance
from armangle.exceptions import InvalidArgumentError
from armangle.paths.plan import PathPlan, plan_path
from armangle.paths.tracking import interpolate_poses
from armangle.presets import ZHOU2015_PRINTED
from armangle.robots import SpaceRobot, SRSArm
from armangle.search.solver import solve

if TYPE_CHECKING:
    from armangle.viz.viewer import ArmViewer

#: The subparsers of the ``armangle`` parser.
Subparsers = argparse._SubParsersAction

__all__ = [
    "HOME_FRACTION", "PAPER_COMPARISON", "Subparsers", "add_parsers", "home_joints", "line_plans",
    "start_view",
]

#: The paper's psi_opt in its GC (+,+,+), the manoeuvre's comparison run for zhou2015.
PAPER_COMPARISON: dict[str, tuple[float, GC]] = {
    "paper's psi_opt": (float(np.radians(ZHOU2015_PRINTED.psi_opt_deg)), (1, 1, 1))}
#: The start target of an arm without one is the tool pose at these joints: each joint
#: this fraction of its half range away from mid-range, with alternating signs, so that
#: no DH angle sits at a singular value (a bent elbow, a wrist off the joint-1 axis).
HOME_FRACTION = 0.3


def home_joints(arm: SRSArm) -> NDArray[np.float64]:
    """The joints of an arm's default start target [rad], shape (7,) (:data:`HOME_FRACTION`)."""
    signs = np.array([1.0, 1.0, 1.0, -1.0, 1.0, 1.0, 1.0])
    return arm.mid_range + HOME_FRACTION * signs * 0.5 * (arm.upper - arm.lower)


def add_parsers(sub: Subparsers) -> None:
    """Add ``view`` and ``animate`` to the subparsers ``sub`` of the ``armangle`` parser."""
    pv = sub.add_parser("view", help="Serve the interactive 3-D viewer to the browser (the viewer extra).",
                        description="Serve the interactive 3-D viewer to the browser until Ctrl-C. It needs "
                                    "the viewer extra: pip install 'armangle[viewer]'.",
                        epilog=example("view"), formatter_class=HelpFormatter)
    source = pv.add_mutually_exclusive_group()
    source.add_argument("--model", choices=presets.names(), default="zhou2015",
                        help="A preset; zhou2015, the default, is the space robot.")
    source.add_argument("--urdf", metavar="PATH", help="The URDF of an SRS arm (its meshes are drawn).")
    pv.add_argument("--root-link", help="The first link of the URDF's chain (default the root).")
    pv.add_argument("--tip-link", help="The last link of the URDF's chain (default the only leaf).")
    pv.add_argument("--host", default="127.0.0.1",
                    help="The interface to listen on (default 127.0.0.1; 0.0.0.0 serves every interface).")
    pv.add_argument("--port", type=int, default=8080, help="The port (default 8080; 0 picks a free one).")
    pv.add_argument("--no-browser", action="store_true", help="Do not open the page in a browser.")
    pv.add_argument("--no-ipopt", action="store_true", help="Leave IPOPT's solution out of the manoeuvre.")
    pv.add_argument("--plan", type=int, default=40, metavar="N",
                    help="Space robot: also play plan_path's least-disturbance path along the straight "
                         "line from q_start's pose to the target, N poses (default 40; 0: none).")
    pv.add_argument("--shared", action="store_true",
                    help="One state for every browser tab (default: each tab its own).")
    pv.add_argument("--collision", action="store_true",
                    help="Colour the elbow circle's arcs in collision red and draw the collision geometry: "
                         "the preset's capsules (and a space robot's satellite body) or the URDF's "
                         "<collision> elements.")
    pv.add_argument("--clearance", type=float, default=None, metavar="M",
                    help="With --collision: the least distance every checked pair keeps [m] (default 0).")
    pv.set_defaults(func=_cmd_view)
    pa = sub.add_parser("animate", help="Write the manoeuvre as a GIF or MP4 (the viewer extra).",
                        description="Write the paper's manoeuvre as a GIF or MP4 animation. It needs the "
                                    "viewer extra: pip install 'armangle[viewer]'.",
                        epilog=example("animate"), formatter_class=HelpFormatter)
    pa.add_argument("--out", required=True, help="The output file, ending in .gif or .mp4.")
    pa.add_argument("--model", choices=presets.names(space_robot=True), default="zhou2015",
                    help="The space robot (default zhou2015).")
    pa.add_argument("--frames", type=count(2), default=40, help="The number of frames (default 40).")
    pa.add_argument("--fps", type=positive, default=8.0, help="Frames per second (default 8).")
    pa.add_argument("--dpi", type=count(1), default=80,
                    help="Pixels per inch of the 10 x 6 inch figure (default 80, where the smallest "
                         "text is 8 pixels high).")
    pa.add_argument("--no-ipopt", action="store_true", help="Leave IPOPT's solution out.")
    pa.set_defaults(func=_cmd_animate)


def start_view(args: argparse.Namespace) -> ArmViewer:
    """Launch the viewer that ``args`` (of ``armangle view``) ask for and return it
    (:class:`armangle.viz.viewer.ArmViewer`)."""
    from armangle.viz.viewer import launch

    if getattr(args, "clearance", None) is not None:  # before the planning of a space robot's start
        if not getattr(args, "collision", False):
            raise InvalidArgumentError("--clearance", args.clearance, "given with --collision only")
        check_clearance(args.clearance)
    if args.urdf is not None:
        from armangle.arm.urdf import arm_from_urdf

        arm = arm_from_urdf(args.urdf, args.root_link, args.tip_link)
        return _launch_arm(arm, args, urdf=args.urdf)
    row = presets.get(args.model)
    model = row.robot()
    if isinstance(model, SpaceRobot):
        assert row.target is not None and row.q_start is not None
        pose, q_start = row.target(), row.q_start()
        best = solve(model, pose, q_start)
        return launch(model, pose, arm_angle=best.arm_angle, gc=best.gc, q_start=q_start,
                      comparisons=PAPER_COMPARISON, ipopt=not args.no_ipopt,
                      plans=line_plans(model, args.plan), host=args.host, port=args.port,
                      clients=_clients(args), **_collision(args))
    return _launch_arm(model, args)


def _launch_arm(arm: SRSArm, args: argparse.Namespace, urdf: str | None = None) -> ArmViewer:
    from armangle.viz.viewer import launch

    q = home_joints(arm)
    psi, gc = arm_angles_from_joints(arm, q)
    return launch(arm, fk(arm, q), arm_angle=float(psi), gc=(int(gc[0]), int(gc[1]), int(gc[2])),
                  host=args.host, port=args.port, root_link=getattr(args, "root_link", None),
                  tip_link=getattr(args, "tip_link", None), urdf=urdf, clients=_clients(args),
                  **_collision(args))


def _collision(args: argparse.Namespace) -> dict[str, Any]:
    """``launch``'s ``collision=`` and ``clearance=`` of ``--collision [--clearance M]``."""
    if not getattr(args, "collision", False):
        return {}
    clearance = getattr(args, "clearance", None)
    return {"collision": True, "clearance": 0.0 if clearance is None else clearance}


def _clients(args: argparse.Namespace) -> str:
    return "shared" if getattr(args, "shared", False) else "each"


def line_plans(robot: SpaceRobot, n: int) -> dict[str, PathPlan]:
    """``armangle view --plan N``: :func:`armangle.plan_path` with ``cost="disturbance"`` along
    the straight line of ``n`` poses from the paper's q_start (a singular start: the plan
    begins with its self-motion) to T_d, by name; none for ``n`` = 0."""
    if n == 0:
        return {}
    if n < 2:
        raise InvalidArgumentError("--plan", n, "0, or at least 2 poses")
    q_start = presets.zhou2015_q_start()
    poses = interpolate_poses(fk(robot.arm, q_start), presets.zhou2015_target(), n)
    plan = plan_path(robot, poses, q_start, cost="disturbance")
    return {f"planned line ({n} poses)": plan} if len(plan.q) else {}


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _cmd_view(args: argparse.Namespace) -> int:
    viewer = start_view(args)
    print(f"armangle viewer at {viewer.url} (Ctrl-C stops it)", flush=True)
    if not args.no_browser:
        webbrowser.open(viewer.url)
    signal.signal(signal.SIGTERM, _interrupt)  # kill stops the server as Ctrl-C does
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        pass
    finally:
        viewer.stop()
    return 0


def _cmd_animate(args: argparse.Namespace) -> int:
    from armangle.space.manoeuvre import manoeuvre
    from armangle.viz.plots.animation import check_writer, write_animation

    if args.frames < 2:
        raise InvalidArgumentError("--frames", args.frames, "an integer of at least 2")
    check_writer(args.out)  # the suffix and its writer, before solving
    row = presets.get(args.model)
    assert row.space_robot is not None and row.target is not None and row.q_start is not None
    robot = row.space_robot()
    runs = manoeuvre(robot, row.target(), row.q_start(),
                     comparisons=PAPER_COMPARISON, ipopt=not args.no_ipopt)
    out = write_animation(args.out, robot, runs, n_frames=args.frames, fps=args.fps, dpi=args.dpi)
    print(f"wrote {out} ({args.frames} frames, {out.stat().st_size / 1e6:.2f} MB)")
    return 0
