"""planner.plotting.plot_report: a PNG with elastic and rigid side by side, limits drawn."""

from __future__ import annotations

import os
import struct
import subprocess
import sys

import matplotlib.image
import numpy as np
import pytest

import models
import planner
from planner import plotting


def png_size(path):
    """(width, height) from the PNG signature and IHDR chunk; fails on anything else."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def horizontal_lines(ax):
    """y values of the horizontal lines (limits) in an axes."""
    return sorted(float(line.get_ydata()[0]) for line in ax.get_lines()
                  if np.ptp(np.asarray(line.get_ydata(), dtype=float)) == 0 and len(line.get_ydata()) == 2)


@pytest.fixture(scope="module")
def planar2_report():
    # planar2 at 1 s: both motor velocities exceed 400 rad/s, elastic and rigid (dense check below)
    planar2 = models.load("planar2")
    return planner.check_limits(planar2, planner.filtered_step([0, 0], [1, 1], order=16, duration=1.0),
                                margin=0.1)


@pytest.mark.parametrize("name", ["planar2", pytest.param("lbr2", marks=pytest.mark.slow)])
def test_png_has_four_columns_per_joint(tmp_path, name):
    robot = models.load(name)
    n = robot.num_joints
    step = planner.filtered_step(np.zeros(n), np.full(n, 1.0), order=16, duration=1.5)
    report = planner.check_limits(robot, step)
    path = plotting.plot_report(report, tmp_path / "limits.png")
    width, height = png_size(path)
    figure = plotting.report_figure(report)
    expected = np.round(figure.get_size_inches() * plotting.DPI).astype(int)
    assert (width, height) == tuple(expected)
    assert len(figure.axes) == 4 * n
    image = matplotlib.image.imread(path)
    assert image.shape[:2] == (height, width) and image[..., :3].std() > 0.05  # not blank
    titles = [ax.get_title() for ax in figure.axes[:4]]
    assert titles == ["motor torque [Nm], elastic", "motor torque [Nm], rigid",
                      "motor velocity [rad/s], elastic", "motor velocity [rad/s], rigid"]


def test_columns_limits_and_violation_spans(planar2_report):
    report = planar2_report
    robot = models.load("planar2")
    figure = plotting.report_figure(report)
    axes = np.array(figure.axes).reshape(2, 4)
    for j in range(2):
        # curves: the elastic and rigid results, each in its own column
        for k, (attribute, model) in enumerate([("tau", "elastic"), ("tau", "rigid"),
                                                ("theta_dot", "elastic"), ("theta_dot", "rigid")]):
            curve = axes[j, k].get_lines()[0]
            np.testing.assert_array_equal(curve.get_ydata(), getattr(getattr(report, model), attribute)[:, j])
            # nominal limits and the margin-reduced ones, in every panel
            limit = (robot.max_motor_torque if k < 2 else robot.max_motor_velocity)[j]
            np.testing.assert_allclose(horizontal_lines(axes[j, k]),
                                       [-limit, -0.9 * limit, 0.9 * limit, limit])
        # each quantity's elastic and rigid panels share the y axis
        assert axes[j, 0].get_ylim() == axes[j, 1].get_ylim()
        assert axes[j, 2].get_ylim() == axes[j, 3].get_ylim()
        # shaded spans where the motor velocity exceeds 90 % of its limit, from the data
        for k, model in ((2, "elastic"), (3, "rigid")):
            over = np.abs(getattr(report, model).theta_dot[:, j]) > 0.9 * robot.max_motor_velocity[j]
            assert over.any()
            spans = [p.get_x() for p in axes[j, k].patches]
            edges = np.flatnonzero(np.diff(over.astype(int)) == 1)
            assert len(spans) == len(edges)
            np.testing.assert_allclose(spans, report.t[edges], atol=2e-3)
        assert not axes[j, 0].patches and not axes[j, 1].patches  # torques stay within 90 %
        assert np.abs(report.elastic.tau[:, j]).max() < 0.9 * robot.max_motor_torque[j]


def test_plot_needs_png(tmp_path, planar2_report):
    with pytest.raises(ValueError, match="must end in .png"):
        plotting.plot_report(planar2_report, tmp_path / "limits.jpg")
    assert not (tmp_path / "limits.jpg").exists()


def test_importing_plotting_chooses_no_backend(tmp_path, planar2_report):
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
    path = plotting.plot_report(planar2_report, tmp_path / "r.png")
    assert png_size(path)[0] > 200
