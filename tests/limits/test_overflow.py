"""Overflow anywhere in a check is a clear error naming the quantity, or a correct verdict
(issue 20): the evaluation layer (planner/limits/evaluation.py) refuses derivatives and signals
beyond MAX_VALUE or not finite, naming the derivative or quantity, the joint and the time, so
that nothing downstream (peaks, bands, the log code) sees an overflow."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

import dynamics
import models
import planner
from planner.cli import main
from planner.limits.evaluation import MAX_VALUE


class Scaled:
    """A trajectory whose k-th derivative is ``factor**k`` times that of ``inner`` (a time
    scaling by 1/factor, without the change of duration): derivatives beyond any bound."""

    def __init__(self, inner, factor):
        self.inner, self.factor = inner, factor
        for name in ("duration", "num_joints", "smoothness", "breakpoints", "q_start", "q_goal", "default_tail"):
            setattr(self, name, getattr(inner, name))

    def derivatives(self, t, order, side="right"):
        qd = self.inner.derivatives(t, order, side=side)
        return qd * self.factor ** np.arange(order + 1)[None, :, None]


def test_derivatives_beyond_the_bound_are_an_error_naming_them():
    robot = models.load("planar2")
    step = planner.filtered_step([0.0, 0.0], [1.0, 1.0], order=16, duration=2.0)
    with pytest.raises(planner.InputError, match=r"derivative \d of q of joint j\d is -?\d.*e\+\d+ rad/s\^\d at "
                                                 r"t = [\d.]+ s: beyond 1e\+100.*needs derivatives of q up to "
                                                 r"order 6"):
        planner.check_limits(robot, Scaled(step, 1e30))


def test_signals_beyond_the_bound_are_an_error_naming_the_quantity(tmp_path, capsys):
    """A link of 1e120 kg (physically valid, absurd): the motor torques overflow the bound; exit 2
    naming the quantity, the joint and the time."""
    source = models.path("planar2").parent
    for f in source.iterdir():
        shutil.copy(f, tmp_path / f.name)
    urdf = tmp_path / "planar2.urdf"
    urdf.write_text(urdf.read_text().replace('<mass value="2"/>', '<mass value="1e120"/>', 1))
    robot = dynamics.ElasticRobot.from_file(tmp_path / "planar2.yaml")
    step = planner.filtered_step([0.0, 0.0], [1.0, 1.0], order=16, duration=2.0)
    with pytest.raises(planner.InputError, match=r"the motor torque of joint j1 is -?[\d.]+e\+1\d\d Nm at t = "
                                                 r"[\d.]+ s: beyond 1e\+100"):
        planner.check_limits(robot, step)
    assert main(["plan", "--robot", str(tmp_path / "planar2.yaml"), "--goal", "1,1", "--method", "filtered_step",
                 "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "the motor torque of joint" in err and "internal error" not in err and err.count("\n") == 1, err


def test_values_within_the_bound_still_give_their_verdict():
    """Far from overflow a large value is a verdict, not an error: a motion played 3 times
    faster violates the limits (the bound is 1e100, not a limit)."""
    robot = models.load("planar2")
    step = planner.filtered_step([0.0, 0.0], [1.0, 1.0], order=16, duration=2.0)
    assert planner.check_limits(robot, step).verdict == "feasible"
    report = planner.check_limits(robot, Scaled(step, 3.0))
    assert report.verdict == "violated" and max(abs(c.peak) for c in report.checks) < MAX_VALUE


def test_a_20_joint_arm_with_a_smooth_log_gives_a_clear_error_or_the_exact_verdict(tmp_path, capsys):
    """models.random_arm(20, 0) needs derivatives up to order 42; a smooth 0.05 rad log of it at
    1 kHz (9 digits) was an IndexError in the log bands (exit 3). Now: exit 2 with a message
    naming the derivative or quantity, or the verdict of the exact motion's check (a band that
    straddles a limit may leave it undecided)."""
    robot_file = models.random_arm(20, 0, tmp_path)
    robot = dynamics.ElasticRobot.from_file(robot_file)
    assert robot.required_order == 42
    step = planner.filtered_step(np.zeros(20), np.full(20, 0.05), order=48, duration=2.0)
    t = np.arange(2001) / 1000.0
    q = step.derivatives(t, 0)[:, 0]
    log = tmp_path / "log.csv"
    np.savetxt(log, np.column_stack([t, q]), delimiter=",", header=",".join(["t", *robot.joint_names]),
               comments="", fmt="%.9g")
    code = main(["check", str(log), "--robot", str(robot_file), "--json"])
    answer = json.loads(capsys.readouterr().out)
    assert code in (0, 1, 2, 4) and "internal error" not in (answer["error"] or "")
    if code == 2:
        assert "derivative" in answer["error"] or "of joint" in answer["error"], answer["error"]
        assert "beyond 1e+100" in answer["error"] or "not finite" in answer["error"]
    else:
        exact = planner.check_limits(robot, step).verdict
        assert answer["verdict"] in (exact, "undecided"), (answer["verdict"], exact)
