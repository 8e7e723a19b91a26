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
  ones too while they show it (two jumps close together look like one of another order from
  afar) -- but a lower order from a window whose polynomial is too short to hold the far one's
  break is that window's truncation, not the jump's order; and a jump J_k that would move the
  derivative below over the window (J_k L) by more than PLAUSIBLE times twice its largest value
  in the smooth fit is several jumps seen as one (the next window decides), and one below
  RESOLVED of that derivative's largest value is none (an exact smoothing's pieces, whose
  higher derivatives step at every sample, show such steps in the lower ones); a closer window that could hold the far one's model must fit it, or fit the smooth
  model and agree on the jump's size (else the far one's polynomial was too short for the
  motion there); a window a test explained (a jump, or smooth) takes the candidates inside it;
* **models**, least squares on the window, weighted by the noise model: smooth -- a polynomial
  of degree d (the best BIC = chi^2 + parameters log n over d), or the least-squares spline of
  the finest knot spacing (a window longer than a polynomial follows); a break of order k at tau -- a
  polynomial of degree d (Legendre basis) plus one-sided terms (u - tau)_+^m / m!, m = k..d (every derivative
  from the k-th may jump; the velocity rows use their derivatives), d the least BIC of the
  break of order 0 (as few parameters as the samples need: more would absorb the jump);
* **computed** from the least-squares factors of the window's polynomial of the largest degree
  on every prefix and every suffix of its samples (one compiled Givens pass each,
  :mod:`.jump_kernels`): the smooth fit of every degree, the break of order 0 (each side its own
  polynomial) of every degree at every split at once, a break of order k >= 1 a small solve in
  the two sides' factors -- the same least squares as the design of the whole window, in
  O(p^2) per tau instead of O(n p^2);
* **order**: tau is located by the most flexible break (k = 0), then refined for each k; the
  order is the largest k whose break fits as well as the break of order 0 (chi^2 within the
  ORDER_QUANTILE quantile of chi^2 with k degrees of freedom): derivatives below it do not
  jump, the k-th does -- unless that jump is significant but below RESOLVED: then the
  derivatives up to k are continuous and the orders above are decided the same way, the break of
  order k + 1 the reference;
