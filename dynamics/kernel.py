"""The compiled elastic inverse dynamics: Algorithm 1 of ``inverse.py``, compiled with numba.

``_block`` is the driver, read beside ``inverse.reference_inverse_dynamics``: the Taylor arrays
of q, the outboard sweep (``kinematics.outboard``, eq. 12), the inboard sweep tip to base
(``inverse._inboard``, eq. 14-15, 22-25, 3) and the motor torques (``inverse._result``, eq. 32).
Each step is a compiled function named after its numpy twin and tested against it
(``tests/dynamics/test_kernel_steps.py``).  The layout differs: samples in blocks of ``BLOCK``,
the sample axis innermost, so every Cauchy product is a loop over the samples of a block, which
LLVM vectorizes.  No fast-math beyond fused multiply-adds: results do not depend on the block
size or the number of threads, and differ from the numpy reference by rounding only (<= 1e-13
relative, ``tests/dynamics/test_kernel.py``).  Compiled code is cached on disk (numba
``cache=True``): only the first process on a machine compiles (about 20 s).  numba's cache
checks only the file of the function it caches, so every compiled function lives in this file
(and it freezes the global ``taylor.NEWTON_STEPS``).  ``compiled.py`` drives it.
"""

from __future__ import annotations

import math

import numpy as np

from . import native
from .native import njit
from .taylor import NEWTON_STEPS

__all__ = ["BLOCK"]

BLOCK = 64  # samples per block: the length of every vectorized inner loop

_JIT = dict(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})  # FMA only: no reassociation
_u = np.uint64  # unsigned indices: no wraparound test, so the addresses stay affine


# Layout: the B samples of a block are the innermost axis, the component axis folded into it:
# the Taylor array V (K, T, 6) of the reference is, for one block, a row V[k 6B + c B + b].  With
# B a compile-time constant every address in an inner loop differs from the others of its array
# by a constant, so LLVM checks the few arrays of a loop for overlap once and vectorizes it.
# Cauchy products take their terms two at a time (m, m + 1): half the accumulator traffic.
# The steps are inlined into the driver (numba ``inline="always"``), so that B stays a
# compile-time constant in every loop: LLVM sees the code of one function.

_step = njit(inline="always", **_JIT)  # the steps: Taylor arithmetic, outboard, inboard sweep


@_step
def _from_derivatives(qd, t0, nb, j, fact, x, length, B):
    """taylor.from_derivatives of joint j: x[k] = q^(k) / k! for the samples t0 .. t0 + nb - 1;
    lanes past nb repeat the last sample."""
    for k in range(length):
        fk = fact[k]
        for b in range(B):
            x[_u(k * B + b)] = qd[t0 + min(b, nb - 1), k, j] / fk


@_step
def _derivative(x, dx, length, B):
    """taylor.derivative: dx[k] = (k + 1) x[k + 1], k < length."""
    for k in range(length):
        kk = k + 1.0
        for b in range(B):
            dx[_u(k * B + b)] = kk * x[_u((k + 1) * B + b)]


@_step
def _expi(x, xdot, zr, zi, length, B, acc):
    """taylor.expi: z = exp(i x) as (zr, zi) to ``length`` coefficients, from xdot = dx/dt:
    z[m] = i/m sum_{l<m} xdot[l] z[m-1-l].  ``acc`` (2B): the sums."""
    for b in range(B):
        zr[_u(b)], zi[_u(b)] = math.cos(x[_u(b)]), math.sin(x[_u(b)])
    for m in range(1, length):
        for y in range(2 * B):
            acc[_u(y)] = 0.0
        for l in range(0, m - 1, 2):  # terms l and l + 1
            ql, zl = l * B, (m - 1 - l) * B
            for b in range(B):
                a, c = xdot[_u(ql + b)], xdot[_u(ql + B + b)]
                acc[_u(b)] -= a * zi[_u(zl + b)] + c * zi[_u(zl - B + b)]
                acc[_u(B + b)] += a * zr[_u(zl + b)] + c * zr[_u(zl - B + b)]
        if m % 2 == 1:
            ql = (m - 1) * B
            for b in range(B):
                a = xdot[_u(ql + b)]
                acc[_u(b)] -= a * zi[_u(b)]
                acc[_u(B + b)] += a * zr[_u(b)]
        for b in range(B):
            zr[_u(m * B + b)], zi[_u(m * B + b)] = acc[_u(b)] / m, acc[_u(B + b)] / m


