"""Trajectories shared by the trajectory tests (module-scoped: built once per module)."""

from __future__ import annotations

import numpy as np
import pytest

import planner

from .shared import LBR2_STEP, WAYPOINTS


@pytest.fixture(scope="module")
def step():
    return planner.filtered_step(np.zeros(7), np.full(7, 2.0), order=16, duration=2.5)


@pytest.fixture(scope="module")
def lbr2():
    return planner.ruckig_trajectory(np.zeros(7), LBR2_STEP, max_velocity=3.0,
                                     max_acceleration=10.0, max_jerk=50.0, smoothness=10)


@pytest.fixture(scope="module")
def arm12():
    rng = np.random.default_rng(3)
    return planner.ruckig_trajectory(rng.uniform(-1, 1, 12), rng.uniform(-1, 1, 12),
                                     max_velocity=rng.uniform(1, 3, 12),
                                     max_acceleration=rng.uniform(5, 15, 12),
                                     max_jerk=rng.uniform(30, 80, 12), smoothness=26)


@pytest.fixture(scope="module")
def path():
    return planner.toppra_trajectory(WAYPOINTS, max_velocity=[2.0, 2.0, 2.0, 2.5, 2.5, 3.0, 3.0],
                                     max_acceleration=8.0, smoothness=10)


@pytest.fixture(scope="module")
def path16():
    return planner.toppra_trajectory(WAYPOINTS[:3], max_velocity=2.0, max_acceleration=8.0,
                                     smoothness=16)
