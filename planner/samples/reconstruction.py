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
  standardized residual of q over its lowest 99 % above EXCESS at the best H: a jump does not
  move it), the noise of that joint is scaled by its square root, and the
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
from scipy.stats import chi2 as chi2_distribution

from .._validate import InputError
from ..trajectories.base import OwnSpan
from ..trajectories.pieces import PolynomialPieces
from .lsq_spline import SplineFit, fit_spline
from .noise import NoiseModel
from .spline_kernels import bspline_basis, bspline_sum

__all__ = ["EXCESS", "MIN_SPACING", "PROBE_SPAN", "SPACINGS", "LogFits", "SplineTrajectory",
           "fit_log", "spacings"]

SPACINGS = 1e-3 * 2.0 ** (np.arange(0, 24) / 2.0)  # candidate knot spacings H [s]
MIN_SPACING = 4e-3  # [s] (the same candidates at 1 and 10 kHz: more samples only narrow)
EXCESS = 1.5       # chi^2 per sample of the best fit beyond which the noise is scaled
TRIM = 0.99        # ... counted over this lower share of the samples
REST_QUANTILE = 0.9999
REST_INTERVALS = 40  # knot intervals at each end on which rest is tested
PROBE_SAMPLES = 60_000  # logs longer than this choose H on probes ...
PROBES = 2              # ... up to this many windows ...
PROBE_SPAN = 8.0        # ... of this many seconds


class SplineTrajectory(OwnSpan):
    """The reconstruction of a log: its least-squares B-spline ``fit`` (a
    :class:`~planner.samples.lsq_spline.SplineFit`), evaluated directly (compiled); the exact
    pieces on demand (``exact_pieces``, for pydrake and exports). Not extrapolated."""

    def __init__(self, fit: SplineFit) -> None:
        ends = fit.derivatives(np.array(fit.span), 0)[:, 0]
        super().__init__(ends[0], ends[1], fit.span[1] - fit.span[0], fit.degree)
        self.fit = fit
        self._start = fit.span[0]

    def _evaluate(self, t: np.ndarray, order: int, side: str) -> np.ndarray:
        return self.fit.derivatives(np.clip(t, 0.0, self.duration) + self._start, order)

    def exact_pieces(self) -> PolynomialPieces:
        return self.fit.pieces()

    def _describe(self) -> list[str]:
        return [f"least-squares spline of degree {self.fit.degree}, knots every "
                f"{1e3 * self.fit.spacing:.3g} ms"]


@dataclass
class LogFits:
    """The fits of a log (module docstring): ``times`` (T,) [s], ``columns`` (T, G+1, N) the
    given orders used, ``degree`` p, ``spacings`` [s] the candidates, ``fits`` {H: SplineFit}
    (on the probes for a long log: ``probes`` their (start, stop) sample ranges, else one
    range), ``rest`` (start, end) tied, ``noise`` the noise model (with the excess), ``detail``
    whether the excess is finer detail rather than scatter, ``jumps`` found."""

    times: np.ndarray
    columns: np.ndarray
    degree: int
    spacings: list[float]
    fits: dict[float, list[SplineFit]]
    probes: list[tuple[int, int]]
    rest: tuple[bool, bool]
    noise: NoiseModel
    detail: bool
    jumps: list[Any]

    @property
    def sigma(self) -> np.ndarray:
        return self.noise.sigma[:self.columns.shape[1]]

    @property
    def long(self) -> bool:
        return self.probes != [(0, len(self.times))]

    def global_fit(self, spacing: float) -> SplineFit:
        """The fit of all samples at ``spacing`` (the probes' fit where it is that)."""
        if not self.long and spacing in self.fits:
            return self.fits[spacing][0]
        return fit_spline(self.times, self.columns, self.sigma, spacing, self.degree, self.rest)

    def trajectory(self, spacing: float) -> SplineTrajectory:
        return SplineTrajectory(self.global_fit(spacing))