@_step
def _tanh(x, y, w, length, B):
    """taylor.tanh: y = tanh x to ``length`` coefficients, from y' = (1 - y^2) x':
    n y[n] = sum_{k<n} (k + 1) x[k + 1] w[n-1-k], w = 1 - y^2 (w[0] = 1 / cosh^2 x[0])."""
    for b in range(B):
        c = math.cosh(x[_u(b)])
        y[_u(b)], w[_u(b)] = math.tanh(x[_u(b)]), 1.0 / (c * c)
    for n in range(1, length):
        o = n * B
        for b in range(B):
            y[_u(o + b)], w[_u(o + b)] = 0.0, 0.0
        for k in range(n):
            kk = k + 1.0
            for b in range(B):
                y[_u(o + b)] += kk * x[_u((k + 1) * B + b)] * w[_u((n - 1 - k) * B + b)]
        for b in range(B):
            y[_u(o + b)] /= n
        for k in range(n + 1):
            for b in range(B):
                w[_u(o + b)] -= y[_u(k * B + b)] * y[_u((n - k) * B + b)]


@_step
def _cubic_inverse(u, a, c, x, s, acc, length, B):
    """taylor.cubic_inverse: x with a x + c x^3 = u to ``length`` coefficients: x[0] by Newton
    (taylor.cubic_root), x[n] = (u[n] - c r[n]) / (a + 3 c x[0]^2); s = x^2; acc: p and r."""
    for b in range(B):
        size = abs(u[_u(b)])
        z = min(size / a, np.cbrt(size / c))
        for _ in range(NEWTON_STEPS):
            z = z - (a * z + c * z**3 - size) / (a + 3.0 * c * z * z)
        x[_u(b)] = math.copysign(z, u[_u(b)])
        s[_u(b)] = x[_u(b)] * x[_u(b)]
    for n in range(1, length):
        o = n * B
        for y in range(2 * B):
            acc[_u(y)] = 0.0
        for k in range(1, n):
            for b in range(B):
                acc[_u(b)] += x[_u(k * B + b)] * x[_u((n - k) * B + b)]
                acc[_u(B + b)] += s[_u(k * B + b)] * x[_u((n - k) * B + b)]
        for b in range(B):
            x[_u(o + b)] = (u[_u(o + b)] - c * (acc[_u(B + b)] + acc[_u(b)] * x[_u(b)])) / (a + 3.0 * c * s[_u(b)])
            s[_u(o + b)] = acc[_u(b)] + 2.0 * x[_u(b)] * x[_u(o + b)]


@_step
def _base(gravity, V, g, length, B):
    """kinematics.outboard's base: at rest (V = 0), accelerated by -g (``gravity``, g[0])."""
    V[: length * 6 * B] = 0.0
    g[: length * 3 * B] = 0.0
    for c in range(3):
        for b in range(B):
            g[_u(c * B + b)] = gravity[c]


@_step
def _fixed_motion(E, r, perm, V, g, w9, length, B):
    """spatial.fixed_motion of the parent's V, E on its g alongside: w9 = [E w; E (v - r x w); E g].
    ``perm``: E as a signed permutation (row c picks column perm[c]), or -1 for a general one."""
    C3, C6, C9 = 3 * B, 6 * B, 9 * B
    if perm[0] >= 0:  # E a signed permutation (exact 0 and +-1): skipping its zeros is exact
        for c in range(3):
            P = perm[c]
            sg = E[c, P]
            A, C = (P + 1) % 3, (P + 2) % 3  # (r x w)_P = r_A w_C - r_C w_A
            ra, rc = r[A], r[C]
            for k in range(length):
                o, og, ow = k * C6, k * C3, k * C9 + c * B
                for b in range(B):
                    w9[_u(ow + b)] = sg * V[_u(o + P * B + b)]
                    w9[_u(ow + C3 + b)] = sg * (V[_u(o + (3 + P) * B + b)]
                                            - (ra * V[_u(o + C * B + b)] - rc * V[_u(o + A * B + b)]))
                    w9[_u(ow + C6 + b)] = sg * g[_u(og + P * B + b)]
    else:
        r0, r1, r2 = r[0], r[1], r[2]
        for c in range(3):  # row c of E
            e0, e1, e2 = E[c, 0], E[c, 1], E[c, 2]
            for k in range(length):
                o, og, ow = k * C6, k * C3, k * C9 + c * B
                for b in range(B):
                    w0, w1, w2 = V[_u(o + b)], V[_u(o + B + b)], V[_u(o + 2 * B + b)]
                    w9[_u(ow + b)] = w0 * e0 + w1 * e1 + w2 * e2
                    w9[_u(ow + C3 + b)] = ((V[_u(o + 3 * B + b)] - (r1 * w2 - r2 * w1)) * e0
                                            + (V[_u(o + 4 * B + b)] - (r2 * w0 - r0 * w2)) * e1
                                            + (V[_u(o + 5 * B + b)] - (r0 * w1 - r1 * w0)) * e2)
                    w9[_u(ow + C6 + b)] = g[_u(og + b)] * e0 + g[_u(og + B + b)] * e1 + g[_u(og + 2 * B + b)] * e2


