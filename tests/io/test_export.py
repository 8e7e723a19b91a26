"""The feed-forward export (planner.io.export): t = k / rate, exactly the path given, and
export -> check round trips with q, q_dot, q_ddot only."""

from __future__ import annotations

import numpy as np
import pytest

import dynamics
import planner
from planner import io, limits

from .shared import GOALS, peaks, write_csv


# ---------------------------------------------------------------------------------------
# export -> check round trip with q, q_dot, q_ddot only (items 2, 7, 8)


@pytest.fixture(scope="module")
def lbr2_plan(robots):
    return planner.plan(robots["lbr2"], GOALS["lbr2"], method="ruckig")


@pytest.mark.slow
@pytest.mark.parametrize("rate", [1000.0, 4000.0])
def test_exported_feasible_plan_rechecks_feasible(robots, lbr2_plan, tmp_path, rate):
    robot = robots["lbr2"]
    path = io.export_feedforward(tmp_path / "plan.csv", robot, lbr2_plan.trajectory, rate=rate,
                                 tail=lbr2_plan.report.tail) and tmp_path / "plan.csv"
    sampled = io.load_trajectory(path, robot)
    assert "spline" in sampled.method and "q_ddot" in sampled.method
    report = planner.check_limits(robot, sampled)
    assert lbr2_plan.report.feasible and report.feasible, report.summary()
    np.testing.assert_allclose(peaks(report), peaks(lbr2_plan.report), rtol=0.01)
    # the motor torque at rest (t = 0) is gravity, not a ringing spline (was 657 %)
    start = dynamics.inverse_dynamics(robot, lbr2_plan.trajectory.derivatives(np.zeros(1), 10)).tau
    at_zero = dynamics.inverse_dynamics(robot, sampled.derivatives(np.zeros(1), 10)).tau
    assert np.abs(at_zero - start).max() < 0.01 * np.min(robot.max_motor_torque)


@pytest.mark.slow
def test_q_only_export_gets_a_verdict_not_ringing(robots, lbr2_plan, tmp_path):
    """The toolkit's own export with its derivative columns removed (issue 10: was refused as
    too coarse): reconstructed, a verdict, and every band holds the plan's exact peak."""
    robot = robots["lbr2"]
    ff = io.feedforward(robot, lbr2_plan.trajectory, rate=1000.0, tail=lbr2_plan.report.tail)
    path = write_csv(tmp_path / "q.csv", ff["t"], {f"q_{j}": ff["q"][:, k] for k, j in enumerate(robot.joint_names)})
    report = planner.check_limits(robot, io.load_trajectory(path, robot))
    assert report.verdict in ("feasible", "undecided") and report.bands
    exact = {(c.joint, c.quantity): (100 - c.margin_percent) / 100 for c in lbr2_plan.report.checks}
    for b in report.bands:
        assert b.lo - 1e-6 <= exact[(b.joint, b.quantity)] <= b.hi + 1e-6, b


@pytest.mark.parametrize("rate", [1000.0, 3000.0, 4096.0])
def test_export_times_are_k_over_rate(robots, rate, tmp_path):
    robot = robots["planar2"]
    motion = planner.filtered_step([0, 0], [0.5, 0.3], order=12, duration=0.4337)
    data = io.export_feedforward(tmp_path / "ff.npz", robot, motion, rate=rate)
    span = motion.duration * 1.2
    n = int(np.floor(span * rate + 1e-9)) + 1
    assert np.array_equal(data["t"], np.arange(n) / rate)
    with np.load(tmp_path / "ff.npz") as z:
        assert np.array_equal(z["t"], np.arange(n) / rate)
        np.testing.assert_allclose(z["q"], motion.derivatives(z["t"], 0)[:, 0], rtol=0, atol=1e-15)


def test_export_writes_exactly_the_given_path(robots, tmp_path):
    robot = robots["planar2"]
    motion = planner.filtered_step([0, 0], [0.5, 0.3], order=12, duration=0.3)
    io.export_feedforward(tmp_path / "FF.NPZ", robot, motion)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["FF.NPZ"]
    with np.load(tmp_path / "FF.NPZ") as z:
        assert list(z["joint_names"]) == ["j1", "j2"]
    with pytest.raises(OSError, match="cannot write export file .*nodir"):
        io.export_feedforward(tmp_path / "nodir" / "ff.csv", robot, motion)


def test_export_reuses_the_check_on_the_same_grid(robots, tmp_path, monkeypatch):
    """A file checked and exported at its own rate: the export takes the report's arrays (no
    dynamics runs), equal to the inverse dynamics of the file's interpolant at t = k / rate."""
    robot = robots["planar2"]
    motion = planner.filtered_step([0, 0], [0.5, 0.3], order=12, duration=0.5)
    path = io.export_feedforward(tmp_path / "ff.csv", robot, motion, rate=1000.0) and tmp_path / "ff.csv"
    report = planner.check_limits(robot, io.load_trajectory(path, robot), rate=1000.0)
    sampled = report.reconstruction.trajectory  # q, q_dot, q_ddot only: the reconstruction is checked

    def forbidden(*args, **kwargs):
        raise AssertionError("the export ran the inverse dynamics again")

    with monkeypatch.context() as patch:
        patch.setattr(limits.evaluation, "inverse_dynamics", forbidden)
        data = io.export_feedforward(tmp_path / "again.npz", robot, sampled, rate=1000.0,
                                     tail=report.tail, report=report)
    t = np.arange(len(data["t"])) / 1000.0
    assert np.array_equal(data["t"], t) and t[-1] == pytest.approx(sampled.duration)
    reference = dynamics.inverse_dynamics(robot, sampled.derivatives(t, robot.required_order))
    for name in ("theta", "theta_dot", "tau", "u"):  # grid points and k / rate differ by an ulp,
        scale = np.abs(getattr(reference, name)).max()  # which can pick the piece on the other
        np.testing.assert_allclose(data[name], getattr(reference, name), rtol=0, atol=1e-8 * scale)  # side of a knot
    # another rate is not on the grid: evaluated afresh
    with monkeypatch.context() as patch:
        patch.setattr(limits.evaluation, "inverse_dynamics", forbidden)
        with pytest.raises(AssertionError, match="again"):
            io.export_feedforward(tmp_path / "other.npz", robot, sampled, rate=700.0, report=report)
