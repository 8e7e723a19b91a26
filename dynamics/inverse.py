"""Elastic recursive inverse dynamics: Algorithm 1 of the seed paper on truncated Taylor arrays.

Every time-dependent quantity is carried as a Taylor array (``taylor.py``): coefficient k is its
k-th time derivative / k!.  In body-fixed coordinates the derivative of a coordinate vector is
the paper's local derivative (eq. 8), so the outboard sweep of V (eq. 12) carried to order K
yields all local derivatives of eq. 17-21 at once, and the inboard sweep of f (eq. 14, 23) those
of eq. 24-25.  The drivetrain closes the loop tip to base: u_i gives theta_i by eq. 3, whose
derivatives enter the rotor momentum on the carrier link (eq. 22) and so the forces of the links
further in.  Motor torques follow from the rotor torque balance (eq. 32).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from . import taylor
from .operators import ChainModel
from .spatial import crf, fixed_force_transpose, fixed_motion, rotz_force, rotz_motion

if TYPE_CHECKING:
    from .robot import ElasticRobot

__all__ = ["InverseDynamicsResult", "inverse_dynamics", "outboard"]


@dataclass(frozen=True)
class InverseDynamicsResult:
    """Per-sample results, each ``(T, N)``, joint order of ``robot.joint_names``.

    tau          motor torque at the motor shaft [Nm]
    theta        motor angle at the motor shaft, relative to the carrier link [rad]
    theta_dot    motor velocity [rad/s];  theta_ddot  motor acceleration [rad/s^2]
    u            spring (joint, torque-sensor) torque on the link, u = K (theta/N - q) [Nm]
    deflection   q - theta/N [rad]
    """

    tau: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    theta_ddot: np.ndarray
    u: np.ndarray
    deflection: np.ndarray
    rigid: bool


def outboard(model: ChainModel, q: np.ndarray) -> tuple[list, list, list]:
    """Outboard sweep (eq. 12, 17-21): link velocities V_i and gravity in link coordinates.

    ``q`` is a Taylor array ``(K+1, T, N)``.  Returns per link the Taylor arrays of
    ``exp(i q_i)`` (K+1), ``V_i`` (K, T, 6) and the base acceleration -g seen from link i
    (K, T, 3: a free linear vector; the paper's accelerated-base treatment of gravity).
    """
    K1, T, n = q.shape
    qdot = taylor.derivative(q)
    rot, V, Vg = [], [], []
    base_V = np.zeros((K1 - 1, T, 6))
    base_g = np.zeros((K1 - 1, T, 3))
    base_g[0] = model.base_acceleration
    for i in range(n):
        z = taylor.expi(q[:, :, i])
        p = model.parent[i]
        Vp, gp = (base_V, base_g) if p < 0 else (V[p], Vg[p])
        # eq. 12: V_i = phi_{i,p} V_p + H_i qdot_i; the gravity vector rides along in the same rotation
        moved = rotz_motion(z, np.concatenate([fixed_motion(model.E[i], model.r[i], Vp), gp @ model.E[i].T], -1))
        Vi = moved[..., :6]
        Vi[..., 2] += qdot[:, :, i]
        rot.append(z)
        V.append(Vi)
        Vg.append(moved[..., 6:])
    return rot, V, Vg


def _pad(x: np.ndarray, length: int) -> np.ndarray:
    """Truncate or zero-pad a Taylor array to ``length`` coefficients."""
    if len(x) >= length:
        return x[:length]
    return np.concatenate([x, np.zeros((length - len(x),) + x.shape[1:])])


def _rotor_torque(axis: np.ndarray, inertia: float, V_carrier: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """d/dt of the rotor's relative angular momentum L = I n theta_dot, eq. 22:
    ``I (n theta_ddot + w x n theta_dot)`` in carrier coordinates, Taylor array (.., T, 3)."""
    theta_dot = taylor.derivative(theta)
    theta_ddot = taylor.derivative(theta_dot)
    m = min(len(theta_ddot), len(V_carrier))
    w_cross_n = np.cross(V_carrier[:m, ..., :3], axis)
    return inertia * (axis * theta_ddot[:m, ..., None] + taylor.mul(w_cross_n, theta_dot[:m, ..., None]))


def inverse_dynamics(robot: "ElasticRobot", qd: np.ndarray, rigid: bool = False) -> InverseDynamicsResult:
    """Motor torques, motor angles and spring torques that realize the joint motion ``qd``.

    qd     (T, K+1, N): ``qd[:, k, :]`` is the k-th time derivative of q [rad/s^k] at T samples;
           K >= ``robot.required_order`` (elastic) or K >= 2 (``rigid=True``).
    rigid  the same robot with infinitely stiff joints: theta = N q, rotor inertia and gyroscopic
           terms kept (the baseline of the paper's Fig. 5).
    """
    order = 2 if rigid else robot.required_order
    qd = robot.check_derivatives(qd, order)
    model = robot.model
    q = taylor.from_derivatives(qd[:, : order + 1, :])
    rot, V, Vg = outboard(model, q)

    n = model.num_joints
    joint_order = np.zeros(n, dtype=int) if rigid else robot.joint_orders
    force_order = [max(joint_order[k] for k in model.path_to_base(i)) for i in range(n)]
    theta: list = [None] * n
    u: list = [None] * n
    f_in: list = [np.zeros((force_order[i] + 1,) + q.shape[1:2] + (6,)) for i in range(n)]
    for i in reversed(range(n)):  # inboard sweep, eq. 14-15, 23-25
        L = force_order[i] + 1
        Vi = V[i][: L + 1]
        a = taylor.derivative(Vi)  # local derivative of V (eq. 17) ...
        a[..., 3:] += Vg[i][:L]  # ... plus the base's fictitious -g
        M = model.inertia[i]
        f = a @ M.T + crf(Vi[:L], Vi[:L] @ M.T) + f_in[i]
        for j in model.children(i):  # rotors carried by link i (eq. 22)
            f[..., :3] += _pad(_rotor_torque(model.rotor_axis[j], model.rotor_inertia[j], Vi, theta[j]), L)
        u[i] = f[..., 2]  # eq. 15: u_i = H_i^T f_i
        if rigid:
            theta[i] = model.reduction[i] * q[:, :, i]
        else:  # eq. 3: theta = N (q + u / K), to the order joint i needs
            o = joint_order[i] + 1
            theta[i] = model.reduction[i] * (q[:o, :, i] + u[i][:o] / model.stiffness[i])
        p = model.parent[i]
        if p >= 0:
            f_p = fixed_force_transpose(model.E[i], model.r[i], rotz_force(rot[i], f))
            f_in[p] += f_p[: force_order[p] + 1]

    tau = np.empty((q.shape[1], n))
    for j in range(n):  # eq. 32: tau = u/N + I (theta_ddot + n . w_dot of the carrier)
        p = model.parent[j]
        w_dot = 0.0 if p < 0 else V[p][1, :, :3] @ model.rotor_axis[j]
        tau[:, j] = u[j][0] / model.reduction[j] + model.rotor_inertia[j] * (2.0 * theta[j][2] + w_dot)

    def column(series: list, k: int) -> np.ndarray:
        return np.column_stack([s[k] for s in series]) * math.factorial(k)

    u0 = column(u, 0)
    return InverseDynamicsResult(
        tau=tau,
        theta=column(theta, 0),
        theta_dot=column(theta, 1),
        theta_ddot=column(theta, 2),
        u=u0,
        deflection=np.zeros_like(u0) if rigid else -u0 / model.stiffness,
        rigid=rigid,
    )