@_step
def _turn(c, s, cc, ss, w, o, p, B, b):
    """Two terms z[m] (x + i y)[k-m] + z[m+1] (x + i y)[k-m-1] of spatial._rotz's Cauchy product,
    z[m] = c + i s, the x, y of one 3-vector of w at o and p."""
    x, y, X, Y = w[_u(o + b)], w[_u(o + B + b)], w[_u(p + b)], w[_u(p + B + b)]
    return (c * x - s * y) + (cc * X - ss * Y), (c * y + s * x) + (cc * Y + ss * X)


@_step
def _turn1(c, s, w, o, B, b):
    """The last term of such a product (m = k, w at its coefficient 0)."""
    x, y = w[_u(o + b)], w[_u(o + B + b)]
    return c * x - s * y, c * y + s * x


@_step
def _rotz_motion(zr, zi, w9, qdot, V, g, length, B):
    """spatial.rotz_motion of the three vectors of w9 (``_fixed_motion``) into link i's V and g:
    x + i y times exp(-i q_i), a Cauchy product, z unchanged; plus H_i qdot_i (eq. 12)."""
    C3, C6, C9 = 3 * B, 6 * B, 9 * B
    for k in range(length):
        o, og, ow = k * C6, k * C3, k * C9
        for b in range(B):
            V[_u(o + b)], V[_u(o + B + b)], V[_u(o + 3 * B + b)], V[_u(o + 4 * B + b)] = 0.0, 0.0, 0.0, 0.0
            g[_u(og + b)], g[_u(og + B + b)] = 0.0, 0.0
            V[_u(o + 2 * B + b)] = w9[_u(ow + 2 * B + b)] + qdot[_u(k * B + b)]
            V[_u(o + 5 * B + b)] = w9[_u(ow + 5 * B + b)]
            g[_u(og + 2 * B + b)] = w9[_u(ow + 8 * B + b)]
        for m in range(0, k, 2):  # terms m and m + 1
            zm, ol = m * B, (k - m) * C9
            for b in range(B):
                c, sn, cc, ss = zr[_u(zm + b)], -zi[_u(zm + b)], zr[_u(zm + B + b)], -zi[_u(zm + B + b)]
                for e in (0, 3):
                    re, im = _turn(c, sn, cc, ss, w9, ol + e * B, ol - C9 + e * B, B, b)
                    V[_u(o + e * B + b)] += re
                    V[_u(o + (e + 1) * B + b)] += im
                re, im = _turn(c, sn, cc, ss, w9, ol + 6 * B, ol - C9 + 6 * B, B, b)
                g[_u(og + b)] += re
                g[_u(og + B + b)] += im
        if k % 2 == 0:  # the last term, m = k
            for b in range(B):
                c, sn = zr[_u(k * B + b)], -zi[_u(k * B + b)]
                for e in (0, 3):
                    re, im = _turn1(c, sn, w9, e * B, B, b)
                    V[_u(o + e * B + b)] += re
                    V[_u(o + (e + 1) * B + b)] += im
                re, im = _turn1(c, sn, w9, 6 * B, B, b)
                g[_u(og + b)] += re
                g[_u(og + B + b)] += im


