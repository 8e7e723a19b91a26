"""planner.plotting: a limit report as one row per joint and one column per checked quantity,
elastic and rigid overlaid, their difference beneath, limits and margins in the legend,
violations shaded; the paper's curves with an inset that covers no curve.

The drawn data are compared with an independent evaluation of the elastic and rigid inverse
dynamics (``dynamics.inverse_dynamics`` on the trajectory's own derivatives at ``report.t``),
the limit lines with the robot's YAML and URDF values, the shaded spans with where those
recomputed signals exceed the allowed value."""

from __future__ import annotations

import os
import struct
import subprocess
import sys

import matplotlib.image
import numpy as np
import pytest

import dynamics
import models
import planner
from planner import plotting
from planner.limits import QUANTITIES

SIGNAL = {"motor_torque": "tau", "motor_velocity": "theta_dot", "spring_torque": "u",
          "deflection": "deflection"}
LIMIT = {"motor_torque": "max_motor_torque", "motor_velocity": "max_motor_velocity",
         "spring_torque": "max_joint_torque", "deflection": "max_deflection"}


def png_size(path):
    """(width, height) from the PNG signature and IHDR chunk; fails on anything else."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def panels(figure):
    """{axes label: axes} of a report figure."""
    return {ax.get_label(): ax for ax in figure.axes}


def lines(ax, label):
    return [line for line in ax.get_lines() if line.get_label() == label]


def levels(ax, label):
    """y values of the horizontal lines called ``label`` (limits, allowed values)."""
    return sorted(float(line.get_ydata()[0]) for line in lines(ax, label))


def spans(ax, gid):
    """(x0, x1) of the shaded spans with ``gid``."""
    return sorted((p.get_x(), p.get_x() + p.get_width()) for p in ax.patches if p.get_gid() == gid)


def edges(t, over):
    """Starts of the runs where ``over`` holds (grid times)."""
    rising = np.flatnonzero(np.diff(over.astype(int)) == 1) + 1
    return t[np.r_[[0] if over[0] else [], rising].astype(int)]


@pytest.fixture(scope="module")
def planar2():
    return models.load("planar2")


@pytest.fixture(scope="module")
def fast(planar2):
    """planar2 at 1 s with a 10 % margin: both motor velocities exceed 90 % of 400 rad/s,
    elastic and rigid; the motor torques stay below 90 %; no spring/deflection limits."""
    step = planner.filtered_step([0, 0], [1, 1], order=16, duration=1.0)
    report = planner.check_limits(planar2, step, margin=0.1)
    qd = step.derivatives(report.t, planar2.required_order)
    elastic = dynamics.inverse_dynamics(planar2.model, qd)
    rigid = dynamics.inverse_dynamics(planar2.model, qd[:, :3], rigid=True)
    return report, qd, elastic, rigid


@pytest.fixture(scope="module")
def fast_figure(fast, planar2):
    return plotting.report_figure(fast[0], robot=planar2)


def test_one_panel_per_joint_and_quantity_with_its_difference(fast_figure, fast, tmp_path):
    report = fast[0]
    axes = panels(fast_figure)
    expected = {f"{j} {q}" for j in report.joints for q in QUANTITIES}
    assert expected | {f"{name} difference" for name in expected} == set(axes)
    assert len(fast_figure.axes) == 2 * 2 * len(QUANTITIES)
    # every axes shares the time axis, which spans the report's grid
    for ax in fast_figure.axes:
        assert ax.get_xlim() == (report.t[0], report.t[-1])
    # column headers name quantity and unit; row labels the joints
    assert axes["j1 motor_torque"].get_title().startswith("motor torque [Nm]\n")
    assert axes["j1 deflection"].get_title().startswith("deflection [rad]\n")
    assert [axes[f"{j} motor_torque"].get_ylabel() for j in report.joints] == ["j1", "j2"]
    path = plotting.plot_report(report, tmp_path / "limits.png")
    width, height = png_size(path)
    assert np.abs(np.array([width, height]) - fast_figure.get_size_inches() * plotting.DPI).max() <= 1
    image = matplotlib.image.imread(path)
    assert image.shape[:2] == (height, width) and image[..., :3].std() > 0.05  # not blank


def test_curves_are_the_inverse_dynamics(fast_figure, fast):
    report, qd, elastic, rigid = fast
    axes = panels(fast_figure)
    for j, joint in enumerate(report.joints):
        for quantity, attribute in SIGNAL.items():
            ax, below = axes[f"{joint} {quantity}"], axes[f"{joint} {quantity} difference"]
            [e], [r] = lines(ax, "elastic"), lines(ax, "rigid")
            np.testing.assert_array_equal(e.get_xdata(), report.t)
            np.testing.assert_allclose(e.get_ydata(), getattr(elastic, attribute)[:, j], rtol=1e-9, atol=1e-12)
            np.testing.assert_allclose(r.get_ydata(), getattr(rigid, attribute)[:, j], rtol=1e-9, atol=1e-12)
            if quantity == "deflection":  # the rigid model has none: no difference panel
                assert not lines(below, "elastic - rigid") and not np.any(r.get_ydata())
                continue
            [d] = lines(below, "elastic - rigid")
            difference = getattr(elastic, attribute)[:, j] - getattr(rigid, attribute)[:, j]
            np.testing.assert_allclose(d.get_ydata(), difference, atol=1e-9 * np.abs(difference).max())
            # its own scale: the difference fills its panel, however small against the signal
            # (the tip joint's spring torque is the same in both models: u_N needs no rotor)
            low, high = below.get_ylim()
            assert high - low < 1.5 * np.ptp(difference) if np.ptp(difference) else not np.any(difference)
            assert f"max {np.abs(difference).max():.3g}" in below.texts[0].get_text()
        # q(t): one curve, the trajectory's own positions
        ax = axes[f"{joint} position"]
        [q] = lines(ax, "elastic")
        assert not lines(ax, "rigid")
        np.testing.assert_allclose(q.get_ydata(), qd[:, 0, j], atol=1e-12)


def test_limits_margins_and_legend(fast_figure, fast, planar2):
    report = fast[0]
    axes = panels(fast_figure)
    for j, joint in enumerate(report.joints):
        for quantity in ("motor_torque", "motor_velocity"):
            limit = getattr(planar2, LIMIT[quantity])[j]
            ax = axes[f"{joint} {quantity}"]
            np.testing.assert_allclose(levels(ax, "limit"), [-limit, limit])
            np.testing.assert_allclose(levels(ax, "allowed"), [-0.9 * limit, 0.9 * limit])
        # planar2 has no spring torque or deflection limits: drawn without limit lines
        for quantity in ("spring_torque", "deflection"):
            ax = axes[f"{joint} {quantity}"]
            assert not levels(ax, "limit") and not levels(ax, "allowed") and not ax.patches
            assert ax.get_title().endswith("no limit")
        # the joint range, both ends (no margin on a joint range)
        ax = axes[f"{joint} position"]
        np.testing.assert_allclose(levels(ax, "limit"), [planar2.joint_lower[j], planar2.joint_upper[j]])
        assert not levels(ax, "allowed")
    [legend] = fast_figure.legends
    labels = [text.get_text() for text in legend.get_texts()]
    assert labels == ["elastic model", "joint position q", "rigid model (theta = N q)",
                      "elastic - rigid (panels beneath)", "limit (nominal; q: joint range)",
                      "allowed: limit x 0.9 (margin 10 %)", "elastic model above allowed",
                      "rigid model above allowed", "peak (% in title)"]
    assert "VIOLATED" in legend.get_title().get_text() and "planar2" in legend.get_title().get_text()


def test_violations_shaded_and_peaks_titled(fast_figure, fast, planar2):
    report, _, elastic, rigid = fast
    axes = panels(fast_figure)
    for j, joint in enumerate(report.joints):
        limit = planar2.max_motor_velocity[j]
        ax = axes[f"{joint} motor_velocity"]
        for gid, result in (("violation", elastic), ("rigid violation", rigid)):
            over = np.abs(result.theta_dot[:, j]) > 0.9 * limit
            assert over.any()
            shaded = spans(ax, gid)
            assert len(shaded) == len(edges(report.t, over))
            np.testing.assert_allclose([s[0] for s in shaded], edges(report.t, over), atol=2e-3)
            ends = report.t[np.flatnonzero(np.diff(over.astype(int)) == -1)]
            np.testing.assert_allclose([s[1] for s in shaded], ends, atol=2e-3)
        check = report.check(joint, "motor_velocity")
        assert not check.feasible
        title = ax.get_title()
        assert f"{100 - check.margin_percent:.1f} % of limit 400" in title and title.endswith("VIOLATED")
        assert ax.title.get_color() == "red" and ax.spines["left"].get_edgecolor()[:3] == (1.0, 0.0, 0.0)
        [peak] = lines(ax, "peak")
        assert (peak.get_xdata()[0], peak.get_ydata()[0]) == (check.time, check.peak)
        assert abs(check.peak) == pytest.approx(np.abs(elastic.theta_dot[:, j]).max(), rel=1e-3)
        # the motor torques stay below 90 %: nothing shaded, title in black
        ax = axes[f"{joint} motor_torque"]
        assert np.abs(elastic.tau[:, j]).max() < 0.9 * planar2.max_motor_torque[j]
        assert not spans(ax, "violation") and not spans(ax, "rigid violation")
        assert ax.title.get_color() == "black" and "VIOLATED" not in ax.get_title()


def test_a_short_violation_is_not_a_hairline(planar2):
    """A violation only at the refined peak (t0 == t1) is shaded MIN_SPAN of the axis wide."""
    step = planner.filtered_step([0, 0], [1, 1], order=16, duration=1.5)
    report = planner.check_limits(planar2, step)
    check = max(report.checks, key=lambda c: c.utilization)
    margin = 1 - (100 - check.margin_percent) / 100 * 0.9999  # the peak just over the allowed value
    report = planner.check_limits(planar2, step, margin=margin)
    check = report.check(check.joint, check.quantity)
    assert len(check.violations) == 1
    ax = panels(plotting.report_figure(report))[f"{check.joint} {check.quantity}"]
    [(x0, x1)] = spans(ax, "violation")
    t0, t1 = check.violations[0]
    assert t1 - t0 < 0.01 * report.t[-1]
    assert x1 - x0 == pytest.approx(max(t1 - t0, plotting.MIN_SPAN * report.t[-1]), rel=1e-6)
    assert x0 <= t0 and x1 >= t1


def test_without_rigid_model_and_robot_and_a_subset_of_quantities(fast, planar2):
    report = planner.check_limits(planar2, planner.filtered_step([0, 0], [1, 1], order=16, duration=1.0),
                                  margin=0.1, rigid=False)
    figure = plotting.report_figure(report, quantities=["position", "motor_torque"])
    axes = panels(figure)
    assert set(axes) == {f"{j} {q}" for j in ("j1", "j2") for q in ("position", "motor_torque")}
    assert [ax.get_label() for ax in figure.axes[:2]] == ["j1 position", "j1 motor_torque"]
    for j, joint in enumerate(report.joints):
        ax = axes[f"{joint} motor_torque"]
        assert len(lines(ax, "elastic")) == 1 and not lines(ax, "rigid")
        # without the robot, the joint-range end the check measured against
        check = report.check(joint, "position")
        assert levels(axes[f"{joint} position"], "limit") == [check.limit] == [planar2.joint_upper[j]]
    labels = [text.get_text() for text in figure.legends[0].get_texts()]
    assert "rigid model (theta = N q)" not in labels
    assert [ax.get_label() for ax in plotting.report_figure(report, quantities="motor velocity").axes] == [
        "j1 motor_velocity", "j2 motor_velocity"]  # the label form names the quantity too
    with pytest.raises(KeyError, match="unknown quantity 'torque'; the quantities are motor_torque, "
                                       "motor_velocity, spring_torque, deflection, position"):
        plotting.report_figure(report, quantities=["torque"])


def test_plot_needs_png(tmp_path, fast):
    with pytest.raises(ValueError, match="must end in .png"):
        plotting.plot_report(fast[0], tmp_path / "limits.jpg")
    assert not (tmp_path / "limits.jpg").exists()


def test_paper_inset_covers_no_curve():
    """Fig. 4's q(t) inset (with its tick labels) leaves every torque curve visible, tau_3's
    end included: in data coordinates, no curve passes through the inset's box."""
    t = np.linspace(0, 2.5, 500)
    tau = np.column_stack([np.sin(2 * t) * 0.5, -0.2 * (t > 1), 0.07 + 0 * t])  # a curve ends top right
    figure = plotting.curve_figure([dict(t=t, curves=tau, labels=["a", "b", "c"], ylabel="tau",
                                         title="x", inset=(t, t))])
    [ax] = figure.axes[:1]
    [sub] = ax.child_axes
    box = sub.get_tightbbox(figure.canvas.get_renderer())
    (x0, y0), (x1, y1) = ax.transData.inverted().transform([[box.x0, box.y0], [box.x1, box.y1]])
    inside = (t >= x0) & (t <= x1)
    assert inside.any()
    for k in range(3):
        assert not np.any((tau[inside, k] >= y0) & (tau[inside, k] <= y1)), k
    assert not plotting.inset_overlaps(ax, sub)