* **decision**: at the largest window where that break fits the samples to their noise
  (chi^2 per degree of freedom at most FIT), it must beat the smooth model by MARGIN in BIC,
  and its jump be SIGNIFICANCE standard errors from zero. Orders are tested TESTED_ABOVE beyond
  the highest that is reported, so that a motion whose higher derivatives step (an exact
  smoothing's pieces) is found to jump there, above what matters, not at the highest order
  reported. A smooth (C-infinity) motion is fitted to
  its noise by a polynomial on a small enough window, so no break wins there.

No dynamics here; the limit check names what a jump means for the robot.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.polynomial import legendre

from .jump_kernels import break_residuals, least_break, prefix_factors
from .lsq_spline import chi2_quantile, knot_vector
from .spline_kernels import lsq_residual

__all__ = ["FIT", "MARGIN", "SIGNIFICANCE", "Jump", "find_jumps"]

MARGIN = 40.0         # BIC units a break must win by
SIGNIFICANCE = 20.0   # |jump| / its standard error at least this
ORDER_QUANTILE = 0.9999
FIT = 2.0             # chi^2 per degree of freedom of a break that fits the samples
AGREE = 3.0           # standard errors within which a closer window must agree on a jump
PLAUSIBLE = 4.0       # J_k L at most this many times twice the largest |q^(k-1)| of the smooth fit
RESOLVED = 1e-3       # a jump below this share of its derivative's largest smooth value is not one
TESTED_ABOVE = 2      # orders tested beyond the highest reported
CANDIDATE = 12.0      # local mean of the standardized squared residual that makes a candidate
WINDOWS = (16, 8, 4, 3, 2, 0)  # window half-widths, in units of ``width`` samples (at least _MIN_HALF)
_CANDIDATES = 3       # per joint
_RETRIED = 2         # unresolved steps of q, q' (a peer's evaluation, sampled) leave the orders above to decide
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


@functools.lru_cache(maxsize=None)
def _legendre_derivatives(degree: int, g: int) -> np.ndarray:
    """(degree + 1, degree + 1): row i the Legendre coefficients of P_i^(g), padded."""
    def derivative(row):
        d = legendre.legder(row, g)
        return np.pad(d, (0, degree + 1 - len(d)))
    return np.array([derivative(row) for row in np.eye(degree + 1)])


@functools.lru_cache(maxsize=None)
def _taylor_terms(degree: int, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The Legendre coefficients of (u - tau)^m / m!, m = k..degree, as sum_i C[:, i] u^i
    (-tau)^(m - i) / (i! (m - i)!): (C (degree + 1, degree + 1) the Legendre coefficients of
    the monomials, the exponents m - i (degree + 1, M) and the factors 1 / (i! (m - i)!), zero
    where i > m)."""
    C = np.array([np.pad(legendre.poly2leg(row), (0, degree + 1 - len(legendre.poly2leg(row))))
                  for row in np.eye(degree + 1)]).T
    i, m = np.arange(degree + 1)[:, None], np.arange(k, degree + 1)[None, :]
    factor = np.where(i <= m, 1.0 / (np.vectorize(math.factorial)(i) * np.vectorize(math.factorial)(np.maximum(m - i, 0))), 0.0)
    return C, np.maximum(m - i, 0), factor


class _Window:
    """The samples of one window in u = (t - centre) / half (derivatives scaled to u), their
    weights, and the least-squares factors of the polynomial of degree ``top`` on every prefix
    and every suffix of its samples (:func:`~planner.samples.jump_kernels.prefix_factors`):
    every model of the module docstring is then a small solve -- the smooth polynomial of
    degree d the whole window's factor; a break of order k at tau between the samples s - 1
    and s a polynomial p on the first s samples and p + sum_(m >= k) beta_m (u - tau)^m / m!
    on the rest (the terms (u - tau)_+^m / m!), least squares in the two sides' factors."""

    def __init__(self, x: np.ndarray, y: np.ndarray, sigma: np.ndarray) -> None:
        self.centre, self.half = 0.5 * (x[0] + x[-1]), 0.5 * (x[-1] - x[0])
        self.u = (x - self.centre) / self.half
        powers = self.half ** np.arange(y.shape[1])
        self.y = (y * powers[None, :]).T.ravel() / np.repeat(sigma * powers, len(x))  # weighted
        self.w = 1.0 / (sigma * powers)
        self.orders, self.size = y.shape[1], y.size
        self.spacing = float(np.median(np.diff(self.u)))
        self.top = int(min(_MAX_DEGREE, y.size // 4 - 1))  # a break has 2 (d + 1) parameters: at most half the data
        if self.top >= 1:
            n = len(x)
            rows = self.smooth_design(self.top).reshape(self.orders, n, -1).transpose(1, 0, 2)
            data = self.y.reshape(self.orders, n).T
            self._left = prefix_factors(rows, data)
            self._right = prefix_factors(rows[::-1], data[::-1])
            self._rss_left, self._rss_right = self._degrees(self._left), self._degrees(self._right)

    def smooth_design(self, degree: int) -> np.ndarray:
        """The weighted design of the Legendre polynomials P_0..P_degree(u) (well conditioned
        on [-1, 1]) and their derivatives, all orders stacked."""
        vander = legendre.legvander(self.u, degree)
        rows = [vander] + [vander @ _legendre_derivatives(degree, g).T for g in range(1, self.orders)]
        return np.concatenate([r * wg for r, wg in zip(rows, self.w)])

    def break_design(self, breaks: tuple[int, ...], tau: float) -> np.ndarray:
        """The weighted design of the one-sided terms (u - tau)_+^m / m!, m in ``breaks``."""
        side = np.maximum(self.u - tau, 0.0)
        rows = []
        for g in range(self.orders):
            cols = [side ** (m - g) / math.factorial(m - g) if m > g else
                    (self.u >= tau).astype(float) if m == g else np.zeros_like(self.u) for m in breaks]
            rows.append(np.stack(cols, axis=1) * self.w[g])
        return np.concatenate(rows)

    @staticmethod
    def _degrees(factors) -> np.ndarray:
        """(n + 1, p): the residual of the fit of each degree 0..top on each prefix."""
        R, z, rss = factors
        tail = np.cumsum((z ** 2)[:, ::-1], axis=1)[:, ::-1]  # sum_(i >= d) z_i^2
        return rss[:, None] + np.concatenate([tail[:, 1:], np.zeros((len(rss), 1))], axis=1)

    def free_breaks(self, taus: np.ndarray) -> np.ndarray:
        """(T, top + 1) the residual of the break of order 0 (two free polynomials: each
        side's own fit) of each degree 0..top at each of ``taus``."""
        split = np.searchsorted(self.u, taus, side="left")  # samples with u < tau on the left
        return self._rss_left[split] + self._rss_right[len(self.u) - split]

    def chi2(self, degree: int, k: int | None = None, tau=0.0) -> np.ndarray | float:
        """The least-squares residual of the polynomial of ``degree`` (``k`` None), or of it
        plus the one-sided terms of orders k..degree at each ``tau`` [in u units]."""
        if k is None:
            return float(self._rss_left[len(self.u), degree])
        taus = np.atleast_1d(np.asarray(tau, float))
        if k == 0:
            return self.free_breaks(taus)[:, degree]
        return break_residuals((*self._left[:2], self._rss_left), (*self._right[:2], self._rss_right), self.u,
                               degree, taus, _taylor_terms(degree, k))

    def least_break(self, degree: int, k: int, bounds: tuple[float, float]) -> tuple[float, float]:
        """(chi^2, tau) of the break of order k (k >= 1) at its best tau in ``bounds``."""
        return least_break((*self._left[:2], self._rss_left), (*self._right[:2], self._rss_right), self.u,
                           degree, bounds, _taylor_terms(degree, k))

    def jump(self, degree: int, k: int, tau: float) -> tuple[float, float]:
        """(size, standard error) of the jump of order k at tau [in u units]."""
        breaks = tuple(range(k, degree + 1))
        a = np.column_stack([self.smooth_design(degree), self.break_design(breaks, tau)])
        scale = np.maximum(np.abs(a).max(axis=0), 1e-300)
        coef, *_ = np.linalg.lstsq(a / scale, self.y, rcond=None)
        cov = np.linalg.pinv((a / scale).T @ (a / scale))
        j = degree + 1  # the coefficient of (u - tau)_+^k / k!
        return float(coef[j] / scale[j]), math.sqrt(max(cov[j, j], 1e-300)) / scale[j]


def _smooth(window: _Window, top: int) -> tuple[float, float]:
    """(best BIC, its chi^2 per degree of freedom) of the smooth polynomials of degree 1..top."""
    return min((window.chi2(d) + (d + 1) * math.log(window.size), window.chi2(d) / max(window.size - d - 1, 1))
               for d in range(1, top + 1))


@functools.lru_cache(maxsize=None)
def _order_limit(k: int) -> float:
    """The ORDER_QUANTILE quantile of chi^2 with k degrees of freedom (once per k)."""
    return chi2_quantile(ORDER_QUANTILE, k)


def _locate(window: _Window, degree: int, k: int, inside: np.ndarray, refine: bool = True) -> tuple[float, float]:
    """(chi^2, tau) of the break of order k: the best sample interval among ``inside`` (u
    between samples), then (k >= 1) the best tau within one sample interval of it (Brent's
    bounded search, compiled: :func:`~planner.samples.jump_kernels.least_break`); ``refine``
    False: the best of ``inside``."""
    chi = window.chi2(degree, k, inside)
    i = int(np.argmin(chi))
    a, b = max(inside[i] - window.spacing, -1.0), min(inside[i] + window.spacing, 1.0)
    if k == 0 or b <= a or not refine:
        return float(chi[i]), float(inside[i])
    found = window.least_break(degree, k, (a, b))
    return found if found[0] < chi[i] else (float(chi[i]), float(inside[i]))


def _spline_bic(x, y, sigma, spacing: float, degree: int) -> tuple[float, float]:
    """(best BIC, its chi^2 per degree of freedom) of the least-squares splines of ``degree``
    with knots every ``spacing`` [s] x 2^j on the window (the smooth model a long window needs:
    a C-infinity motion no single polynomial follows)."""
    best = (np.inf, np.inf)
    while (x[-1] - x[0]) / spacing >= 2:  # the spacing and its doublings
        chi2, params = lsq_residual(x, y, knot_vector(x[0], x[-1], spacing, degree), degree, 1.0 / sigma)
        best = min(best, (chi2 + params * math.log(y.size), chi2 / max(y.size - params, 1)))
        spacing *= 2.0
    return best


def _test(x, y, sigma, max_order, resolution, spacing=None, degree=None):
    """("jump", (order, tau [s], size [rad/s^k], z)), "smooth" (a break fits but does not win)
    or "unfit" (no break fits the samples at this scale) for one window (module docstring);
    x (n,) [s], y (n, G+1), sigma (G+1,); ``resolution()`` (max_order + 1,) the least jump of
    each order that is one [rad/s^k] (called once a jump is significant); ``spacing`` [s] and
    ``degree`` of the smooth spline that competes too (fitted only where a decision needs it). A significant jump of order k < _RETRIED below ``resolution`` makes the derivatives
    up to k continuous: the orders above decide, the break of order k + 1 the reference
    (Ruckig's own evaluation steps q' by ~2e-6 rad/s, significant at 9 digits but below RESOLVED,
    where its jerk steps: that is no velocity jump, and the jerk step is the order)."""
    window = _Window(x, y, sigma)
    top = window.top
    if top < 1:
        return "unfit", None
    polynomial = _smooth(window, top)
    spline_degree = degree

    @functools.lru_cache(maxsize=None)
    def smooth() -> tuple[float, float]:  # (BIC, chi^2 per dof) of the best smooth model
        if spacing is None:
            return polynomial
        return min(polynomial, _spline_bic(x, y, sigma, spacing, spline_degree))

    def no_break_fits():
        return ("smooth" if polynomial[1] <= FIT or smooth()[1] <= FIT else "unfit"), None
    u = window.u
    inside = u[(u > -0.5) & (u < 0.5)]
    if inside.size < 2:
        return "unfit", None
    inside = 0.5 * (inside[:-1] + inside[1:])                     # between samples
    _, tau0 = _locate(window, min(top, 5), 0, inside)
    near = inside[np.abs(inside - tau0) <= 2.5 * window.spacing + 1e-12]
    # the break's polynomial degree: the least BIC of the most flexible break near tau0
    free = window.free_breaks(near)  # (taus, degrees): _locate of order 0 at every degree at once
    scores = []
    for d in range(1, top + 1):
        i = int(np.argmin(free[:, d]))
        scores.append((float(free[i, d]) + 2 * (d + 1) * math.log(y.size), d, float(free[i, d]), float(near[i])))
    _, degree, chi0, tau0 = min(scores)
    reference, taus = (0, chi0, tau0), np.union1d(near, [tau0])
    # no break of any order fits where the freest one, with the fewest parameters any has,
    # does not (over every split the refinement reaches: one sample interval beyond ``near``)
    reach = np.r_[near[0] - window.spacing, near, near[-1] + window.spacing]
    if window.free_breaks(reach)[:, degree].min() / max(y.size - (degree + 1 - min(max_order, degree)) - degree - 1, 1) > FIT:
        return no_break_fits()
    while True:
        k, chi_k, tau = _order(window, degree, reference, taus, max_order)
        params = degree + 1 + (degree + 1 - k)
        if chi_k / max(y.size - params, 1) > FIT:  # no single break fits at this scale
            return no_break_fits()
        bic = chi_k + params * math.log(y.size)
        if bic >= polynomial[0] - MARGIN or bic >= smooth()[0] - MARGIN:
            return "smooth", None
        size, se = window.jump(degree, k, tau)
        if abs(size) > SIGNIFICANCE * se and abs(size) / window.half ** k >= resolution()[k]:
            return "jump", (k, float(window.centre + tau * window.half), float(size / window.half ** k),
                            float(abs(size) / se), degree)
        if k >= _RETRIED or k + 1 > min(max_order - TESTED_ABOVE, degree) or abs(size) <= SIGNIFICANCE * se:
            return "smooth", None
        reference = (k + 1, *_locate(window, degree, k + 1, taus))


def _order(window: _Window, degree: int, reference: tuple[int, float, float], taus: np.ndarray,
           max_order: int) -> tuple[int, float, float]:
    """(k, chi^2, tau): the largest order k whose break fits as well as the ``reference`` break
    (its order l, chi^2, tau): chi^2 within the ORDER_QUANTILE quantile of chi^2 with k - l
    degrees of freedom (the parameters it has fewer), each order above l in turn."""
    lowest, chi0, _ = reference
    best = reference
    for k in range(lowest + 1, min(max_order, degree) + 1):
        if _locate(window, degree, k, taus, refine=False)[0] - chi0 <= _order_limit(k - lowest):
            best = (k, None, None)  # fits before the refinement, so after it: refined if it is the order
            continue
        chi_k, tau_k = _locate(window, degree, k, taus)
        if chi_k - chi0 <= _order_limit(k - lowest):
            best = (k, chi_k, tau_k)
        else:
            break
    k, chi_k, tau = best
    if chi_k is None:
        chi_k, tau = _locate(window, degree, k, taus)
    return k, chi_k, tau


def _agrees(x, y, sigma, k: int, tau: float, size: float) -> bool:
    """Whether a smaller window, where the smooth model fits, estimates the jump of order k at
    tau [s] as ``size`` (within AGREE standard errors or 10 %): else the jump a longer window
    showed was the misfit of a polynomial too short for it, not a jump."""
    window = _Window(x, y, sigma)
    top = window.top
    if top < k:
        return True
    degree = min(range(k, top + 1), key=lambda d: window.chi2(d) + (d + 1) * math.log(window.size))
    estimate, se = window.jump(degree, k, (tau - window.centre) / window.half)
    scale = window.half ** k
    return abs(estimate / scale - size) <= AGREE * se / scale + 0.1 * abs(size)


def _candidates(energy: np.ndarray, width: int) -> list[int]:
    """Indices of the prominent local maxima of the local residual ``energy``, most first:
    above max(CANDIDATE, 10 x its median), each at least 2 ``width`` from a more prominent one,
    at most 4 _CANDIDATES (only the samples above the threshold are sorted)."""
    threshold = max(CANDIDATE, 10.0 * float(np.median(energy)))
    above = np.flatnonzero(energy >= threshold)
    taken: list[int] = []
    for i in above[np.argsort(energy[above])[::-1]]:
        if len(taken) >= 4 * _CANDIDATES:
            break
        if any(abs(int(i) - c) < 2 * width for c in taken):
            continue
        taken.append(int(i))
    return taken


def find_jumps(t: np.ndarray, columns: np.ndarray, fits, sigma: np.ndarray, spacing: float,
               degree: int, max_order: int) -> list[Jump]:
    """Jumps of q^(k), k = 0..``max_order``, in the samples t (T,) [s], ``columns`` (T, G+1, N)
    (q and its given derivatives) with noise ``sigma`` (G+1, N), given smooth least-squares
    ``fits`` (candidates where they miss most: a fine one finds low orders, a coarse one the
    high orders a fine spline follows; any objects with ``derivatives(t, order)``), the finest
    of knot spacing [s] ``spacing``. At most _CANDIDATES per joint, the most significant first."""
    orders = columns.shape[1]
    h = float(np.median(np.diff(t)))
    width = max(int(round(spacing / h)), 4)
    fitted = [np.concatenate([fit.derivatives(t[a:a + 100_000], orders - 1)
                              for a in range(0, len(t), 100_000)]) for fit in fits]
    tested = max_order + TESTED_ABOVE

    @functools.lru_cache(maxsize=None)
    def derivative_scales() -> np.ndarray:  # (tested + 1, N): only once a window is tested
        return np.max([np.abs(fits[0].derivatives(t[a:a + 100_000], tested)).max(axis=0)
                       for a in range(0, len(t), 100_000)], axis=0)
    jumps: list[Jump] = []
    for j in range(columns.shape[2]):
        candidates: list[int] = []
        for values in fitted:
            r = np.sum(((columns[:, :, j] - values[:, :, j]) / sigma[None, :, j]) ** 2, axis=1) / orders
            energy = np.convolve(r, np.ones(width) / width, mode="same")
            candidates += [c for c in _candidates(energy, width)
                           if all(abs(c - other) >= 2 * width for other in candidates)]
        found_here: list[Jump] = []
        done: list[tuple[int, int]] = []  # sample ranges a test has explained
        for c in candidates:
            if len(found_here) >= _CANDIDATES:
                break
            if any(a <= c <= b for a, b in done):
                continue
            local, explained = None, None
            centre = c
            for factor in WINDOWS:  # largest first; after a jump, the most local one that shows it
                half = max(factor * width, _MIN_HALF)
                if local is not None:  # closer windows around the jump found
                    centre = int(np.clip(np.searchsorted(t, local[1]), 0, len(t) - 1))
                a, b = max(centre - half, 0), min(centre + half, len(t) - 1)
                if b - a < 2 * _MIN_HALF:
                    continue
                every = max(int(np.ceil((b - a + 1) / _WINDOW)), 1)
                x, y = t[a:b + 1:every], columns[a:b + 1:every, :, j]
                outcome, found = _test(x, y, sigma[:, j], tested, lambda: RESOLVED * derivative_scales()[:, j],
                                       spacing, degree)
                if outcome == "jump" and found[0] >= 1 and \
                        abs(found[2]) * (x[-1] - x[0]) > PLAUSIBLE * 2.0 * derivative_scales()[found[0] - 1, j]:
                    outcome = "unfit"  # would move the derivative below more than it ever moves: several jumps seen as one
                if outcome == "jump" and local is not None and found[0] < local[0] and found[4] < local[4]:
                    break  # a lower order closer in, whose polynomial cannot hold the far one's break
                if outcome == "jump":
                    local, explained = found, explained or (a, b)
                elif local is not None:  # a smooth window closer in that disagrees: the far one misfit
                    if outcome == "smooth" and not _agrees(x, y, sigma[:, j], *local[:3]):
                        local = None
                    break
                elif outcome == "smooth":
                    explained = (a, b)
                    break
            if explained is not None:
                done.append(explained)
            if local is not None and local[0] <= max_order:  # a step above: no jump that matters
                k, tau, size, z, _ = local
                found_here.append(Jump(k, tau, j, size, z))
        jumps += found_here
    return sorted(jumps, key=lambda jump: (jump.order, -jump.z))
