"""Logs (positions, maybe velocities, printed with 6-17 digits): every verdict against the exact
answer of the generating trajectory, the bands against the exact peaks, monotonicity in samples
and digits, jumps the samples show, and the command line (planner.limits.logs, planner.io)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import planner
from planner import io
from planner.cli import main

from .shared import GOALS

SPAN = 2.0  # [s] of every synthetic log


def write_log(path, robot, motion, rate, digits, *, velocities=False, span=SPAN):
    """CSV of t, q (and q_dot) of ``motion`` (t -> (T, 2, N)) at ``rate``, ``digits`` digits."""
    t = np.arange(int(round(span * rate)) + 1) / rate
    qd = motion(t)
    columns = [("t", t)] + [(f"q_{j}", qd[:, 0, k]) for k, j in enumerate(robot.joint_names)]
    if velocities:
        columns += [(f"q_dot_{j}", qd[:, 1, k]) for k, j in enumerate(robot.joint_names)]
    lines = [",".join(name for name, _ in columns)]
    lines += [",".join(f"{c[i]:.{digits}g}" for _, c in columns) for i in range(len(t))]
    path.write_text("\n".join(lines) + "\n")
    return path


def exact_peaks(robot, trajectory, span=SPAN):
    report = planner.check_limits(robot, trajectory, tail=max(span - trajectory.duration, 0.0))
    return report, {(c.joint, c.quantity): (100 - c.margin_percent) / 100 for c in report.checks}


def step(robot, duration):
    return planner.filtered_step(np.zeros(robot.num_joints), GOALS[robot.name], order=16,
                                 duration=duration)


def quintic(goal, t0=0.5, length=1.0):
    goal = np.asarray(goal, float)

    def motion(t):
        s = np.clip((t - t0) / length, 0, 1)[:, None]
        inside = ((t >= t0) & (t <= t0 + length))[:, None]
        q = goal * (10 * s**3 - 15 * s**4 + 6 * s**5)
        v = goal * (30 * s**2 - 60 * s**3 + 30 * s**4) / length * inside
        return np.stack([q, v], axis=1)
    return motion


def check_file(robot, path):
    return planner.check_limits(robot, io.load_trajectory(path, robot))


def assert_bands_hold(report, exact):
    for b in report.bands:
        assert b.lo - 1e-9 <= exact[(b.joint, b.quantity)] <= b.hi + 1e-9, b


@pytest.mark.parametrize("digits", [6, 9, 12])
@pytest.mark.parametrize("duration, verdict", [(1.5, "feasible"), (0.35, "violated")])
def test_positions_only_verdict_and_bands(robots, tmp_path, digits, duration, verdict):
    """A filtered step (smooth) and a too-fast one, positions only at 1 kHz: the verdict is the
    exact one and every band contains the exact peak."""
    robot = robots["planar2"]
    motion = step(robot, duration)
    truth, exact = exact_peaks(robot, motion, span=SPAN - 0.3)
    assert truth.verdict == verdict
    path = write_log(tmp_path / "log.csv", robot, lambda t: motion.derivatives(t - 0.3, 1), 1000.0,
                     digits)  # at rest for 0.3 s first, as a log starts
    report = check_file(robot, path)
    assert report.verdict == verdict and not report.jumps, report.summary()
    assert_bands_hold(report, exact)


def test_velocities_and_npz(robots, tmp_path):
    """With velocity columns (9 digits) and as a binary NPZ (full precision): feasible, bands hold."""
    robot = robots["planar2"]
    motion = step(robot, 1.5)
    _, exact = exact_peaks(robot, motion)
    path = write_log(tmp_path / "v.csv", robot, lambda t: motion.derivatives(t, 1), 1000.0, 9,
                     velocities=True)
    report = check_file(robot, path)
    assert report.verdict == "feasible" and max(b.hi - b.lo for b in report.bands) < 1e-3
    assert_bands_hold(report, exact)
    t = np.arange(2001) / 1000.0
    np.savez(tmp_path / "q.npz", t=t, q=motion.derivatives(t, 0)[:, 0])
    binary = check_file(robot, tmp_path / "q.npz")
    assert binary.verdict == "feasible"
    assert_bands_hold(binary, exact)


def test_more_samples_or_digits_never_widen_the_band(robots, tmp_path):
    robot = robots["planar2"]
    motion = step(robot, 1.5)
    widths = {}
    for rate, digits in ((1000.0, 6), (1000.0, 9), (1000.0, 12), (10000.0, 6)):
        path = write_log(tmp_path / f"{rate:g}_{digits}.csv", robot,
                         lambda t: motion.derivatives(t, 1), rate, digits)
        widths[rate, digits] = max(b.hi - b.lo for b in check_file(robot, path).bands)
    assert widths[1000.0, 9] <= 1.05 * widths[1000.0, 6] + 1e-7
    assert widths[1000.0, 12] <= 1.05 * widths[1000.0, 9] + 1e-7
    assert widths[10000.0, 6] <= 1.05 * widths[1000.0, 6] + 1e-7


@pytest.mark.slow
def test_paper_motion_band_within_two_percent(robots, tmp_path):
    """The paper's 16th-order step (2 rad over 2.5 s, then rest) on lbr2, positions only at
    1 kHz and 9 digits: feasible, every band contains the exact peak and is < 2 % wide."""
    robot = robots["lbr2"]
    motion = planner.filtered_step([0.0] * 7, [2.0] * 7, order=16, duration=2.5)
    _, exact = exact_peaks(robot, motion, span=3.0)
    path = write_log(tmp_path / "paper.csv", robot, lambda t: motion.derivatives(t, 1), 1000.0, 9,
                     span=3.0)
    report = check_file(robot, path)
    assert report.verdict == "feasible"
    assert_bands_hold(report, exact)
    assert max(b.hi - b.lo for b in report.bands) < 0.02


@pytest.mark.parametrize("velocities", [False, True])
def test_quintic_jerk_jump_is_not_feasible(robots, tmp_path, velocities):
    """10s^3 - 15s^4 + 6s^5 from 0.5 s to 1.5 s (9 digits): its jerk jumps at both ends (by
    60 x step); the check names the derivative, the time and what it means."""
    robot = robots["planar2"]
    path = write_log(tmp_path / "quintic.csv", robot, quintic(GOALS["planar2"]), 1000.0, 9,
                     velocities=velocities)
    report = check_file(robot, path)
    assert report.verdict == "violated" and report.jumps
    assert "q''' (q_d3) jumps by" in report.jumps[0] and "impulsive" in report.jumps[0]
    jump = report.reconstruction.jumps[0]
    assert jump.order == 3 and min(abs(jump.time - 0.5), abs(jump.time - 1.5)) < 2e-3
    assert abs(abs(jump.size) - 60 * GOALS["planar2"][jump.joint]) < 0.05 * 60
    assert main(["check", str(path), "--robot", "planar2"]) == 1


def test_kink_is_a_velocity_jump(robots, tmp_path):
    robot = robots["planar2"]

    def kinked(t):
        q = np.column_stack([0.3 * np.abs(t - 1.0), 0.2 * np.sin(t)])
        return np.stack([q, np.zeros_like(q)], axis=1)
    report = check_file(robot, write_log(tmp_path / "kink.csv", robot, kinked, 1000.0, 9))
    jump = report.reconstruction.jumps[0]
    assert report.verdict == "violated" and jump.order == 1 and abs(jump.time - 1.0) < 1e-3
    assert abs(jump.size - 0.6) < 0.01


def test_undecided_exit_status_and_json(robots, tmp_path, capsys):
    """A margin that puts the allowed level inside a band: undecided, exit status 4, and the
    JSON gives the verdict and the bands."""
    robot = robots["planar2"]
    motion = step(robot, 1.5)
    path = write_log(tmp_path / "log.csv", robot, lambda t: motion.derivatives(t, 1), 1000.0, 6)
    report = check_file(robot, path)
    band = max((b for b in report.bands if b.quantity != "position"), key=lambda b: b.hi)
    margin = 1 - 0.5 * (band.lo + band.hi)
    assert main(["check", str(path), "--robot", "planar2", "--margin", f"{margin:.12f}", "--json"]) == 4
    data = json.loads(capsys.readouterr().out)
    assert data["verdict"] == "undecided" and data["exit_status"] == 4
    assert any(b["verdict"] == "undecided" for b in data["bands"])


def test_json_on_every_exit_and_hints(robots, tmp_path, capsys):
    assert main(["check", str(tmp_path / "missing.csv"), "--robot", "planar2", "--json"]) == 2
    data = json.loads(capsys.readouterr().out)
    assert data["exit_status"] == 2 and "not found" in data["error"]
    assert main(["plan", "--robot", "planar2", "--goal", "90,45", "--json"]) == 2
    data = json.loads(capsys.readouterr().out)
    assert "outside its range" in data["error"] and "look like degrees" in data["error"]
    t = np.arange(0, 3_000_000, 1.0)  # milliseconds: 50 minutes read as 3e6 s
    path = tmp_path / "ms.npz"
    np.savez(path, t=t, q=np.zeros((len(t), 2)))
    assert main(["check", str(path), "--robot", "planar2"]) == 2
    assert "if t is in milliseconds, divide it by 1000" in capsys.readouterr().err