@_step
def _inertia_force(M, V, g, h, f, length, B):
    """M a of eq. 14 with a = dV/dt + (0, -g) (eq. 17): the momentum h = M V to length + 1
    coefficients, then f[k] = (k + 1) h[k + 1] + M (0, -g)[k], k < length; row by row of M."""
    C3, C6 = 3 * B, 6 * B
    for c in range(6):
        m0, m1, m2, m3, m4, m5 = M[c, 0], M[c, 1], M[c, 2], M[c, 3], M[c, 4], M[c, 5]
        for k in range(length + 1):
            o = k * C6
            for b in range(B):
                h[_u(o + c * B + b)] = (V[_u(o + b)] * m0 + V[_u(o + B + b)] * m1 + V[_u(o + 2 * B + b)] * m2
                                        + V[_u(o + 3 * B + b)] * m3 + V[_u(o + 4 * B + b)] * m4
                                        + V[_u(o + 5 * B + b)] * m5)
        for k in range(length):
            kk, o, og = k + 1.0, k * C6, k * C3
            for b in range(B):
                f[_u(o + c * B + b)] = kk * h[_u(o + C6 + c * B + b)] + (
                    g[_u(og + b)] * m3 + g[_u(og + B + b)] * m4 + g[_u(og + 2 * B + b)] * m5)


@_step
def _crf(V, h, out, length, B):
    """spatial.crf: out = V x* h = [w x h_n + v x h_f; w x h_f] as Cauchy products, k < length."""
    C6 = 6 * B
    for k in range(length):
        o = k * C6
        for y in range(C6):
            out[_u(o + y)] = 0.0
        for m in range(0, k, 2):  # terms m and m + 1
            om, ol = m * C6, (k - m) * C6
            for b in range(B):
                w0, w1, w2 = V[_u(om + b)], V[_u(om + B + b)], V[_u(om + 2 * B + b)]
                v0, v1, v2 = V[_u(om + 3 * B + b)], V[_u(om + 4 * B + b)], V[_u(om + 5 * B + b)]
                a0, a1, a2 = h[_u(ol + b)], h[_u(ol + B + b)], h[_u(ol + 2 * B + b)]
                b0, b1, b2 = h[_u(ol + 3 * B + b)], h[_u(ol + 4 * B + b)], h[_u(ol + 5 * B + b)]
                W0, W1, W2 = V[_u(om + C6 + b)], V[_u(om + C6 + B + b)], V[_u(om + C6 + 2 * B + b)]
                U0, U1, U2 = V[_u(om + C6 + 3 * B + b)], V[_u(om + C6 + 4 * B + b)], V[_u(om + C6 + 5 * B + b)]
                A0, A1, A2 = h[_u(ol - C6 + b)], h[_u(ol - C6 + B + b)], h[_u(ol - C6 + 2 * B + b)]
                B0, B1, B2 = h[_u(ol - C6 + 3 * B + b)], h[_u(ol - C6 + 4 * B + b)], h[_u(ol - C6 + 5 * B + b)]
                out[_u(o + b)] += ((w1 * a2 - w2 * a1) + (v1 * b2 - v2 * b1)
                                   + ((W1 * A2 - W2 * A1) + (U1 * B2 - U2 * B1)))
                out[_u(o + B + b)] += ((w2 * a0 - w0 * a2) + (v2 * b0 - v0 * b2)
                                       + ((W2 * A0 - W0 * A2) + (U2 * B0 - U0 * B2)))
                out[_u(o + 2 * B + b)] += ((w0 * a1 - w1 * a0) + (v0 * b1 - v1 * b0)
                                           + ((W0 * A1 - W1 * A0) + (U0 * B1 - U1 * B0)))
                out[_u(o + 3 * B + b)] += (w1 * b2 - w2 * b1) + (W1 * B2 - W2 * B1)
                out[_u(o + 4 * B + b)] += (w2 * b0 - w0 * b2) + (W2 * B0 - W0 * B2)
                out[_u(o + 5 * B + b)] += (w0 * b1 - w1 * b0) + (W0 * B1 - W1 * B0)
        if k % 2 == 0:  # the last term, m = k
            for b in range(B):
                w0, w1, w2 = V[_u(o + b)], V[_u(o + B + b)], V[_u(o + 2 * B + b)]
                v0, v1, v2 = V[_u(o + 3 * B + b)], V[_u(o + 4 * B + b)], V[_u(o + 5 * B + b)]
                a0, a1, a2 = h[_u(b)], h[_u(B + b)], h[_u(2 * B + b)]
                b0, b1, b2 = h[_u(3 * B + b)], h[_u(4 * B + b)], h[_u(5 * B + b)]
                out[_u(o + b)] += (w1 * a2 - w2 * a1) + (v1 * b2 - v2 * b1)
                out[_u(o + B + b)] += (w2 * a0 - w0 * a2) + (v2 * b0 - v0 * b2)
                out[_u(o + 2 * B + b)] += (w0 * a1 - w1 * a0) + (v0 * b1 - v1 * b0)
                out[_u(o + 3 * B + b)] += w1 * b2 - w2 * b1
                out[_u(o + 4 * B + b)] += w2 * b0 - w0 * b2
                out[_u(o + 5 * B + b)] += w0 * b1 - w1 * b0


