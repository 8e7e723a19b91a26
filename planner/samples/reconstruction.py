"""The reconstruction of a log, without dynamics: least-squares B-splines at candidate knot
spacings, the ends at rest, the scatter beyond the noise model, the jumps the samples show.

A log with fewer derivatives G than the K a robot needs does not fix q^(K); it is fitted by
the least-squares B-spline of degree p = K + 1 (q^(K) continuous) through all its columns
(:func:`planner.samples.lsq_spline.fit_spline`, weighted by the noise model) at knot spacings
H from SPACINGS (1 ms x 2^(j/2), at least MIN_SPACING and three sample steps per given order).
Which H is the reconstruction is decided by the limit check (the bias-variance balance of the
limited signals, :mod:`planner.limits.logs`); this module provides the fits:

* **rest**: an end is tied to rest (the spline's first / last p coefficients equal: derivatives
  1..p-1 vanish there) when tying does not worsen the finest fit beyond the 99.99 % quantile of
  chi^2 with p - 1 degrees of freedom -- the samples' own say, however short the rest;
* **excess**: where the residual of every fit exceeds the noise model (the mean squared
  standardized residual of q over its lowest 99 %, ``SplineFit.trimmed``, above EXCESS at the
  best H: a jump does not move it), the noise of that joint is scaled by its square root, and the
  fit says whether the samples scatter (the residual is flat in H) or carry detail finer than
  the finest spacing resolves (it falls with H: a precise export of a fast motion);
* **jumps** (:mod:`planner.samples.jumps`): candidates where the fit misses most, tested by
  local model comparison.

Long logs are fitted at the candidate spacings on PROBES windows of PROBE_SPAN seconds where
the samples move fastest and accelerate most; the chosen H (and 2H) are then fitted globally
(banded: memory and time linear in the samples).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validate import InputError
from ..trajectories.base import OwnSpan
from ..trajectories.pieces import PolynomialPieces
from .lsq_spline import SplineFit, chi2_quantile, fit_spline
from .noise import NoiseModel
from .spline_kernels import bspline_basis, bspline_sum

__all__ = ["EXCESS", "MIN_SPACING", "PROBE_SPAN", "SPACINGS", "LogFits", "SplineTrajectory",
           "fit_log", "spacings"]

SPACINGS = 1e-3 * 2.0 ** (np.arange(0, 24) / 2.0)  # candidate knot spacings H [s]
MIN_SPACING = 4e-3  # [s] (the same candidates at 1 and 10 kHz: more samples only narrow)
EXCESS = 1.5       # chi^2 per sample of the best fit beyond which the noise is scaled
EXCESS_CANDIDATES = 4  # ... and the finest this many candidates (up to 2.8 x the finest spacing)
REST_QUANTILE = 0.9999
REST_INTERVALS = 40  # knot intervals at each end on which rest is tested
PROBE_SAMPLES = 60_000  # logs longer than this choose H on probes ...
PROBES = 2              # ... up to this many windows ...
PROBE_SPAN = 8.0        # ... of this many seconds
PROBE_BLOCK = 65_536    # samples per block of the search for them


class SplineTrajectory(OwnSpan):
    """The reconstruction of a log: its least-squares B-spline ``fit`` (a
    :class:`~planner.samples.lsq_spline.SplineFit`), evaluated directly (compiled); the exact
    pieces on demand (``exact_pieces``, for pydrake and exports). Not extrapolated; a long one
    is checked in one streamed pass (``streamed``)."""

    streamed = True

    def __init__(self, fit: SplineFit) -> None:
        ends = fit.derivatives(np.array(fit.span), 0)[:, 0]
        super().__init__(ends[0], ends[1], fit.span[1] - fit.span[0], fit.degree)
        self.fit = fit
        self._start = fit.span[0]

    def _evaluate(self, t: np.ndarray, order: int, side: str) -> np.ndarray:
        return self.fit.piecewise_derivatives(np.clip(t, 0.0, self.duration) + self._start, order)

    def exact_pieces(self) -> PolynomialPieces:
        return self.fit.pieces()

    def _describe(self) -> list[str]:
        return [f"least-squares spline of degree {self.fit.degree}, knots every "
                f"{1e3 * self.fit.spacing:.3g} ms"]


@dataclass
class LogFits:
    """The fits of a log (module docstring): ``times`` (T,) [s], ``columns`` (T, G+1, N) the
    given orders used, ``degree`` p, ``spacings`` [s] the candidates, ``probes`` the (start,
    stop) sample ranges the candidates are fitted on (one range, all samples, unless the log is
    long), ``rest`` (start, end) tied, ``noise`` the noise model (with the excess), ``detail``
    whether the excess is finer detail rather than scatter, ``jumps`` found; :meth:`at` the
    fits of a candidate (computed on first use)."""

    times: np.ndarray
    columns: np.ndarray
    degree: int
    spacings: list[float]
    probes: list[tuple[int, int]]
    rest: tuple[bool, bool]
    noise: NoiseModel
    detail: bool = False
    jumps: list[Any] = dataclasses.field(default_factory=list)
    _fits: dict[float, list[SplineFit]] = dataclasses.field(default_factory=dict, repr=False)
    _global: dict[float, SplineFit] = dataclasses.field(default_factory=dict, repr=False)

    def at(self, spacing: float) -> list[SplineFit]:
        """The fits at candidate ``spacing``, one per probe."""
        if spacing not in self._fits:
            n = len(self.times)
            self._fits[spacing] = [
                fit_spline(self.times[a:b], self.columns[a:b], self.sigma, spacing, self.degree,
                           (self.rest[0] and a == 0, self.rest[1] and b == n)) for a, b in self.probes]
        return self._fits[spacing]

    @property
    def sigma(self) -> np.ndarray:
        return self.noise.sigma[:self.columns.shape[1]]

    @property
    def long(self) -> bool:
        return self.probes != [(0, len(self.times))]

    def global_fit(self, spacing: float) -> SplineFit:
        """The fit of all samples at ``spacing`` (the probes' fit where it is that; the last
        two used are kept: the jump scan's fits serve the check where it chooses their spacing)."""
        if not self.long:
            return self.at(spacing)[0]
        fit = self._global.pop(spacing, None) or fit_spline(
            self.times, self.columns, self.sigma, spacing, self.degree, self.rest,
            trimmed=False)  # the probes' fits decide the excess
        self._global[spacing] = fit
        while len(self._global) > 2:
            self._global.pop(next(iter(self._global)))  # the least recently used
        return fit

    def trajectory(self, spacing: float) -> SplineTrajectory:
        return SplineTrajectory(self.global_fit(spacing))


def spacings(times: np.ndarray, degree: int, orders: int, resting: bool = False) -> list[float]:
    """The candidate knot spacings [s] for samples at ``times`` with ``orders`` given columns
    (at least three; a log that rests throughout, whose every fit is the same, may have one:
    the smallest that fits)."""
    step, span = float(np.median(np.diff(times))), float(times[-1] - times[0])
    least = max(3.0 * step / orders, MIN_SPACING)
    ok = [float(h) for h in SPACINGS if h >= least * (1 - 1e-9) and span / h >= 2 * degree + 2]
    if resting and not ok:
        ok = [max(least, span / (2 * degree + 2))]
    if len(ok) < (1 if resting else 3):
        raise InputError(f"{len(times)} samples over {span:g} s are too coarse (or too few) to "
                         f"reconstruct the derivatives the robot needs (knot spacings of at least "
                         f"{1e3 * least:.3g} ms, at least {2 * degree + 2} knot intervals)")
    return ok


def _probes(times: np.ndarray, q: np.ndarray) -> list[tuple[int, int]]:
    """Sample ranges of up to PROBES windows of PROBE_SPAN s centred on the fastest motion and
    on the largest acceleration (over 20 ms differences); the whole log when it is short."""
    if len(times) <= PROBE_SAMPLES or times[-1] - times[0] <= PROBES * PROBE_SPAN:
        return [(0, len(times))]
    lag = max(int(round(0.02 / float(np.median(np.diff(times))))), 1)
    span = np.ptp(q, axis=0) + 1e-300
    n = len(times)
    fastest = _first_largest(lambda a, b: np.abs(q[a + lag:b + lag] - q[a:b]) / span, n - lag)
    sharpest = _first_largest(lambda a, b: np.abs(q[a + 2 * lag:b + 2 * lag] - 2 * q[a + lag:b + lag] + q[a:b]) / span,
                              n - 2 * lag)
    centres = [float(times[fastest + lag // 2]), float(times[sharpest + lag])]
    out: list[tuple[int, int]] = []
    for centre in centres[:PROBES]:
        start = min(max(centre - PROBE_SPAN / 2, times[0]), times[-1] - PROBE_SPAN)
        lo, hi = int(np.searchsorted(times, start)), int(np.searchsorted(times, start + PROBE_SPAN, side="right"))
        if not any(abs(lo - a) < (hi - lo) // 2 for a, _ in out):
            out.append((lo, hi))
    return out


def _first_largest(measure, count: int) -> int:
    """np.argmax(measure(0, count).max(axis=1)), ``measure(a, b)`` (b - a, N) evaluated
    PROBE_BLOCK rows at a time (no (T, N) temporaries)."""
    best, where = -np.inf, 0
    for a in range(0, count, PROBE_BLOCK):
        largest = measure(a, min(a + PROBE_BLOCK, count)).max(axis=1)
        k = int(np.argmax(largest))
        if largest[k] > best:  # the first of equal ones, as argmax
            best, where = largest[k], a + k
    return where


def _chi2(fit: SplineFit, samples: int) -> np.ndarray:
    """(N,) chi^2 of a fit per joint, summed over its columns."""
    return np.sum(fit.residual ** 2, axis=0) * samples


def _rest(times, columns, sigma, spacing, degree) -> tuple[bool, bool]:
    """The ends where tying the finest fit to rest is consistent with the samples (each end
    tested on its own REST_INTERVALS knot intervals)."""
    step = float(np.median(np.diff(times)))
    n = min(len(times), max(int(REST_INTERVALS * spacing / step), 4 * (degree + 1)))
    limit = chi2_quantile(REST_QUANTILE, degree - 1)
    out = []
    for part, tie in ((slice(0, n), (True, False)), (slice(len(times) - n, len(times)), (False, True))):
        t, y = times[part], columns[part]
        if (t[-1] - t[0]) / spacing < 2 * degree + 2:
            out.append(False)
            continue
        free = fit_spline(t, y, sigma, spacing, degree, covariance=False)
        base = _chi2(free, len(t))
        scale = np.maximum(base / max(len(t) * y.shape[1] - (len(free.knots) - degree - 1), 1), 1.0)
        tied = fit_spline(t, y, sigma, spacing, degree, tie, covariance=False)
        out.append(bool(np.all((_chi2(tied, len(t)) - base) / scale <= limit)))
    return out[0], out[1]


def fit_log(times: np.ndarray, columns: np.ndarray, noise: NoiseModel, degree: int,
            max_jump_order: int) -> LogFits:
    """The fits of a log (module docstring): ``columns`` (T, G+1, N) at ``times`` (T,) [s] with
    ``noise``, B-splines of ``degree``; jumps of orders 0..``max_jump_order`` tested."""
    from .jumps import find_jumps

    orders = columns.shape[1]
    resting = bool(np.all(np.ptp(columns[:, 0], axis=0) <= 2.0 * noise.units[0] + 1e-12 * np.abs(columns[:, 0]).max(axis=0)))
    candidates = spacings(times, degree, orders, resting)
    sigma = noise.sigma[:orders]
    probes = _probes(times, columns[:, 0])
    rest = _rest(times, columns, sigma, candidates[0], degree)
    fits = LogFits(np.asarray(times, float), columns, degree, candidates, probes, rest, noise)
    first = candidates[:EXCESS_CANDIDATES]
    per_sample = {h: np.max([f.trimmed for f in fits.at(h)], axis=0) for h in first}
    best = np.min(np.array(list(per_sample.values())), axis=0)  # (N,) over the candidates
    excess = np.where(best > EXCESS, np.sqrt(best), 1.0)
    fine, coarse = per_sample[first[0]], per_sample[first[min(2, len(first) - 1)]]
    detail = bool(np.any(excess > 1.0) and np.all(coarse[excess > 1.0] > 4.0 * fine[excess > 1.0]))
    if np.any(excess > 1.0):
        fits.noise = noise = noise.with_excess(excess)
        scaled = noise.sigma[:orders]
        for fs in fits._fits.values():
            for f in fs:
                f.scale = f.scale * excess
                f.sigma = scaled
    # jumps are tested against the scatter the samples show, not against detail finer than the
    # knots (a smooth misfit, which a break would fit better than a polynomial); candidates
    # from the finest fit and one of 8 x its spacing
    coarse_spacing = candidates[min(6, len(candidates) - 1)]
    fits.detail = detail
    fits.jumps = find_jumps(times, columns, [fits.global_fit(candidates[0]), fits.global_fit(coarse_spacing)],
                            sigma if detail else noise.sigma[:orders], candidates[0], degree, max_jump_order)
    return fits
