"""Per-joint truncation is exact: every order shows with soft, heavy drives.

With realistic drives the highest Taylor coefficients of the motor angles are some 1e-7 of a
limit, so a wrong coefficient hides.  Here every joint gets a soft, heavy drive (stiffness
0.2 Nm/rad, rotor inertia 1e-4 kg m^2, reduction 160), so that every order of theta matters, and
the solution from exactly ``required_order`` derivatives (each joint carried to its own o_j) is
compared with the untruncated computation (every joint carried to the generic 2N, needing 2N + 2
derivatives), and theta_ddot with a finite difference of theta_dot in time.
"""

from __future__ import annotations


import numpy as np
import pytest

import dynamics
import models
from dynamics import verification

SOFT = verification.SOFT_DRIVE
OUTPUTS = ("tau", "theta", "theta_dot", "theta_ddot", "u")


soft_copy = verification.soft_drives


def sinusoids(n: int, seed: int):
    """Slow sinusoids (0.5-1.2 rad/s), q_j(t) = b_j + a_j sin(w_j t + p_j) with exact derivatives."""
    return verification.sinusoids(n, seed, frequencies=(0.5, 1.2))


CASES = [("bundled", name) for name in models.names()] + [
    ("random", (n, seed, axes)) for n, seed, axes in (
        (2, 21, "general"), (3, 22, "orthogonal"), (4, 23, "parallel"), (5, 24, "general"),
        (6, 25, "orthogonal"), (7, 26, "orthogonal"), (7, 27, "parallel"), (7, 28, "general"))]


@pytest.fixture(scope="module", params=CASES, ids=lambda c: str(c[1]))
def soft_robot(request, tmp_path_factory):
    kind, what = request.param
    directory = tmp_path_factory.mktemp("soft")
    if kind == "bundled":
        return soft_copy(models.path(what), directory)
    n, seed, axes = what
    return soft_copy(models.random_arm(n, seed, directory, axes=axes), directory)


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def test_required_order_equals_the_untruncated_computation(soft_robot):
    """tau, theta, theta_dot, theta_ddot, u from exactly ``required_order`` derivatives equal the
    computation with every joint carried to the generic order 2N + 2, to 1e-12 relative."""
    robot = soft_robot
    n = robot.num_joints
    qd = sinusoids(n, seed=n)(np.linspace(0.0, 2.0, 41), robot.generic_order)
    truncated = dynamics.inverse_dynamics(robot.model, qd[:, : robot.required_order + 1])
    full = dynamics.inverse_dynamics(robot.model, qd, joint_orders=np.full(n, 2 * n))
    for name in OUTPUTS:
        assert rel_err(getattr(truncated, name), getattr(full, name)) <= 1e-12, (robot.name, name)
    # the drives are soft enough that the elastic terms are of the order of the solution itself
    rigid = dynamics.inverse_dynamics(robot.model, qd, rigid=True)
    assert rel_err(rigid.tau, full.tau) > 1e-2, robot.name


def test_theta_ddot_is_the_time_derivative_of_theta_dot(soft_robot):
    """theta_ddot equals an 8th-order central difference of theta_dot in time."""
    robot = soft_robot
    motion = sinusoids(robot.num_joints, seed=robot.num_joints + 100)
    t0, h = np.linspace(0.1, 1.9, 7), 2e-3
    weights = np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0.0, 4 / 5, -1 / 5, 4 / 105, -1 / 280])
    steps = np.arange(-4, 5)
    times = (t0[:, None] + h * steps[None, :]).ravel()
    res = dynamics.inverse_dynamics(robot.model, motion(times, robot.required_order))
    theta_dot = res.theta_dot.reshape(len(t0), len(steps), -1)
    difference = np.einsum("s,tsj->tj", weights, theta_dot) / h
    centre = res.theta_ddot.reshape(len(t0), len(steps), -1)[:, 4]
    assert rel_err(difference, centre) <= 1e-8, robot.name