def test_importing_plotting_chooses_no_backend(tmp_path, fast):
    """No matplotlib.use() on import and no pyplot: the caller's backend stays as it is, and a
    PNG is written with any backend (here without MPLBACKEND)."""
    code = ("import sys, matplotlib\n"
            "calls = []\n"
            "matplotlib.use = lambda *a, **k: calls.append(a)\n"
            "import planner.plotting\n"
            "print(calls, 'matplotlib.pyplot' in sys.modules)")
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         timeout=120, check=True).stdout
    assert out.split() == ["[]", "False"], out
    path = plotting.plot_report(fast[0], tmp_path / "r.png")
    assert png_size(path)[0] > 200


@pytest.mark.slow
def test_lbr2_paper_motion_and_a_violating_ruckig_motion(tmp_path):
    """Seven joints on one page; the elastic - rigid difference of the paper motion (0.018 Nm
    on a1) is drawn on its own scale; a Ruckig motion with the drivetrain bounds is shaded
    where the report says it violates."""
    robot = models.load("lbr2")
    step = planner.filtered_step([0.0] * 7, [2.0] * 7, order=16, duration=2.5)
    paper = planner.check_limits(robot, step)
    figure = plotting.report_figure(paper, robot=robot)
    axes = panels(figure)
    assert len(figure.axes) == 7 * 5 * 2
    below = axes["a1 motor_torque difference"]
    [d] = lines(below, "elastic - rigid")
    assert np.abs(d.get_ydata()).max() == pytest.approx(0.0179, abs=5e-4)
    low, high = below.get_ylim()
    assert high - low < 0.05  # the signal's panel spans +-1.5 Nm
    assert "88.1 % of bound" in axes["a2 position"].get_title()  # the paper motion's binding limit
    figure.savefig(tmp_path / "paper.png", dpi=plotting.DPI)  # as plot_report saves it
    assert np.abs(np.array(png_size(tmp_path / "paper.png")) - figure.get_size_inches() * plotting.DPI).max() <= 1

    goal = np.array([1.2, -0.8, 1.0, 1.5, -1.0, 1.2, 0.8])
    bounds = planner.planning.link_side_limits(robot, np.vstack([np.zeros(7), goal]))
    naive = planner.ruckig_trajectory(np.zeros(7), goal, smoothness=robot.required_order + 1, **bounds)
    report = planner.check_limits(robot, naive, margin=0.1)
    assert not report.feasible
    axes = panels(plotting.report_figure(report, robot=robot))
    for check in report.checks:
        ax = axes[f"{check.joint} {check.quantity}"]
        shaded = spans(ax, "violation")
        assert len(shaded) == len(check.violations)
        for (x0, x1), (t0, t1) in zip(shaded, check.violations):
            assert x0 <= t0 + 1e-12 and x1 >= t1 - 1e-12
        assert ("VIOLATED" in ax.get_title()) == (not check.feasible)


