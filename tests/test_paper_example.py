"""The paper's example (Zhou et al. 2015, section 6), compared, not tuned.

The paper prints T_d to 3 decimals; we project it onto SO(3). The joints then
reproduce to ~0.2 deg, hence the 0.25 deg tolerance. The feasible sets are
checked against sampling elsewhere; here they are printed beside the paper's.
"""

from __future__ import annotations

import numpy as np

from armangle import presets
from armangle.arm.feasible import feasible_arm_angles
from armangle.arm.kinematics import ik

PAPER_Q_PSI0 = [15.479, 29.437, 0.0, 121.282, -95.001, 52.2726, 175.764]
PAPER_PSI_OPT = -96.452
PAPER_Q_OPT = [70.389, 92.328, -97.949, 121.281, 89.096, 38.009, 28.5831]
PAPER_SET = [(-159.454, -38.216), (32.143, 116.769)]
#: Rounding of T_d to 3 decimals moves the joints by up to ~0.2 deg.
JOINT_TOL_DEG = 0.25


def test_joints_match_the_paper():
    arm, pose = presets.zhou2015(), presets.zhou2015_target()
    q0 = np.degrees(ik(arm, pose, 0.0).q)
    qopt = np.degrees(ik(arm, pose, np.radians(PAPER_PSI_OPT)).q)
    print("\npsi = 0      ours ", np.round(q0, 3), "\n             paper", PAPER_Q_PSI0)
    print("psi = -96.452 ours ", np.round(qopt, 3), "\n             paper", PAPER_Q_OPT)
    np.testing.assert_allclose(q0, PAPER_Q_PSI0, atol=JOINT_TOL_DEG)
    np.testing.assert_allclose(qopt, PAPER_Q_OPT, atol=JOINT_TOL_DEG)
    # The paper notes theta_7 at psi = 0 breaks its limit; so do we.
    assert q0[6] > 170.0


def test_feasible_set_beside_the_paper():
    arm, pose = presets.zhou2015(), presets.zhou2015_target()
    fs = feasible_arm_angles(arm, pose, (1, 1, 1))
    print("\nours :", " U ".join(f"[{a:.3f}, {b:.3f}]" for a, b in fs.degrees()))
    print("paper:", " U ".join(f"[{a:.3f}, {b:.3f}]" for a, b in PAPER_SET))
    # The paper's optimum lies in our set; its two intervals overlap ours.
    assert np.radians(PAPER_PSI_OPT) in fs
    for lo, hi in PAPER_SET:
        assert np.radians(0.5 * (lo + hi)) in fs


def test_presets_print_the_same_numbers():
    """presets.ZHOU2015_PRINTED (what the library keeps for comparison) holds the
    values transcribed here from the paper."""
    printed = presets.ZHOU2015_PRINTED
    assert printed.psi_opt_deg == PAPER_PSI_OPT
    assert list(printed.q_psi0_deg) == PAPER_Q_PSI0 and list(printed.q_opt_deg) == PAPER_Q_OPT
    assert [tuple(iv) for iv in printed.feasible_deg] == PAPER_SET