@_step
def _add(f, a, b, length):
    """f = f + a + b, the first ``length`` entries."""
    for y in range(length):
        f[_u(y)] = f[_u(y)] + a[_u(y)] + b[_u(y)]


@_step
def _rotor_torque(axis, inertia, V, theta, theta_len, f, length, B, thd, thdd, wn, tmp):
    """inverse._rotor_torque added to f: I ((w x n) theta_dot + n theta_ddot) (eq. 22), each term
    with every coefficient of its factor of theta, the rest zero; thd, thdd, wn, tmp: work."""
    C3, C6 = 3 * B, 6 * B
    n0, n1, n2 = axis[0], axis[1], axis[2]
    _derivative(theta, thd, theta_len - 1, B)
    _derivative(thd, thdd, theta_len - 2, B)
    for m in range(min(length, theta_len - 1)):  # w x n
        o, ow = m * C6, m * C3
        for b in range(B):
            w0, w1, w2 = V[_u(o + b)], V[_u(o + B + b)], V[_u(o + 2 * B + b)]
            wn[_u(ow + b)], wn[_u(ow + B + b)] = w1 * n2 - w2 * n1, w2 * n0 - w0 * n2
            wn[_u(ow + 2 * B + b)] = w0 * n1 - w1 * n0
    for k in range(length):
        o = k * C6
        for y in range(C3):
            tmp[_u(o + y)] = 0.0
        if k < theta_len - 1:  # (w x n) theta_dot, a Cauchy product
            for m in range(0, k, 2):  # terms m and m + 1
                ow, ol = m * C3, (k - m) * B
                for b in range(B):
                    d, e = thd[_u(ol + b)], thd[_u(ol - B + b)]
                    tmp[_u(o + b)] += wn[_u(ow + b)] * d + wn[_u(ow + C3 + b)] * e
                    tmp[_u(o + B + b)] += wn[_u(ow + B + b)] * d + wn[_u(ow + C3 + B + b)] * e
                    tmp[_u(o + 2 * B + b)] += wn[_u(ow + 2 * B + b)] * d + wn[_u(ow + C3 + 2 * B + b)] * e
            if k % 2 == 0:
                ow = k * C3
                for b in range(B):
                    d = thd[_u(b)]
                    tmp[_u(o + b)] += wn[_u(ow + b)] * d
                    tmp[_u(o + B + b)] += wn[_u(ow + B + b)] * d
                    tmp[_u(o + 2 * B + b)] += wn[_u(ow + 2 * B + b)] * d
        if k < theta_len - 2:  # + n theta_ddot
            for b in range(B):
                d = thdd[_u(k * B + b)]
                f[_u(o + b)] += inertia * (tmp[_u(o + b)] + n0 * d)
                f[_u(o + B + b)] += inertia * (tmp[_u(o + B + b)] + n1 * d)
                f[_u(o + 2 * B + b)] += inertia * (tmp[_u(o + 2 * B + b)] + n2 * d)
        else:
            for y in range(C3):
                f[_u(o + y)] += inertia * (tmp[_u(o + y)] + 0.0)


@_step
def _spring_torque(f, damping, coulomb, stribeck, qdot, u, x, y, w, length, B):
    """u_i = H_i^T f_i + d_i qdot_i (eq. 15) + C'_i tanh(qdot_i / v'_i) (the link-side friction
    of ``drives.py``), k < length; ``x``, ``y``, ``w``: work arrays of ``_tanh``."""
    for k in range(length):
        for b in range(B):
            u[_u(k * B + b)] = f[_u(k * 6 * B + 2 * B + b)] + damping * qdot[_u(k * B + b)]
    if coulomb != 0.0:
        for z in range(length * B):
            x[_u(z)] = qdot[_u(z)] / stribeck
        _tanh(x, y, w, length, B)
        for z in range(length * B):
            u[_u(z)] += coulomb * y[_u(z)]


