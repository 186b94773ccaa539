"""The arm model: validation of parameters, derived values, presets."""

from __future__ import annotations

import numpy as np
import pytest

import armangle
from armangle import SRSArm, models


def _args(**kw):
    base = dict(name="t", d_bs=0.1, d_se=0.5, d_ew=0.4, d_wt=0.1, lower=-np.ones(7), upper=np.ones(7))
    base.update(kw)
    return base


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(d_se=0.0), "positive"),
        (dict(d_bs=-0.1), "non-negative"),
        (dict(lower=np.ones(7)), "lower < upper"),
        (dict(upper=np.ones(6)), "shape"),
        (dict(joint_sign=np.full(7, 2.0)), r"\+1 or -1"),
        (dict(base_transform=np.diag([2.0, 1, 1, 1])), "rigid"),
        (dict(d_wt=np.nan), "finite"),
    ],
)
def test_invalid_arms_are_rejected(kw, match):
    with pytest.raises(armangle.InvalidArmError, match=match):
        SRSArm(**_args(**kw))


def test_presets():
    z = models.zhou2015()
    assert (z.d_bs, z.d_se, z.d_ew, z.d_wt) == (0.13, 1.62, 1.46, 0.08)
    np.testing.assert_allclose(np.degrees(z.mid_range), [0, 0, 0, 90, 0, 0, 0], atol=1e-12)
    i = models.iiwa14()
    np.testing.assert_allclose(np.degrees(i.upper), [170, 120, 170, 120, 170, 120, 175])
    assert i.reach == pytest.approx((0.02, 0.82))
    with pytest.raises(ValueError, match="frame"):
        models.zhou2015_target("world")


def test_arm_is_immutable_and_margin():
    arm = models.iiwa14()
    with pytest.raises(AttributeError):
        arm.d_se = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        arm.lower[0] = 0.0
    m = arm.with_margin(np.radians(5))
    np.testing.assert_allclose(m.upper, arm.upper - np.radians(5))
    with pytest.raises(armangle.InvalidArmError, match="margin"):
        arm.with_margin(3.0)


def test_joints_from_dh_picks_the_in_limit_representative():
    arm = SRSArm(**_args(lower=np.full(7, 2.5), upper=np.full(7, 4.0)))
    q = arm.joints_from_dh(np.full(7, -3.0))  # -3 + 2 pi = 3.28 lies in [2.5, 4]
    np.testing.assert_allclose(q, -3.0 + 2 * np.pi)


def test_public_api_names_exist():
    for name in armangle.__all__:
        assert hasattr(armangle, name), name


def test_gc_labels_round_trip():
    for gc in armangle.GCS:
        assert armangle.parse_gc(armangle.gc_label(gc)) == gc
        assert armangle.parse_gc(armangle.gc_label(gc, compact=True)) == gc
    assert armangle.gc_label((1, -1, 1)) == "(+,-,+)"
    with pytest.raises(ValueError, match="three signs"):
        armangle.parse_gc("++")
