"""The limit check of a long log (hours at 1 kHz) in bounded memory, with progress.

A log whose reconstruction needs more spline coefficients than one fit holds
(``logs.MAX_COEFFICIENTS`` at the smallest knot spacing: ~10 s at 4 ms) is checked so:

1. **knot spacing H** from probes: the reconstruction of :mod:`planner.limits.logs` (its
   candidates, bands and choice) runs on up to PROBES windows of PROBE_SPAN seconds centred
   where the samples move fastest and accelerate most; H is the candidate whose widest band
   over the probes is narrowest; the noise above the print precision, the signals'
   sensitivities and the bias inflation are the largest the probes show;
2. **windowed fits** at H and 2H (:func:`planner.trajectories.lsq_spline.fit_windowed`: one
   global spline stitched from overlapping banded fits, C^K everywhere);
3. **jumps** tested on all samples as for short logs;
4. **one pass over the samples** (the check grid is the log's own samples), CHUNK at a time:
   the elastic model of the H fit, the 2H fit for the bias, the covariance for the variance,
   e and the running maxima per check (peak, band ends, violation intervals); the band's time
   range is kept to 1 s blocks; a progress line on stderr every PROGRESS_SECONDS;
5. the peaks refined around their best samples (as every check refines them).

The report holds every REPORT_EVERY-th sample (at most REPORT_SAMPLES) of the grid for plots;
its peaks, bands and violations come from every sample. The rigid peak beside each check is
that of the kept samples.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.ndimage import maximum_filter1d

from ..trajectories.base import OwnSpan
from ..samples.jumps import find_jumps
from ..samples.lsq_spline import WindowedFit, fit_windowed
from .evaluation import Evaluation, _join, evaluate, rigid_model
from .logs import (MAX_JUMP_ORDER, Z, Reconstruction, _jump_message, _notes, _utilisation, log_data,
                   noise, reconstruct)
from .peaks import refined_peaks, violation_intervals
from .ranges import QUANTITIES, admissible_ranges
from .report import Band, LimitCheck, LimitReport

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["CHUNK", "LongLogFit", "check_long_log"]

CHUNK = 20_000          # samples per step of the pass
PROBES = 2              # probe windows for the choice of H ...
PROBE_SPAN = 8.0        # ... of this many seconds each
BLOCK = 1000            # samples per block of the band's time range
REPORT_SAMPLES = 100_000
PROGRESS_SECONDS = 2.0


@dataclass
class _Window:
    """A part of a log, as the reconstruction reads one."""

    times: np.ndarray
    samples: np.ndarray
    units: Any
    time_unit: Any
    given_order: int

    @property
    def duration(self) -> float:
        return float(self.times[-1])


class LongLogFit(OwnSpan):
    """The reconstruction of a long log: a :class:`WindowedFit` evaluated by its B-spline (its
    exact pieces would not fit in memory); not extrapolated, ``default_tail`` 0."""

    def __init__(self, fit: WindowedFit) -> None:
        ends = fit.derivatives(np.array(fit.span), 0)[:, 0]
        super().__init__(ends[0], ends[1], fit.span[1], fit.degree)
        self.fit = fit

    def _evaluate(self, t: np.ndarray, order: int, side: str) -> np.ndarray:
        return self.fit.derivatives(np.clip(t, 0.0, self.duration), order)


def _probe_centres(t: np.ndarray, q: np.ndarray) -> list[float]:
    """Times of the fastest motion and of the largest acceleration (over 20 ms differences)."""
    lag = max(int(round(0.02 / float(np.median(np.diff(t))))), 1)
    span = np.ptp(q, axis=0) + 1e-300
    v = np.abs(q[lag:] - q[:-lag]) / span
    a = np.abs(q[2 * lag:] - 2 * q[lag:-lag] + q[:-2 * lag]) / span
    return [float(t[int(np.argmax(v.max(axis=1))) + lag // 2]), float(t[int(np.argmax(a.max(axis=1))) + lag])]


def _choose(robot: ElasticRobot, sampled: Any, ranges) -> tuple:
    """(H, noise excess (N,), sensitivities (C, K+1, N), probe starts, bias inflation) from the
    probes."""
    t, y = sampled.times, sampled.samples
    widths: dict[float, float] = {}
    inflations: list[dict] = []
    excess, sensitivity, starts = np.ones(y.shape[2]), None, []
    for centre in _probe_centres(t, y[:, 0])[:PROBES]:
        start = min(max(centre - PROBE_SPAN / 2, t[0]), t[-1] - PROBE_SPAN)
        if any(abs(start - s) < PROBE_SPAN / 2 for s in starts):
            continue
        starts.append(start)
        lo, hi = np.searchsorted(t, start), np.searchsorted(t, start + PROBE_SPAN, side="right")
        window = _Window(t[lo:hi] - t[lo], y[lo:hi], sampled.units, sampled.time_unit, sampled.given_order)
        recon, _, sens = reconstruct(robot, window, ranges)
        for h, w in recon.widths.items():
            widths[h] = max(widths.get(h, 0.0), w)
        inflations.append(recon.inflations)
        base = noise(window, y.shape[1])[0]
        excess = np.maximum(excess, recon.sigma[0] / np.maximum(base, 1e-300))
        sensitivity = sens if sensitivity is None else np.maximum(sensitivity, sens)
    best = min(widths, key=lambda h: (widths[h], -h))
    inflation = max(i.get(best, 1.0) for i in inflations)
    return best, excess, sensitivity, starts, inflation


class _Peak:
    """Running maxima of one check over the pass."""

    def __init__(self, blocks: int) -> None:
        self.rho, self.index, self.value = -np.inf, 0, 0.0
        self.hi = self.lo = -np.inf
        self.block_hi = np.full(blocks, -np.inf)
        self.violations: list[tuple[float, float]] = []


def check_long_log(robot: ElasticRobot, sampled: Any, margin: float, refine: bool, rigid: bool,
                   notes: list[str], progress: bool = False) -> LimitReport:
    """check_limits of a long log (module docstring)."""
    clock = time.monotonic()
    ranges = admissible_ranges(robot, margin)
    K, degree, t, y, sigma, rest = log_data(robot, sampled)
    spacing, excess, sensitivity, probes, inflation = _choose(robot, sampled, ranges)
    sigma = sigma * np.maximum(excess, 1.0)[None, :]
    fits = [fit_windowed(t, y, sigma, h, degree, rest) for h in (spacing, 2 * spacing)]
    for f in fits:
        f.scale_noise(np.maximum(excess, 1.0))
    fine, coarse = LongLogFit(fits[0]), LongLogFit(fits[1])
    fitted = np.concatenate([fits[0].derivatives(t[a:a + CHUNK], 0)[:, 0] for a in range(0, len(t), CHUNK)])
    jumps = find_jumps(t, y[:, 0], fitted, sigma[0], spacing, degree, min(K - 1, MAX_JUMP_ORDER))
    del fitted
    labels = [(r, j) for r in ranges for j in np.flatnonzero(np.isfinite(r.half))]
    step = float(np.median(np.diff(t)))
    pad = int(np.ceil(2 * spacing / step)) + 1
    keep = max(1, int(np.ceil(len(t) / REPORT_SAMPLES)))
    peaks = [_Peak(int(np.ceil(len(t) / BLOCK))) for _ in labels]
    kept: list[Evaluation] = []
    said = clock
    for a in range(0, len(t), CHUNK):
        b = min(a + CHUNK, len(t))
        lo, hi = max(a - pad, 0), min(b + pad, len(t))
        grid = evaluate(robot, fine.derivatives, t[lo:hi])
        sig = grid.signals()
        rho = _utilisation(robot, sig, ranges)
        other = _utilisation(robot, evaluate(robot, coarse.derivatives, t[lo:hi]).signals(), ranges)
        other = rho + inflation * (other - rho)
        var = Z * np.einsum("ckl,tkl->tc", sensitivity, fits[0].std(t[lo:hi], K))
        e = maximum_filter1d(np.abs(rho - other), size=2 * pad + 1, axis=0) + var
        inner = slice(a - lo, b - lo)
        rho, e, times = rho[inner], e[inner], t[a:b]
        for c, (r, j) in enumerate(labels):
            peak = peaks[c]
            k = int(np.argmax(rho[:, c]))
            if rho[k, c] > peak.rho:
                peak.rho, peak.index, peak.value = float(rho[k, c]), a + k, float(sig[r.quantity][inner][k, j])
            peak.hi = max(peak.hi, float((rho[:, c] + e[:, c]).max()))
            peak.lo = max(peak.lo, float((rho[:, c] - e[:, c]).max()))
            up = rho[:, c] + e[:, c]
            for block in range(a // BLOCK, (b - 1) // BLOCK + 1):
                part = up[max(block * BLOCK - a, 0):min((block + 1) * BLOCK - a, b - a)]
                if part.size:
                    peak.block_hi[block] = max(peak.block_hi[block], float(part.max()))
            for start, end in violation_intervals(times, rho[:, c], r.allowed):
                if peak.violations and start <= peak.violations[-1][1] + 1.5 * step:
                    peak.violations[-1] = (peak.violations[-1][0], end)
                else:
                    peak.violations.append((start, end))
        index = np.arange(a + (-a) % keep, b, keep) - lo
        kept.append(Evaluation(grid.t[index], grid.motion[index],
                               replace(grid.elastic, **{f: getattr(grid.elastic, f)[index] for f in
                                                        ("tau", "theta", "theta_dot", "theta_ddot", "u", "deflection")}),
                               None))
        if progress and (time.monotonic() - said >= PROGRESS_SECONDS or b == len(t)):
            said = time.monotonic()
            print(f"limit-check check: {b:,} / {len(t):,} samples ({100 * b / len(t):.0f} %), "
                  f"{said - clock:.0f} s", file=sys.stderr, flush=True)
    report_t = np.concatenate([k.t for k in kept])
    motion = np.concatenate([k.motion for k in kept])
    elastic = _join([k.elastic for k in kept])
    rigid_result = rigid_model(robot, motion) if rigid else None
    refined, extra = {}, 0
    if refine:
        around = np.unique(np.concatenate([np.arange(p.index - 2, p.index + 3) for p in peaks]).clip(0, len(t) - 1))
        at = lambda x: evaluate(robot, fine.derivatives, x).signals()
        refined, extra = refined_peaks(at, t[around], at(t[around]), ranges)
    checks, bands = [], []
    rigid_signals = Evaluation(report_t, motion, elastic, rigid_result).signals("rigid") if rigid else None
    for c, (r, j) in enumerate(labels):
        p = peaks[c]
        best = max(refined.get((r.quantity, j), (p.rho, t[p.index], p.value)), (p.rho, float(t[p.index]), p.value))
        rigid_peak = None
        if rigid_signals is not None:
            x = rigid_signals[r.quantity]
            rigid_peak = float(x[int(np.argmax(r.utilization(x)[:, j])), j])
        checks.append(LimitCheck(robot.joint_names[j], r.quantity, QUANTITIES[r.quantity][0], best[2],
                                 best[1], r.limit(j, best[2]), 100.0 * (1.0 - best[0]),
                                 100.0 * r.allowed, p.violations or ([(best[1], best[1])] if best[0] > r.allowed else []),
                                 rigid_peak))
        lo = min(p.lo, best[0])
        hi = max(p.hi, best[0] + (p.hi - p.rho))
        reach = np.flatnonzero(p.block_hi >= lo)
        bands.append(Band(robot.joint_names[j], r.quantity, best[0], lo, hi, r.allowed,
                          float(t[reach[0] * BLOCK]), float(t[min((reach[-1] + 1) * BLOCK, len(t)) - 1]), 0.0))
    recon = Reconstruction(spacing, degree, sigma, rest, jumps, fine, {}, [], inflation)
    report = LimitReport(
        robot=robot.name, joints=list(robot.joint_names), duration=float(sampled.duration), tail=0.0,
        rate=1.0 / step, margin=float(margin), checks=checks, t=report_t, motion=motion,
        elastic=elastic, rigid=rigid_result, samples=len(t) + extra, notes=list(notes), bands=bands,
        jumps=[_jump_message(robot, jump, 0.0) for jump in jumps], reconstruction=recon)
    report.notes += _notes(robot, sampled, recon, bands, sensitivity) + [
        f"long log: {len(t):,} samples checked in one pass (the grid is the log's samples), fitted in "
        f"{len(fits[0].windows)} overlapping windows; knot spacing chosen on {len(probes)} probe(s) of "
        f"{PROBE_SPAN:g} s where it moves fastest; the report's arrays hold every {keep}-th sample "
        f"(for plots), peaks and bands come from every sample; {time.monotonic() - clock:.0f} s"]
    return report
