"""The figures' edge cases (armangle.viz.plots): a value on the +-180 deg seam printed one way,
the singular-point value of Fig. 3 from a stated rule, Fig. 5c across the seam with both GCs'
feasible bands, our run at the paper's psi_opt beside its printed attitude, a benchmark
figure in panels with a short legend, and an animation legible at its default dpi."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st_

from armangle import feasible_arm_angles, ik, presets
from armangle.space.disturbance import attitude_history
from armangle.space.motion import rpy_from_quaternion
from armangle.viz.plots import arm_3d, profile_search, style
from armangle.viz.plots import attitude as fig_attitude
from armangle.viz.plots import benchmark as fig_benchmark
from armangle.viz.plots import disturbance as fig_disturbance
from armangle.viz.plots import profile_types as fig_profile_types

from .helpers import examples
from .test_figures import PLOT_TOL, artist, fresh, synthetic_benchmark

ON_SEAM = [np.pi, -np.pi, np.nextafter(np.pi, 0), np.nextafter(-np.pi, 0), np.radians(179.6),
           np.radians(-179.6)]


@settings(max_examples=examples(300))
@given(st_.one_of(st_.sampled_from(ON_SEAM), st_.floats(-4 * np.pi, 4 * np.pi)), st_.integers(0, 3))
@example(np.pi, 0)
@example(-np.pi, 0)
@example(np.nextafter(-np.pi, 0), 2)
@example(-1e-12, 1)  # would print as "-0.0"
def test_seam_deg_prints_one_representative(angle, decimals):
    """The printed value is in (-180, 180], never "-0", and within half a unit of its last
    place of the angle (mod 360); an angle that rounds onto the seam prints as 180."""
    text = style.seam_deg(angle, decimals)
    value = float(text)
    assert -180.0 < value <= 180.0
    assert not (value == 0 and text.startswith("-"))
    off = (value - np.degrees(angle) + 180.0) % 360.0 - 180.0
    assert abs(off) <= 0.5 * 10.0**-decimals + 1e-9
    if abs(abs(np.degrees(angle) % 360.0 - 180.0)) * 10**decimals < 0.49:  # rounds onto the seam
        assert value == 180.0


def test_a_joint_on_the_seam_is_printed_the_same_way_either_side():
    """Before: "joint 3 at -180 deg" on a fresh run, "180 deg" in the committed copy."""
    arm = presets.zhou2015()
    q = arm.mid_range.copy()
    texts = set()
    for value in ON_SEAM[:4]:
        q[2] = value
        texts.add(arm_3d._limits_text(arm, q))
    assert texts == {"outside the limits: joint 3 at 180 deg"}


def test_the_singular_point_value_is_iks_limit_from_below():
    """Before: the lone dot of panel (c) was ik's value at the grid point nearest the
    singular arm angle (the atan2 of round-off: -90 deg fresh, near +75 deg committed). Now
    it is ik at the singular arm angle itself, whose rule takes the split continuous with
    the lower arm angles: equal to the curve's limit from below (a 1e-7 rad step changes
    theta by far less than 1e-4 deg here), on every call."""
    arm = presets.zhou2015()
    fig = fig_profile_types.make()
    singular = [p for p in profile_search.profile_panels() if p.kind == profile_search.TAN_SINGULAR]
    assert [p.letter for p in singular] == ["c", "d"]
    for p in singular:
        x, y = artist(fig, f"singular-{p.letter}").get_data()
        assert x[0] == pytest.approx(np.degrees(p.singular_psi), abs=PLOT_TOL)
        below = ik(arm, p.pose, p.singular_psi - 1e-7, p.gc).q[p.joint]
        above = ik(arm, p.pose, p.singular_psi + 1e-7, p.gc).q[p.joint]
        assert y[0] == pytest.approx(np.degrees(below), abs=1e-4)
        assert abs(np.degrees(above) - y[0]) > 90  # the flip: from above it is the other branch
        assert y[0] == np.degrees(profile_search.singular_value(p))
    again = fig_profile_types.make()
    for p in singular:
        assert artist(again, f"singular-{p.letter}").get_data()[1][0] == artist(
            fig, f"singular-{p.letter}").get_data()[1][0]


def _spans(fig, pattern):
    """The x extents [deg] of the shaded spans whose gid matches ``pattern``."""
    out = []
    for a in fig.findobj():
        if re.fullmatch(pattern, a.get_gid() or ""):
            if hasattr(a, "get_width"):  # a Rectangle (axvspan)
                out.append((a.get_x(), a.get_x() + a.get_width()))
            else:  # a Polygon
                xs = np.asarray(a.get_xy())[:, 0]
                out.append((xs.min(), xs.max()))
    return sorted(out)


def test_fig5c_shades_both_gcs_and_explains_the_seam():
    """Before: only (+,+,+)'s band was shaded, and the global optimum's curve showed a stray
    stub at +180 deg (its feasible arc runs through +-180)."""
    robot, pose, _, best, *_ = fresh()
    fig = fig_disturbance.make()
    bands = {"curve-best-gc": r"feasible-best-\d+", "curve-paper-gc": r"feasible-\d+"}
    for (gid, pattern), gc in zip(bands.items(), (best.gc, (1, 1, 1)), strict=True):
        exact = sorted(feasible_arm_angles(robot.arm, pose, gc).degrees())
        np.testing.assert_allclose(_spans(fig, pattern), exact, atol=1e-9)
        # Every drawn piece of the curve lies in a shaded band of its GC.
        x, y = (np.asarray(v, float) for v in artist(fig, gid).get_data())
        inside = np.zeros(x.size, bool)
        for lo, hi in _spans(fig, pattern):
            inside |= (x >= lo - 1e-9) & (x <= hi + 1e-9)
        assert inside[np.isfinite(y)].all(), gid
    x, y = artist(fig, "curve-best-gc").get_data()
    assert np.isfinite(y[0]) and np.isfinite(y[-1])  # the curve runs through the seam...
    assert y[0] == pytest.approx(y[-1], abs=1e-9)  # ...continuously (-180 and 180 deg: one arm angle)
    note = artist(fig, "seam-note")
    assert "continues at" in note.get_text() and note.xy[0] > 170


def test_base_attitude_shows_our_run_at_the_papers_psi_opt():
    """Before: the paper's final-attitude crosses stood alone, with no run of ours at the
    paper's psi_opt to compare them with."""
    robot, pose, q_start, *_ = fresh()
    fig = fig_attitude.make()
    q = ik(robot.arm, pose, np.radians(presets.ZHOU2015_PRINTED.psi_opt_deg), (1, 1, 1)).q
    hist = attitude_history(robot, q_start, q)
    rpy = np.degrees(rpy_from_quaternion(hist.quaternions))
    for k, name in enumerate(("roll", "pitch", "yaw")):
        t, v = artist(fig, f"run3-{name}").get_data()
        np.testing.assert_allclose(t, hist.times, atol=PLOT_TOL)
        np.testing.assert_allclose(v, rpy[:, k], atol=PLOT_TOL)
        tp, _ = artist(fig, f"paper-{name}").get_data()
        assert tp[0] == pytest.approx(t[-1])  # the cross stands at the run's end
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any("ours at the paper's" in lab for lab in labels)