def spacings(times: np.ndarray, degree: int, orders: int) -> list[float]:
    """The candidate knot spacings [s] for samples at ``times`` with ``orders`` given columns."""
    step, span = float(np.median(np.diff(times))), float(times[-1] - times[0])
    least = max(3.0 * step / orders, MIN_SPACING)
    ok = [float(h) for h in SPACINGS if h >= least * (1 - 1e-9) and span / h >= 2 * degree + 2]
    if len(ok) < 3:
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
    v = np.abs(q[lag:] - q[:-lag]) / span
    a = np.abs(q[2 * lag:] - 2 * q[lag:-lag] + q[:-2 * lag]) / span
    centres = [float(times[int(np.argmax(v.max(axis=1))) + lag // 2]),
               float(times[int(np.argmax(a.max(axis=1))) + lag])]
    out: list[tuple[int, int]] = []
    for centre in centres[:PROBES]:
        start = min(max(centre - PROBE_SPAN / 2, times[0]), times[-1] - PROBE_SPAN)
        lo, hi = int(np.searchsorted(times, start)), int(np.searchsorted(times, start + PROBE_SPAN, side="right"))
        if not any(abs(lo - a) < (hi - lo) // 2 for a, _ in out):
            out.append((lo, hi))
    return out


def _robust(times: np.ndarray, columns: np.ndarray, fit: SplineFit) -> np.ndarray:
    """(N,) the mean squared standardized residual of q over its lower TRIM share: about 1 where
    the samples scatter as the noise model says (uniform rounding or Gaussian), and a jump,
    which misses on a few samples, does not move it."""
    r2 = ((fit.derivatives(times, 0)[:, 0] - columns[:, 0]) / fit.sigma[0][None, :]) ** 2
    keep = max(int(TRIM * len(r2)), 1)
    return np.mean(np.partition(r2, keep - 1, axis=0)[:keep], axis=0)


def _chi2(fit: SplineFit, samples: int) -> np.ndarray:
    """(N,) chi^2 of a fit per joint, summed over its columns."""
    return np.sum(fit.residual ** 2, axis=0) * samples


def _rest(times, columns, sigma, spacing, degree) -> tuple[bool, bool]:
    """The ends where tying the finest fit to rest is consistent with the samples (each end
    tested on its own REST_INTERVALS knot intervals)."""
    step = float(np.median(np.diff(times)))
    n = min(len(times), max(int(REST_INTERVALS * spacing / step), 4 * (degree + 1)))
    limit = chi2_distribution.ppf(REST_QUANTILE, degree - 1)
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
    candidates = spacings(times, degree, orders)
    sigma = noise.sigma[:orders]
    probes = _probes(times, columns[:, 0])
    rest = _rest(times, columns, sigma, candidates[0], degree)
    fits = {h: [fit_spline(times[a:b], columns[a:b], sigma, h, degree,
                           rest if (a, b) == (0, len(times)) else (rest[0] and a == 0, rest[1] and b == len(times)))
                for a, b in probes] for h in candidates}
    per_sample = {h: np.max([_robust(times[a:b], columns[a:b], f) for f, (a, b) in zip(fs, probes)], axis=0)
                  for h, fs in fits.items()}
    best = np.min(np.array(list(per_sample.values())), axis=0)  # (N,) over the candidates
    excess = np.where(best > EXCESS, np.sqrt(best), 1.0)
    fine, coarse = per_sample[candidates[0]], per_sample[candidates[min(2, len(candidates) - 1)]]
    detail = bool(np.any(excess > 1.0) and np.all(coarse[excess > 1.0] > 4.0 * fine[excess > 1.0]))
    if np.any(excess > 1.0):
        noise = noise.with_excess(excess)
        scaled = noise.sigma[:orders]
        for fs in fits.values():
            for f in fs:
                f.scale = f.scale * excess
                f.sigma = scaled
    finest = fits[candidates[0]][0] if len(probes) == 1 else \
        fit_spline(times, columns, noise.sigma[:orders], candidates[0], degree, rest, covariance=False)
    # jumps are tested against the scatter the samples show, not against detail finer than the
    # knots (a smooth misfit, which a break would fit better than a polynomial)
    coarse = candidates[min(6, len(candidates) - 1)]  # 8 x the finest spacing
    coarser = fits[coarse][0] if len(probes) == 1 else \
        fit_spline(times, columns, noise.sigma[:orders], coarse, degree, rest, covariance=False)
    jumps = find_jumps(times, columns, [finest, coarser], sigma if detail else noise.sigma[:orders],
                       candidates[0], degree, max_jump_order)
    return LogFits(np.asarray(times, float), columns, degree, candidates, fits, probes, rest,
                   noise, detail, jumps)
