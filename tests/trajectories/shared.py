"""Shared data and helpers of the trajectory tests (fixtures: ``conftest.py``)."""

from __future__ import annotations

import numpy as np

LBR2_STEP = np.array([2.0, 1.5, -1.0, 2.0, 0.5, -2.0, 0.0])   # rad, 7 joints, one at rest
WAYPOINTS = [[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
             [0.8, -0.4, 0.3, 1.0, 0.2, -0.5, 0.1],
             [1.5, 0.3, -0.2, 1.8, 0.9, -1.0, 0.4],
             [2.0, 1.0, 0.5, 1.2, 1.5, -0.4, 0.0]]


class DiagonalRobot:
    """Toy rigid model for the torque limits: tau = I qdd + d qd + g sin(q)."""

    def __init__(self, n):
        self.inertia = np.linspace(2.0, 0.5, n)
        self.damping = np.full(n, 0.3)
        self.gravity = np.linspace(8.0, 1.0, n)
        self.max_motor_velocity = np.full(n, 100.0)        # rad/s
        self.reduction = np.full(n, 100.0)                 # -> 1 rad/s at the link

    def rigid_joint_torque(self, q, qd, qdd):
        return self.inertia * qdd + self.damping * qd + self.gravity * np.sin(q)



def scales(traj, order):
    """max |q^(k)| over a dense sample, per order (floor: tiny)."""
    t = np.union1d(np.linspace(0, traj.duration, 3001), traj.breakpoints)
    return np.abs(traj.derivatives(t, order)).max(axis=(0, 2)) + 1e-300


def time_scale(traj):
    """A time over which the highest derivatives vary (box width or 1/bandwidth) [s]."""
    if hasattr(traj, "bandwidth"):
        return 1.0 / traj.bandwidth
    return float(np.min(traj.box_widths))


def central_difference(f, x, h):
    """f'(x) ~ (f(x - 2h) - 8 f(x - h) + 8 f(x + h) - f(x + 2h)) / 12h; h: scalar or per x."""
    values = [f(x + i * h) for i in (-2, -1, 1, 2)]
    step = np.reshape(h, np.shape(h) + (1,) * (values[0].ndim - np.ndim(h)))
    return (values[0] - 8 * values[1] + 8 * values[2] - values[3]) / (12 * step)
