"""Global configurations and their tables (armangle.arm.configurations)."""

from __future__ import annotations

import numpy as np
import pytest

import armangle
import armangle.arm.configurations
from armangle.arm import configurations as cfg


def test_gc_order_and_tables_agree():
    assert len(set(cfg.GCS)) == 8
    for k, (g2, g4, g6) in enumerate(cfg.GCS):
        assert cfg.gc_index((g2, g4, g6)) == k
        assert cfg.gc_index((float(g2), float(g4), float(g6))) == k  # floats equal to +-1 are signs
        assert cfg.gc_index(armangle.gc_label((g2, g4, g6))) == k  # and so is the text form
        with pytest.raises(armangle.InvalidArgumentError, match="each \\+1 or -1"):
            cfg.gc_index((2 * g2, 0.5 * g4, 3 * g6))
        assert cfg.GC4_INDEX[k] == (0 if g4 > 0 else 1)
        np.testing.assert_array_equal(cfg.COS_SIGN[k][cfg.COS_TYPE], [g2, g6])
        np.testing.assert_array_equal(cfg.TAN_FLIP[k][~cfg.COS_TYPE], [g2, g2, g6, g6])
        np.testing.assert_array_equal(cfg.GC_SIGNS[k], (g2, g4, g6))
    assert [cfg.PSI_JOINTS[j] for j in np.flatnonzero(cfg.COS_TYPE)] == [1, 5]
    with pytest.raises(ValueError, match="each \\+1 or -1"):
        cfg.gc_index((1, 0, 1))


def test_gc_labels_round_trip():
    for gc in armangle.GCS:
        assert armangle.arm.configurations.parse_gc(armangle.gc_label(gc)) == gc
        assert armangle.arm.configurations.parse_gc(armangle.gc_label(gc, compact=True)) == gc
    assert armangle.gc_label((1, -1, 1)) == "(+,-,+)"
    with pytest.raises(ValueError, match="three signs"):
        armangle.arm.configurations.parse_gc("++")
    with pytest.raises(ValueError, match="three signs"):
        armangle.arm.configurations.parse_gc("+x+")
