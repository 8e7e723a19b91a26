"""The outboard sweep of Algorithm 1: link velocities and gravity in link coordinates, eq. 12, 17-21.

In body-fixed coordinates the paper's local derivative (eq. 8) of a vector is the derivative of
its coordinates, so carrying ``V_i`` as a Taylor array to order K gives every local derivative of
eq. 17-21 at once.  Gravity is the paper's accelerated base: the base accelerates by -g, and that
free vector is rotated into every link frame alongside ``V``.
"""

from __future__ import annotations

import numpy as np

from . import taylor
from .model import ChainModel
from .spatial import fixed_motion, rotz_motion

__all__ = ["outboard"]


def outboard(model: ChainModel, q: np.ndarray) -> tuple[list, list, list]:
    """Outboard sweep (eq. 12, 17-21) of the Taylor array ``q`` (K+1, T, N) [rad].

    Returns per link i the Taylor arrays of ``exp(i q_i)`` (K+1, T), of ``V_i`` (K, T, 6) in link
    coordinates [rad/s, m/s], and of the base acceleration -g seen from link i (K, T, 3) [m/s^2].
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
