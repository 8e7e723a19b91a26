"""The limit check of a smoothed log (``check FILE --smooth``): exact check, bands for the data.

The smoothed log (:func:`planner.trajectories.smoothed.smooth` of a log) is an exact piecewise
polynomial built from the samples -- their linear interpolant, smoothed by m boxes of width
w -- and is checked exactly (it is what an export of it commands). How well the samples fix the
smoothing of the motion they record is each peak's band, e = e_interp + e_round:

* e_interp: the change of the signals (utilisations rho) when every other sample is smoothed
  instead, max-filtered over +-w (the linear interpolant's error ~ h^2 grows 4-fold at 2h, so
  this is about 3 times the error at h: conservative);
* e_round: the rounding of the samples (noise sigma per joint, :func:`planner.limits.logs.noise`)
  moves y^(k) by at most 2^k sigma / w^k (y^(k) is a k-fold difference of averages of the
  samples at spacing w), carried to rho by the signals' sensitivities as in
  :mod:`planner.limits.logs` (Z = 4 standard deviations, a triangle bound).

The verdict is the bands' (feasible, violated, undecided), as for a log.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from scipy.ndimage import maximum_filter1d

from ..trajectories.smoothed import Smoothed, smooth_samples
from .evaluation import evaluate
from .logs import Z, _sensitivity, _utilisation, noise, peak_bands
from .ranges import admissible_ranges
from .report import LimitReport

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["check_smoothed_log"]


def check_smoothed_log(robot: ElasticRobot, smoothed: Smoothed, margin: float, rate: float,
                       refine: bool, rigid: bool, notes: list[str], check) -> LimitReport:
    """check_limits of a smoothed log (module docstring); ``check`` is the check of a
    trajectory (``planner.limits.check._check``)."""
    log = smoothed.original
    report = check(robot, smoothed, margin, rate, None, refine, rigid, notes)
    ranges = admissible_ranges(robot, margin)
    t = report.t
    rho = _utilisation(robot, report.signals("elastic"), ranges)
    keep = np.union1d(np.arange(0, len(log.times), 2), [len(log.times) - 1])
    coarse = smooth_samples(log.times[keep], log.samples[keep, 0], smoothed.box_widths)
    other = _utilisation(robot, evaluate(robot, coarse.derivatives, t).signals(), ranges)
    width = float(smoothed.box_widths[0]) if len(smoothed.box_widths) else 1e-3
    step = float(np.median(np.diff(t)))
    interp = maximum_filter1d(np.abs(rho - other), size=max(int(2 * width / step) | 1, 1), axis=0)
    K = robot.required_order
    sensitivity = _sensitivity(robot, smoothed, ranges, K)           # (C, K+1, N)
    sigma = noise(log, 1)[0]                                          # (N,)
    k = np.arange(K + 1.0)
    std = (2.0 ** k / width ** k)[:, None] * sigma[None, :]           # (K+1, N)
    var = np.broadcast_to(Z * np.einsum("ckl,kl->c", sensitivity, std), rho.shape)
    report.bands = peak_bands(report, rho, interp + var, var)
    worst = max(report.bands, key=lambda b: b.hi - b.lo)
    report.notes.append(
        f"the smoothed motion is an exact polynomial of the samples, checked exactly; the bands "
        f"are how well the samples fix the same smoothing of the motion they record: smoothing "
        f"every other sample instead moves a utilisation by up to {100 * float(interp.max()):.2g} % "
        f"of its limit, the rounding by up to {100 * float(var.max()):.2g} % (4 sigma); widest "
        f"band {100 * (worst.hi - worst.lo):.2g} % ({worst.joint} {worst.quantity.replace('_', ' ')})")
    return report
