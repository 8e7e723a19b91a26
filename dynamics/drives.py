"""The drivetrain force law of an elastic joint (eq. 2-5): the one place that says which forces
the springs and gears put on the link coordinates q and on the rotor coordinates theta.

Used by every forward model (``rotor_plant.RotorPlant.simulate``, the Drake systems of a
simulation), so that a new term (friction, a nonlinear spring) enters all of them at once. The
inverse dynamics (``inverse.py``, ``kernel.py``) implements the same law on Taylor arrays.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .robot import ElasticRobot

__all__ = ["drive_forces"]


def drive_forces(robot: ElasticRobot, q: np.ndarray, theta: np.ndarray, qdot: np.ndarray,
                 theta_dot: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Generalized forces of the drivetrains, in the robot's joint order (each (N,)):

    - on joint j [Nm]: the spring torque ``u_j = K_j (theta_j / N_j - q_j)`` (eq. 3);
    - on rotor j [Nm]: the motor torque minus the spring's reaction through the gear,
      ``tau_j - u_j / N_j`` (eq. 5).

    ``theta`` [rad] is the motor angle at the motor shaft relative to its carrier link,
    ``q`` [rad] the joint angle; ``qdot``, ``theta_dot`` [rad/s] their rates (no term uses them
    yet); ``tau`` [Nm] the motor torque. The joint damping of the description is not here: it
    is a force element of the Drake plant.
    """
    u = robot.stiffness * (theta / robot.reduction - q)
    return u, tau - u / robot.reduction
