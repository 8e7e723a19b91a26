"""Elastic recursive inverse dynamics: Algorithm 1 of the seed paper on truncated Taylor arrays.

Every time-dependent quantity is carried as a Taylor array (``taylor.py``): coefficient k is its
k-th time derivative / k!.  The outboard sweep (``kinematics.outboard``, eq. 12, 17-21) gives the
link velocities to order K; the inboard sweep here forms the link forces (eq. 14, 23-25) and
closes the loop through the drivetrains tip to base: u_i gives theta_i by eq. 3, whose
derivatives enter the rotor momentum on the carrier link (eq. 22) and so the forces of the links
further in.  Motor torques follow from the rotor torque balance (eq. 32).

Beyond the seed paper, the drive law of ``drives.py``: the spring supplies the link-side
friction C' tanh(qdot / v') beside the damping d qdot (both in u, differentiated with it); a
hardening spring u = K d + K3 d^3 is inverted on the Taylor arrays (``taylor.cubic_inverse``),
so theta = N (q + d) stays exact; the motor friction b theta_dot + C tanh(theta_dot / v) adds to
tau.  None of them changes the order a joint needs: d^(m) needs u^(0..m) only (the
characteristic's slope K + 3 K3 d^2 >= K > 0), as u^(m) / K did; the friction in u^(m) needs
q^(m+1), below the q^(m+2) of the link accelerations; the motor friction needs theta_dot only.
"""

from __future__ import annotations

import math

import numpy as np

from . import taylor
from .drives import motor_friction
from .errors import InputError
from .kinematics import outboard
from .model import ChainModel
from .result import InverseDynamicsResult, check_derivatives, check_orders
from .spatial import crf, fixed_force_transpose, rotz_force

__all__ = ["InverseDynamicsResult", "inverse_dynamics", "check_derivatives", "check_orders",
           "reference_inverse_dynamics"]


def _pad(x: np.ndarray, length: int) -> np.ndarray:
    """Truncate or zero-pad a Taylor array to ``length`` coefficients."""
    if len(x) >= length:
        return x[:length]
    return np.concatenate([x, np.zeros((length - len(x),) + x.shape[1:], x.dtype)])


