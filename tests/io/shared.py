"""Helpers shared by the file and export tests."""

from __future__ import annotations

import numpy as np

from planner import io, limits

QUANTITIES = ("motor_torque", "motor_velocity", "spring_torque")
GOALS = {"lbr2": [1.2, -0.8, 1.0, 1.5, -1.0, 1.2, 0.8], "planar2": [1.0, 0.7], "arm3": [0.8, -0.5, 0.7]}


def grid(duration, rate):
    return np.arange(int(np.floor(duration * rate + 1e-9)) + 1) / rate


def signal_error(robot, sampled, exact, t):
    """Largest |x_sampled - x_exact| / max|x_exact| over the limited quantities at t."""
    K = robot.required_order
    a = limits.signals(robot, sampled.derivatives(t, K))
    b = limits.signals(robot, exact.derivatives(t, K))
    return max(np.max(np.abs(a[q] - b[q]) / np.abs(b[q]).max(axis=0)) for q in QUANTITIES)


def peaks(report):
    """|peak| of every motor/spring check, in report order."""
    return np.array([abs(c.peak) for c in report.checks if c.quantity != "position"])


def from_file(tmp_path, t, qd, robot):
    """The samples through an NPZ file (t, q, qd) and load_trajectory."""
    np.savez(tmp_path / "samples.npz", t=t, q=qd[:, 0], qd=qd)
    return io.load_trajectory(tmp_path / "samples.npz", robot)


def write_csv(path, t, columns: dict):
    header = ",".join(["t", *columns])
    np.savetxt(path, np.column_stack([t, *columns.values()]), delimiter=",", header=header,
               comments="", fmt="%.17g")
    return path
