"""Helpers shared by the dynamics tests."""

from __future__ import annotations

import numpy as np


def sinusoids(n: int, seed: int, omega: tuple[float, float] = (1.5, 4.0)):
    """q_j(t) = b_j + a_j sin(w_j t + p_j) with its exact derivatives, ``qd(t, K)`` (T, K+1, n);
    the frequencies w_j [rad/s] are drawn from ``omega``."""
    rng = np.random.default_rng(seed)
    a, w = rng.uniform(0.2, 0.6, n), rng.uniform(*omega, n)
    p, b = rng.uniform(0, 2 * np.pi, n), rng.uniform(-0.5, 0.5, n)

    def qd(t, K: int) -> np.ndarray:
        t = np.atleast_1d(t)[:, None, None]
        k = np.arange(K + 1)[None, :, None]
        out = a * w**k * np.sin(w * t + p + k * np.pi / 2)
        out[:, 0] += b
        return out

    return qd