@_step
def _motor_angle(reduction, stiffness, cubic, q, u, theta, d, s, acc, length, rigid, B):
    """theta_i = N (q + d) (eq. 3), u = K d + K3 d^3 (d = u / K for K3 = 0, else ``_cubic_inverse``
    into d), or N q for the rigid variant, to ``length`` coefficients."""
    if rigid:
        for y in range(length * B):
            theta[_u(y)] = reduction * q[_u(y)]
    elif cubic == 0.0:
        for y in range(length * B):
            theta[_u(y)] = reduction * (q[_u(y)] + u[_u(y)] / stiffness)
    else:
        _cubic_inverse(u, stiffness, cubic, d, s, acc, length, B)
        for y in range(length * B):
            theta[_u(y)] = reduction * (q[_u(y)] + d[_u(y)])


@_step
def _rotz_force(zr, zi, f, out, length, B):
    """spatial.rotz_force: out = R_z(q_i) f (x + i y times exp(i q_i), a Cauchy product), k < length."""
    C6 = 6 * B
    for k in range(length):
        o = k * C6
        for b in range(B):
            out[_u(o + b)], out[_u(o + B + b)], out[_u(o + 3 * B + b)], out[_u(o + 4 * B + b)] = 0.0, 0.0, 0.0, 0.0
            out[_u(o + 2 * B + b)], out[_u(o + 5 * B + b)] = f[_u(o + 2 * B + b)], f[_u(o + 5 * B + b)]
        for m in range(0, k, 2):  # terms m and m + 1
            zm, ol = m * B, (k - m) * C6
            for b in range(B):
                c, sn, cc, ss = zr[_u(zm + b)], zi[_u(zm + b)], zr[_u(zm + B + b)], zi[_u(zm + B + b)]
                for e in (0, 3):
                    re, im = _turn(c, sn, cc, ss, f, ol + e * B, ol - C6 + e * B, B, b)
                    out[_u(o + e * B + b)] += re
                    out[_u(o + (e + 1) * B + b)] += im
        if k % 2 == 0:  # the last term, m = k
            for b in range(B):
                for e in (0, 3):
                    re, im = _turn1(zr[_u(k * B + b)], zi[_u(k * B + b)], f, e * B, B, b)
                    out[_u(o + e * B + b)] += re
                    out[_u(o + (e + 1) * B + b)] += im


@_step
def _fixed_force_transpose(E, r, perm, f, out, length, B):
    """spatial.fixed_force_transpose added to out: [E^T n + r x E^T f; E^T f], k < length."""
    C6, (r0, r1, r2) = 6 * B, (r[0], r[1], r[2])
    if perm[0] >= 0:  # E^T of a signed permutation: component d is s x_c for perm[c] = d
        Q0, Q1, Q2 = perm[3], perm[4], perm[5]
        s0, s1, s2 = E[Q0, 0], E[Q1, 1], E[Q2, 2]
        for k in range(length):
            o = k * C6
            for b in range(B):
                l0, l1 = s0 * f[_u(o + (3 + Q0) * B + b)], s1 * f[_u(o + (3 + Q1) * B + b)]
                l2 = s2 * f[_u(o + (3 + Q2) * B + b)]
                out[_u(o + b)] += s0 * f[_u(o + Q0 * B + b)] + (r1 * l2 - r2 * l1)
                out[_u(o + B + b)] += s1 * f[_u(o + Q1 * B + b)] + (r2 * l0 - r0 * l2)
                out[_u(o + 2 * B + b)] += s2 * f[_u(o + Q2 * B + b)] + (r0 * l1 - r1 * l0)
                out[_u(o + 3 * B + b)] += l0
                out[_u(o + 4 * B + b)] += l1
                out[_u(o + 5 * B + b)] += l2
    else:
        e00, e01, e02, e10, e11, e12 = E[0, 0], E[0, 1], E[0, 2], E[1, 0], E[1, 1], E[1, 2]
        e20, e21, e22 = E[2, 0], E[2, 1], E[2, 2]
        for k in range(length):
            o = k * C6
            for b in range(B):
                a0, a1, a2 = f[_u(o + b)], f[_u(o + B + b)], f[_u(o + 2 * B + b)]
                b0, b1, b2 = f[_u(o + 3 * B + b)], f[_u(o + 4 * B + b)], f[_u(o + 5 * B + b)]
                l0, l1 = b0 * e00 + b1 * e10 + b2 * e20, b0 * e01 + b1 * e11 + b2 * e21
                l2 = b0 * e02 + b1 * e12 + b2 * e22
                out[_u(o + b)] += (a0 * e00 + a1 * e10 + a2 * e20) + (r1 * l2 - r2 * l1)
                out[_u(o + B + b)] += (a0 * e01 + a1 * e11 + a2 * e21) + (r2 * l0 - r0 * l2)
                out[_u(o + 2 * B + b)] += (a0 * e02 + a1 * e12 + a2 * e22) + (r0 * l1 - r1 * l0)
                out[_u(o + 3 * B + b)] += l0
                out[_u(o + 4 * B + b)] += l1
                out[_u(o + 5 * B + b)] += l2