def synthetic_simulation(feedforward: str, amplitude: float):
    """A Simulation of made-up samples: joint j off the plan by amplitude (j + 1) sin(9 t),
    the tool off by that of joint 1 [m]."""
    from planner.simulation import Simulation

    t = np.linspace(0.0, 1.5, 301)
    desired = np.column_stack([np.minimum(t, 1.0), -np.minimum(t, 1.0)])
    q = desired + amplitude * np.outer(np.sin(9 * t), [1.0, 2.0])
    zeros = np.zeros(2)
    return Simulation(robot="planar2", joints=["j1", "j2"], feedforward=feedforward, duration=1.0, settle=0.5,
                      frame="link2", tolerance=1e-4, q_goal=np.array([1.0, -1.0]), q_rest=np.array([1.0, -1.0]),
                      tracking_error=np.max(np.abs(q - desired), axis=0), residual_vibration=zeros,
                      static_error=zeros, tool_error=amplitude, tool_vibration=amplitude, tool_static_error=0.0,
                      settling_time=np.inf, saturated=False, saturation={}, t=t, q=q, q_desired=desired,
                      theta=100 * q, tau=0 * q, tool_distance=np.abs(amplitude * np.sin(9 * t)),
                      kp=np.ones(2), kd=np.ones(2))


