"""The uncertainty of a log's check: its reconstruction, the band of every peak, its jumps.

A log (positions, maybe velocities, fewer derivatives than the K the robot needs) does not fix
q^(K). Its check (:class:`Reconstruction`, an :class:`~planner.limits.uncertainty.Uncertainty`)

1. **reconstructs** q(t) by least-squares B-splines of degree K + 1 at candidate knot spacings H
   (:mod:`planner.samples.reconstruction`, weighted by the log's noise model,
   :mod:`planner.samples.noise`) and tests the jumps the samples show
   (:mod:`planner.samples.jumps`);
2. **propagates** the uncertainty to the utilizations rho_c (motor torque, motor velocity,
   spring torque, deflection, position) at the candidate peaks t_i of every check c:
   * variance: rho_c(t_i) linearized in the derivatives, a_(c,l,k) = d rho_c / d q_l^(k) by
     differences of the elastic inverse dynamics over one standard deviation of the fit (their
     secant over the noise); Var rho_c = sum_l d_l^T Cov(c_l) d_l with
     d_l = sum_k a_(c,l,k) B^(k)(t_i) (the basis and its derivatives; Cov the banded
     coefficient covariance): correlations between the orders are kept;
   * bias: D, the max over |t - t_i| <= H of |rho_c(fit H) - rho_c(fit 2H)| (for an error
     ~ H^m, the change (2^m - 1) times the H fit's error) beyond its own noise: the change of
     two nested least-squares fits is noisy with Var = Var_H - Var_2H, and counts as
     sqrt(max(D^2 - (Z std)^2, 0)) (a change of noise alone, which the variance part already
     covers, counted again made bands 5 times the spread of the estimates at 3 ms); scaled up
     to the largest such change of any finer spacing beyond both fits' noise (a feature
     shorter than H that both coarse fits miss would pass unseen);
   * quantum: half a quantum of every given column, carried by a (the rounding of a motion at
     rest is one offset, not averaged out); time scale: the clock's period error eps moves
     q^(k) by k eps q^(k) (its std joins the variance);
   * e = Z std + bias + quantum, at most the physical prior's bound (a motion without content
     above the drives' bandwidth omega_l = max motor torque / (rotor inertia max motor
     velocity) has |q_l^(k)| <= omega_l^(k-1) max|q_l'| by Bernstein's inequality: no
     derivative of order k >= 1 is off by more than twice that), and the band
     [max_i (rho_i - e_i), max_i (rho_i + e_i)] over the candidates, its lower end at least 0
     (utilizations are magnitudes);
3. **chooses H** as the candidate with the fewest bands straddling their allowed value, then the
   narrowest widest band, from the same quantities linearized (no dynamics per candidate), at
   the highest local maximum of every check on a fit of a middle candidate; finest first,
   until STOP_AFTER candidates in a row are wider than the narrowest.

Verdicts: ``feasible`` every band below its allowed value, ``violated`` some band above it or a
jump, ``undecided`` a band straddles it -- then :func:`what_decides` says what would decide it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .._validate import MAX_LOG_SAMPLES, InputError
from ..samples.jumps import Jump
from ..samples.reconstruction import LogFits, fit_log
from ..samples.sampled import SampledTrajectory, derivative_name
from ..samples.spline_kernels import bspline_basis, bspline_variance
from .evaluation import evaluate, signals
from .peaks import candidates
from .ranges import QUANTITIES, admissible_ranges
from .report import Band, Bands

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

    from .report import LimitReport

__all__ = ["MAX_JUMP_ORDER", "Z", "Reconstruction", "what_decides"]

Z = 3.0  # standard deviations in the variance part of a band
MAX_JUMP_ORDER = 6  # derivatives tested for jumps: 0..min(K - 1, this)
SELECTION_POINTS = 2000  # grid on which the candidate peaks for the choice of H are found
CLUSTER = 5e-3  # [s] candidate times this close share their sensitivities
STOP_AFTER = 4  # candidates past the narrowest, all wider, end the choice of H
REUSE = 10e-3  # [s] the bands reuse the choice's sensitivities this close to their times
BIAS_POINTS = np.linspace(-1.0, 1.0, 5)  # times t_i + H x these for the bias


def _labels(ranges) -> list[tuple[Any, int]]:
    return [(r, int(j)) for r in ranges for j in np.flatnonzero(np.isfinite(r.half))]


def utilization(sig: dict[str, np.ndarray], ranges) -> np.ndarray:
    """rho (T, C) of the C checks, in check order (quantity, then joint)."""
    return np.stack([r.utilization(sig[r.quantity])[:, j] for r, j in _labels(ranges)], axis=1)


def _cluster(times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(cluster times, index of each time's cluster): times within CLUSTER share one."""
    order = np.argsort(times)
    centres, index = [], np.empty(len(times), dtype=int)
    for i in order:
        if not centres or times[i] - centres[-1] > CLUSTER:
            centres.append(times[i])
        index[i] = len(centres) - 1
    return np.array(centres), index