@_step
def _result(t0, nb, B, parent, axis, reduction, rotor_inertia, stiffness, cubic, viscous, coulomb, stribeck,
            rigid, V, theta, u, d, out):
    """inverse._result for the nb stored lanes: tau = u/N + I (theta_ddot + n . w_dot of the
    carrier) (eq. 32) + b theta_dot + C tanh(theta_dot / v), and the derivatives."""
    C6 = 6 * B
    for j in range(parent.shape[0]):
        p = parent[j] + 1
        n0, n1, n2 = axis[j, 0], axis[j, 1], axis[j, 2]
        Nj, Ij, Kj, bj, cj, vj = reduction[j], rotor_inertia[j], stiffness[j], viscous[j], coulomb[j], stribeck[j]
        Vp, th, uj, dj = V[p], theta[j], u[j], d[j]
        for b in range(nb):
            w_dot = Vp[_u(C6 + b)] * n0 + Vp[_u(C6 + B + b)] * n1 + Vp[_u(C6 + 2 * B + b)] * n2
            t = t0 + b
            out[0, t, j] = uj[_u(b)] / Nj + Ij * (2.0 * th[_u(2 * B + b)] + w_dot)
            out[1, t, j] = th[_u(b)]
            out[2, t, j] = th[_u(B + b)]
            out[3, t, j] = th[_u(2 * B + b)] * 2.0
            out[4, t, j] = uj[_u(b)]
            out[5, t, j] = 0.0 if rigid else (-uj[_u(b)] / Kj if cubic[j] == 0.0 else -dj[_u(b)])
            out[6, t, j] = 0.0
        if bj != 0.0 or cj != 0.0:  # the motor friction (drives.motor_friction)
            for b in range(nb):
                th1, t = th[_u(B + b)], t0 + b
                out[6, t, j] = bj * th1 + (cj * math.tanh(th1 / vj) if cj != 0.0 else 0.0)
                out[0, t, j] += out[6, t, j]


