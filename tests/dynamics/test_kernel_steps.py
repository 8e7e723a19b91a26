"""Each compiled step of ``dynamics/kernel.py`` equals its numpy twin (taylor.py, spatial.py,
kinematics.py, inverse.py) on random Taylor arrays, in the kernel's layout.

The kernel keeps a block of B samples innermost: the reference's Taylor array x (K, B, C) is the
row x[k C B + c B + b].  The steps are called here from Python with B = 5 lanes (in the kernel
they are inlined with B a compile-time constant); the whole kernel is compared with the numpy
reference in ``test_kernel.py``.
"""

from __future__ import annotations

import numpy as np
import pytest

from dynamics import inverse, kernel, spatial, taylor

B, K = 5, 9  # lanes, Taylor coefficients
RNG = np.random.default_rng(2024)


def rows(x: np.ndarray) -> np.ndarray:
    """Reference layout (K, B[, C]) -> the kernel's row x[k C B + c B + b]."""
    x = x if x.ndim == 3 else x[..., None]
    return np.ascontiguousarray(x.transpose(0, 2, 1)).ravel()


def unrows(row: np.ndarray, length: int, components: int = 1) -> np.ndarray:
    x = row[: length * components * B].reshape(length, components, B).transpose(0, 2, 1)
    return x[..., 0] if components == 1 else x


def close(a: np.ndarray, b: np.ndarray, tol: float = 1e-13) -> None:
    assert a.shape == b.shape
    assert np.max(np.abs(a - b)) <= tol * max(np.max(np.abs(b)), 1e-300), np.max(np.abs(a - b))


def series(*shape) -> np.ndarray:
    return RNG.normal(size=(K, B) + shape)


def rotation() -> np.ndarray:
    q, _ = np.linalg.qr(RNG.normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


SIGNED_PERMUTATION = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]])


def perm_of(E: np.ndarray) -> np.ndarray:
    """The kernel's signed-permutation form of E (as ``compiled.CompiledModel`` derives it), or
    -1 for a general rotation."""
    out = np.full(6, -1, dtype=np.int64)
    if np.all((E == 0) | (np.abs(E) == 1)):
        out[:3], out[3:] = np.argmax(E != 0, axis=1), np.argmax(E != 0, axis=0)
    return out


def test_from_derivatives_and_derivative():
    qd = RNG.normal(size=(8, K, 3))
    x = np.empty(K * B)
    kernel._from_derivatives(qd, 2, 4, 1, taylor.factorials(K), x, K, B)  # lane 4 repeats sample 5
    expected = taylor.from_derivatives(qd[[2, 3, 4, 5, 5]])[:, :, 1]
    close(unrows(x, K), expected, 0.0)
    dx = np.empty((K - 1) * B)
    kernel._derivative(x, dx, K - 1, B)
    close(unrows(dx, K - 1), taylor.derivative(expected), 0.0)


def test_expi():
    x = series()
    xdot = rows(taylor.derivative(x))
    zr, zi, acc = np.empty(K * B), np.empty(K * B), np.empty(2 * B)
    kernel._expi(rows(x), xdot, zr, zi, K - 1, B, acc)
    z = taylor.expi(x)[: K - 1]
    close(unrows(zr, K - 1), z.real)
    close(unrows(zi, K - 1), z.imag)


def test_tanh():
    x = series() * 0.8
    x[0, :] = [-30.0, -2.0, 0.0, 0.4, 3.0]
    y, w = np.empty(K * B), np.empty(K * B)
    kernel._tanh(rows(x), y, w, K, B)
    close(unrows(y, K), taylor.tanh(x))


@pytest.mark.parametrize("a, c", [(1.2e4, 3.0e10), (0.2, 1e-3)])
def test_cubic_inverse(a, c):
    u = series() * 20
    x, s, acc = np.empty(K * B), np.empty(K * B), np.empty(2 * B)
    kernel._cubic_inverse(rows(u), a, c, x, s, acc, K, B)
    close(unrows(x, K), taylor.cubic_inverse(u, a, c), 1e-12)


