"""The drivetrain force law of an elastic joint (eq. 2-5, extended): the one place that says which
forces the springs, gears and friction put on the link coordinates q and on the rotor
coordinates theta.

Per joint j, with the deflection d_j = theta_j / N_j - q_j [rad]:

    spring       u_j = K_j d_j + K3_j d_j^3                            [Nm]   (eq. 3; K3: hardening)
    motor        tau_f,j = b_j theta_dot_j + C_j tanh(theta_dot_j / v_j)  [Nm]   at the motor shaft
    link side    C'_j tanh(qdot_j / v'_j)                               [Nm]   beside the damping d qdot

on joint j:  u_j - C'_j tanh(qdot_j / v'_j)   (the viscous damping -d_j qdot_j is Drake's own
             force element of the plant, so it is not here);
on rotor j:  tau_j - u_j / N_j - tau_f,j      (eq. 5 with the motor friction).

K [Nm/rad] > 0, K3 [Nm/rad^3] >= 0, b [Nm s/rad], C, C' [Nm] >= 0, v, v' [rad/s] > 0: the
``ChainModel`` fields ``stiffness``, ``stiffness_cubic``, ``motor_viscous``, ``motor_coulomb``,
``motor_stribeck``, ``joint_coulomb``, ``joint_stribeck`` (the robot YAML's ``stiffness``,
``stiffness_cubic``, ``motor_friction: {viscous, coulomb, stribeck_velocity}`` and
``joint_friction: {coulomb, stribeck_velocity}``).  tanh makes the Coulomb terms smooth, so
every derivative the elastic model needs exists; with all of them zero this is the seed
paper's linear, frictionless drive.

Used by every forward model (``rotor_plant.RotorPlant.simulate``, the Drake systems of a
simulation), so that a new term enters all of them at once.  The inverse dynamics
(``inverse.py``, ``kernel.py``) implements the same law on Taylor arrays: u from the link side
plus the friction ``C' tanh(qdot / v')`` (``taylor.tanh``), d from u by inverting the spring
characteristic (``taylor.cubic_inverse``), and ``motor_friction`` added to the motor torque.
``catalogue_spring`` fits K and K3 to a Harmonic Drive catalogue's three stiffness segments.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .model import ChainModel
    from .robot import ElasticRobot

__all__ = ["SpringFit", "catalogue_spring", "drive_forces", "joint_friction", "motor_friction", "spring_torque"]


def spring_torque(model: ChainModel, deflection: np.ndarray) -> np.ndarray:
    """u = K d + K3 d^3 [Nm] of the deflections d = theta/N - q [rad] (..., N)."""
    return model.stiffness * deflection + model.stiffness_cubic * deflection**3


def motor_friction(model: ChainModel, theta_dot: np.ndarray) -> np.ndarray:
    """b theta_dot + C tanh(theta_dot / v) [Nm] at the motor shaft, theta_dot [rad/s] (..., N)."""
    return model.motor_viscous * theta_dot + model.motor_coulomb * np.tanh(theta_dot / model.motor_stribeck)


def joint_friction(model: ChainModel, qdot: np.ndarray) -> np.ndarray:
    """The link-side Coulomb friction C' tanh(qdot / v') [Nm], qdot [rad/s] (..., N)."""
    return model.joint_coulomb * np.tanh(qdot / model.joint_stribeck)


def drive_forces(robot: ElasticRobot | ChainModel, q: np.ndarray, theta: np.ndarray, qdot: np.ndarray,
                 theta_dot: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Generalized forces of the drivetrains, in the robot's joint order (each (N,)) [Nm]:
    on joint j ``u_j - C'_j tanh(qdot_j / v'_j)``, on rotor j ``tau_j - u_j / N_j - tau_f,j``
    (the module docstring).

    ``theta`` [rad] is the motor angle at the motor shaft relative to its carrier link,
    ``q`` [rad] the joint angle; ``qdot``, ``theta_dot`` [rad/s] their rates; ``tau`` [Nm] the
    motor torque.  ``robot``: an ``ElasticRobot`` or its ``ChainModel``.
    """
    model = getattr(robot, "model", robot)
    u = spring_torque(model, theta / model.reduction - q)
    return u - joint_friction(model, qdot), tau - u / model.reduction - motor_friction(model, theta_dot)


@dataclass(frozen=True)
class SpringFit:
    """A hardening spring u = K d + K3 d^3 fitted to a piecewise-linear catalogue characteristic:
    ``stiffness`` K [Nm/rad], ``stiffness_cubic`` K3 [Nm/rad^3] (the robot YAML's keys), and the
    fit's largest torque error ``max_error`` [Nm] and its ``rms_error`` [Nm] over the fitted
    torques."""

    stiffness: float
    stiffness_cubic: float
    max_error: float
    rms_error: float

    def __repr__(self) -> str:
        return f"SpringFit(K {self.stiffness:.4g}, K3 {self.stiffness_cubic:.4g}, error <= {self.max_error:.3g} Nm)"


def catalogue_spring(T1: float, T2: float, K1: float, K2: float, K3: float, max_torque: float, *,
                     sensor_stiffness: float = math.inf, samples: int = 400) -> SpringFit:
    """Fit u = K d + K3' d^3 to the Harmonic Drive catalogue's torsional characteristic.

    The catalogue gives the wind-up as three straight segments: slope K1 [Nm/rad] up to the
    torque T1 [Nm], K2 from T1 to T2, K3 beyond; ``sensor_stiffness`` [Nm/rad] adds a linear
    spring in series (a joint torque sensor).  K and K3' >= 0 minimise the squared torque error
    at ``samples`` torques spread evenly over 0 .. ``max_torque`` and at the kinks T1, T2.
    """
    from scipy.optimize import nnls

    torque = np.union1d(np.linspace(0.0, float(max_torque), samples), [T1, T2])
    torque = torque[torque <= max_torque]
    wind_up = (np.minimum(torque, T1) / K1 + np.clip(torque - T1, 0.0, T2 - T1) / K2
               + np.maximum(torque - T2, 0.0) / K3 + torque / sensor_stiffness)
    (K, cubic), _ = nnls(np.column_stack([wind_up, wind_up**3]), torque)
    error = K * wind_up + cubic * wind_up**3 - torque
    return SpringFit(float(K), float(cubic), float(np.abs(error).max()), float(np.sqrt(np.mean(error**2))))