@njit(**_JIT)  # the driver: Algorithm 1 on one block
def _block(qd, t0, nb, B, model, work, out):
    """Algorithm 1 for the samples t0 .. t0 + nb - 1 of ``qd`` (T, K+1, N) into ``out`` (7, T, N):
    tau, theta, theta_dot, theta_ddot, u, deflection, motor_friction.  Loops over samples run
    over the B lanes (B a compile-time constant); lanes past nb repeat the last sample and are
    not stored.  ``model``: ``CompiledModel.arguments``; ``work``: ``_work``."""
    native.literally(B)  # compiled per block length: B = 1 is scalar code, B = BLOCK vectorized
    order, rigid, parent, child_ptr, child_idx, th_len, f_len, E, r, M, axis, drives, grav, fact, perm = model
    red, stiff, rin, damp, cubic = drives[0], drives[1], drives[2], drives[3], drives[4]  # compiled.DRIVE_ROWS
    m_visc, m_coul, m_strb, j_coul, j_strb = drives[5], drives[6], drives[7], drives[8], drives[9]
    (q, qdot, zr, zi, V, Vg, w9, fin, f, h, cr, ft, th, u, wn, thd, thdd, acc, d) = work
    n, C6 = parent.shape[0], 6 * B
    for j in range(n):  # Taylor arrays of q and qdot
        _from_derivatives(qd, t0, nb, j, fact, q[j], order + 1, B)
        _derivative(q[j], qdot[j], order, B)
    # outboard sweep (kinematics.outboard): V_i = phi_{i,p} V_p + H_i qdot_i (eq. 12), -g alongside
    _base(grav, V[0], Vg[0], order, B)
    for i in range(n):
        p = parent[i] + 1
        _expi(q[i], qdot[i], zr[i], zi[i], order, B, acc)
        _fixed_motion(E[i], r[i], perm[i], V[p], Vg[p], w9, order, B)
        _rotz_motion(zr[i], zi[i], w9, qdot[i], V[i + 1], Vg[i + 1], order, B)
    # inboard sweep (inverse._inboard), tip to base
    for i in range(n):
        for z in range(f_len[i] * C6):
            fin[i, _u(z)] = 0.0
    for i in range(n - 1, -1, -1):
        s, L = i + 1, f_len[i]
        _inertia_force(M[i], V[s], Vg[s], h, f, L, B)  # f_i = M a  (eq. 14)
        _crf(V[s], h, cr, L, B)  # + V x* M V
        _add(f, cr, fin[i], L * C6)  # + phi^T f_i+1
        for c in range(child_ptr[i], child_ptr[i + 1]):  # + the rotors carried (eq. 22)
            j = child_idx[c]
            _rotor_torque(axis[j], rin[j], V[s], th[j], th_len[j], f, L, B, thd, thdd, wn, cr)
        _spring_torque(f, damp[i], j_coul[i], j_strb[i], qdot[i], u[i], thd, thdd, wn, L, B)  # eq. 15
        _motor_angle(red[i], stiff[i], cubic[i], q[i], u[i], th[i], d[i], thd, acc, th_len[i], rigid, B)  # eq. 3
        pi = parent[i]
        if pi >= 0:  # f_i to the parent, to the parent's order
            _rotz_force(zr[i], zi[i], f, ft, f_len[pi], B)
            _fixed_force_transpose(E[i], r[i], perm[i], ft, fin[pi], f_len[pi], B)
    _result(t0, nb, B, parent, axis, red, rin, stiff, cubic, m_visc, m_coul, m_strb, rigid, V, th, u, d, out)  # eq. 32


@njit(**_JIT)
def _work(n, order, Lmax, TLmax, B):
    """The work arrays of one block of B samples, in the layout of ``_block``."""
    K1, KV = order + 1, order
    return (np.empty((n, K1 * B)), np.empty((n, KV * B)), np.empty((n, KV * B)), np.empty((n, KV * B)),
            np.empty((n + 1, KV * 6 * B)), np.empty((n + 1, KV * 3 * B)), np.empty(KV * 9 * B),
            np.empty((n, Lmax * 6 * B)), np.empty(Lmax * 6 * B), np.empty((Lmax + 1) * 6 * B),
            np.empty(Lmax * 6 * B), np.empty(Lmax * 6 * B), np.empty((n, TLmax * B)),
            np.empty((n, Lmax * B)), np.empty(Lmax * 3 * B), np.empty(TLmax * B), np.empty(TLmax * B),
            np.empty(2 * B), np.empty((n, TLmax * B)))


@njit(**_JIT)
def _singles(qd, start, stop, model, work1, out):
    """Samples [start, stop) one at a time (B = 1)."""
    for t0 in range(start, stop):
        _block(qd, t0, 1, 1, model, work1, out)


@njit(**_JIT)
def _one(qd, model, Lmax, TLmax):
    """One sample qd (K+1, N) -> (finite, results (7, N)): the online call of ``FeedForward`` in
    one compiled step (the finiteness check, the work arrays and the B = 1 kernel); nothing is
    computed when qd holds NaN or inf."""
    order = model[0]
    K1, n = order + 1, qd.shape[1]
    sample = np.empty((1, K1, n))
    for k in range(K1):
        for j in range(n):
            if not np.isfinite(qd[k, j]):
                return False, np.zeros((7, n))
            sample[0, k, j] = qd[k, j]
    out = np.empty((7, 1, n))
    _block(sample, 0, 1, 1, model, _work(n, order, Lmax, TLmax, 1), out)
    return True, out[:, 0]


@njit(**_JIT)
def _serial(qd, start, split, stop, model, work, work1, out):
    """Samples [start, split) in blocks of BLOCK (the last one padded) with the work arrays
    ``work``, samples [split, stop) one at a time with ``work1``.  Releases the GIL, so that
    threads can run disjoint ranges at once."""
    for t0 in range(start, split, BLOCK):
        _block(qd, t0, min(BLOCK, split - t0), BLOCK, model, work, out)
    _singles(qd, split, stop, model, work1, out)
