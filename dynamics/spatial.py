"""Spatial vector algebra in body-fixed coordinates, on Taylor arrays.

Spatial vectors are ``[angular; linear]`` (6 components on the last axis), as in the seed paper
and Featherstone's spatial_v2.  Every link frame has its joint axis along z, so the joint part
of a transform is a rotation about z, a product with the Taylor array of exp(i q); the fixed part
(the paper's offsets inside phi_{i,i-1}) is constant.  ``crf`` is spatial_v2's force cross
product ``v x*``.
"""

from __future__ import annotations

import numpy as np

from . import taylor
from .taylor import cross

__all__ = ["rotz_motion", "rotz_force", "fixed_motion", "fixed_force_transpose", "crf"]


def _rotz(z: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Multiply the x-y part of every 3-vector in ``w`` (last axis 3 m), read as x + i y, by the
    Taylor array ``z`` (L, T) of a unit complex number: a rotation about z."""
    n = min(len(z), len(w))
    triples = w[:n].reshape(w[:n].shape[:-1] + (-1, 3))
    xy = taylor.mul(z[:n, ..., None], triples[..., 0] + 1j * triples[..., 1])
    out = triples.copy()
    out[..., 0], out[..., 1] = xy.real, xy.imag
    return out.reshape(w[:n].shape)


def rotz_motion(z: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Coordinates in link frame i of vectors given in its joint frame J_i: R_z(q_i)^T w.

    ``z`` is the Taylor array of exp(i q_i); the rotation multiplies x + i y by exp(-i q_i)."""
    return _rotz(np.conj(z), w)


def rotz_force(z: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Coordinates in joint frame J_i of vectors given in link frame i: R_z(q_i) w."""
    return _rotz(z, w)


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
