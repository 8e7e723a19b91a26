"""Jumps in the derivatives that logged samples show (smoothness the data show).

A motion whose k-th derivative jumps (k < K, the order the robot needs: a quintic's jerk at its
start, a cosine blend's acceleration, a kink's velocity) has an impulsive elastic motor torque
there: it is not feasible as given, whatever any smooth reconstruction says. The test is a
model comparison on a local window of the q samples around each candidate time:

* candidates: where the residual of the least-squares spline fit (knot spacing H) is largest
  relative to the noise sigma (a C^(p-1) spline cannot follow a jump);
* models, each a least-squares spline on the window, scored by the Bayesian information
  criterion BIC = sum (r / sigma)^2 + (parameters) log(samples):
  smooth splines of spacing H, H/2, H/4, ... (down to four samples: a smooth but fast
  feature is resolved by a finer smooth spline), and splines of spacing H with a knot of
  multiplicity p - k + 1 at a time tau (the k-th derivative may jump there; tau scanned, one
  more parameter);
* a jump of derivative k is reported when the break model of least BIC (over k = 0..max: a
  break of order k also allows jumps of every higher order, so a lower k only adds parameters)
  beats every smooth model by more than ``MARGIN``, and its jump size is ``SIGNIFICANCE``
  standard errors from zero. Candidates are only times whose local misfit stands out from the
  joint's typical misfit (a fit biased everywhere is too coarse, not broken).

No dynamics here; the limit check names what the jump means for the robot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .lsq_spline import design, knot_vector
from .spline_kernels import lsq_residual

__all__ = ["MARGIN", "Jump", "find_jumps"]

MARGIN = 50.0        # BIC units a break model must win by
SIGNIFICANCE = 10.0  # |jump| / its standard error at least this
_CANDIDATES = 2      # candidate times per joint
_SCAN = 21           # break times tried per candidate (then zoomed)
_WINDOW = 500        # samples per window at most (every m-th sample beyond)


@dataclass(frozen=True)
class Jump:
    """A jump of q^(``order``) of joint index ``joint`` by ``size`` [rad/s^k] at ``time`` [s]
    (in the log's time from its first sample), ``z`` standard errors from zero."""

    order: int
    time: float
    joint: int
    size: float
    z: float


def _local_fit(x, y, sigma, knots, degree):
    b = design(x, knots, degree, 0).toarray()
    keep = np.flatnonzero(np.abs(b).sum(axis=0) > 0)
    b = b[:, keep]
    coef, *_ = np.linalg.lstsq(b / sigma, y / sigma, rcond=None)
    r = (b @ coef - y) / sigma
    return float(r @ r), keep.size, coef, keep, b


def _chi2(x, y, sigma, knots, degree) -> tuple[float, int]:
    """(chi2, parameters) of the least-squares fit of ``_local_fit``, without its design matrix
    (compiled Givens rotations: the scans below make hundreds of fits per window)."""
    return lsq_residual(x, y / sigma, knots, degree)


def _bic(chi2: float, params: int, n: int) -> float:
    return chi2 + params * np.log(n)


def _break_knots(x, spacing, degree, k, tau):
    """The window's knots of spacing H with a break of order k at tau."""
    return knot_vector(x[0], x[-1], spacing, degree, ((tau, k),))


def _break_fit(x, y, sigma, spacing, degree, k, tau):
    knots = _break_knots(x, spacing, degree, k, tau)
    return _local_fit(x, y, sigma, knots, degree) + (knots,)


def _best_break(x, y, sigma, spacing, degree, k, taus, levels):
    """The break time tau of order k with the least residual: a scan of ``taus``, then up to
    ``levels`` zooms (x4) around the best, until the residual no longer improves (a jump of
    a low derivative must be placed to sigma / size)."""
    best = None
    for level in range(levels + 1):
        chi = [_chi2(x, y, sigma, _break_knots(x, spacing, degree, k, tau), degree)[0] for tau in taus]
        i = int(np.argmin(chi))
        previous = best
        if best is None or chi[i] < best[0]:
            best = (chi[i], taus[i])
        step = taus[1] - taus[0]
        if level >= 2 and previous is not None and previous[0] - best[0] < 1e-3 * best[0]:
            break
        if step < 1e-12 * (x[-1] - x[0]):
            break
        taus = np.linspace(best[1] - step, best[1] + step, 9)
    return best


def _test(x, y, sigma, spacing, degree, max_order, h):
    """(jump order, tau, size, z) or None on one window."""
    n = len(x)
    smooth = []
    s = spacing
    while s >= 4 * h and (x[-1] - x[0]) / s < n / 3:
        chi2, m = _chi2(x, y, sigma, knot_vector(x[0], x[-1], s, degree), degree)
        smooth.append(_bic(chi2, m, n))
        s /= 2
    if not smooth:
        return None
    best_smooth = min(smooth)
    # where: the most flexible break (every derivative may jump) locates it; each order
    # then refines that time locally
    lo, hi = x[0] + 0.3 * (x[-1] - x[0]), x[-1] - 0.3 * (x[-1] - x[0])
    _, where = _best_break(x, y, sigma, spacing, degree, 0, np.linspace(lo, hi, _SCAN), 4)
    step = (hi - lo) / (_SCAN - 1) / 4
    best = None  # (BIC, k, tau): the break model of least BIC
    for k in range(max_order, -1, -1):
        chi2, tau = _best_break(x, y, sigma, spacing, degree, k,
                                np.linspace(where - step, where + step, 9), 24)
        m = len(_break_knots(x, spacing, degree, k, tau)) - degree - 1
        score = _bic(chi2, m + 1, n)
        if best is None or score < best[0]:
            best = (score, k, tau)
    if best is None or best[0] >= best_smooth - MARGIN:
        return None
    _, k, tau = best
    _, m, coef, keep, b, knots = _break_fit(x, y, sigma, spacing, degree, k, tau)
    eps = 1e-9 * spacing
    d = (design(np.array([tau + eps]), knots, degree, k).toarray()
         - design(np.array([tau - eps]), knots, degree, k).toarray())[0, keep]
    size = float(d @ coef)
    cov = np.linalg.pinv((b / sigma).T @ (b / sigma))
    se = float(np.sqrt(max(d @ cov @ d, 1e-300)))
    return (k, float(tau), size, abs(size) / se) if abs(size) > SIGNIFICANCE * se else None


def find_jumps(t: np.ndarray, q: np.ndarray, fitted: np.ndarray, sigma: np.ndarray, spacing: float,
               degree: int, max_order: int) -> list[Jump]:
    """Jumps of q^(k), k = 0..``max_order``, in samples t (T,), q (T, N) with noise ``sigma``
    (N,), given the smooth least-squares fit ``fitted`` (T, N) of spacing [s] ``spacing``
    (candidates where it misses most). At most one jump per joint and candidate."""
    h = float(np.median(np.diff(t)))
    width = max(int(round(spacing / h)), 4)
    jumps: list[Jump] = []
    for j in range(q.shape[1]):
        r = ((q[:, j] - fitted[:, j]) / sigma[j]) ** 2
        local = np.convolve(r, np.ones(width) / width, mode="same")
        order = np.argsort(local)[::-1]
        background = float(np.median(local))  # a misfit everywhere is bias, not a jump
        taken: list[int] = []
        for i in order:
            if local[i] < max(16, 10 * background) or len(taken) >= _CANDIDATES:
                break
            if any(abs(i - c) < 6 * width for c in taken):
                continue
            taken.append(int(i))
            a = max(int(i - 6 * width), 0)
            b = min(int(i + 6 * width), len(t) - 1)
            if b - a < 8 * degree:
                continue
            every = max(int(np.ceil((b - a + 1) / _WINDOW)), 1)
            found = _test(t[a:b + 1:every], q[a:b + 1:every, j], sigma[j], spacing, degree,
                          max_order, h * every)
            if found is not None:
                k, tau, size, z = found
                jumps.append(Jump(k, tau, j, size, z))
    return sorted(jumps, key=lambda jump: (jump.order, -jump.z))
