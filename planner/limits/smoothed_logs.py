"""The uncertainty of a smoothed log (``check FILE --smooth``): exact check, bands for the data.

The smoothed log (:func:`planner.trajectories.smoothed.smooth` of a log) is an exact piecewise
polynomial built from the samples -- their linear interpolant, smoothed by m boxes of width
w -- and is checked exactly (it is what an export of it commands). How well the samples fix the
smoothing of the motion they record is each peak's band (:class:`Smoothing`), e = e_interp +
e_round:

* e_interp: the change of the utilizations rho when every other sample is smoothed instead,
  max-filtered over +-w (the linear interpolant's error ~ h^2 grows 4-fold at 2h, so this is
  about 3 times the error at h: conservative);
* e_round: the noise of the samples (the noise model's sigma per joint,
  :mod:`planner.samples.noise`) moves y^(k) by at most 2^k sigma / w^k (y^(k) is a k-fold
  difference of averages of the samples at spacing w), carried to rho by the signals'
  sensitivities (central differences at SENSITIVITY_POINTS times, their largest value) as Z
  standard deviations, summed over the orders and joints (a triangle bound).

The verdict is the bands' (feasible, violated, undecided), as for a log.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.ndimage import maximum_filter1d

from ..trajectories.smoothed import smooth_samples
from .evaluation import evaluate
from .logs import Z, _sensitivities, utilization
from .peaks import candidates
from .ranges import admissible_ranges
from .report import Band, Bands

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

    from .report import LimitReport

__all__ = ["SENSITIVITY_POINTS", "Smoothing"]

SENSITIVITY_POINTS = 32


class Smoothing:
    """The uncertainty of a smoothed log (module docstring): ``trajectory`` the smoothed motion."""

    kind = "smoothing"

    def __init__(self, robot: ElasticRobot, smoothed: Any, margin: float = 0.0) -> None:
        self.trajectory = smoothed
        self.ranges = admissible_ranges(robot, margin)
        self.method = smoothed.describe_smoothing()

    def bands(self, robot: ElasticRobot, report: LimitReport) -> Bands:
        smoothed, log = self.trajectory, self.trajectory.original
        t = report.t
        rho = utilization(report.signals("elastic"), self.ranges)
        keep = np.union1d(np.arange(0, len(log.times), 2), [len(log.times) - 1])
        coarse = smooth_samples(log.times[keep], log.samples[keep, 0], smoothed.box_widths)
        other = utilization(evaluate(robot, coarse.derivatives, t).signals(), self.ranges)
        width = float(smoothed.box_widths[0]) if len(smoothed.box_widths) else 1e-3
        step = float(np.median(np.diff(t)))
        interp = maximum_filter1d(np.abs(rho - other), size=max(int(2 * width / step) | 1, 1), axis=0)
        K = robot.required_order
        at = np.linspace(0.0, smoothed.duration, SENSITIVITY_POINTS)
        qd = smoothed.derivatives(at, K)
        grad = np.abs(_sensitivities(robot, self.ranges, qd, np.zeros_like(qd))).max(axis=0)  # (C, K+1, N)
        sigma = log.noise.sigma[0]                                        # (N,)
        k = np.arange(K + 1.0)
        std = (2.0 ** k / width ** k)[:, None] * sigma[None, :]           # (K+1, N)
        var = Z * np.einsum("ckl,kl->c", grad, std)                       # (C,)
        e = interp + var[None, :]
        bands = []
        for c, (check, found) in enumerate(zip(report.checks, candidates(rho))):
            peak = (100.0 - check.margin_percent) / 100.0
            index = np.r_[found, int(np.argmin(np.abs(t - check.time)))]
            lo = max(float(np.max(rho[found, c] - e[found, c])) if found.size else 0.0, peak - float(var[c]), 0.0)
            hi = max(float(np.max(rho[index, c] + e[index, c])), peak + float(var[c]))
            reach = t[index][rho[index, c] + e[index, c] >= lo]
            bands.append(Band(check.joint, check.quantity, peak, min(lo, peak), hi, check.allowed_percent / 100.0,
                              float(reach.min()), float(reach.max()), float(var[c] / max(float(e[index[-1], c]), 1e-300))))
        worst = max(bands, key=lambda b: b.hi - b.lo)
        note = (f"the smoothed motion is an exact polynomial of the samples, checked exactly; the bands "
                f"are how well the samples fix the same smoothing of the motion they record: smoothing "
                f"every other sample instead moves a utilization by up to {100 * float(interp.max()):.2g} % "
                f"of its limit, the noise by up to {100 * float(var.max()):.2g} % ({Z:g} sigma); widest "
                f"band {100 * (worst.hi - worst.lo):.2g} % ({worst.joint} {worst.quantity.replace('_', ' ')})")
        return Bands(bands, [], [note], log.noise.describe())
