"""Logs, continued: C^2 and C^1 logs (the jump found, exit 1; --smooth gives a verdict whose
bands hold the exact smoothing's peaks and whose added time is the boxes'), logs of trajectories
through every format (CSV, NPZ, bag), 10 kHz, long logs (windowed fits, one streamed pass, memory
and progress in a child process)."""

from __future__ import annotations

import json
import resource
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import planner
from planner import io
from planner.cli import main
from planner.trajectories import PiecewiseTrajectory, PolynomialPieces, Trajectory
from planner.trajectories.smoothed import _velocity
from planner.trajectories.smoothing import smooth_rest_to_rest

from .shared import GOALS
from .test_bags import write_bag
from .test_logs import assert_bands_hold, exact_peaks, write_log

ROOT = Path(__file__).resolve().parents[2]


def blend(goal, degree, t0=0.5, length=1.0):
    """Exact pieces of the quintic (degree 5: C^2, jerk jumps) or cubic (3: C^1) smoothstep
    from 0 to ``goal`` over [t0, t0 + length], resting 0.5 s after."""
    goal = np.asarray(goal, float)
    shape = {5: [0, 0, 0, 10, -15, 6], 3: [0, 0, 3, -2, 0, 0]}[degree]
    coeffs = np.zeros((3, 6, goal.size))
    coeffs[1] = np.array(shape, float)[:, None] / length ** np.arange(6)[:, None] * goal
    coeffs[2, 0] = goal
    return PiecewiseTrajectory(np.zeros_like(goal), goal,
                               PolynomialPieces([0.0, t0, t0 + length, t0 + length + 0.5], coeffs), degree - 2)


