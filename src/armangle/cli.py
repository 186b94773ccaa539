"""Command-line interface: ``armangle ik``.

Every subcommand parses its arguments, calls the public API and prints. Errors of
the library's own hierarchy are printed as one line and give exit status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import __version__, models
from .exceptions import ArmAngleError
from .feasible import FeasibleArmAngles, feasible_arm_angles, limit_avoiding_arm_angles
from .kinematics import ik
from .robots import GCS, SRSArm
from .validation import rotation_from_matrix

__all__ = ["main"]

MODELS = {"zhou2015": models.zhou2015, "iiwa14": models.iiwa14}


def _gc_text(gc: Sequence[int]) -> str:
    return "".join("+" if g > 0 else "-" for g in gc)


def _parse_gc(text: str) -> tuple[int, int, int]:
    if len(text) != 3 or set(text) - {"+", "-"}:
        raise argparse.ArgumentTypeError(f"GC must be three signs such as +++ or +-+, got {text!r}")
    return tuple(1 if ch == "+" else -1 for ch in text)  # type: ignore[return-value]


def _rotation_from_args(args: argparse.Namespace) -> NDArray[np.float64]:
    if args.quat is not None:
        w, x, y, z = args.quat
        n = np.sqrt(w * w + x * x + y * y + z * z)
        if n == 0:
            raise SystemExit("error: --quat must not be zero")
        w, x, y, z = w / n, x / n, y / n, z / n
        return np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
            ]
        )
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
        pose = models.zhou2015_target("arm")
    else:
        raise SystemExit(f"error: model {args.model} has no default pose; give --pose or --xyz")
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
    arm: SRSArm = MODELS[args.model]()
    pose = _pose_from_args(args)
    sets = feasible_arm_angles(arm, pose)
    assert isinstance(sets, dict)
    _, psi_avoid = limit_avoiding_arm_angles(arm, pose)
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
        entry: dict[str, Any] = {"gc": list(gc), **_set_json(fs), "arm_angle": psi, "arm_angle_source": source}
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
        out = {"armangle_version": __version__, "model": arm.name, "pose": pose.tolist(), "configurations": rows}
        print(json.dumps(out, indent=2))
        return 0
    np.set_printoptions(precision=4, suppress=True)
    print(f"model {arm.name}; pose (arm base frame):\n{pose}")
    for entry, gc in zip(rows, gcs):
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


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``armangle`` command."""
    parser = argparse.ArgumentParser(prog="armangle", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"armangle {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("ik", help="feasible arm angles and joints of one pose")
    p.add_argument("--model", choices=sorted(MODELS), default="zhou2015")
    p.add_argument("--pose", type=float, nargs=16, metavar="M", help="4x4 pose, 16 numbers row by row [m]")
    p.add_argument("--xyz", type=float, nargs=3, metavar=("X", "Y", "Z"), help="tool position [m]")
    rot = p.add_mutually_exclusive_group()
    rot.add_argument("--quat", type=float, nargs=4, metavar=("W", "X", "Y", "Z"), help="rotation quaternion, wxyz")
    rot.add_argument("--rpy-deg", type=float, nargs=3, metavar=("R", "P", "Y"),
                     help="rotation Rz(yaw) Ry(pitch) Rx(roll) [deg]")
    p.add_argument("--project", action="store_true", help="project a rounded rotation onto SO(3) first")
    p.add_argument("--psi", type=float, metavar="DEG", help="arm angle [deg] (default: the limit-avoiding psi)")
    p.add_argument("--gc", type=_parse_gc, help="one global configuration, e.g. +++ (default: all 8)")
    p.add_argument("--json", action="store_true", help="machine-readable output (see README)")
    p.set_defaults(func=_cmd_ik)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``armangle`` console script."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except ArmAngleError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
