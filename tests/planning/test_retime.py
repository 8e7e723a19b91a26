"""retime (planner.retime, limit-check plan --from): the fastest feasible uniform time scaling of
a given motion, checked independently on a 20 kHz brute-force grid (feasible, and 2 % faster
not), slow logs sped up, infeasible paths refused, other planners' objects, the command line."""

from __future__ import annotations

import json

import numpy as np
import pytest
from pydrake.trajectories import PiecewisePolynomial

import models
import planner
from planner import io, limits
from planner.cli import main
from planner.limits.ranges import admissible_ranges
from planner.trajectories import TimeScaled

GOAL = [1.0, 0.7]


@pytest.fixture(scope="module")
def planar2():
    return models.load("planar2")


def write_log(path, motion, rate=1000.0, digits=9, rest=0.3):
    span = motion.duration + 2 * rest
    t = np.arange(int(round(span * rate)) + 1) / rate
    q = motion.derivatives(t - rest, 0)[:, 0]
    lines = ["t,q_j1,q_j2"] + [f"{x:.4f}," + ",".join(f"{v:.{digits}g}" for v in row) for x, row in zip(t, q)]
    path.write_text("\n".join(lines) + "\n")
    return path


def brute_force(robot, trajectory, rate=20000.0):
    """The largest utilization relative to its allowed value (motor/spring limits) on a
    uniform grid of ``rate`` over the motion."""
    t = np.linspace(0.0, trajectory.duration, int(trajectory.duration * rate) + 1)
    sig = limits.signals(robot, trajectory.derivatives(t, robot.required_order))
    worst = 0.0
    for r in admissible_ranges(robot):
        if r.quantity != "position":
            worst = max(worst, float(np.nanmax(r.utilization(sig[r.quantity]) / r.allowed)))
    return worst


@pytest.mark.slow
def test_retime_of_a_too_fast_log_is_the_boundary(planar2, tmp_path):
    fast = planner.filtered_step([0.0, 0.0], GOAL, order=16, duration=0.35)
    log = io.load_trajectory(write_log(tmp_path / "fast.csv", fast), planar2)
    assert planner.check_limits(planar2, log).verdict == "violated"
    plan = planner.retime(planar2, log, tolerance=0.01)
    assert plan.method == "retime" and plan.feasible and plan.parameters["time_stretch"] > 1
    assert isinstance(plan.trajectory, TimeScaled) and plan.trajectory.unit.smoothness == planar2.required_order + 1
    assert np.isclose(plan.parameters["smoothing_time"], plan.parameters["time_stretch"] * plan.trajectory.unit.smoothing_time)
    assert brute_force(planar2, plan.trajectory) <= 1.0 + 1e-6
    faster = TimeScaled(plan.trajectory.unit, 0.98 * plan.trajectory.factor)
    assert brute_force(planar2, faster) > 1.0


def test_retime_speeds_up_a_slow_log_and_exports(planar2, tmp_path, capsys):
    slow = planner.filtered_step([0.0, 0.0], GOAL, order=16, duration=3.0)
    path = write_log(tmp_path / "slow.csv", slow)
    log = io.load_trajectory(path, planar2)
    plan = planner.retime(planar2, log)
    assert plan.feasible and plan.parameters["time_stretch"] < 0.8 and plan.duration < 0.8 * log.duration
    assert plan.history[0].slowness == 1.0  # the search starts at the motion as given
    x = plan.parameters["time_stretch"]
    assert plan.request.source == str(path) and plan.request.tolerance == 0.01
    assert f"plan: retime of {path}, shortest feasible duration {plan.duration:.4f} s (to 1 %): the motion " \
           f"played {x:.4g} times as long ({1 / x:.4g} x its speed)" in plan.summary()[0]
    assert np.isclose(plan.duration, x * plan.trajectory.unit.duration, rtol=1e-12)  # x: the stretch
    # the export at 10 kHz: the stop the smoothing adds at the log's end (it is cut before the
    # step settles) changes q^(5) by ~2,000 rad/s^5 per millisecond, which 1 kHz samples
    # cannot tell from a jump (a check of a 1 kHz export says so)
    assert main(["plan", "--robot", "planar2", "--from", str(path), "--export", str(tmp_path / "ff.npz"),
                 "--json", "--quiet", "--rate", "10000"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["plan"]["method"] == "retime" and np.isclose(data["duration"], plan.duration, rtol=1e-9)
    assert "retime of" in " ".join(data["notes"])
    exported = planner.check_limits(planar2, io.load_trajectory(tmp_path / "ff.npz", planar2))
    assert exported.verdict == "feasible"
    assert main(["plan", "--robot", "planar2", "--from", str(path), "--goal", "1,1"]) == 2
    assert "--goal cannot be given with it" in capsys.readouterr().err
    assert main(["plan", "--robot", "planar2", "--goal", "1,1", "--smooth"]) == 2
    assert "apply to plan --from FILE only" in capsys.readouterr().err


def test_retime_without_smoothing(planar2, tmp_path):
    """smooth=False: a smooth log is retimed through its reconstruction; a log whose samples
    show a jump is refused with the jump and the way out."""
    slow = planner.filtered_step([0.0, 0.0], GOAL, order=16, duration=3.0)
    log = io.load_trajectory(write_log(tmp_path / "slow.csv", slow), planar2)
    plan = planner.retime(planar2, log, smooth=False)
    assert plan.feasible and type(plan.trajectory.unit).__name__ == "SplineTrajectory"
    kinked = io.load_trajectory(write_log(tmp_path / "kink.csv", planner.trajectories.PiecewiseTrajectory(
        np.zeros(2), np.array(GOAL), planner.trajectories.PolynomialPieces(
            [0.0, 1.0], np.array([[[0.0, 0.0], GOAL]])), 1)), planar2)
    with pytest.raises(planner.InputError, match=r"jumps by .*retime it with smooth=True"):
        planner.retime(planar2, kinked, smooth=False)


def test_retime_of_objects_and_refusals(planar2):
    cubic = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        [0.0, 0.6, 1.2], np.array([[0.0, 0.5, 1.0], [0.0, 0.2, 0.7]]), np.zeros(2), np.zeros(2))
    plan = planner.retime(planar2, cubic)
    assert plan.feasible and plan.trajectory.unit.smoothness == planar2.required_order + 1
    with pytest.raises(planner.InputError, match=r"only C\^1.*planner.smooth"):
        planner.retime(planar2, cubic, smooth=False)
    outside = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        [0.0, 1.0], np.array([[0.0, 9.0], [0.0, 0.0]]), np.zeros(2), np.zeros(2))
    with pytest.raises(planner.InfeasibleError, match="range of joint j1"):
        planner.retime(planar2, outside)
    heavy = planar2.with_payload(60.0)
    with pytest.raises(planner.InfeasibleError, match="gravity alone"):
        planner.retime(heavy, cubic)
    with pytest.raises(planner.InputError, match="tolerance"):
        planner.retime(planar2, cubic, tolerance=2.0)
