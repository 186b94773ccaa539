"""The iterative IK peers of the peers benchmark (:mod:`armangle.bench.peers`), each loaded
from one URDF (:mod:`armangle.bench.dh_urdf` writes the iiwa14 preset's) and called one pose
at a time from an initial guess.

* roboticstoolbox-python's C++ ``ik_LM`` on the ETS of ``rtb.Robot.URDF`` (its default
  restarts, ``slimit=100``, within limits, ``tol=1e-20`` on half the squared error);
* ikpy's ``inverse_kinematics`` (scipy least squares, full orientation, ``tol=1e-15``);
* a CasADi/IPOPT least-squares IK of :func:`armangle.arm.urdf.chain_fk`'s chain (pose error
  ``|p - p_d|^2 + |R - R_d|_F^2``, joints bounded, exact Hessian, adaptive barrier, SX graph);
* pybullet's ``calculateInverseKinematics`` (1,000 iterations, threshold 1e-12), with the
  limits (its null-space form: limits, ranges, the guess as rest pose) and without them (plain
  damped least squares, whose answer may leave the limits; the check then drops it).

Each maker returns a :class:`Peer`: the solve, a label with the version, and the peer's own
FK of the URDF, which the benchmark compares with ``armangle.fk`` before it runs (pybullet
computes in single precision, hence its own :data:`FLOAT32_FK_TOL`). None of them has a batch
API. Each peer is imported only when its maker runs.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from importlib.metadata import version
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from armangle import SRSArm
from armangle.arm import urdf
from armangle.bench.dh_urdf import BASE, FK_TOL, TIP

__all__ = ["FLOAT32_FK_TOL", "Peer", "make_ikpy", "make_ipopt", "make_pybullet", "make_rtb"]

#: The FK agreement expected of a peer that computes in float32 (pybullet's wheels) [m].
FLOAT32_FK_TOL = 1e-6

Solve = Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]]


class Peer(NamedTuple):
    """One iterative IK solver loaded with the benchmark's URDF.

    Attributes:
        label: Name and version (and the settings where they matter).
        solve: ``solve(target (4, 4), initial guess (7,)) -> q (7,)`` (NaN where it reports
            failure).
        fk: The solver's own FK of the URDF, ``fk(q (7,)) -> (4, 4)``.
        fk_tol: The largest FK gap to ``armangle.fk`` accepted before the run.
    """

    label: str
    solve: Solve
    fk: Callable[[NDArray[np.float64]], NDArray[np.float64]]
    fk_tol: float


def make_rtb(path: Path) -> Peer:
    """roboticstoolbox-python's ``ik_LM`` on the URDF's ETS."""
    import roboticstoolbox as rtb

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = rtb.Robot.URDF(str(path))
    ets = robot.ets(start=BASE, end=TIP)

    def solve(target: NDArray[np.float64], guess: NDArray[np.float64]) -> NDArray[np.float64]:
        # tol is on E = 1/2 e^T e; 1e-20 asks for |e| ~ 1e-10.
        sol = ets.ik_LM(target, q0=guess, ilimit=100, slimit=100, tol=1e-20, joint_limits=True)
        return np.asarray(sol.q, dtype=float) if sol.success else np.full(7, np.nan)

    def fk(q: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(ets.fkine(q).A, dtype=float)

    return Peer(f"roboticstoolbox-python {rtb.__version__} `ik_LM`", solve, fk, FK_TOL)


def make_ikpy(path: Path) -> Peer:
    """ikpy's ``inverse_kinematics`` on the URDF's chain (base and tool links inactive)."""
    import ikpy
    import ikpy.chain

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chain = ikpy.chain.Chain.from_urdf_file(
            str(path), base_elements=[BASE], active_links_mask=[False] + [True] * 7 + [False])

    def solve(target: NDArray[np.float64], guess: NDArray[np.float64]) -> NDArray[np.float64]:
        q = chain.inverse_kinematics(target[:3, 3], target[:3, :3], orientation_mode="all",
                                     initial_position=np.r_[0.0, guess, 0.0], tol=1e-15)
        return np.asarray(q[1:8], dtype=float)

    def fk(q: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(chain.forward_kinematics(np.r_[0.0, q, 0.0]), dtype=float)

    return Peer(f"ikpy {ikpy.__version__}", solve, fk, FK_TOL)


def make_ipopt(path: Path) -> Peer:
    """A CasADi/IPOPT least-squares IK of the URDF's chain (module docstring)."""
    import casadi as ca

    chain = urdf.chain_from_urdf(path, root_link=BASE, tip_link=TIP)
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
    cost = ca.sumsqr(pose[:3, 3] - target[9:]) + ca.sumsqr(pose[:3, :3] - ca.reshape(target[:9], 3, 3).T)
    opts = {
        "print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.tol": 1e-14,
        "ipopt.acceptable_tol": 1e-14, "ipopt.mu_strategy": "adaptive",
        "ipopt.bound_relax_factor": 0.0,  # the answer must lie within the limits exactly
    }
    solver = ca.nlpsol("ipopt_ik", "ipopt", {"x": q, "p": target, "f": 0.5 * cost}, opts)
    fk_fn = ca.Function("fk", [q], [pose])

    def solve(target_pose: NDArray[np.float64], guess: NDArray[np.float64]) -> NDArray[np.float64]:
        par = np.r_[target_pose[:3, :3].reshape(-1), target_pose[:3, 3]]
        res = solver(x0=guess, p=par, lbx=chain.lower, ubx=chain.upper)
        return np.asarray(res["x"].full(), dtype=float).reshape(-1)

    def fk(qv: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(fk_fn(qv).full(), dtype=float)

    return Peer(f"CasADi {ca.__version__} / IPOPT least squares", solve, fk, FK_TOL)


def make_pybullet(path: Path, arm: SRSArm, limits: bool = True) -> Peer:
    """pybullet's ``calculateInverseKinematics`` on the URDF loaded with a fixed base (the
    tool link is pybullet's link 7), given the limits (its null-space form) or not."""
    import pybullet
    from scipy.spatial.transform import Rotation

    client = pybullet.connect(pybullet.DIRECT)
    robot = pybullet.loadURDF(str(path), useFixedBase=True, physicsClientId=client)
    tip = pybullet.getNumJoints(robot, physicsClientId=client) - 1
    ranges = list(arm.upper - arm.lower)

    def set_joints(q: NDArray[np.float64]) -> None:
        for j in range(7):
            pybullet.resetJointState(robot, j, float(q[j]), physicsClientId=client)

    def solve(target: NDArray[np.float64], guess: NDArray[np.float64]) -> NDArray[np.float64]:
        set_joints(guess)
        quat = Rotation.from_matrix(target[:3, :3]).as_quat()  # x, y, z, w
        null_space = {"lowerLimits": list(arm.lower), "upperLimits": list(arm.upper), "jointRanges": ranges,
                      "restPoses": list(guess)} if limits else {}
        q = pybullet.calculateInverseKinematics(
            robot, tip, list(target[:3, 3]), list(quat), maxNumIterations=1000, residualThreshold=1e-12,
            physicsClientId=client, **null_space)
        return np.asarray(q, dtype=float)

    def fk(q: NDArray[np.float64]) -> NDArray[np.float64]:
        set_joints(q)
        state = pybullet.getLinkState(robot, tip, computeForwardKinematics=True, physicsClientId=client)
        out = np.eye(4)
        out[:3, :3] = np.reshape(pybullet.getMatrixFromQuaternion(state[5]), (3, 3))
        out[:3, 3] = state[4]
        return out

    label = f"pybullet {version('pybullet')} `calculateInverseKinematics`, " + (
        "limits (null space)" if limits else "no limits")
    return Peer(label, solve, fk, FLOAT32_FK_TOL)