def _rotor_torque(axis: np.ndarray, inertia: float, V_carrier: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """d/dt of the rotor's relative angular momentum L = I n theta_dot, eq. 22:
    ``I (n theta_ddot + (w x n) theta_dot)`` in carrier coordinates, Taylor array (L, T, 3).

    Each term is carried as far as its factors go.  Where the order of theta_j is set by a
    Coriolis-only coupling (o_j = o_i + 1), theta_ddot has one coefficient less than the
    gyroscopic term needs; that coefficient of the axial term is multiplied by S_ij = 0 in every
    spring torque that needs it (``structure.py``), so it is left zero, never cut from theta_dot.
    """
    theta_dot = taylor.derivative(theta)
    theta_ddot = taylor.derivative(theta_dot)
    gyroscopic = taylor.mul(np.cross(V_carrier[..., :3], axis), theta_dot[..., None])
    axial = axis * theta_ddot[..., None]
    length = max(len(gyroscopic), len(axial))
    return inertia * (_pad(gyroscopic, length) + _pad(axial, length))


def inverse_dynamics(model: ChainModel, qd: np.ndarray, *, rigid: bool = False,
                     joint_orders: np.ndarray | None = None,
                     implementation: str = "compiled") -> InverseDynamicsResult:
    """Motor torques, motor angles and spring torques that realize the joint motion ``qd``.

    model         the constant ``ChainModel`` (``robot.model``; an ``ElasticRobot`` is accepted too)
    qd            (T, K+1, N): ``qd[:, k, :]`` is the k-th time derivative of q [rad/s^k] at T
                  samples; K >= ``model.required_order`` (elastic) or K >= 2 (``rigid=True``).
                  One sample (K+1, N) gives results of shape (N,), T samples (T, N)
    rigid         the same robot with infinitely stiff joints: theta = N q, rotor inertia and
                  gyroscopic terms kept (the baseline of the paper's Fig. 5)
    joint_orders  o_j to carry instead of the model's (N,) ints >= the model's; K must then be
                  >= max o_j + 2.  With every o_j = 2N this is the untruncated computation.
    implementation  "compiled" (default): the numba kernel of ``kernel.py``; "numpy": this
                  module's reference implementation of Algorithm 1.  Both validate alike and
                  agree to ~1e-13 relative (``tests/dynamics/test_kernel.py``).
    """
    model = getattr(model, "model", model)  # an ElasticRobot bundles its model
    if implementation not in ("compiled", "numpy"):
        raise InputError(f"implementation must be 'compiled' or 'numpy', got {implementation!r}")
    orders = check_orders(model, rigid, joint_orders)
    order = 2 if rigid else int(orders.max()) + 2
    single = np.ndim(qd) == 2  # one sample (K+1, N): results (N,)
    qd = check_derivatives(model, qd, order)
    if implementation == "compiled":
        from . import compiled  # numba is imported on first use only

        result = InverseDynamicsResult(*compiled.run(model, qd, compiled.compiled_model(model).orders(rigid, orders)),
                                       rigid=rigid)
    else:
        result = reference_inverse_dynamics(model, qd, orders, rigid)
    return result.sample(0) if single else result


def reference_inverse_dynamics(model: ChainModel, qd: np.ndarray, orders: np.ndarray,
                               rigid: bool) -> InverseDynamicsResult:
    """Algorithm 1 in numpy on validated input (``inverse_dynamics(..., implementation="numpy")``)."""
    order = 2 if rigid else int(orders.max()) + 2
    q = taylor.from_derivatives(qd[:, : order + 1, :])
    rot, V, Vg = outboard(model, q)
    u, theta, d = _inboard(model, q, rot, V, Vg, orders, rigid)
    return _result(model, q, V, u, theta, d, rigid)


def _inboard(model: ChainModel, q: np.ndarray, rot: list, V: list, Vg: list,
             orders: np.ndarray, rigid: bool) -> tuple[list, list, list]:
    """Inboard sweep (eq. 14-15, 22-25): spring torques u_i, motor angles theta_i and spring
    deflections d_i = theta_i/N_i - q_i, tip to base, each a Taylor array to the order its joint
    needs (d: None for the rigid variant)."""
    n = model.num_joints
    qdot = taylor.derivative(q)
    force_order = [max(orders[k] for k in model.path_to_base(i)) for i in range(n)]
    theta: list = [None] * n
    u: list = [None] * n
    d: list = [None] * n
    f_in: list = [np.zeros((force_order[i] + 1,) + q.shape[1:2] + (6,)) for i in range(n)]
    for i in reversed(range(n)):
        L = force_order[i] + 1
        Vi = V[i][: L + 1]
        a = taylor.derivative(Vi)  # local derivative of V (eq. 17) ...
        a[..., 3:] += Vg[i][:L]  # ... plus the base's fictitious -g
        M = model.inertia[i]
        f = a @ M.T + crf(Vi[:L], Vi[:L] @ M.T) + f_in[i]  # eq. 14
        for j in model.children(i):  # rotors carried by link i (eq. 22)
            f[..., :3] += _pad(_rotor_torque(model.rotor_axis[j], model.rotor_inertia[j], Vi, theta[j]), L)
        u[i] = f[..., 2] + model.damping[i] * qdot[:L, :, i]  # eq. 15: u_i = H_i^T f_i (+ d qdot)
        if model.joint_coulomb[i]:  # + C' tanh(qdot / v'), the link-side friction
            u[i] = u[i] + model.joint_coulomb[i] * taylor.tanh(qdot[:L, :, i] / model.joint_stribeck[i])
        if rigid:
            theta[i] = model.reduction[i] * q[:, :, i]
        else:  # eq. 3: theta = N (q + d), d from u = K d + K3 d^3, to the order joint i needs
            o = orders[i] + 1
            d[i] = taylor.cubic_inverse(u[i][:o], model.stiffness[i], model.stiffness_cubic[i])
            theta[i] = model.reduction[i] * (q[:o, :, i] + d[i])
        p = model.parent[i]
        if p >= 0:
            f_p = fixed_force_transpose(model.E[i], model.r[i], rotz_force(rot[i], f))
            f_in[p] += f_p[: force_order[p] + 1]
    return u, theta, d


def _result(model: ChainModel, q: np.ndarray, V: list, u: list, theta: list, d: list,
            rigid: bool) -> InverseDynamicsResult:
    """Motor torques by eq. 32 plus the motor friction, tau = u/N + I (theta_ddot + n . w_dot
    of the carrier) + tau_f(theta_dot), and the Taylor coefficients turned into derivatives."""
    def column(series: list, k: int) -> np.ndarray:
        return np.column_stack([s[k] for s in series]) * math.factorial(k)

    n = model.num_joints
    theta_dot = column(theta, 1)
    friction = motor_friction(model, theta_dot)
    tau = np.empty((q.shape[1], n))
    for j in range(n):
        p = model.parent[j]
        w_dot = 0.0 if p < 0 else V[p][1, :, :3] @ model.rotor_axis[j]
        tau[:, j] = (u[j][0] / model.reduction[j] + model.rotor_inertia[j] * (2.0 * theta[j][2] + w_dot)
                     + friction[:, j])
    u0 = column(u, 0)
    return InverseDynamicsResult(
        tau=tau,
        theta=column(theta, 0),
        theta_dot=theta_dot,
        theta_ddot=column(theta, 2),
        u=u0,
        deflection=np.zeros_like(u0) if rigid else -column(d, 0),
        motor_friction=friction,
        rigid=rigid,
    )
