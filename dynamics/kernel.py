"""The compiled elastic inverse dynamics: Algorithm 1 of ``inverse.py``, compiled with numba.

The same algorithm as the numpy reference ``inverse.py`` (which stays the readable version, with
the equation numbers): the outboard sweep carries V_i (eq. 12) and the base's -g as Taylor
arrays, exp(i q_i) by its recurrence, rotations about z as (real, imaginary) pairs multiplied by
that Taylor array; the inboard sweep forms f_i (eq. 14, 22-25) with the rotor terms of the
carried joints, u_i = H^T f_i + d_i qdot_i, theta_i by eq. 3 to the order o_i + 1 each joint
needs, and the motor torques by eq. 32; trees through the parent array.  What changes is the
layout: samples are processed in blocks of ``BLOCK``, the sample axis is the innermost
(contiguous) one, and every Cauchy product is a loop over the samples of a block, which LLVM
vectorizes.  No fast-math beyond fused multiply-adds (no reassociation): each sample sees the
same IEEE operations in every block and on every thread, so results do not depend on the block
size or the number of threads; they differ from the numpy reference only by rounding (order of
summation, fused multiply-adds: <= 1e-13 relative, ``tests/dynamics/test_kernel.py``).
Compiled code is cached on disk (numba ``cache=True``, in ``dynamics/__pycache__``), so only the
first process on a machine compiles (about 20 s); later processes load it in about 0.2 s.
The driver (flat model arrays, threads, ``FeedForward``) is ``compiled.py``.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import njit

__all__ = ["BLOCK"]

BLOCK = 64  # samples per block: the length of every vectorized inner loop

_JIT = dict(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})  # FMA only: no reassociation
_u = np.uint64  # unsigned indices: no wraparound test, so the addresses stay affine


# ---------------------------------------------------------------------------------------------
# the compiled sweeps over one block of samples
#
# Layout: the B samples of a block are the innermost axis, and the component axis is folded
# into it: the Taylor array of a spatial vector V (K, T, 6) of the reference is, for one block,
# a row V[k * 6B + c * B + b].  With B a compile-time constant every address in an inner loop
# differs from the others of its array by a constant, so LLVM can check the few arrays of a loop
# for overlap once and vectorize it.  Cauchy products take their terms two at a time (m, m + 1),
# which halves the loads and stores of the accumulators.
# ---------------------------------------------------------------------------------------------


@njit(**_JIT)
def _block(qd, t0, nb, B, model, work, out):
    """Algorithm 1 for the samples t0 .. t0 + nb - 1 of ``qd`` (T, K+1, N); results into ``out``
    (6, T, N): tau, theta, theta_dot, theta_ddot, u, deflection.  Every loop over the samples
    runs over the B (a compile-time constant) lanes of the block; lanes past nb repeat the last
    sample and are not stored.  ``model``: ``CompiledModel.arguments``; ``work``: ``_work``.
    """
    numba.literally(B)  # compiled per block length: B = 1 is scalar code, B = BLOCK vectorized
    (order, rigid, parent, child_ptr, child_idx, th_len, f_len, E, r, M, axis, red, stiff, rin,
     damp, grav, fact, perm) = model
    # rows per link or coefficient: q, qdot, exp(i q) [k B + b]; V [k 6B + c B + b]; the base's
    # -g in link coordinates Vg [k 3B + c B + b]; f_i+1 passed inwards fin; theta th [k B + b]
    (q, qdot, zr, zi, V, Vg, w9, fin, f, h, cr, ft, th, u, wn, thd, thdd, acc) = work
    n = parent.shape[0]
    K1 = order + 1
    KV = order
    C3, C6, C9 = 3 * B, 6 * B, 9 * B

    # Taylor arrays of q and qdot (taylor.from_derivatives, taylor.derivative)
    for j in range(n):
        for k in range(K1):
            fk = fact[k]
            for b in range(B):
                q[j, _u(k * B + b)] = qd[t0 + min(b, nb - 1), k, j] / fk
        for k in range(KV):
            kk = k + 1.0
            for b in range(B):
                qdot[j, _u(k * B + b)] = kk * q[j, _u((k + 1) * B + b)]

    # the base: at rest, accelerated by -g (kinematics.outboard)
    for x in range(KV * C6):
        V[0, _u(x)] = 0.0
    for x in range(KV * C3):
        Vg[0, _u(x)] = 0.0
    for c in range(3):
        for b in range(B):
            Vg[0, _u(c * B + b)] = grav[c]

    # ---- outboard sweep (eq. 12, 17-21) ----
    for i in range(n):
        s = i + 1
        p = parent[i] + 1
        # exp(i q_i): z[m] = i/m sum_{l<m} qdot[l] z[m-1-l] (taylor.expi); its last coefficient,
        # z[K], is never used
        for b in range(B):
            zr[i, _u(b)] = math.cos(q[i, _u(b)])
            zi[i, _u(b)] = math.sin(q[i, _u(b)])
        for m in range(1, KV):  # the sums in acc [re B + b, im B + b], apart from z
            for x in range(2 * B):
                acc[_u(x)] = 0.0
            for l in range(0, m - 1, 2):
                ql, zl = l * B, (m - 1 - l) * B
                for b in range(B):
                    x, y = qdot[i, _u(ql + b)], qdot[i, _u(ql + B + b)]
                    acc[_u(b)] -= x * zi[i, _u(zl + b)] + y * zi[i, _u(zl - B + b)]
                    acc[_u(B + b)] += x * zr[i, _u(zl + b)] + y * zr[i, _u(zl - B + b)]
            if m % 2 == 1:
                ql = (m - 1) * B
                for b in range(B):
                    x = qdot[i, _u(ql + b)]
                    acc[_u(b)] -= x * zi[i, _u(b)]
                    acc[_u(B + b)] += x * zr[i, _u(b)]
            o = m * B
            for b in range(B):
                zr[i, _u(o + b)] = acc[_u(b)] / m
                zi[i, _u(o + b)] = acc[_u(B + b)] / m
        # fixed part of phi (spatial.fixed_motion) on V_p, and E on the parent's gravity vector,
        # into w9 [k 9B + c B + b]: E w, E (v - r x w), E g
        r0, r1, r2 = r[i, 0], r[i, 1], r[i, 2]
        if perm[i, 0] >= 0:  # E a signed permutation (exact 0 and +-1): row c picks column P
            for c in range(3):
                P = perm[i, c]
                sg = E[i, c, P]
                A, C = (P + 1) % 3, (P + 2) % 3  # (r x w)_P = r_A w_C - r_C w_A
                ra, rc = r[i, A], r[i, C]
                for k in range(KV):
                    o, og, ow = k * C6, k * C3, k * C9 + c * B
                    for b in range(B):
                        w9[_u(ow + b)] = sg * V[p, _u(o + P * B + b)]
                        w9[_u(ow + C3 + b)] = sg * (V[p, _u(o + (3 + P) * B + b)]
                                                - (ra * V[p, _u(o + C * B + b)] - rc * V[p, _u(o + A * B + b)]))
                        w9[_u(ow + C6 + b)] = sg * Vg[p, _u(og + P * B + b)]
        else:
            e00, e01, e02 = E[i, 0, 0], E[i, 0, 1], E[i, 0, 2]
            e10, e11, e12 = E[i, 1, 0], E[i, 1, 1], E[i, 1, 2]
            e20, e21, e22 = E[i, 2, 0], E[i, 2, 1], E[i, 2, 2]
            for k in range(KV):
                o, og, ow = k * C6, k * C3, k * C9
                for b in range(B):
                    w0, w1, w2 = V[p, _u(o + b)], V[p, _u(o + B + b)], V[p, _u(o + 2 * B + b)]
                    v0 = V[p, _u(o + 3 * B + b)] - (r1 * w2 - r2 * w1)
                    v1 = V[p, _u(o + 4 * B + b)] - (r2 * w0 - r0 * w2)
                    v2 = V[p, _u(o + 5 * B + b)] - (r0 * w1 - r1 * w0)
                    g0, g1, g2 = Vg[p, _u(og + b)], Vg[p, _u(og + B + b)], Vg[p, _u(og + 2 * B + b)]
                    w9[_u(ow + b)] = w0 * e00 + w1 * e01 + w2 * e02
                    w9[_u(ow + B + b)] = w0 * e10 + w1 * e11 + w2 * e12
                    w9[_u(ow + 2 * B + b)] = w0 * e20 + w1 * e21 + w2 * e22
                    w9[_u(ow + 3 * B + b)] = v0 * e00 + v1 * e01 + v2 * e02
                    w9[_u(ow + 4 * B + b)] = v0 * e10 + v1 * e11 + v2 * e12
                    w9[_u(ow + 5 * B + b)] = v0 * e20 + v1 * e21 + v2 * e22
                    w9[_u(ow + 6 * B + b)] = g0 * e00 + g1 * e01 + g2 * e02
                    w9[_u(ow + 7 * B + b)] = g0 * e10 + g1 * e11 + g2 * e12
                    w9[_u(ow + 8 * B + b)] = g0 * e20 + g1 * e21 + g2 * e22
        # joint part: x + i y times exp(-i q_i), a Cauchy product (spatial.rotz_motion); the z
        # components are unchanged, plus H_i qdot_i
        for k in range(KV):
            o, og = k * C6, k * C3
            for b in range(B):
                V[s, _u(o + b)] = 0.0
                V[s, _u(o + B + b)] = 0.0
                V[s, _u(o + 3 * B + b)] = 0.0
                V[s, _u(o + 4 * B + b)] = 0.0
                Vg[s, _u(og + b)] = 0.0
                Vg[s, _u(og + B + b)] = 0.0
            for m in range(0, k, 2):  # terms m and m + 1
                zm, ow = m * B, (k - m) * C9
                for b in range(B):
                    c, sn, cc, ss = zr[i, _u(zm + b)], zi[i, _u(zm + b)], zr[i, _u(zm + B + b)], zi[i, _u(zm + B + b)]
                    x0, y0, X0, Y0 = w9[_u(ow + b)], w9[_u(ow + B + b)], w9[_u(ow - C9 + b)], w9[_u(ow - C9 + B + b)]
                    x1, y1 = w9[_u(ow + 3 * B + b)], w9[_u(ow + 4 * B + b)]
                    X1, Y1 = w9[_u(ow - C9 + 3 * B + b)], w9[_u(ow - C9 + 4 * B + b)]
                    x2, y2 = w9[_u(ow + 6 * B + b)], w9[_u(ow + 7 * B + b)]
                    X2, Y2 = w9[_u(ow - C9 + 6 * B + b)], w9[_u(ow - C9 + 7 * B + b)]
                    V[s, _u(o + b)] += (c * x0 + sn * y0) + (cc * X0 + ss * Y0)
                    V[s, _u(o + B + b)] += (c * y0 - sn * x0) + (cc * Y0 - ss * X0)
                    V[s, _u(o + 3 * B + b)] += (c * x1 + sn * y1) + (cc * X1 + ss * Y1)
                    V[s, _u(o + 4 * B + b)] += (c * y1 - sn * x1) + (cc * Y1 - ss * X1)
                    Vg[s, _u(og + b)] += (c * x2 + sn * y2) + (cc * X2 + ss * Y2)
                    Vg[s, _u(og + B + b)] += (c * y2 - sn * x2) + (cc * Y2 - ss * X2)
            if k % 2 == 0:  # the last term, m = k
                zm = k * B
                for b in range(B):
                    c, sn = zr[i, _u(zm + b)], zi[i, _u(zm + b)]
                    x0, y0 = w9[_u(b)], w9[_u(B + b)]
                    x1, y1 = w9[_u(3 * B + b)], w9[_u(4 * B + b)]
                    x2, y2 = w9[_u(6 * B + b)], w9[_u(7 * B + b)]
                    V[s, _u(o + b)] += c * x0 + sn * y0
                    V[s, _u(o + B + b)] += c * y0 - sn * x0
                    V[s, _u(o + 3 * B + b)] += c * x1 + sn * y1
                    V[s, _u(o + 4 * B + b)] += c * y1 - sn * x1
                    Vg[s, _u(og + b)] += c * x2 + sn * y2
                    Vg[s, _u(og + B + b)] += c * y2 - sn * x2
            ow = k * C9
            for b in range(B):
                V[s, _u(o + 2 * B + b)] = w9[_u(ow + 2 * B + b)] + qdot[i, _u(k * B + b)]
                V[s, _u(o + 5 * B + b)] = w9[_u(ow + 5 * B + b)]
                Vg[s, _u(og + 2 * B + b)] = w9[_u(ow + 8 * B + b)]

    # ---- inboard sweep (eq. 14-15, 22-25, 3) ----
    for i in range(n):
        for x in range(f_len[i] * C6):
            fin[i, _u(x)] = 0.0
    for i in range(n - 1, -1, -1):
        s = i + 1
        L = f_len[i]
        # momentum h = M V, one coefficient more than f needs, and f = M a with
        # a = dV/dt + (0, -g) (eq. 14, 17): M a[k] = (k + 1) h[k + 1] + M (0, -g)[k]
        m00, m01, m02, m03, m04, m05 = M[i, 0, 0], M[i, 0, 1], M[i, 0, 2], M[i, 0, 3], M[i, 0, 4], M[i, 0, 5]
        m10, m11, m12, m13, m14, m15 = M[i, 1, 0], M[i, 1, 1], M[i, 1, 2], M[i, 1, 3], M[i, 1, 4], M[i, 1, 5]
        m20, m21, m22, m23, m24, m25 = M[i, 2, 0], M[i, 2, 1], M[i, 2, 2], M[i, 2, 3], M[i, 2, 4], M[i, 2, 5]
        m30, m31, m32, m33, m34, m35 = M[i, 3, 0], M[i, 3, 1], M[i, 3, 2], M[i, 3, 3], M[i, 3, 4], M[i, 3, 5]
        m40, m41, m42, m43, m44, m45 = M[i, 4, 0], M[i, 4, 1], M[i, 4, 2], M[i, 4, 3], M[i, 4, 4], M[i, 4, 5]
        m50, m51, m52, m53, m54, m55 = M[i, 5, 0], M[i, 5, 1], M[i, 5, 2], M[i, 5, 3], M[i, 5, 4], M[i, 5, 5]
        for k in range(L + 1):
            o = k * C6
            for b in range(B):
                v0, v1, v2 = V[s, _u(o + b)], V[s, _u(o + B + b)], V[s, _u(o + 2 * B + b)]
                v3, v4, v5 = V[s, _u(o + 3 * B + b)], V[s, _u(o + 4 * B + b)], V[s, _u(o + 5 * B + b)]
                h[_u(o + b)] = v0 * m00 + v1 * m01 + v2 * m02 + v3 * m03 + v4 * m04 + v5 * m05
                h[_u(o + B + b)] = v0 * m10 + v1 * m11 + v2 * m12 + v3 * m13 + v4 * m14 + v5 * m15
                h[_u(o + 2 * B + b)] = v0 * m20 + v1 * m21 + v2 * m22 + v3 * m23 + v4 * m24 + v5 * m25
                h[_u(o + 3 * B + b)] = v0 * m30 + v1 * m31 + v2 * m32 + v3 * m33 + v4 * m34 + v5 * m35
                h[_u(o + 4 * B + b)] = v0 * m40 + v1 * m41 + v2 * m42 + v3 * m43 + v4 * m44 + v5 * m45
                h[_u(o + 5 * B + b)] = v0 * m50 + v1 * m51 + v2 * m52 + v3 * m53 + v4 * m54 + v5 * m55
        for k in range(L):
            kk = k + 1.0
            o, og = k * C6, k * C3
            for b in range(B):
                g0, g1, g2 = Vg[s, _u(og + b)], Vg[s, _u(og + B + b)], Vg[s, _u(og + 2 * B + b)]
                f[_u(o + b)] = kk * h[_u(o + C6 + b)] + (g0 * m03 + g1 * m04 + g2 * m05)
                f[_u(o + B + b)] = kk * h[_u(o + C6 + B + b)] + (g0 * m13 + g1 * m14 + g2 * m15)
                f[_u(o + 2 * B + b)] = kk * h[_u(o + C6 + 2 * B + b)] + (g0 * m23 + g1 * m24 + g2 * m25)
                f[_u(o + 3 * B + b)] = kk * h[_u(o + C6 + 3 * B + b)] + (g0 * m33 + g1 * m34 + g2 * m35)
                f[_u(o + 4 * B + b)] = kk * h[_u(o + C6 + 4 * B + b)] + (g0 * m43 + g1 * m44 + g2 * m45)
                f[_u(o + 5 * B + b)] = kk * h[_u(o + C6 + 5 * B + b)] + (g0 * m53 + g1 * m54 + g2 * m55)
        # + V x* (M V) as Cauchy products (spatial.crf) + f_i+1 from outboard
        for k in range(L):
            o = k * C6
            for x in range(C6):
                cr[_u(o + x)] = 0.0
            for m in range(0, k, 2):  # terms m and m + 1
                om, ol = m * C6, (k - m) * C6
                for b in range(B):
                    w0, w1, w2 = V[s, _u(om + b)], V[s, _u(om + B + b)], V[s, _u(om + 2 * B + b)]
                    v0, v1, v2 = V[s, _u(om + 3 * B + b)], V[s, _u(om + 4 * B + b)], V[s, _u(om + 5 * B + b)]
                    a0, a1, a2 = h[_u(ol + b)], h[_u(ol + B + b)], h[_u(ol + 2 * B + b)]
                    b0, b1, b2 = h[_u(ol + 3 * B + b)], h[_u(ol + 4 * B + b)], h[_u(ol + 5 * B + b)]
                    W0, W1, W2 = V[s, _u(om + C6 + b)], V[s, _u(om + C6 + B + b)], V[s, _u(om + C6 + 2 * B + b)]
                    U0, U1, U2 = V[s, _u(om + C6 + 3 * B + b)], V[s, _u(om + C6 + 4 * B + b)], V[s, _u(om + C6 + 5 * B + b)]
                    A0, A1, A2 = h[_u(ol - C6 + b)], h[_u(ol - C6 + B + b)], h[_u(ol - C6 + 2 * B + b)]
                    B0, B1, B2 = h[_u(ol - C6 + 3 * B + b)], h[_u(ol - C6 + 4 * B + b)], h[_u(ol - C6 + 5 * B + b)]
                    cr[_u(o + b)] += ((w1 * a2 - w2 * a1) + (v1 * b2 - v2 * b1)
                                  + ((W1 * A2 - W2 * A1) + (U1 * B2 - U2 * B1)))
                    cr[_u(o + B + b)] += ((w2 * a0 - w0 * a2) + (v2 * b0 - v0 * b2)
                                      + ((W2 * A0 - W0 * A2) + (U2 * B0 - U0 * B2)))
                    cr[_u(o + 2 * B + b)] += ((w0 * a1 - w1 * a0) + (v0 * b1 - v1 * b0)
                                          + ((W0 * A1 - W1 * A0) + (U0 * B1 - U1 * B0)))
                    cr[_u(o + 3 * B + b)] += (w1 * b2 - w2 * b1) + (W1 * B2 - W2 * B1)
                    cr[_u(o + 4 * B + b)] += (w2 * b0 - w0 * b2) + (W2 * B0 - W0 * B2)
                    cr[_u(o + 5 * B + b)] += (w0 * b1 - w1 * b0) + (W0 * B1 - W1 * B0)
            if k % 2 == 0:  # the last term, m = k
                for b in range(B):
                    w0, w1, w2 = V[s, _u(o + b)], V[s, _u(o + B + b)], V[s, _u(o + 2 * B + b)]
                    v0, v1, v2 = V[s, _u(o + 3 * B + b)], V[s, _u(o + 4 * B + b)], V[s, _u(o + 5 * B + b)]
                    a0, a1, a2 = h[_u(b)], h[_u(B + b)], h[_u(2 * B + b)]
                    b0, b1, b2 = h[_u(3 * B + b)], h[_u(4 * B + b)], h[_u(5 * B + b)]
                    cr[_u(o + b)] += (w1 * a2 - w2 * a1) + (v1 * b2 - v2 * b1)
                    cr[_u(o + B + b)] += (w2 * a0 - w0 * a2) + (v2 * b0 - v0 * b2)
                    cr[_u(o + 2 * B + b)] += (w0 * a1 - w1 * a0) + (v0 * b1 - v1 * b0)
                    cr[_u(o + 3 * B + b)] += w1 * b2 - w2 * b1
                    cr[_u(o + 4 * B + b)] += w2 * b0 - w0 * b2
                    cr[_u(o + 5 * B + b)] += w0 * b1 - w1 * b0
            for x in range(C6):
                f[_u(o + x)] = f[_u(o + x)] + cr[_u(o + x)] + fin[i, _u(o + x)]
        # rotors carried by link i: d/dt (I n theta_dot_j) in link coordinates (eq. 22,
        # inverse._rotor_torque): the gyroscopic term (w x n) theta_dot with every coefficient of
        # theta_dot, the axial one n theta_ddot with those of theta_ddot, the rest zero
        for ci in range(child_ptr[i], child_ptr[i + 1]):
            j = child_idx[ci]
            tl = th_len[j]
            n0, n1, n2 = axis[j, 0], axis[j, 1], axis[j, 2]
            inertia = rin[j]
            for k in range(tl - 1):
                kk = k + 1.0
                for b in range(B):
                    thd[_u(k * B + b)] = kk * th[j, _u((k + 1) * B + b)]
            for k in range(tl - 2):
                kk = k + 1.0
                for b in range(B):
                    thdd[_u(k * B + b)] = kk * thd[_u((k + 1) * B + b)]
            for m in range(min(L, tl - 1)):  # w x n
                o, ow = m * C6, m * C3
                for b in range(B):
                    w0, w1, w2 = V[s, _u(o + b)], V[s, _u(o + B + b)], V[s, _u(o + 2 * B + b)]
                    wn[_u(ow + b)] = w1 * n2 - w2 * n1
                    wn[_u(ow + B + b)] = w2 * n0 - w0 * n2
                    wn[_u(ow + 2 * B + b)] = w0 * n1 - w1 * n0
            for k in range(L):
                o = k * C6
                for x in range(C3):
                    cr[_u(o + x)] = 0.0
                if k < tl - 1:
                    for m in range(0, k, 2):  # terms m and m + 1
                        ow, ol = m * C3, (k - m) * B
                        for b in range(B):
                            d, e = thd[_u(ol + b)], thd[_u(ol - B + b)]
                            cr[_u(o + b)] += wn[_u(ow + b)] * d + wn[_u(ow + C3 + b)] * e
                            cr[_u(o + B + b)] += wn[_u(ow + B + b)] * d + wn[_u(ow + C3 + B + b)] * e
                            cr[_u(o + 2 * B + b)] += wn[_u(ow + 2 * B + b)] * d + wn[_u(ow + C3 + 2 * B + b)] * e
                    if k % 2 == 0:
                        ow = k * C3
                        for b in range(B):
                            d = thd[_u(b)]
                            cr[_u(o + b)] += wn[_u(ow + b)] * d
                            cr[_u(o + B + b)] += wn[_u(ow + B + b)] * d
                            cr[_u(o + 2 * B + b)] += wn[_u(ow + 2 * B + b)] * d
                if k < tl - 2:
                    for b in range(B):
                        d = thdd[_u(k * B + b)]
                        f[_u(o + b)] += inertia * (cr[_u(o + b)] + n0 * d)
                        f[_u(o + B + b)] += inertia * (cr[_u(o + B + b)] + n1 * d)
                        f[_u(o + 2 * B + b)] += inertia * (cr[_u(o + 2 * B + b)] + n2 * d)
                else:
                    for x in range(C3):
                        f[_u(o + x)] += inertia * (cr[_u(o + x)] + 0.0)
        # u_i = H^T f_i + d_i qdot_i (eq. 15); theta_i = N (q + u / K) (eq. 3) or N q (rigid)
        di = damp[i]
        for k in range(L):
            for b in range(B):
                u[i, _u(k * B + b)] = f[_u(k * C6 + 2 * B + b)] + di * qdot[i, _u(k * B + b)]
        Ni, Ki = red[i], stiff[i]
        if rigid:
            for x in range(th_len[i] * B):
                th[i, _u(x)] = Ni * q[i, _u(x)]
        else:
            for x in range(th_len[i] * B):
                th[i, _u(x)] = Ni * (q[i, _u(x)] + u[i, _u(x)] / Ki)
        # f_i to the parent: rotation about z by q_i (spatial.rotz_force), then the fixed part
        # transposed (spatial.fixed_force_transpose), to the parent's order
        pi = parent[i]
        if pi < 0:
            continue
        Lp = f_len[pi]
        for k in range(Lp):
            o = k * C6
            for b in range(B):
                ft[_u(o + b)] = 0.0
                ft[_u(o + B + b)] = 0.0
                ft[_u(o + 2 * B + b)] = f[_u(o + 2 * B + b)]
                ft[_u(o + 3 * B + b)] = 0.0
                ft[_u(o + 4 * B + b)] = 0.0
                ft[_u(o + 5 * B + b)] = f[_u(o + 5 * B + b)]
            for m in range(0, k, 2):  # terms m and m + 1
                zm, ol = m * B, (k - m) * C6
                for b in range(B):
                    c, sn, cc, ss = zr[i, _u(zm + b)], zi[i, _u(zm + b)], zr[i, _u(zm + B + b)], zi[i, _u(zm + B + b)]
                    x0, y0, X0, Y0 = f[_u(ol + b)], f[_u(ol + B + b)], f[_u(ol - C6 + b)], f[_u(ol - C6 + B + b)]
                    x1, y1 = f[_u(ol + 3 * B + b)], f[_u(ol + 4 * B + b)]
                    X1, Y1 = f[_u(ol - C6 + 3 * B + b)], f[_u(ol - C6 + 4 * B + b)]
                    ft[_u(o + b)] += (c * x0 - sn * y0) + (cc * X0 - ss * Y0)
                    ft[_u(o + B + b)] += (c * y0 + sn * x0) + (cc * Y0 + ss * X0)
                    ft[_u(o + 3 * B + b)] += (c * x1 - sn * y1) + (cc * X1 - ss * Y1)
                    ft[_u(o + 4 * B + b)] += (c * y1 + sn * x1) + (cc * Y1 + ss * X1)
            if k % 2 == 0:  # the last term, m = k
                zm = k * B
                for b in range(B):
                    c, sn = zr[i, _u(zm + b)], zi[i, _u(zm + b)]
                    x0, y0, x1, y1 = f[_u(b)], f[_u(B + b)], f[_u(3 * B + b)], f[_u(4 * B + b)]
                    ft[_u(o + b)] += c * x0 - sn * y0
                    ft[_u(o + B + b)] += c * y0 + sn * x0
                    ft[_u(o + 3 * B + b)] += c * x1 - sn * y1
                    ft[_u(o + 4 * B + b)] += c * y1 + sn * x1
        r0, r1, r2 = r[i, 0], r[i, 1], r[i, 2]
        if perm[i, 0] >= 0:  # E^T of a signed permutation: component d is s x_c for P_c = d
            Q0, Q1, Q2 = perm[i, 3], perm[i, 4], perm[i, 5]
            s0, s1, s2 = E[i, Q0, 0], E[i, Q1, 1], E[i, Q2, 2]
            for k in range(Lp):
                o = k * C6
                for b in range(B):
                    l0 = s0 * ft[_u(o + (3 + Q0) * B + b)]
                    l1 = s1 * ft[_u(o + (3 + Q1) * B + b)]
                    l2 = s2 * ft[_u(o + (3 + Q2) * B + b)]
                    fin[pi, _u(o + b)] += s0 * ft[_u(o + Q0 * B + b)] + (r1 * l2 - r2 * l1)
                    fin[pi, _u(o + B + b)] += s1 * ft[_u(o + Q1 * B + b)] + (r2 * l0 - r0 * l2)
                    fin[pi, _u(o + 2 * B + b)] += s2 * ft[_u(o + Q2 * B + b)] + (r0 * l1 - r1 * l0)
                    fin[pi, _u(o + 3 * B + b)] += l0
                    fin[pi, _u(o + 4 * B + b)] += l1
                    fin[pi, _u(o + 5 * B + b)] += l2
        else:
            e00, e01, e02 = E[i, 0, 0], E[i, 0, 1], E[i, 0, 2]
            e10, e11, e12 = E[i, 1, 0], E[i, 1, 1], E[i, 1, 2]
            e20, e21, e22 = E[i, 2, 0], E[i, 2, 1], E[i, 2, 2]
            for k in range(Lp):
                o = k * C6
                for b in range(B):
                    a0, a1, a2 = ft[_u(o + b)], ft[_u(o + B + b)], ft[_u(o + 2 * B + b)]
                    b0, b1, b2 = ft[_u(o + 3 * B + b)], ft[_u(o + 4 * B + b)], ft[_u(o + 5 * B + b)]
                    l0 = b0 * e00 + b1 * e10 + b2 * e20
                    l1 = b0 * e01 + b1 * e11 + b2 * e21
                    l2 = b0 * e02 + b1 * e12 + b2 * e22
                    fin[pi, _u(o + b)] += (a0 * e00 + a1 * e10 + a2 * e20) + (r1 * l2 - r2 * l1)
                    fin[pi, _u(o + B + b)] += (a0 * e01 + a1 * e11 + a2 * e21) + (r2 * l0 - r0 * l2)
                    fin[pi, _u(o + 2 * B + b)] += (a0 * e02 + a1 * e12 + a2 * e22) + (r0 * l1 - r1 * l0)
                    fin[pi, _u(o + 3 * B + b)] += l0
                    fin[pi, _u(o + 4 * B + b)] += l1
                    fin[pi, _u(o + 5 * B + b)] += l2

    # ---- motor torques (eq. 32) and the results (inverse._result) ----
    for j in range(n):
        p = parent[j] + 1
        n0, n1, n2 = axis[j, 0], axis[j, 1], axis[j, 2]
        Nj, Ij, Kj = red[j], rin[j], stiff[j]
        for b in range(nb):
            w_dot = V[p, _u(C6 + b)] * n0 + V[p, _u(C6 + B + b)] * n1 + V[p, _u(C6 + 2 * B + b)] * n2
            u0 = u[j, _u(b)]
            t = t0 + b
            out[0, t, j] = u0 / Nj + Ij * (2.0 * th[j, _u(2 * B + b)] + w_dot)
            out[1, t, j] = th[j, _u(b)]
            out[2, t, j] = th[j, _u(B + b)]
            out[3, t, j] = th[j, _u(2 * B + b)] * 2.0
            out[4, t, j] = u0
            out[5, t, j] = 0.0 if rigid else -u0 / Kj


@njit(**_JIT)
def _work(n, order, Lmax, TLmax, B):
    """The work arrays of one block of B samples, in the layout of ``_block``."""
    K1, KV = order + 1, order
    return (np.empty((n, K1 * B)), np.empty((n, KV * B)), np.empty((n, KV * B)), np.empty((n, KV * B)),
            np.empty((n + 1, KV * 6 * B)), np.empty((n + 1, KV * 3 * B)), np.empty(KV * 9 * B),
            np.empty((n, Lmax * 6 * B)), np.empty(Lmax * 6 * B), np.empty((Lmax + 1) * 6 * B),
            np.empty(Lmax * 6 * B), np.empty(Lmax * 6 * B), np.empty((n, TLmax * B)),
            np.empty((n, Lmax * B)), np.empty(Lmax * 3 * B), np.empty(TLmax * B), np.empty(TLmax * B),
            np.empty(2 * B))


@njit(**_JIT)
def _singles(qd, start, stop, model, work1, out):
    """Samples [start, stop) one at a time (B = 1)."""
    for t0 in range(start, stop):
        _block(qd, t0, 1, 1, model, work1, out)


@njit(**_JIT)
def _one(qd, model, Lmax, TLmax):
    """One sample qd (K+1, N) -> (finite, results (6, N)): the online call of ``FeedForward`` in
    one compiled step (the finiteness check, the work arrays and the B = 1 kernel); nothing is
    computed when qd holds NaN or inf."""
    order = model[0]
    K1, n = order + 1, qd.shape[1]
    sample = np.empty((1, K1, n))
    for k in range(K1):
        for j in range(n):
            if not np.isfinite(qd[k, j]):
                return False, np.zeros((6, n))
            sample[0, k, j] = qd[k, j]
    out = np.empty((6, 1, n))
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