@pytest.mark.parametrize("degree, order, rate", [(5, 3, 1000.0), (3, 2, 1000.0), (5, 3, 10000.0)])
def test_c2_and_c1_logs_jump_and_smooth(robots, tmp_path, capsys, degree, order, rate):
    """The quintic (C^2) and the cubic blend (C^1), positions at 9 digits: the jump of the right
    order is found (exit 1); smoothed (--smooth) the log gets a verdict, the time added is the
    boxes' total, and every band holds the exact peak of the same smoothing of the exact motion."""
    robot = robots["planar2"]
    exact_motion = blend(GOALS["planar2"], degree)
    path = write_log(tmp_path / "blend.csv", robot, lambda t: exact_motion.derivatives(t, 1), rate, 9)
    log = io.load_trajectory(path, robot)
    report = planner.check_limits(robot, log)
    assert report.verdict == "violated" and report.reconstruction.jumps[0].order == order
    assert main(["check", str(path), "--robot", "planar2"]) == 1
    capsys.readouterr()
    smoothed = planner.smooth(log, robot.required_order + 1)
    widths = smoothed.box_widths
    assert len(widths) == robot.required_order and np.allclose(widths, 0.01)
    assert np.isclose(smoothed.duration - log.duration, widths.sum(), rtol=1e-12)
    exact = smooth_rest_to_rest(_velocity(exact_motion.position), widths, [np.zeros(2)])
    exact = PiecewiseTrajectory(np.zeros(2), GOALS["planar2"], exact, robot.required_order + 1)
    _, peaks = exact_peaks(robot, exact, span=exact.duration)
    checked = planner.check_limits(robot, smoothed)
    assert checked.verdict == "feasible" and not checked.jumps
    assert_bands_hold(checked, peaks)
    assert max(b.hi - b.lo for b in checked.bands) < 1e-3
    assert main(["check", str(path), "--robot", "planar2", "--smooth", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["verdict"] == "feasible" and np.isclose(data["trajectory"]["smoothing_time"], widths.sum())
    assert any(f"{widths.sum():.4g} s added" in n for n in data["notes"])


def test_smooth_width_option(robots, tmp_path, capsys):
    robot = robots["planar2"]
    motion = blend(GOALS["planar2"], 5)
    path = write_log(tmp_path / "q.csv", robot, lambda t: motion.derivatives(t, 1), 1000.0, 9)
    assert main(["check", str(path), "--robot", "planar2", "--smooth", "--smooth-width", "0.02", "--json"]) == 0
    assert np.isclose(json.loads(capsys.readouterr().out)["trajectory"]["smoothing_time"], 6 * 0.02)
    assert main(["check", str(path), "--robot", "planar2", "--smooth-width", "0.02"]) == 2
    assert "--smooth-width needs --smooth" in capsys.readouterr().err


@pytest.mark.parametrize("form", ["csv", "npz", "bag"])
def test_logs_of_trajectories_through_every_format(robots, tmp_path, form):
    """A smoothed Ruckig motion too fast for arm3, logged at 1 kHz (9 digits / binary), through
    CSV, NPZ and a bag: violated, as its exact check, and every band holds the exact peak."""
    robot = robots["arm3"]
    motion = planner.ruckig_trajectory(np.zeros(3), GOALS["arm3"], max_velocity=6.0, max_acceleration=60.0,
                                       max_jerk=1000.0, smoothness=robot.required_order + 1)
    span = motion.duration + 0.6  # at rest for 0.3 s first, as a log starts
    truth, exact = exact_peaks(robot, motion, span=span - 0.3)
    derivatives = lambda t: motion.derivatives(t - 0.3, 1)
    if form == "csv":
        path = write_log(tmp_path / "m.csv", robot, derivatives, 1000.0, 9, span=span)
    elif form == "npz":
        t = np.arange(int(round(span * 1000)) + 1) / 1000.0
        path = tmp_path / "m.npz"
        np.savez(path, t=t, q=derivatives(t)[:, 0])
    else:
        path = write_bag(tmp_path / "m", robot, derivatives, span=span)
    report = planner.check_limits(robot, io.load_trajectory(path, robot))
    assert report.verdict == truth.verdict == "violated"
    assert_bands_hold(report, exact)


def test_ten_kilohertz_bands_hold(robots, tmp_path):
    robot = robots["planar2"]
    motion = planner.filtered_step(np.zeros(2), GOALS["planar2"], order=16, duration=0.6)
    truth, exact = exact_peaks(robot, motion)
    path = write_log(tmp_path / "fast.csv", robot, lambda t: motion.derivatives(t, 1), 10000.0, 9)
    report = planner.check_limits(robot, io.load_trajectory(path, robot))
    assert report.verdict == truth.verdict
    assert_bands_hold(report, exact)


class Steps(Trajectory):
    """Filtered steps one after another: q = sum of each step minus its start, each resting at
    its start before it begins (exact, C^15 everywhere)."""

    def __init__(self, steps):
        self.steps = steps  # [(start time [s], FilteredStep)]
        end = steps[-1][0] + steps[-1][1].duration
        super().__init__(steps[0][1].q_start, steps[-1][1].q_goal, end + 1.0, 16)

    @property
    def breakpoints(self):
        return np.array([])

    def _rest_masks(self, t, side):
        return t < 0.0, np.zeros(t.shape, bool)

    def _evaluate(self, t, order, side):
        out = np.zeros((t.size, order + 1, self.num_joints))
        out[:, 0] = self.q_start
        for start, s in self.steps:
            part = s.derivatives(t - start, order)
            part[:, 0] -= s.q_start
            out += part
        return out


def steps_motion(goal, count, every=3.0, duration=1.2):
    rng = np.random.default_rng(3)
    q, steps = np.zeros(len(goal)), []
    for k in range(count):
        target = np.clip(q + rng.uniform(-1, 1, len(goal)) * np.asarray(goal), -2.0, 2.0)
        steps.append((0.5 + k * every, planner.filtered_step(q, target, order=16, duration=duration)))
        q = target
    return Steps(steps)


@pytest.mark.slow
def test_long_log_one_pass_against_the_exact_check(robots, tmp_path, capsys, monkeypatch):
    """A minute of planar2 steps at 1 kHz (60,001 samples; the streamed pass made to start at
    20,000 grid samples instead of 200,000): checked in one streamed pass, its H chosen on
    probes; verdicts and bands against the generating motion's exact check."""
    monkeypatch.setattr(planner.limits.check, "STREAMED", 20_000)
    monkeypatch.setattr(planner.samples.reconstruction, "PROBE_SAMPLES", 20_000)
    robot = robots["planar2"]
    motion = steps_motion(GOALS["planar2"], 19)
    truth, exact = exact_peaks(robot, motion, span=motion.duration)
    path = write_log(tmp_path / "minute.csv", robot, lambda t: motion.derivatives(t, 1), 1000.0, 9,
                     span=motion.duration)
    log = io.load_trajectory(path, robot)
    assert len(log.times) > 55_000
    report = planner.check_limits(robot, log, progress=True)
    assert any(n.startswith("long motion:") for n in report.notes)
    assert report.verdict == truth.verdict and not report.jumps
    assert_bands_hold(report, exact)
    assert "samples (100 %)" in capsys.readouterr().err
    tight = planner.check_limits(robot, log, margin=0.3)  # the motor velocity above 70 % of its limit
    assert not planner.check_limits(robot, motion, margin=0.3, tail=0.0).feasible
    assert tight.verdict == "violated"
    assert_bands_hold(tight, exact)


@pytest.mark.slow
def test_ten_minute_log_in_bounded_memory(tmp_path):
    """600,001 samples of lbr2 (7 joints, 9 digits, 52 MB of CSV) checked by the installed
    command in a child process: progress on stderr, a verdict, peak RSS well under 2 GB."""
    script = tmp_path / "make.py"
    script.write_text(f"""
import sys; sys.path.insert(0, {str(ROOT)!r})
import numpy as np, models
from tests.io.test_logs_more import steps_motion
robot = models.load("lbr2")
motion = steps_motion([0.8] * 7, 199, duration=2.5)
with open({str(tmp_path / 'ten.csv')!r}, "w") as f:
    f.write("t," + ",".join(robot.joint_names) + "\\n")
    for a in range(0, 600_001, 50_000):
        t = np.arange(a, min(a + 50_000, 600_001)) / 1000.0
        q = motion.derivatives(t, 0)[:, 0]
        f.write("\\n".join(f"{{x:.3f}}," + ",".join(f"{{v:.9g}}" for v in row) for x, row in zip(t, q)) + "\\n")
""")
    subprocess.run([sys.executable, str(script)], check=True)
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    done = subprocess.run([str(ROOT / ".venv/bin/limit-check"), "check", str(tmp_path / "ten.csv"),
                           "--robot", "lbr2", "--json"], capture_output=True, text=True)
    peak_kib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    assert done.returncode in (0, 1, 4), done.stderr
    data = json.loads(done.stdout)
    assert data["verdict"] in ("feasible", "violated", "undecided") and data["bands"]
    assert "600,001 / 600,001 samples (100 %)" in done.stderr
    assert max(peak_kib, before) < 1.2 * 1024**2, f"peak RSS {peak_kib / 1024:.0f} MiB"