def _sensitivities(robot: ElasticRobot, ranges, qd: np.ndarray, std: np.ndarray) -> np.ndarray:
    """a (M, C, K+1, N) = d rho_c / d q_l^(k) at M states qd (M, K+1, N), by differences over
    steps of ``std`` (M, K+1, N) (floored): the secant over one standard deviation."""
    m, orders, n = qd.shape
    step = np.maximum(std, 1e-7 * (np.abs(qd) + np.abs(qd).max(axis=0, keepdims=True)) + 1e-12)
    batch = [qd]
    for k in range(orders):
        for l in range(n):
            moved = qd.copy()
            moved[:, k, l] += step[:, k, l]
            batch.append(moved)
    rho = utilization(signals(robot, np.concatenate(batch)), ranges).reshape(1 + orders * n, m, -1)
    grad = (rho[1:] - rho[:1]) / np.moveaxis(step, 0, -1).reshape(orders * n, m)[:, :, None]
    return np.moveaxis(grad.reshape(orders, n, m, -1), (2, 3), (0, 1))  # (M, C, K+1, N)


def _std(fit, t: np.ndarray, grad: np.ndarray) -> np.ndarray:
    """(M, C) std of rho_c(t_m), linearized: grad (M, C, K+1, N) at the times t (M,)."""
    orders = grad.shape[2]
    first, values = bspline_basis(t, fit.knots, fit.degree, orders - 1)       # (M,), (M, K+1, p+1)
    free = fit.free
    combined = np.einsum("mckl,mkw->mclw", grad, values)                       # (M, C, N, p+1)
    m, c, n, width = combined.shape
    var = np.zeros((m, c))
    for g in range(fit.covariance.shape[0]):
        joints = np.flatnonzero(fit.group == g)
        rows = combined[:, :, joints].reshape(-1, 1, width)
        part = bspline_variance(np.repeat(first, c * len(joints)), rows, free, fit.covariance[g])
        var += (part.reshape(m, c, len(joints)) * fit.scale[joints] ** 2).sum(axis=2)
    return np.sqrt(var)


def _linear_change(fine, coarse, t: np.ndarray, grad: np.ndarray, spacing: float) -> np.ndarray:
    """(M, C): max over t_m + H BIAS_POINTS of |sum a (q_fine^(k) - q_coarse^(k))|."""
    orders = grad.shape[2]
    times = (t[:, None] + spacing * BIAS_POINTS[None, :]).ravel()
    lo, hi = fine.span
    times = np.clip(times, lo, hi)
    diff = (fine.derivatives(times, orders - 1) - coarse.derivatives(times, orders - 1)).reshape(
        len(t), len(BIAS_POINTS), orders, -1)
    return np.abs(np.einsum("mckl,mpkl->mpc", grad, diff)).max(axis=1)


def _beyond_noise(change: np.ndarray, std_fine: np.ndarray, std_coarse: np.ndarray) -> np.ndarray:
    """The change rho(fit H) - rho(fit 2H) beyond its own noise (module docstring, bias):
    sqrt(max(change^2 - Z^2 (std_H^2 - std_2H^2), 0)), elementwise."""
    noise = np.maximum(std_fine ** 2 - std_coarse ** 2, 0.0)
    return np.sqrt(np.maximum(change ** 2 - Z ** 2 * noise, 0.0))


