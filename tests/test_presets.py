"""Preset robots and the paper's printed data (armangle.presets), checked against the
paper's tables typed in here, not against the module's own constants."""

from __future__ import annotations

import numpy as np
import pytest

import armangle
import armangle.arm.kinematics
from armangle import presets
from armangle.exceptions import InvalidArmError

#: Geometric identities on metre-scale lengths, computed in float64.
LENGTH_TOL = 1e-12
#: Table 3 of Zhou et al. 2015, typed from the paper.
PAPER_MASSES = [3.691, 60.416, 3.678, 35.653, 3.460, 2.624, 0.113]
PAPER_LENGTHS = [0.130, 1.500, 0.120, 1.240, 0.220, 0.070, 0.010]
PAPER_TOTAL_MASS = 1146.347


def test_arm_presets_are_the_papers_tables():
    z = presets.zhou2015()
    assert (z.d_bs, z.d_se, z.d_ew, z.d_wt) == (0.13, 1.62, 1.46, 0.08)
    np.testing.assert_allclose(np.degrees(z.lower), [-170, -150, -150, 30, -170, -170, -170], atol=1e-12)
    np.testing.assert_allclose(np.degrees(z.upper), [170, 150, 150, 150, 170, 170, 170], atol=1e-12)
    np.testing.assert_allclose(np.degrees(presets.zhou2015_q_start()), [0, 0, 0, 90, 0, 0, 0], atol=1e-12)
    i = presets.iiwa14()
    assert (i.d_bs, i.d_se, i.d_ew, i.d_wt) == (0.360, 0.420, 0.400, 0.126)
    np.testing.assert_allclose(np.degrees(i.upper), [170, 120, 170, 120, 170, 120, 175], atol=1e-12)
    np.testing.assert_array_equal(i.lower, -i.upper)


def test_stretched_arms_reach_straight_up():
    """At q = 0 the DH core stands upright: the tool is at d_bs + d_se + d_ew + d_wt on z."""
    for arm, height in ((presets.iiwa14(), 1.306), (presets.zhou2015(), 3.29)):
        pose = armangle.fk(arm, np.zeros(7))
        np.testing.assert_allclose(pose[:3, 3], [0.0, 0.0, height], atol=LENGTH_TOL)


def test_target_frames():
    printed = np.array(presets.ZHOU2015_PRINTED.target)
    sat = presets.zhou2015_target("satellite")
    arm = presets.zhou2015_target("arm")
    np.testing.assert_array_equal(sat[:3, 3], [1.5, 1.2, 0.7])
    # Mount (0, 0.850, 0.476) m, as the paper prints it.
    np.testing.assert_allclose(arm[:3, 3], [1.5, 0.35, 0.224], atol=1e-15)
    np.testing.assert_array_equal(arm[:3, :3], sat[:3, :3])
    assert np.abs(sat[:3, :3] - printed[:3, :3]).max() < 2e-3
    with pytest.raises(ValueError, match="frame"):
        presets.zhou2015_target("world")


def test_space_robot_masses_and_satellite():
    robot = presets.zhou2015_space()
    np.testing.assert_array_equal(robot.link_mass, PAPER_MASSES)
    assert robot.total_mass == pytest.approx(PAPER_TOTAL_MASS, abs=1e-9)
    assert robot.satellite_mass == pytest.approx(PAPER_TOTAL_MASS - sum(PAPER_MASSES), abs=1e-9)
    assert robot.satellite_inertia[1, 2] == pytest.approx((-4.100 + -5.000) / 2, abs=1e-15)
    assert robot.satellite_inertia[0, 0] == 291.1 and robot.satellite_inertia[2, 2] == 669.6
    np.testing.assert_array_equal(robot.mount[:3, 3], [0.0, 0.850, 0.476])
    np.testing.assert_array_equal(robot.mount[:3, :3], np.eye(3))
    for i in range(7):
        np.testing.assert_array_equal(robot.link_inertia[i], np.diag(np.diag(robot.link_inertia[i])))


def test_centres_of_mass_lie_at_piece_midpoints() -> None:
    """Each CoM, mapped to frame 0 by the DH frames, sits on its segment at the midpoint of
    its piece: distances to the segment's ends are as the paper's lengths say."""
    robot = presets.zhou2015_space()
    rng = np.random.default_rng(3)
    seg_of_link = [0, 1, 1, 2, 2, 3, 3]
    start_of_link = [0.0, 0.0, PAPER_LENGTHS[1], 0.0, PAPER_LENGTHS[3], 0.0, PAPER_LENGTHS[5]]
    for q in rng.uniform(robot.arm.lower, robot.arm.upper, (5, 7)):
        frames = armangle.arm.kinematics.dh_frames(robot.arm, q)
        org = frames[:, :3, 3]
        com = np.array([frames[i + 1, :3, :3] @ robot.link_com[i] + org[i + 1] for i in range(7)])
        for i in range(7):
            a, b = org[2 * seg_of_link[i]], org[2 * seg_of_link[i] + 1]
            along = start_of_link[i] + 0.5 * PAPER_LENGTHS[i]
            assert np.linalg.norm(com[i] - a) == pytest.approx(along, abs=LENGTH_TOL)
            assert np.linalg.norm(com[i] - b) == pytest.approx(np.linalg.norm(b - a) - along, abs=LENGTH_TOL)


def test_chain_lengths_must_add_up() -> None:
    arm = presets.zhou2015()
    with pytest.raises(InvalidArmError, match="l2 \\+ l3"):
        presets.coms_from_chain_lengths(arm, [0.13, 1.5, 0.2, 1.24, 0.22, 0.07, 0.01])
    with pytest.raises(InvalidArmError, match="non-negative"):
        presets.coms_from_chain_lengths(arm, [0.13, -1.5, 3.12, 1.24, 0.22, 0.07, 0.01])


def test_printed_values_are_the_papers():
    """The paper's section-6 numbers as typed from the paper (a typo in the module would
    show here)."""
    p = presets.ZHOU2015_PRINTED
    assert p.psi_opt_deg == -96.452 and p.delta_q == 0.1556
    assert p.feasible_deg == ((-159.454, -38.216), (32.143, 116.769))
    assert p.q_opt_deg == (70.389, 92.328, -97.949, 121.281, 89.096, 38.009, 28.5831)
    assert p.q_psi0_deg == (15.479, 29.437, 0.0, 121.282, -95.001, 52.2726, 175.764)
    assert p.attitude_deg == (17.029, 5.658, 1.632)