def test_the_benchmark_figure_is_panels_with_at_most_8_legend_entries(tmp_path):
    """Before: one pair of axes with 17 legend entries, GA and PSO both drawn as 'v'."""
    import json

    data = json.loads(synthetic_benchmark(tmp_path / "b.json").read_text())
    for t in data["tasks"]:
        for name in ("ga", "pso"):
            t[name] = {"time_to_gap_s": {"1e-06": None}, "best_gap": 0.01, "time_s": 2.0}
    fig = fig_benchmark.make(data)
    assert len([ax for ax in fig.axes if ax.has_data()]) == 4
    entries = [t.get_text() for t in fig.legends[0].get_texts()]
    assert len(fig.legends) == 1 and len(entries) <= 8
    markers = {name: artist(fig, f"gap-best-{name}").get_marker() for name in ("ga", "pso", "exact",
                                                                            "limited-memory")}
    assert len(set(markers.values())) == 4  # each method its own marker shape
    colours = {name: artist(fig, f"gap-best-{name}").get_color() for name in markers}
    assert len(set(colours.values())) == 4


@pytest.fixture(scope="module")
def animation_figure():
    from armangle.space.manoeuvre import manoeuvre
    from armangle.viz.plots import animation

    robot = presets.zhou2015_space()
    runs = manoeuvre(robot, presets.zhou2015_target(), presets.zhou2015_q_start(), ipopt=False,
                     comparisons={"psi 0": (0.0, (1, 1, 1))})
    fig, art = animation._figure(robot, runs, (10.0, 6.0))
    fig.set_dpi(animation.DPI)
    fig.canvas.draw()
    yield fig, art, runs
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_the_animation_is_legible_at_its_default_dpi(animation_figure):
    """Before: tick labels 6 pt at 64 dpi (about 5 px), no axis labels on the 3-D panels.
    Every text drawn (ticks, labels, titles, legend) is at least 8 px high at the default
    dpi: its font size [pt] times dpi / 72."""
    from armangle.viz.plots import animation

    fig, _, _ = animation_figure
    texts = [t for t in fig.findobj(lambda a: hasattr(a, "get_fontsize") and hasattr(a, "get_text"))
             if t.get_visible() and t.get_text().strip()]
    assert len(texts) > 30
    smallest = min(t.get_fontsize() * animation.DPI / 72 for t in texts)
    assert smallest >= 8.0, smallest
    three_d = [ax for ax in fig.axes if ax.name == "3d"]
    assert len(three_d) == 2
    for ax in three_d:
        assert ax.get_xlabel() and ax.get_ylabel() and ax.get_zlabel()


def test_the_time_cursor_is_clear_of_the_frame_at_start_and_end(animation_figure):
    """Before: the cursor at t = 0 and t = 20 s lay on the axes' frame (invisible)."""
    fig, art, runs = animation_figure
    for cursor in art["cursor"]:
        ax = cursor.axes
        for t in (runs[0].times[0], runs[0].times[-1]):
            px = ax.transData.transform([[t, 0.0]])[0, 0]
            left, right = ax.transAxes.transform([[0, 0], [1, 1]])[:, 0]
            assert left + 3 <= px <= right - 3
        assert cursor.get_zorder() > max(line.get_zorder() for line in ax.get_lines() if line is not cursor)