def _band(rho: list[np.ndarray], e: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """(lo (C,), hi (C,)) of [max_i (rho_i - e_i), max_i (rho_i + e_i)] over each check's
    candidates (lists per check), lo at least 0."""
    lo = np.array([max(float(np.max(r - x)), 0.0) for r, x in zip(rho, e)])
    hi = np.array([float(np.max(r + x)) for r, x in zip(rho, e)])
    return lo, hi


class Reconstruction:
    """The uncertainty of a log (module docstring): ``trajectory`` the reconstruction that is
    checked (a :class:`~planner.samples.reconstruction.SplineTrajectory`), ``fits`` the log's
    fits, ``spacing`` H [s], ``inflation`` (C,) of the bias per check."""

    kind = "reconstruction"

    def __init__(self, robot: ElasticRobot, sampled: SampledTrajectory, margin: float = 0.0) -> None:
        K = robot.required_order
        if len(sampled.times) > MAX_LOG_SAMPLES:
            raise InputError(f"{sampled.source or 'the log'}: {len(sampled.times):,} samples, more than "
                             f"the {MAX_LOG_SAMPLES:,} a log may have (MAX_LOG_SAMPLES); check it in parts")
        self.sampled = sampled
        G = min(sampled.given_order, K - 1)
        self.fits: LogFits = fit_log(sampled.times, sampled.samples[:, :G + 1], sampled.noise, K + 1,
                                     min(K - 1, MAX_JUMP_ORDER))
        self.ranges = admissible_ranges(robot, margin)
        self.spacing, self.inflation, self.widths = self._choose(robot)
        self.trajectory = self.fits.trajectory(self.spacing)
        self._coarse = self.fits.global_fit(self._double(self.spacing))
        self.method = (f"reconstructed by a least-squares spline of degree {K + 1} with knots every "
                       f"{1e3 * self.spacing:.3g} ms from {derivative_name(G)} and below "
                       f"({len(sampled.times)} samples)")

    @property
    def jumps(self) -> list[Jump]:
        """The jumps the samples show (:class:`~planner.samples.jumps.Jump`)."""
        return self.fits.jumps

    def _double(self, spacing: float) -> float:
        i = self.fits.spacings.index(spacing)
        return self.fits.spacings[min(i + 2, len(self.fits.spacings) - 1)]

    def _choose(self, robot: ElasticRobot) -> tuple[float, np.ndarray, dict[float, float]]:
        """(H, inflation (C,), {H: widest band}) from the candidate peaks of the fits (module
        docstring, 3)."""
        K = robot.required_order
        spacings = self.fits.spacings
        middle = spacings[len(spacings) // 3]
        found = []  # (check, time, probe, rho): each check's highest local maximum per probe
        for probe, fit in enumerate(self.fits.at(middle)):
            lo, hi = fit.span
            grid = np.linspace(lo, hi, min(SELECTION_POINTS, len(self.fits.times)))
            rho = utilization(evaluate(robot, fit.derivatives, grid).signals(), self.ranges)
            for c, maxima in enumerate(candidates(rho)):
                found += [(c, grid[i], probe, rho[i, c]) for i in maxima[:1]]
        check, times, probe_of, values = (np.array(column) for column in zip(*found))
        centres, index = _cluster(times)
        probe = np.array([probe_of[np.flatnonzero(index == m)[0]] for m in range(len(centres))])

        def per_probe(function, h):  # (M, C) of function(fit, cluster indices) on each probe's fit
            out = np.zeros((len(centres), len(_labels(self.ranges))))
            for p, fit in enumerate(self.fits.at(h)):
                inside = np.flatnonzero(probe == p)
                if inside.size:
                    out[inside] = function(p, fit, inside)
            return out

        qd = np.empty((len(centres), K + 1, self.fits.columns.shape[2]))
        std = np.empty_like(qd)
        for p, fit in enumerate(self.fits.at(middle)):
            inside = np.flatnonzero(probe == p)
            if inside.size:
                qd[inside], std[inside] = fit.derivatives(centres[inside], K), fit.std(centres[inside], K)
        grad = _sensitivities(robot, self.ranges, qd, std)                    # (M, C, K+1, N)
        self._known = (centres, grad)  # the bands reuse them near these times
        own = [index[check == c] for c in range(len(_labels(self.ranges)))]   # clusters per check
        rho = [values[check == c] for c in range(len(own))]
        std_of: dict[float, np.ndarray] = {}

        def std_at(h):
            if h not in std_of:
                std_of[h] = per_probe(lambda p, f, ms: _std(f, centres[ms], grad[ms]), h)
            return std_of[h]

        allowed = np.array([r.allowed for r, _ in _labels(self.ranges)])
        largest = np.zeros(len(own))
        scores, inflations, widths = {}, {}, {}
        for h in spacings[:max(len(spacings) - 2, 1)]:  # finest first: the running maximum of the changes beyond noise
            double = self._double(h)
            changes = per_probe(lambda p, f, ms: _linear_change(f, self.fits.at(double)[p], centres[ms],
                                                                 grad[ms], h), h)
            change = np.array([np.max(changes[o, c]) for c, o in enumerate(own)])
            noise = np.array([np.max(Z * (std_at(h)[o, c] + std_at(double)[o, c])) for c, o in enumerate(own)])
            largest = np.maximum(largest, change - noise)
            inflation = np.where(change > 0, np.maximum(largest / np.maximum(change, 1e-300), 1.0), 1.0)
            bias = _beyond_noise(changes, std_at(h), std_at(double))
            e = [Z * std_at(h)[o, c] + inflation[c] * bias[o, c] for c, o in enumerate(own)]
            lo, hi = _band(rho, e)
            straddle = int(np.sum((lo <= allowed) & (hi > allowed)))
            widths[h] = float(np.max(hi - lo))
            scores[h], inflations[h] = (straddle, widths[h], -h), inflation
            leader = min(scores, key=lambda x: scores[x])
            if spacings.index(h) - spacings.index(leader) >= STOP_AFTER:
                break  # wider at every one of the last candidates: the bias has taken over
        best = min(scores, key=lambda h: scores[h])
        return best, inflations[best], widths

    # -- the bands of a report --------------------------------------------------------

    def bands(self, robot: ElasticRobot, report: LimitReport) -> Bands:
        """The band of every check of ``report`` (the check of :attr:`trajectory`), its jumps,
        notes and what would decide it (module docstring, 2)."""
        K = robot.required_order
        fit = self.trajectory.fit
        start = fit.span[0]
        rho_grid = utilization(report.signals("elastic"), self.ranges)
        times, owner, rho = [], [], []
        for c, (check, found) in enumerate(zip(report.checks, candidates(rho_grid))):
            peak = (100.0 - check.margin_percent) / 100.0
            ts = [check.time] + [float(report.t[i]) for i in found if abs(report.t[i] - check.time) > CLUSTER]
            xs = [peak] + [float(rho_grid[i, c]) for i in found if abs(report.t[i] - check.time) > CLUSTER]
            times += ts
            owner += [c] * len(ts)
            rho.append(np.array(xs))
        times, owner = np.array(times) + start, np.array(owner)
        centres, index = _cluster(times)
        qd = fit.derivatives(centres, K)
        grad = self._gradients(robot, centres, qd, fit.std(centres, K))
        fitted = _std(fit, centres, grad)
        std = np.hypot(fitted, self._time_scale(grad, qd))                      # (M, C)
        bias = _beyond_noise(self._change(robot, centres), fitted, _std(self._coarse, centres, grad))
        quantum = self._quantum(grad)
        q_error = 2.0 * (Z * fit.std(centres, 0)[:, 0] + float(np.max(self.inflation)) * np.abs(
            fit.derivatives(centres, 0)[:, 0] - self._coarse.derivatives(centres, 0)[:, 0]))
        prior = self._prior(robot, grad, np.abs(report.motion[:, 1]).max(axis=0), q_error)  # (M, C)
        e, stds, capped = [], [], 0
        for c in range(len(report.checks)):
            mine = index[owner == c]
            raw = Z * std[mine, c] + self.inflation[c] * bias[mine, c] + quantum[mine, c]
            e.append(np.minimum(raw, prior[mine, c]))
            capped += bool(np.any(raw > prior[mine, c]))
            stds.append(Z * std[mine, c])
        lo, hi = _band(rho, e)
        bands = []
        for c, check in enumerate(report.checks):
            mine = np.flatnonzero(owner == c)
            reach = times[mine][rho[c] + e[c] >= lo[c]] - start
            share = float(stds[c][0] / max(e[c][0], 1e-300))
            bands.append(Band(check.joint, check.quantity, float(rho[c][0]), float(lo[c]), float(hi[c]),
                              check.allowed_percent / 100.0, float(reach.min()), float(reach.max()), share))
        jumps = [jump_message(robot, j) for j in self.fits.jumps]
        notes = self._notes(robot, bands)
        if capped:
            notes.append(f"{capped} band(s) reach the physical prior (a motion slower than the drives' "
                         f"bandwidth, omega = max motor torque / (rotor inertia x max motor velocity) = "
                         f"{np.min(self._bandwidth(robot)):.3g}..{np.max(self._bandwidth(robot)):.3g} rad/s: "
                         f"|q^(k)| <= omega^(k-1) max|q'|) and are bounded by it")
        decide = what_decides(robot, self, bands) if any(b.verdict == "undecided" for b in bands) and not jumps else None
        return Bands(bands, jumps, notes + ([decide] if decide else []), self.fits.noise.describe(), decide)

    def _gradients(self, robot: ElasticRobot, centres: np.ndarray, qd: np.ndarray, std: np.ndarray) -> np.ndarray:
        """The sensitivities (M, C, K+1, N) at ``centres``: those of the choice of H where it
        had them within REUSE (they vary with the motion, not within milliseconds), else new."""
        known, grad = self._known
        nearest = np.clip(np.searchsorted(known, centres), 1, len(known) - 1) if len(known) > 1 else np.zeros(len(centres), int)
        if len(known) > 1:
            nearest = np.where(np.abs(known[nearest - 1] - centres) < np.abs(known[nearest] - centres), nearest - 1, nearest)
        close = np.abs(known[nearest] - centres) <= REUSE
        out = np.empty((len(centres),) + grad.shape[1:])
        out[close] = grad[nearest[close]]
        if np.any(~close):
            out[~close] = _sensitivities(robot, self.ranges, qd[~close], std[~close])
        return out

    @staticmethod
    def _bandwidth(robot: ElasticRobot) -> np.ndarray:
        """omega (N,) [rad/s]: the fastest reversal at full motor speed the motor torque allows
        its own rotor, max_motor_torque / (rotor_inertia max_motor_velocity)."""
        inertia = np.maximum(np.asarray(robot.rotor_inertia, float), 1e-300)
        return np.asarray(robot.max_motor_torque, float) / (inertia * np.asarray(robot.max_motor_velocity, float))

    def _prior(self, robot: ElasticRobot, grad: np.ndarray, speed: np.ndarray,
               q_error: np.ndarray) -> np.ndarray:
        """(M, C) the physical prior's bound on a band's half width: a motion without content
        above the drives' bandwidth omega has |q^(k)| <= omega^(k-1) max|q'| (Bernstein's
        inequality), so no derivative of order k >= 1 is off by more than twice that; q itself
        by ``q_error`` (M, N) (twice its own band: Z std and the change H to 2H) and half a quantum;
        carried by the sensitivities a."""
        omega = np.minimum(self._bandwidth(robot), 1e6)                       # (N,)
        k = np.arange(grad.shape[2])[:, None]
        bound = np.where(k >= 1, 2.0 * omega[None, :] ** np.maximum(k - 1, 0) * speed[None, :], 0.0)
        position = np.einsum("mcl,ml->mc", np.abs(grad[:, :, 0]), q_error)
        return np.einsum("mckl,kl->mc", np.abs(grad), bound) + position + self._quantum(grad)

    def _time_scale(self, grad: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """(M, C) std of rho from the clock's time scale error eps (q^(k) -> (1 + eps)^k q^(k)):
        |sum_(l,k) a_(c,l,k) k q_l^(k)| std(eps)."""
        k = np.arange(qd.shape[1])[None, :, None]
        return np.abs(np.einsum("mckl,mkl->mc", grad, k * qd)) * self.fits.noise.time_scale

    def _quantum(self, grad: np.ndarray) -> np.ndarray:
        """(M, C) the effect of half a quantum of every given column: the rounding of a motion at
        rest (or slower than a quantum per sample) is one offset, not averaged out."""
        units = self.fits.noise.units[:self.fits.columns.shape[1]]
        orders = units.shape[0]
        return 0.5 * np.einsum("mckl,kl->mc", np.abs(grad[:, :, :orders]), units)

    def _change(self, robot: ElasticRobot, centres: np.ndarray) -> np.ndarray:
        """(M, C) max over t_m + H BIAS_POINTS of |rho(fit H) - rho(fit 2H)|, by the dynamics."""
        fit, coarse = self.trajectory.fit, self._coarse
        lo, hi = fit.span
        t = np.clip((centres[:, None] + self.spacing * BIAS_POINTS[None, :]).ravel(), lo, hi)
        K = robot.required_order
        a = utilization(signals(robot, fit.derivatives(t, K)), self.ranges)
        b = utilization(signals(robot, coarse.derivatives(t, K)), self.ranges)
        return np.abs(a - b).reshape(len(centres), len(BIAS_POINTS), -1).max(axis=1)

    def _notes(self, robot: ElasticRobot, bands: list[Band]) -> list[str]:
        fits = self.fits
        rest = [w for w, r in zip(("start", "end"), fits.rest) if r]
        notes = [f"reconstructed by a least-squares spline of degree {fits.degree} with knots every "
                 f"{1e3 * self.spacing:.3g} ms (chosen for the narrowest bands of the limited signals"
                 + (f"; tied to rest at the {' and '.join(rest)}" if rest else "")
                 + "); the band column is the uncertainty of each peak (3 standard deviations of the "
                   "noise model plus the reconstruction's bias)"]
        excess = fits.noise.excess
        if excess is not None and np.any(excess > 1.0):
            j = int(np.argmax(excess))
            if fits.detail:
                notes.append(f"the samples resolve the motion more finely than knots every "
                             f"{1e3 * fits.spacings[0]:.3g} ms can follow (joint {robot.joint_names[j]}: the "
                             f"finest fit misses by {excess[j]:.3g} times the noise): that misfit is "
                             f"counted as noise")
            else:
                notes.append(f"the samples scatter {excess[j]:.3g} times more than the noise model "
                             f"(joint {robot.joint_names[j]}): the noise is taken from the fit's residual")
        free = [w for w, r in zip(("start", "end"), fits.rest) if not r]
        if free:
            notes.append(f"the log does not rest at its {' and '.join(free)}: the derivatives there "
                         f"are determined from one side only (nothing beyond the log is extrapolated)")
        return notes


def jump_message(robot: ElasticRobot, jump: Jump) -> str:
    """The one line of a jump: what jumps, by how much, when, and what it means."""
    units = "rad" + ("" if jump.order == 0 else "/s" if jump.order == 1 else f"/s^{jump.order}")
    name = {0: "q", 1: "q'", 2: "q''", 3: "q'''"}.get(jump.order, f"q^({jump.order})")
    return (f"{name} ({derivative_name(jump.order)}) jumps by {jump.size:.4g} {units} at "
            f"t = {jump.time:.4f} s (joint {robot.joint_names[jump.joint]}; "
            f"{jump.z:.3g} standard errors): robot {robot.name} needs q continuous to "
            f"derivative {robot.required_order - 1}, so the elastic motor torque is impulsive "
            f"there; the motion is not feasible as given (use --smooth, or planner.smooth, to "
            f"check it smoothed)")


def what_decides(robot: ElasticRobot, reconstruction: Reconstruction, bands: list[Band]) -> str:
    """One line: the undecided band farthest from decided, and what would decide it -- more
    digits, a shorter sample period or velocity columns where the noise dominates it (the
    variance part of a band falls as sigma sqrt(h): f-fold by f times finer rounding or f^2
    times more samples), the smoothed motion where the reconstruction's bias does."""
    undecided = [b for b in bands if b.verdict == "undecided"]
    worst = max(undecided, key=lambda b: min(b.hi - b.allowed, b.allowed - b.lo))
    label = QUANTITIES[worst.quantity][1]
    K = robot.required_order
    smooth = f"--smooth (the log smoothed by {K} boxes of 10 ms: {10 * K} ms added)"
    head = (f"undecided: the {label} of joint {worst.joint} lies in {100 * worst.lo:.1f}.."
            f"{100 * worst.hi:.1f} % of its limit (allowed {100 * worst.allowed:.3g} %)")
    gap = abs(worst.peak - worst.allowed)
    half = max(worst.hi - worst.peak, worst.peak - worst.lo, 1e-300)
    noise_part = worst.variance_share * half
    bias_part = half - noise_part
    if worst.variance_share >= 0.5 and gap > bias_part:
        factor = noise_part / max(gap - bias_part, 1e-300)
        digits = int(np.ceil(np.log10(max(factor, 1.0)) + 1e-9))
        step = float(np.median(np.diff(reconstruction.sampled.times)))
        more = [f"{digits} more digit{'s' if digits != 1 else ''}",
                f"a sample period of {1e3 * step / factor ** 2:.3g} ms (now {1e3 * step:.3g} ms)"]
        if reconstruction.sampled.given_order == 0:
            more.append("velocity columns")
        return f"{head}: the noise dominates; {', '.join(more)} or {smooth} would decide it"
    if gap > 0.0 and worst.variance_share < 0.5:
        return (f"{head}: the reconstruction's bias dominates (the motion has detail the knots do "
                f"not resolve); denser samples or {smooth} would decide it")
    return f"{head}: its peak lies at the limit; {smooth} would decide it"