@pytest.mark.parametrize("E", [rotation(), SIGNED_PERMUTATION], ids=["general", "signed permutation"])
def test_fixed_motion(E):
    r, V, g = RNG.normal(size=3), series(6), series(3)
    out = np.empty(K * 9 * B)
    kernel._fixed_motion(E, r, perm_of(E), rows(V), rows(g), out, K, B)
    expected = np.concatenate([spatial.fixed_motion(E, r, V), g @ E.T], axis=-1)
    close(unrows(out, K, 9), expected)


def test_rotz_motion_and_rotz_force():
    q = series()
    z = taylor.expi(q)
    zr, zi = rows(z.real), rows(z.imag)
    w9, qdot = series(9), series()
    V, g = np.empty(K * 6 * B), np.empty(K * 3 * B)
    kernel._rotz_motion(zr, zi, rows(w9), rows(qdot), V, g, K, B)
    moved = spatial.rotz_motion(z, w9)
    moved[..., 2] += qdot
    close(unrows(V, K, 6), moved[..., :6])
    close(unrows(g, K, 3), moved[..., 6:])
    f, out = series(6), np.empty(K * 6 * B)
    kernel._rotz_force(zr, zi, rows(f), out, K, B)
    close(unrows(out, K, 6), spatial.rotz_force(z, f))


def test_inertia_force_and_crf():
    A = RNG.normal(size=(6, 6))
    M = A @ A.T
    V, g = series(6), series(3)
    L = K - 2
    h, f, cr = np.empty(K * 6 * B), np.empty(K * 6 * B), np.empty(K * 6 * B)
    kernel._inertia_force(M, rows(V), rows(g), h, f, L, B)
    a = taylor.derivative(V)[:L]  # the reference's M a (inverse._inboard)
    a[..., 3:] += g[:L]
    close(unrows(f, L, 6), a @ M.T)
    kernel._crf(rows(V), h, cr, L, B)
    close(unrows(cr, L, 6), spatial.crf(V[:L], V[:L] @ M.T))


@pytest.mark.parametrize("theta_len", [4, 7, 9])
def test_rotor_torque(theta_len):
    axis = RNG.normal(size=3)
    axis /= np.linalg.norm(axis)
    V, theta = series(6), series()[:theta_len]
    L = 7
    f = np.zeros(K * 6 * B)
    work = [np.empty(K * B), np.empty(K * B), np.empty(K * 3 * B), np.empty(K * 6 * B)]
    kernel._rotor_torque(axis, 3e-4, rows(V), rows(theta), theta_len, f, L, B, *work)
    expected = np.zeros((L, B, 6))
    expected[..., :3] = inverse._pad(inverse._rotor_torque(axis, 3e-4, V[: L + 1], theta), L)
    close(unrows(f, L, 6), expected)


@pytest.mark.parametrize("coulomb", [0.0, 1.3])
def test_spring_torque(coulomb):
    f, qdot = series(6), series()
    L = K - 1
    u, x, y, w = (np.empty(K * B) for _ in range(4))
    kernel._spring_torque(rows(f), 0.7, coulomb, 0.2, rows(qdot), u, x, y, w, L, B)
    expected = f[:L, :, 2] + 0.7 * qdot[:L] + coulomb * taylor.tanh(qdot[:L] / 0.2)
    close(unrows(u, L), expected)


@pytest.mark.parametrize("cubic", [0.0, 3.0e9])
@pytest.mark.parametrize("rigid", [False, True])
def test_motor_angle(cubic, rigid):
    q, u = series(), series() * 30
    theta, d, s, acc = np.empty(K * B), np.empty(K * B), np.empty(K * B), np.empty(2 * B)
    kernel._motor_angle(160.0, 1.2e4, cubic, rows(q), rows(u), theta, d, s, acc, K, rigid, B)
    expected = 160.0 * (q if rigid else q + taylor.cubic_inverse(u, 1.2e4, cubic))
    close(unrows(theta, K), expected)


@pytest.mark.parametrize("E", [rotation(), SIGNED_PERMUTATION], ids=["general", "signed permutation"])
def test_fixed_force_transpose(E):
    r, f = RNG.normal(size=3), series(6)
    start = series(6)
    out = rows(start).copy()
    kernel._fixed_force_transpose(E, r, perm_of(E), rows(f), out, K, B)
    close(unrows(out, K, 6), start + spatial.fixed_force_transpose(E, r, f))
