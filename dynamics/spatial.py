"""Spatial vector algebra in body-fixed coordinates, on Taylor arrays.

Spatial vectors are ``[angular; linear]`` (6 components on the last axis), as in the seed paper
and Featherstone's spatial_v2.  Every link frame has its joint axis along z, so the joint part
of a transform is a rotation about z whose sine and cosine are Taylor arrays; the fixed part
(the paper's offsets inside phi_{i,i-1}) is constant.  ``crf`` is spatial_v2's force cross
product ``v x*``.
"""

from __future__ import annotations

import numpy as np

from .taylor import cross, mul

__all__ = ["rotz_motion", "rotz_force", "fixed_motion", "fixed_force_transpose", "crf"]


def _rotz(c: np.ndarray, s: np.ndarray, w: np.ndarray, sign: float) -> np.ndarray:
    """Rotate the x-y parts of every 3-vector in ``w`` (last axis 3 or 6) by the angle q,
    ``sign=-1`` giving coordinates in the rotated frame (R_z(q)^T w), ``+1`` back (R_z(q) w)."""
    n = min(len(c), len(w))
    xy = w[:n].reshape(w[:n].shape[:-1] + (-1, 3))[..., :2]  # (..., m, 2)
    c, s = c[:n, ..., None, None], s[:n, ..., None, None]
    cx, sx = mul(c, xy), mul(s, xy)
    out = np.array(w[:n].reshape(xy.shape[:-1] + (3,)))
    out[..., 0] = cx[..., 0] - sign * sx[..., 1]
    out[..., 1] = cx[..., 1] + sign * sx[..., 0]
    return out.reshape(w[:n].shape)


def rotz_motion(c: np.ndarray, s: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Coordinates in link frame i of a vector given in its joint frame J_i (rotated by -q_i)."""
    return _rotz(c, s, w, -1.0)


def rotz_force(c: np.ndarray, s: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Coordinates in joint frame J_i of a vector given in link frame i: R_z(q_i) w."""
    return _rotz(c, s, w, +1.0)


def fixed_motion(E: np.ndarray, r: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Constant motion transform parent -> J: ``[E w; E (v - r x w)]``.

    ``E`` (3, 3) maps parent coordinates to J coordinates, ``r`` (3,) is J's origin in the parent
    frame.  Linear in ``m``, so it applies coefficient by coefficient.
    """
    w, v = m[..., :3], m[..., 3:]
    return np.concatenate([w @ E.T, (v - np.cross(r, w)) @ E.T], axis=-1)


def fixed_force_transpose(E: np.ndarray, r: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Force transform J -> parent (the transpose of ``fixed_motion``): ``[E^T n + r x E^T f; E^T f]``."""
    n, lin = f[..., :3] @ E, f[..., 3:] @ E
    return np.concatenate([n + np.cross(r, lin), lin], axis=-1)


def crf(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Force cross product ``v x* f = [w x f_n + v_v x f_f; w x f_f]`` of Taylor arrays."""
    w, lin = v[..., :3], v[..., 3:]
    return np.concatenate(
        [cross(w, f[..., :3]) + cross(lin, f[..., 3:]), cross(w, f[..., 3:])], axis=-1
    )
