"""Jumps in the derivatives that logged samples show (the smoothness the data show).

A motion whose k-th derivative jumps (k < K, the order a robot needs: TOPP-RA's constant-
acceleration segments at every grid point, Ruckig's and a cubic spline's jerk steps, a quintic
from rest) has an impulsive elastic motor torque there: it is not feasible as given, whatever a
smooth reconstruction says. The test is a model comparison on local windows of all the given
columns (q, and q_dot, ... where the log has them: a velocity column resolves what the rounding
of q hides):

* **candidates**: where the smooth least-squares fit of the log misses most -- local means of
  its standardized squared residual (over ``width`` samples, about one knot interval) that
  stand out from the joint's typical misfit (above max(CANDIDATE, 10 x median)); at most
  _CANDIDATES per joint, the most prominent first;
* **window**: around a candidate, half-widths of WINDOWS x width samples (at least _MIN_HALF),
  largest first, in the variable u = (t - t_c) / L; where no single break fits the samples
  (TOPP-RA's jumps lie a few samples apart) the next smaller one, and after a jump the smaller
  ones too while they show it (two jumps close together look like one of a lower order from
  afar); a window a test explained (a jump, or smooth) takes the candidates inside it;
* **models**, least squares on the window, weighted by the noise model: smooth -- a polynomial
  of degree d (the best BIC = chi^2 + parameters log n over d); a break of order k at tau -- a
  polynomial of degree d plus one-sided terms (u - tau)_+^m / m!, m = k..d (every derivative
  from the k-th may jump; the velocity rows use their derivatives), d the least BIC of the
  break of order 0 (as few parameters as the samples need: more would absorb the jump);
* **order**: tau is located by the most flexible break (k = 0), then refined for each k; the
  order is the largest k whose break fits as well as the break of order 0 (chi^2 within the
  ORDER_QUANTILE quantile of chi^2 with k degrees of freedom): derivatives below it do not
  jump, the k-th does;
* **decision**: at the largest window where that break fits the samples to their noise
  (chi^2 per degree of freedom at most FIT), it must beat the smooth model by MARGIN in BIC and
  its jump be SIGNIFICANCE standard errors from zero. A smooth (C-infinity) motion is fitted to
  its noise by a polynomial on a small enough window, so no break wins there.

No dynamics here; the limit check names what a jump means for the robot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.stats import chi2 as chi2_distribution

__all__ = ["FIT", "MARGIN", "SIGNIFICANCE", "Jump", "find_jumps"]

MARGIN = 40.0         # BIC units a break must win by
SIGNIFICANCE = 8.0    # |jump| / its standard error at least this
ORDER_QUANTILE = 0.9999
FIT = 2.0             # chi^2 per degree of freedom of a break that fits the samples
CANDIDATE = 12.0      # local mean of the standardized squared residual that makes a candidate
WINDOWS = (8, 4, 2, 0)  # window half-widths, in units of ``width`` samples (at least _MIN_HALF)
_CANDIDATES = 3       # per joint
_MAX_DEGREE = 11      # of the local polynomials
_MIN_HALF = 5         # samples: the smallest half-width tested
_WINDOW = 400         # samples per window at most (every m-th sample beyond)


@dataclass(frozen=True)
class Jump:
    """A jump of q^(``order``) of joint index ``joint`` by ``size`` [rad/s^k] at ``time`` [s]
    (in the log's time from its first sample), ``z`` standard errors from zero."""

    order: int
    time: float
    joint: int
    size: float
    z: float


def _rows(u: np.ndarray, degree: int, breaks: tuple[int, ...], tau: float, orders: int) -> list[np.ndarray]:
    """Per given order g: the design (n, degree + 1 + len(breaks)) of the polynomial u^i / i!
    and the one-sided terms (u - tau)_+^m / m! (m in ``breaks``), differentiated g times."""
    out = []
    side = np.maximum(u - tau, 0.0)
    step = (u >= tau).astype(float)
    for g in range(orders):
        cols = [u ** (i - g) / math.factorial(i - g) if i >= g else np.zeros_like(u) for i in range(degree + 1)]
        for m in breaks:
            if m > g:
                cols.append(side ** (m - g) / math.factorial(m - g))
            elif m == g:
                cols.append(step)
            else:
                cols.append(np.zeros_like(u))
        out.append(np.stack(cols, axis=1))
    return out


def _fit(u, y, w, degree, breaks=(), tau=0.0):
    """(chi^2, coefficients, design (rows stacked, weighted)) of the least-squares model."""
    mats = _rows(u, degree, breaks, tau, y.shape[1])
    a = np.concatenate([m * wg for m, wg in zip(mats, w)])
    b = np.concatenate([y[:, g] * w[g] for g in range(y.shape[1])])
    scale = np.maximum(np.abs(a).max(axis=0), 1e-300)
    coef, *_ = np.linalg.lstsq(a / scale, b, rcond=None)
    r = a @ (coef / scale) - b
    return float(r @ r), coef / scale, a


def _smooth(u, y, w, top):
    """(best BIC, its chi^2, degree) of the smooth polynomials of degree 1..top."""
    n = y.size
    best = None
    for d in range(1, top + 1):
        chi2 = _fit(u, y, w, d)[0]
        bic = chi2 + (d + 1) * math.log(n)
        if best is None or bic < best[0]:
            best = (bic, chi2, d)
    return best


def _locate(u, y, w, degree, k, lo, hi, inside):
    """(chi^2, tau) of the break of order k: the best sample interval among ``inside`` (u
    values of the samples), then the best tau within it."""
    breaks = tuple(range(k, degree + 1))
    chi = [_fit(u, y, w, degree, breaks, tau)[0] for tau in inside]
    i = int(np.argmin(chi))
    a, b = inside[max(i - 1, 0)], inside[min(i + 1, len(inside) - 1)]
    if k == 0 or b <= a:
        return chi[i], float(inside[i])
    found = minimize_scalar(lambda tau: _fit(u, y, w, degree, breaks, tau)[0], bounds=(a, b),
                            method="bounded", options={"xatol": 1e-6 * (hi - lo)})
    return (float(found.fun), float(found.x)) if found.fun < chi[i] else (chi[i], float(inside[i]))


def _test(x, y, sigma, max_order):
    """("jump", (order, tau [s], size [rad/s^k], z)), "smooth" (a break fits but does not win)
    or "unfit" (no break fits the samples at this scale) for one window (module docstring);
    x (n,) [s], y (n, G+1), sigma (G+1,)."""
    n = len(x)
    centre, half = 0.5 * (x[0] + x[-1]), 0.5 * (x[-1] - x[0])
    u = (x - centre) / half
    scaled = y * half ** np.arange(y.shape[1])[None, :]           # derivatives in u
    w = 1.0 / (sigma * half ** np.arange(y.shape[1]))
    top = int(min(_MAX_DEGREE, y.size // 4 - 1))  # a break has 2 (d + 1) parameters: at most half the data
    if top < 1:
        return "unfit", None
    smooth_bic, _, _ = _smooth(u, scaled, w, top)
    inside = u[(u > -0.5) & (u < 0.5)]
    if inside.size < 2:
        return "unfit", None
    inside = 0.5 * (inside[:-1] + inside[1:])                     # between samples
    _, tau0 = _locate(u, scaled, w, min(top, 5), 0, -1.0, 1.0, inside)
    near = inside[np.abs(inside - tau0) <= 2.5 * (inside[1] - inside[0]) + 1e-12] \
        if inside.size > 1 else np.array([tau0])
    # the break's polynomial degree: the least BIC of the most flexible break near tau0
    scores = []
    for d in range(1, top + 1):
        chi_d, tau_d = _locate(u, scaled, w, d, 0, -1.0, 1.0, near)
        scores.append((chi_d + 2 * (d + 1) * math.log(y.size), d, chi_d, tau_d))
    _, degree, chi0, tau0 = min(scores)
    best = (0, chi0, tau0)
    for k in range(1, min(max_order, degree) + 1):
        chi_k, tau_k = _locate(u, scaled, w, degree, k, -1.0, 1.0, np.union1d(near, [tau0]))
        if chi_k - chi0 <= chi2_distribution.ppf(ORDER_QUANTILE, k):
            best = (k, chi_k, tau_k)
        else:
            break
    k, chi_k, tau = best
    breaks = tuple(range(k, degree + 1))
    params = degree + 1 + len(breaks)
    if chi_k / max(y.size - params, 1) > FIT:
        return "unfit", None  # no single break fits at this scale: try a smaller window
    if chi_k + params * math.log(y.size) >= smooth_bic - MARGIN:
        return "smooth", None
    _, coef, a = _fit(u, scaled, w, degree, breaks, tau)
    cov = np.linalg.pinv(a.T @ a)
    j = degree + 1  # the coefficient of (u - tau)_+^k / k!
    size, se = coef[j], math.sqrt(max(cov[j, j], 1e-300))
    if abs(size) <= SIGNIFICANCE * se:
        return "smooth", None
    return "jump", (k, float(centre + tau * half), float(size / half ** k), float(abs(size) / se))


def _candidates(energy: np.ndarray, width: int) -> list[int]:
    """Indices of the prominent local maxima of the local residual ``energy``, most first."""
    background = float(np.median(energy))
    threshold = max(CANDIDATE, 10.0 * background)
    order = np.argsort(energy)[::-1]
    taken: list[int] = []
    for i in order:
        if energy[i] < threshold or len(taken) >= 4 * _CANDIDATES:
            break
        if any(abs(int(i) - c) < 2 * width for c in taken):
            continue
        taken.append(int(i))
    return taken


def find_jumps(t: np.ndarray, columns: np.ndarray, fit, sigma: np.ndarray, spacing: float,
               degree: int, max_order: int) -> list[Jump]:
    """Jumps of q^(k), k = 0..``max_order``, in the samples t (T,) [s], ``columns`` (T, G+1, N)
    (q and its given derivatives) with noise ``sigma`` (G+1, N), given the smooth least-squares
    ``fit`` of knot spacing [s] ``spacing`` (candidates where it misses most; any object with
    ``derivatives(t, order)``). At most _CANDIDATES per joint, the most significant first."""
    orders = columns.shape[1]
    h = float(np.median(np.diff(t)))
    width = max(int(round(spacing / h)), 4)
    fitted = np.concatenate([fit.derivatives(t[a:a + 100_000], orders - 1)
                             for a in range(0, len(t), 100_000)])
    jumps: list[Jump] = []
    for j in range(columns.shape[2]):
        r = np.sum(((columns[:, :, j] - fitted[:, :, j]) / sigma[None, :, j]) ** 2, axis=1) / orders
        energy = np.convolve(r, np.ones(width) / width, mode="same")
        candidates = _candidates(energy, width)
        found_here: list[Jump] = []
        done: list[tuple[int, int]] = []  # sample ranges a test has explained
        for c in candidates:
            if len(found_here) >= _CANDIDATES:
                break
            if any(a <= c <= b for a, b in done):
                continue
            local, explained = None, None
            for factor in WINDOWS:  # largest first; after a jump, the most local one that shows it
                half = max(factor * width, _MIN_HALF)
                a, b = max(c - half, 0), min(c + half, len(t) - 1)
                if b - a < 2 * _MIN_HALF:
                    continue
                every = max(int(np.ceil((b - a + 1) / _WINDOW)), 1)
                outcome, found = _test(t[a:b + 1:every], columns[a:b + 1:every, :, j], sigma[:, j],
                                       max_order)
                if outcome == "jump":
                    local, explained = found, explained or (a, b)
                elif outcome == "smooth" and local is None:
                    explained = (a, b)
                    break
                elif local is not None:
                    break
            if explained is not None:
                done.append(explained)
            if local is not None:
                k, tau, size, z = local
                found_here.append(Jump(k, tau, j, size, z))
        jumps += found_here
    return sorted(jumps, key=lambda jump: (jump.order, -jump.z))