def test_simulation_figure_draws_the_errors_of_each_feedforward(tmp_path):
    """One row per simulation (tracking error |q - q_desired| per joint, q - q_goal after the
    end in mrad), a last row with the tool error in mm; the curves are the samples'."""
    sims = [synthetic_simulation("elastic", 1e-9), synthetic_simulation("rigid", 1e-3)]
    fig = plotting.simulation_figure(sims)
    axes = {ax.get_label(): ax for ax in fig.axes}
    assert set(axes) == {"elastic tracking error", "elastic residual vibration", "rigid tracking error",
                         "rigid residual vibration", "tool error"}
    for s in sims:
        lines = [line for line in axes[f"{s.feedforward} tracking error"].get_lines() if line.get_label() in s.joints]
        for j, line in enumerate(lines):
            np.testing.assert_allclose(line.get_ydata(), np.maximum(np.abs(s.q[:, j] - s.q_desired[:, j]), 1e-16))
        after = s.t >= 1.0
        residual = [line for line in axes[f"{s.feedforward} residual vibration"].get_lines()]
        np.testing.assert_allclose(residual[1].get_ydata(), 1e3 * (s.q[after, 1] - s.q_goal[1]))
        assert axes[f"{s.feedforward} tracking error"].get_yscale() == "log"
    tool = [line for line in axes["tool error"].get_lines() if line.get_label().startswith("rigid")][0]
    np.testing.assert_allclose(tool.get_ydata(), np.maximum(1e3 * sims[1].tool_distance, 1e-16))
    path = plotting.plot_simulations(sims, tmp_path / "sim.png")
    assert png_size(path)[0] > 1000
    with pytest.raises(planner.InputError, match=r"\.png"):
        plotting.plot_simulations(sims, tmp_path / "sim.jpg")
