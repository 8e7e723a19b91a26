"""The limit check of a log: the motion reconstructed with a known uncertainty, peaks with bands.

A log (positions, maybe velocities and accelerations, fewer derivatives than the K the robot
needs) does not fix q^(K); its values are rounded (d printed digits: error uniform in +-half a
unit of the last digit, std unit / sqrt(12)) or noisy. The check therefore

1. **reconstructs** q(t) as the least-squares B-spline of degree K + 1 (q^(K) continuous) with
   knot spacing H far coarser than the samples (:mod:`planner.trajectories.lsq_spline`), tied
   to rest at an end where the log rests there. The noise sigma of each column is the
   rounding of its print precision (CSV: the digits detected per column; binary NPZ/bags:
   float precision), raised where the fit's residual shows more (sensor noise, jitter of t);
2. **propagates** the uncertainty to the limited signals x (motor torque, motor velocity,
   spring torque, deflection, position), as utilisation rho = |x| / limit:
   * variance: the coefficient covariance sigma^2 A^-1 gives the std of every derivative
     q_l^(k)(t) of the fit; the signals' sensitivities |d x_i / d q_l^(k)| are taken by finite
     differences of the elastic inverse dynamics at SENSITIVITY_POINTS times (their largest
     value); e_var(t) = Z sum_{k,l} |d rho / d q_l^(k)| std(q_l^(k)(t)) (a triangle bound);
   * bias: the change of the signals between the fits of spacing H and 2H, e_bias(t) =
     max over +-H of |rho_H - rho_2H| (for an error ~ H^m this is (2^m - 1) times the error
     of the H fit: conservative), scaled up to the largest such change of any finer candidate
     spacing beyond both fits' variance parts (an error grows with H: a coarse pair of fits
     that both miss a feature shorter than H agree with each other, and would understate it --
     measured on a Ruckig motion smoothed by 4 ms boxes, whose bands missed the exact motor
     torque peaks by up to 8 %; changes within the noise of the finer fits do not count);
   and the band of a peak is [max_t (rho_H - e), max_t (rho_H + e)], e = e_bias + e_var;
3. **chooses H** from SPACINGS (1 ms x 2^(j/2), at least 4 ms and three sample steps) as the one whose
   widest band (on a selection grid) is narrowest: the bias-variance balance of the signals
   that are limited, not of q. The candidates are absolute times, so more samples or more
   digits (a smaller variance for every H, the same bias) can only narrow the chosen band;
4. **tests smoothness** (:mod:`planner.trajectories.jumps`): a jump of q^(k), k < K, that the
   samples show makes the motor torque impulsive: the motion is not feasible as given.

Verdicts: ``feasible`` (every band's upper end within the allowed utilisation), ``violated``
(some band's lower end above it, or a jump), ``undecided`` (a band straddles a limit).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.ndimage import maximum_filter1d

from .._validate import MAX_LOG_SAMPLES, InputError
from ..trajectories.base import Hold
from ..samples.jumps import Jump, find_jumps
from ..samples.lsq_spline import SplineFit, fit_spline, rests
from ..trajectories.pieces import PiecewiseTrajectory
from ..samples.sampled import SampledTrajectory, derivative_name
from .evaluation import evaluate, signals
from .ranges import QUANTITIES, admissible_ranges
from .report import Band, LimitReport

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["SPACINGS", "Z", "LogFit", "check_log", "noise", "peak_bands", "reconstruct"]

Z = 4.0  # standard deviations in the variance part of a band
SPACINGS = 1e-3 * 2.0 ** (np.arange(0, 24) / 2.0)  # candidate knot spacings H [s]
MIN_SPACING = 4e-3  # [s] (the same candidates at 1 and 10 kHz: more samples only narrow)
SELECTION_POINTS = 1500  # grid on which H is chosen
SENSITIVITY_POINTS = 32  # times at which the signals' sensitivities are differenced
MAX_COEFFICIENTS = 2500  # spline coefficients of one fit at most (dense covariance)
MAX_JUMP_ORDER = 6  # derivatives tested for jumps: 0..min(K - 1, this)


class LogFit(PiecewiseTrajectory):
    """The reconstructed motion of a log: the least-squares spline as exact pieces; not
    extrapolated (``default_tail`` 0). ``fit`` the :class:`SplineFit`."""

    fit: SplineFit

    def __init__(self, fit: SplineFit) -> None:
        pieces = fit.pieces()
        ends = pieces.derivatives(pieces.breakpoints[[0, -1]], 0)[:, 0]
        super().__init__(ends[0], ends[1], pieces, fit.degree)
        self.fit = fit

    @property
    def breakpoints(self) -> np.ndarray:
        return np.array([])  # q^(K+1) jumps at the knots; q^(K) and the torques do not

    @property
    def default_tail(self) -> float:
        return 0.0

    def _rest_masks(self, t: np.ndarray, side: str) -> tuple[np.ndarray, np.ndarray]:
        none = np.zeros(t.shape, dtype=bool)
        return none, none  # the log's own ends: it need not rest there

    def _evaluate(self, t: np.ndarray, order: int, side: str) -> np.ndarray:
        return self.position.derivatives(np.clip(t, 0.0, self.duration), order, side)


@dataclass
class Reconstruction:
    """How a log was reconstructed: knot ``spacing`` H [s], ``degree``, the noise ``sigma``
    (G+1, N) per column, the ``rest`` ends, the ``jumps`` found, ``trajectory`` (the fit,
    :class:`LogFit`), ``widths`` {H: widest band} of the candidates, ``notes``."""

    spacing: float
    degree: int
    sigma: np.ndarray
    rest: tuple[bool, bool]
    jumps: list[Jump]
    trajectory: LogFit
    widths: dict[float, float]
    notes: list[str]
    inflation: float = 1.0

    def to_dict(self) -> dict[str, Any]:
        return {"knot_spacing": self.spacing, "degree": self.degree,
                "noise": np.asarray(self.sigma).tolist(), "rest": list(self.rest),
                "candidates": {f"{h:.6g}": w for h, w in self.widths.items()}}


def noise(sampled: SampledTrajectory, orders: int) -> np.ndarray:
    """sigma (orders, N) of the first ``orders`` columns: rounding unit / sqrt(12) where the
    print precision is known (``sampled.units``), float precision otherwise; the rounding of
    t enters q as |q_dot| sigma_t (unless the printed times lie on an exact uniform grid)."""
    y = sampled.samples[:, :orders]
    scale = np.abs(y).max(axis=0)
    units = getattr(sampled, "units", None)
    unit = np.asarray(units, float)[:orders] if units is not None else 4e-16 * scale
    sigma = np.maximum(unit, 2e-16 * scale + 1e-300) / np.sqrt(12.0)
    t_unit = getattr(sampled, "time_unit", None)
    t = sampled.times
    uniform = np.abs(t - np.linspace(t[0], t[-1], len(t))).max() <= 1e-9 * (t[-1] - t[0]) / len(t)
    if t_unit and not uniform:  # printed times on an exact grid (k / rate) carry no rounding
        speed = np.abs(np.diff(y[:, 0], axis=0) / np.diff(sampled.times)[:, None]).max(axis=0)
        sigma[0] = np.hypot(sigma[0], speed * t_unit / np.sqrt(12.0))
    return sigma


def is_long(sampled: Any, degree: int) -> bool:
    """Whether one fit at the smallest candidate spacing would need MAX_COEFFICIENTS or more (the
    log is then checked in one streamed pass, :mod:`planner.limits.long_logs`)."""
    t = sampled.times
    step = float(np.median(np.diff(t)))
    smallest = min((h for h in SPACINGS if h >= max(3 * step, MIN_SPACING)), default=SPACINGS[-1])
    return (t[-1] - t[0]) / smallest + degree >= MAX_COEFFICIENTS


def _spacings(t: np.ndarray, order: int) -> list[float]:
    step, span = float(np.median(np.diff(t))), float(t[-1] - t[0])
    ok = [h for h in SPACINGS if h >= max(3 * step, MIN_SPACING) and span / h >= 2 * order + 2 and span / h + order < MAX_COEFFICIENTS]
    if len(ok) < 3:
        raise InputError(f"{len(t)} samples over {span:g} s are too coarse (or too few) to "
                         f"reconstruct the derivatives the robot needs (knot spacings of at least three sample "
                         f"steps, at least {2 * order + 2} knot intervals)")
    return ok


def _utilisation(robot: ElasticRobot, sig: dict[str, np.ndarray], ranges) -> np.ndarray:
    """rho (T, C) for the C checks, in check order (quantity, then joint)."""
    cols = []
    for r in ranges:
        rho = r.utilization(sig[r.quantity])
        cols += [rho[:, j] for j in np.flatnonzero(np.isfinite(r.half))]
    return np.stack(cols, axis=1)


def _sensitivity(robot: ElasticRobot, trajectory: LogFit, ranges, K: int) -> np.ndarray:
    """max_t |d rho_c / d q_l^(k)|: (C, K+1, N), by finite differences at a few times."""
    t = np.linspace(0.0, trajectory.duration, SENSITIVITY_POINTS)
    qd = trajectory.derivatives(t, K)
    n = qd.shape[2]
    step = 1e-6 * (np.abs(qd).max(axis=0) + 1e-9)  # (K+1, N)
    batch = [qd]
    for k in range(K + 1):
        for l in range(n):
            moved = qd.copy()
            moved[:, k, l] += step[k, l]
            batch.append(moved)
    rho = _utilisation(robot, signals(robot, np.concatenate(batch)), ranges)  # (M (1 + (K+1)N), C)
    rho = rho.reshape(1 + (K + 1) * n, len(t), -1)
    grad = np.abs(rho[1:] - rho[:1]) / step.reshape(-1)[:, None, None]
    return np.moveaxis(grad.max(axis=1).reshape(K + 1, n, -1), 2, 0)


def _variance_part(fit: SplineFit, t: np.ndarray, sensitivity: np.ndarray) -> np.ndarray:
    std = fit.std(t, sensitivity.shape[1] - 1)  # (T, K+1, N)
    return Z * np.einsum("ckl,tkl->tc", sensitivity, std)


def _band_width(rho, other, var, spacing, step):
    e = maximum_filter1d(np.abs(rho - other), size=max(int(2 * spacing / step) | 1, 1), axis=0) + var
    return float(np.max((rho + e).max(axis=0) - (rho - e).max(axis=0))), e


def log_data(robot: ElasticRobot, sampled: Any) -> tuple:
    """(K, degree K + 1, t, the columns fitted y (T, G+1, N), their noise sigma (G+1, N), the
    rest ends) of a log."""
    K = robot.required_order
    t = sampled.times
    G = min(sampled.given_order, K - 1)
    y = sampled.samples[:, :G + 1]
    sigma = noise(sampled, G + 1)
    unit = np.sqrt(12.0) * sigma[0]
    return K, K + 1, t, y, sigma, (rests(t, y[:, 0], unit, "start"), rests(t, y[:, 0], unit, "end"))


def reconstruct(robot: ElasticRobot, sampled: SampledTrajectory, ranges=None):
    """The reconstruction of ``sampled`` for ``robot`` (see the module docstring): returns
    (Reconstruction, the fit at 2H, sensitivities (C, K+1, N))."""
    ranges = ranges or admissible_ranges(robot)
    K, degree, t, y, sigma, rest = log_data(robot, sampled)
    spacings = _spacings(t, degree)
    fits = [fit_spline(t, y, sigma, h, degree, rest) for h in spacings]
    # noise above the print precision (sensor noise, jitter) shows in every fit's residual
    excess = np.maximum(np.min([f.residual for f in fits], axis=0), 1.0)  # (G+1, N)
    notes = []
    if np.any(excess[0] > 1.5):
        j = int(np.argmax(excess[0]))
        notes.append(f"the samples scatter {excess[0, j]:.3g} times more than their print precision "
                     f"(joint {robot.joint_names[j]}): the noise is taken from the fit's residual")
    sigma = sigma * excess
    for f in fits:
        f.scale = f.scale * excess[0]
        f.sigma = sigma
    trajectories = [LogFit(f) for f in fits]
    sensitivity = _sensitivity(robot, trajectories[len(fits) // 2], ranges, K)
    grid = np.linspace(0.0, sampled.duration, min(SELECTION_POINTS, len(t)))
    step = grid[1] - grid[0]
    rho = [_utilisation(robot, evaluate(robot, tr.derivatives, grid).signals(), ranges)
           for tr in trajectories]
    widths, inflation, largest = {}, {}, 0.0
    variance = [_variance_part(f, grid, sensitivity) for f in fits]
    for i in range(len(fits) - 2):  # finest first: the running maximum of the bias estimates
        size = max(int(2 * spacings[i] / step) | 1, 1)
        change = maximum_filter1d(np.abs(rho[i] - rho[i + 2]), size=size, axis=0)
        bias = float(change.max())
        largest = max(largest, float(np.max(change - variance[i] - variance[i + 2])))  # beyond noise
        inflation[spacings[i]] = max(largest / bias, 1.0) if bias > 0 else 1.0
        other = rho[i] + inflation[spacings[i]] * (rho[i + 2] - rho[i])
        widths[spacings[i]] = _band_width(rho[i], other, variance[i], spacings[i], step)[0]
    best = min(widths, key=lambda h: (widths[h], -h))
    i = spacings.index(best)
    jumps = find_jumps(t, y[:, 0], fits[i].derivatives(t, 0)[:, 0], sigma[0], best, degree,
                       min(K - 1, MAX_JUMP_ORDER))
    recon = Reconstruction(best, degree, sigma, rest, jumps, trajectories[i], widths, notes,
                           inflation[best])
    recon.inflations = inflation  # per candidate (the long-log check chooses over several probes)
    return recon, trajectories[i + 2], sensitivity


def _jump_message(robot: ElasticRobot, jump: Jump, time0: float) -> str:
    units = "rad" + ("" if jump.order == 0 else "/s" if jump.order == 1 else f"/s^{jump.order}")
    name = {0: "q", 1: "q'", 2: "q''", 3: "q'''"}.get(jump.order, f"q^({jump.order})")
    return (f"{name} ({derivative_name(jump.order)}) jumps by {jump.size:.4g} {units} at "
            f"t = {jump.time + time0:.4f} s (joint {robot.joint_names[jump.joint]}; "
            f"{jump.z:.3g} standard errors): robot {robot.name} needs q continuous to "
            f"derivative {robot.required_order - 1}, so the elastic motor torque is impulsive "
            f"there; the motion is not feasible as given (use --smooth, or planner.smooth, to "
            f"check it smoothed)")


def peak_bands(report: LimitReport, rho: np.ndarray, e: np.ndarray, var: np.ndarray) -> list[Band]:
    """One :class:`Band` per check of ``report``: [max (rho - e), max (rho + e)] on the report's
    grid, widened to hold its (refined) peak +- e there; ``var`` the variance part of e."""
    t = report.t
    bands = []
    for c_index, check_entry in enumerate(report.checks):
        peak = (100.0 - check_entry.margin_percent) / 100.0
        k = int(np.argmin(np.abs(t - check_entry.time)))
        lo = min(float((rho[:, c_index] - e[:, c_index]).max()), peak)
        hi = max(float((rho[:, c_index] + e[:, c_index]).max()), peak + float(e[k, c_index]))
        reach = np.flatnonzero(rho[:, c_index] + e[:, c_index] >= lo)
        allowed = check_entry.allowed_percent / 100.0
        variance_share = float(var[k, c_index]) / max(float(e[k, c_index]), 1e-300)
        bands.append(Band(check_entry.joint, check_entry.quantity, peak, lo, hi, allowed,
                          float(t[reach[0]]), float(t[reach[-1]]), variance_share))
    return bands


def check_log(robot: ElasticRobot, sampled: SampledTrajectory, margin: float, rate: float,
              refine: bool, rigid: bool, notes: list[str], check, progress: bool = False,
              long_check=None) -> LimitReport:
    """check_limits for a log with fewer derivatives than the robot needs: the check of the
    reconstruction, with a band per peak and a verdict (module docstring). ``check`` is the
    check of a trajectory (``planner.limits.check._check``). A log longer than one fit holds is
    checked by ``long_check`` in one streamed pass (:mod:`planner.limits.long_logs`; ``progress``
    on stderr)."""
    if len(sampled.times) > MAX_LOG_SAMPLES:
        raise InputError(f"{sampled.source or 'the log'}: {len(sampled.times):,} samples, more than "
                         f"the {MAX_LOG_SAMPLES:,} a log may have (MAX_LOG_SAMPLES); check it in parts")
    q = sampled.samples[:, 0]
    unit = np.sqrt(12.0) * noise(sampled, 1)[0]
    if np.all(np.ptp(q, axis=0) <= 4 * unit + 1e-15 * np.abs(q).max(axis=0)):  # at rest throughout
        notes = notes + [f"the log rests throughout (every joint within 4 rounding units): checked "
                         f"as holding still at its mean position for its {sampled.duration:g} s"]
        hold = Hold(q.mean(axis=0))  # constant signals: a long log's first 10 s say it all
        report = check(robot, hold, margin, rate, min(sampled.duration, 10.0), refine, rigid, notes)
        report.reconstruction = Reconstruction(0.0, 0, noise(sampled, 1), (True, True), [], hold, {}, [])
        return report
    if long_check is not None and is_long(sampled, robot.required_order + 1):
        return long_check(robot, sampled, margin, refine, rigid, notes, progress)
    ranges = admissible_ranges(robot, margin)
    recon, coarse, sensitivity = reconstruct(robot, sampled, ranges)
    fit = recon.trajectory
    report = check(robot, fit, margin, rate, 0.0, refine, rigid, notes)
    t = report.t
    rho = _utilisation(robot, report.signals("elastic"), ranges)
    other = _utilisation(robot, evaluate(robot, coarse.derivatives, t).signals(), ranges)
    other = rho + recon.inflation * (other - rho)
    var = _variance_part(fit.fit, t, sensitivity)
    _, e = _band_width(rho, other, var, recon.spacing, float(np.median(np.diff(t))))
    bands = peak_bands(report, rho, e, var)
    report.bands = bands
    report.jumps = [_jump_message(robot, j, 0.0) for j in recon.jumps]
    report.reconstruction = recon
    report.notes += recon.notes + _notes(robot, sampled, recon, bands, sensitivity)
    return report


def _notes(robot, sampled, recon, bands, sensitivity) -> list[str]:
    digits = getattr(sampled, "digits", None)
    precision = (f"{min(digits)} to {max(digits)} significant digits" if digits
                 else "binary floats")
    notes = [f"reconstructed by a least-squares spline of degree {recon.degree} with knots every "
             f"{1e3 * recon.spacing:.3g} ms (chosen for the narrowest bands of the limited "
             f"signals; {precision}; noise {np.max(recon.sigma[0]):.2g} rad"
             + ("; tied to rest at the " + " and ".join(
                 w for w, r in zip(("start", "end"), recon.rest) if r) if any(recon.rest) else "")
             + "); the band column is the uncertainty of each peak"]
    free = [w for w, r in zip(("start", "end"), recon.rest) if not r]
    if free:
        notes.append(f"the log does not rest at its {' and '.join(free)}: the derivatives there "
                     f"are determined from one side only (nothing beyond the log is extrapolated); "
                     f"within ~{2e3 * recon.spacing:.3g} ms of it the bands are least reliable")
    straddle = [b for b in bands if b.verdict == "undecided"]
    if straddle:
        worst = max(straddle, key=lambda b: b.hi - b.lo)
        label = QUANTITIES[worst.quantity][1]
        if worst.variance_share > 0.5:
            c = [b for b in bands].index(worst)
            order = int(np.argmax(sensitivity[c].max(axis=1)
                                  * recon.trajectory.fit.std(np.array([worst.t_lo]), sensitivity.shape[1] - 1)[0].max(axis=1)))
            what = f"{min(digits)} digits are" if digits else "the samples' precision is"
            notes.append(f"{what} too few for derivative {order} ({derivative_name(order)}) at this "
                         f"sample rate: the rounding alone spreads the {label} of joint {worst.joint} "
                         f"over {100 * worst.lo:.1f}..{100 * worst.hi:.1f} % of its limit; more digits, "
                         f"a higher sample rate or velocity columns would narrow it")
        else:
            notes.append(f"undecided: the {label} of joint {worst.joint} lies in "
                         f"{100 * worst.lo:.1f}..{100 * worst.hi:.1f} % of its limit (the allowed "
                         f"{100 * worst.allowed:.3g} % inside): the reconstruction between knot "
                         f"spacings H and 2H disagrees by that much; denser or more precise samples help")
    return notes
