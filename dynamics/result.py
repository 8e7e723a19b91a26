"""What both implementations of Algorithm 1 share: the result and the argument checks.

``inverse.py`` (the numpy reference) and ``kernel.py`` (the compiled one) validate alike and
return the same ``InverseDynamicsResult``.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from .errors import InputError
from .model import ChainModel

__all__ = ["InverseDynamicsResult", "check_derivatives", "check_orders"]


@dataclass(frozen=True, repr=False)
class InverseDynamicsResult:
    """Per-sample results, each ``(T, N)`` (``(N,)`` for one sample: ``FeedForward``, or
    ``inverse_dynamics`` of a (K+1, N) ``qd``), joint
    order of ``model.joint_names``.

    tau          motor torque at the motor shaft [Nm]
    theta        motor angle at the motor shaft, relative to the carrier link [rad]
    theta_dot    motor velocity [rad/s];  theta_ddot  motor acceleration [rad/s^2]
    u            spring (joint, torque-sensor) torque on the link, u = K d + K3 d^3 with
                 d = theta/N - q [Nm] (``drives.py``)
    deflection   q - theta/N = -d [rad]
    motor_friction  the motor friction b theta_dot + C tanh(theta_dot / v) at the motor shaft,
                 included in tau [Nm] (zero without ``motor_friction`` in the robot YAML)
    """

    tau: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    theta_ddot: np.ndarray
    u: np.ndarray
    deflection: np.ndarray
    motor_friction: np.ndarray
    rigid: bool

    def sample(self, t: int) -> "InverseDynamicsResult":
        """The results of sample ``t`` alone, each (N,)."""
        return replace(self, **{f.name: getattr(self, f.name)[t] for f in fields(self) if f.name != "rigid"})

    def __repr__(self) -> str:
        shape = np.shape(self.tau)
        samples = f"{shape[0]} samples x " if len(shape) == 2 else ""
        return f"InverseDynamicsResult({'rigid' if self.rigid else 'elastic'}, {samples}{shape[-1]} joints)"


def check_derivatives(model: ChainModel, qd, order: int) -> np.ndarray:
    """Validate a derivative array ``qd`` (T, K+1, N), or (K+1, N) for one sample, with K >=
    ``order``; returns it as floats (T, K+1, N)."""
    given = np.asarray(qd, dtype=float)
    qd = given[None] if given.ndim == 2 else given
    n = model.num_joints
    if qd.ndim != 3 or qd.shape[2] != n or qd.shape[0] < 1:
        raise InputError(f"qd must have shape (T, K+1, {n}), or (K+1, {n}) for one sample, for the joints "
                         f"{', '.join(model.joint_names)}; got shape {given.shape}")
    if qd.shape[1] < order + 1:
        raise InputError(f"the model needs derivatives of q up to order {order} "
                         f"(qd.shape[1] >= {order + 1}); got up to order {qd.shape[1] - 1}")
    bad = ~np.isfinite(qd[:, : order + 1])
    if bad.any():
        t, k, j = np.argwhere(bad)[0]
        raise InputError(f"qd contains NaN or inf: sample {t}, derivative {k}, joint '{model.joint_names[j]}'")
    return qd


def check_orders(model: ChainModel, rigid: bool, joint_orders=None) -> np.ndarray:
    """The orders o_j to carry, (N,) ints: zeros for ``rigid``, else the model's or the validated
    ``joint_orders`` (each >= the model's)."""
    if rigid:
        return np.zeros(model.num_joints, dtype=int)
    orders = np.asarray(model.joint_orders if joint_orders is None else joint_orders, dtype=int)
    if orders.shape != (model.num_joints,) or (orders < model.joint_orders).any():
        raise InputError(f"joint_orders must be {model.num_joints} integers >= the model's "
                         f"{model.joint_orders.tolist()}, got {np.asarray(joint_orders).tolist()}")
    return orders
