"""Structure of the link-rotor coupling and the derivative order each joint needs.

Rotor j on carrier link c = parent(j) enters the spring torque of every joint i on the path from
c to the base as ``S_ij(q) theta_ddot_j + C_ij(q, qdot) theta_dot_j`` with (eq. 29, 30)

    S_ij = I_j  e_z . R_{i<-c}(q) n_j,        C_ij = I_j  e_z . R_{i<-c}(q) (w_c x n_j),

S being the link-rotor block of the mass matrix (eq. 4-6) and C the rotor Coriolis terms (eq. 7).

Order rule (Algorithm 1, first lines).  Let o_j be the highest derivative of theta_j the solution
needs.  The motor torque needs theta_ddot_j, so o_j >= 2.  Computing u_i^(o_i) needs
theta_j^(o_i + 2) where S_ij is not identically zero, and theta_j^(o_i + 1) where only C_ij is
not.  Hence, base to tip,

    o_j = max(2, max_i { o_i + 2 : S_ij != 0 ;  o_i + 1 : S_ij == 0, C_ij != 0 }),

and u_i^(o) needs q^(o + 2), so ``required_order = max_j o_j + 2``.  A generic chain gives
o_j = 2j and 2N + 2; where consecutive axes are orthogonal S_{i,i+1} vanishes (eq. 31 and
Sec. VI) and C_12 too for a fixed base, which lowers the order (10 for a 7-axis LBR-like arm).
Permanent zeros are detected on random states: S and C are analytic in (q, qdot), so a term that
vanishes at many random states vanishes identically, with probability one.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .kinematics import outboard
from .model import ChainModel
from .spatial import rotz_force

__all__ = ["analyse", "couplings", "permanent_zeros", "joint_orders"]


def couplings(model: ChainModel, q: np.ndarray, qdot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """S(q) and C(q, qdot), each (T, N, N) with ``[t, i, j]`` the coefficient of theta_ddot_j /
    theta_dot_j in u_i (eq. 29, 30); q, qdot are (T, N) [rad, rad/s]."""
    q, qdot = np.atleast_2d(q), np.atleast_2d(qdot)
    T, n = q.shape
    rot, V, _ = outboard(model, np.stack([q, qdot]))
    S, C = np.zeros((T, n, n)), np.zeros((T, n, n))
    for j in range(n):
        carrier = model.parent[j]
        if carrier < 0:
            continue
        axis = np.broadcast_to(model.rotor_axis[j], (1, T, 3))
        torques = np.concatenate([axis, np.cross(V[carrier][:1, :, :3], model.rotor_axis[j])], axis=-1)
        for i in model.path_to_base(carrier):
            S[:, i, j] = model.rotor_inertia[j] * torques[0, :, 2]
            C[:, i, j] = model.rotor_inertia[j] * torques[0, :, 5]
            torques = rotz_force(rot[i][:1], torques)  # to joint frame J_i
            torques = np.concatenate([torques[..., :3] @ model.E[i], torques[..., 3:] @ model.E[i]], axis=-1)
    return S, C


def permanent_zeros(model: ChainModel, samples: int = 16, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Boolean (N, N) patterns of the entries of S and C that vanish identically."""
    rng = np.random.default_rng(seed)
    n = model.num_joints
    q = rng.uniform(-np.pi, np.pi, (samples, n))
    qdot = rng.normal(size=(samples, n))
    S, C = couplings(model, q, qdot)
    scale = 1e-10 * model.rotor_inertia[None, None, :] * (1.0 + np.abs(qdot).sum(axis=1))[:, None, None]
    return np.all(np.abs(S) <= scale, axis=0), np.all(np.abs(C) <= scale, axis=0)


def joint_orders(model: ChainModel, S_zero: np.ndarray, C_zero: np.ndarray) -> np.ndarray:
    """o_j of the module docstring: the highest derivative of theta_j needed, (N,) ints."""
    o = np.full(model.num_joints, 2, dtype=int)
    for j in range(model.num_joints):
        for i in model.path_to_base(model.parent[j]):
            if not S_zero[i, j]:
                o[j] = max(o[j], o[i] + 2)
            elif not C_zero[i, j]:
                o[j] = max(o[j], o[i] + 1)
    return o


def analyse(model: ChainModel) -> tuple[ChainModel, np.ndarray, np.ndarray]:
    """The model with its ``joint_orders`` set, and the permanent-zero patterns of S and C."""
    S_zero, C_zero = permanent_zeros(model)
    return dataclasses.replace(model, joint_orders=joint_orders(model, S_zero, C_zero)), S_zero, C_zero
