"""A motion given by samples (a trajectory file): exact piecewise-polynomial interpolation.

The samples are t (T,) [s] and qd (T, G+1, N): q [rad] and its first G derivatives
[rad/s^k]. With K = robot.required_order, the interpolant is stored as local Taylor
coefficients (:class:`planner.trajectories.pieces.PolynomialPieces`):

* G >= K: two-point Hermite interpolation of the derivative orders l..G (l = G - m),
  built on each interval in the normalised variable u = (t - t_i) / h_i, the orders
  below l integrated from the interval's first sample. The full Hermite (l = 0) is
  hopeless at 1 kHz -- the rounding of q (1e-16) enters q^(K) as 1e-16 / h^K -- so m is
  chosen per file where the interpolants of m and m + 1 agree best.
* G < K: a natural spline of degree d (odd, >= K - G + 1; end conditions: derivatives
  (d+1)/2 .. d-1 of q^(G) vanish, no ringing at rest-to-rest ends) through the q^(G)
  samples, the lower orders integrated from each interval's first sample.

Either way the result is C^K (the lower orders up to the integration residual, which is
checked here: derivative columns that are not the derivatives of q -- the integral of the
higher orders misses the next sample by more than 1 % of the change over one step -- are
refused, naming the column). No dynamics runs here: how far two interpolants consistent with
the samples disagree in the motor torques (the interpolation uncertainty) is measured by the
limit check (:mod:`planner.limits.uncertainty`) from the :meth:`SampledTrajectory.comparisons`
declared here.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING, Callable, Sequence

import numpy as np

from dynamics import taylor

from .. import _validate
from .._validate import InputError
from ..trajectories.base import Trajectory
from ..trajectories.pieces import PolynomialPieces
from .noise import NoiseModel, noise_model

__all__ = ["CONSISTENCY", "EXTRA_ORDERS", "MAX_DERIVATIVE", "MAX_SAMPLE_STEP", "Comparison", "SampledTrajectory", "derivative_name", "validate_samples",
           "hermite_pieces", "mid_points", "sample_times", "sample_values", "spline_pieces"]


CONSISTENCY = 0.01  # derivative columns: integration residual, fraction of one step's change
CONSISTENCY_SAMPLES = 200_000  # longer logs skip that test (its interpolant is global)
EXTRA_ORDERS = 4  # derivative orders above the robot's K that the Hermite pieces still use
#: the largest |derivative| [rad/s^k] a trajectory file may give: products of such values in the
#: inverse dynamics would overflow double precision
MAX_DERIVATIVE = 1e100
#: a median time step of this many seconds or more is refused: no elastic motor torque is
#: resolved by such samples; it is how a file with t in milliseconds looks
MAX_SAMPLE_STEP = 1.0


def derivative_name(k: int) -> str:
    """Name of the k-th derivative of q (file columns, messages): q, q_dot, q_ddot, q_d3, ..."""
    return {0: "q", 1: "q_dot", 2: "q_ddot"}.get(k, f"q_d{k}")


@functools.lru_cache(maxsize=None)
def _hermite_operator(m: int) -> np.ndarray:
    """R (m+1, 2m+2): the u-coefficients r_0..r_m of u^(m+1) .. u^(2m+1) of the two-point
    Hermite polynomial p(u) = sum_k a_k u^k + u^(m+1) sum_s r_s u^s on [0, 1] whose Taylor
    coefficients are a (at u = 0) and b (at u = 1): r = R [a; b], computed exactly."""
    n = m + 1
    # Taylor coefficient j at u = 1 of u^(n+s) is C(n+s, j); of sum_k a_k u^k: sum C(k, j) a_k
    augmented = [[Fraction(math.comb(n + s, j)) for s in range(n)]
                 + [Fraction(-math.comb(k, j)) for k in range(n)]
                 + [Fraction(int(i == j)) for i in range(n)] for j in range(n)]
    for c in range(n):  # Gauss-Jordan in exact rationals
        p = next(i for i in range(c, n) if augmented[i][c] != 0)
        augmented[c], augmented[p] = augmented[p], augmented[c]
        pivot = augmented[c][c]
        augmented[c] = [x / pivot for x in augmented[c]]
        for i in range(n):
            if i != c and augmented[i][c] != 0:
                f = augmented[i][c]
                augmented[i] = [x - f * y for x, y in zip(augmented[i], augmented[c])]
    return np.array([[float(x) for x in row[n:]] for row in augmented])


def hermite_pieces(t: np.ndarray, qd: np.ndarray, m: int) -> PolynomialPieces:
    """Pieces matching orders 0..G at each interval's start and G-m..G at its end.

    t (T,) [s], qd (T, G+1, N). On [t_i, t_i + h] the order l = G - m is the two-point
    Hermite polynomial of its derivatives 0..m in u = (t - t_i) / h (degree 2m + 1); the
    orders below l are its integrals from the samples at t_i. Degree G + m + 1.
    """
    G = qd.shape[1] - 1
    l = G - m
    h = np.diff(t)[:, None, None]
    power = np.arange(2 * m + 2)[None, :, None]
    fac = taylor.factorials(G + m + 2)[None, :, None]
    a = qd[:-1, l:] * h ** power[:, :m + 1] / fac[:, :m + 1]
    b = qd[1:, l:] * h ** power[:, :m + 1] / fac[:, :m + 1]
    r = np.einsum("sj,pjn->psn", _hermite_operator(m), np.concatenate([a, b], axis=1))
    # back to t: coefficient s of q^(l) is r / h^s; integrating l times: s! / (l+s)!
    high = r / h ** power[:, m + 1:] * fac[:, m + 1:2 * m + 2] / fac[:, l + m + 1:]
    return PolynomialPieces(t, np.concatenate([qd[:-1] / fac[:, :G + 1], high], axis=1))


def spline_pieces(t: np.ndarray, qd: np.ndarray, degree: int) -> PolynomialPieces:
    """Natural spline of odd ``degree`` through the top order q^(G) of qd (T, G+1, N); the
    orders below G integrated from each interval's start. Degree G + degree."""
    from scipy.interpolate import make_interp_spline  # its 0.7 s import only where it is used

    G = qd.shape[1] - 1
    zero = np.zeros(qd.shape[2])
    c = (degree - 1) // 2
    ends = [(k, zero) for k in range(c + 1, degree)]
    spline = make_interp_spline(t, qd[:, G], k=degree, bc_type=(ends, ends) if ends else None, axis=0)
    fac = taylor.factorials(G + degree + 1)
    top = [spline(t[:-1], nu=j) / fac[G + j] for j in range(degree + 1)]
    return PolynomialPieces(t, np.concatenate([qd[:-1, :G] / fac[:G, None], np.stack(top, axis=1)], axis=1))


def mid_points(t: np.ndarray) -> np.ndarray:
    return 0.5 * (t[1:] + t[:-1])


def _scales(qd: np.ndarray) -> np.ndarray:
    """Per order and joint: the largest magnitude among the samples (floored)."""
    s = np.abs(qd).max(axis=0)
    return np.maximum(s, np.maximum(1e-12 * s.max(axis=1, keepdims=True), 1e-300))


@dataclass(frozen=True)
class Comparison:
    """Two admissible interpolations of the same samples and the times [s] to compare them at;
    ``first``/``second``: (t, order) -> derivatives (len(t), order+1, N); ``how`` says what is
    compared (for messages)."""

    how: str
    t: np.ndarray
    first: Callable[[np.ndarray, int], np.ndarray]
    second: Callable[[np.ndarray, int], np.ndarray]


class SampledTrajectory(Trajectory):
    """A motion given by samples t (T,) [s], qd (T, G+1, N); time shifted to start at 0. It
    needs no robot: ``order`` K is the smoothness its interpolant is built to (a check passes
    the robot's ``required_order``; default 2 N + 3, what any robot of N joints can need, as
    :func:`planner.smooth`), ``joint_names`` name its columns.

    ``derivatives(t, order)`` is exact for the interpolant (C^K, see the module docstring). It
    is not extrapolated: ``default_tail`` is 0 and times outside [0, duration] are refused.

    Attributes (besides those of :class:`Trajectory`): ``times`` (T,) [s] from 0 (the time base
    of the noise model: the clock behind the stamps or the stamps), ``start_time`` [s] (the
    first stamp in the file), ``samples`` (T, G+1, N) the derivatives used, ``given_order`` G,
    ``required_order`` K, ``joint_names``, ``labels[k][j]`` (names the data of order k and
    joint j in messages), ``notes`` (reordered columns, ... for the report), ``source`` (the
    file, or None), ``noise`` (the :class:`~planner.samples.noise.NoiseModel`), ``position``
    (the interpolant, :class:`PolynomialPieces`), ``alternative`` (the other admissible
    interpolant it is compared with), ``hermite_order`` m (None for splines), ``method``
    (what was done) and ``compared`` (what the uncertainty compares).
    """

    times: np.ndarray
    start_time: float
    samples: np.ndarray
    given_order: int
    required_order: int
    joint_names: list[str]
    labels: list[list[str]]
    notes: list[str]
    source: str | None
    noise: NoiseModel
    hermite_order: int | None
    method: str
    compared: str

    def __init__(self, t: np.ndarray, qd: np.ndarray, *, order: int | None = None,
                 joint_names: Sequence[str] | None = None,
                 labels: Sequence[Sequence[str]] | None = None, notes: Sequence[str] = (),
                 source: str | None = None, noise: NoiseModel | None = None) -> None:
        t = np.asarray(t, dtype=float)
        qd = np.asarray(qd, dtype=float)
        if qd.ndim == 2:
            qd = qd[:, None, :]
        joints = list(joint_names) if joint_names is not None else [
            f"j{j + 1}" for j in range(qd.shape[2] if qd.ndim == 3 else 0)]
        self.labels = [list(row) for row in labels] if labels else [
            [f"{derivative_name(k)} of joint {j}" for j in joints]
            for k in range(qd.shape[1] if qd.ndim == 3 else 1)]
        validate_samples(t, qd, self.labels, joints)
        self.notes, self.source = list(notes), source
        self.joint_names = joints
        self.start_time = float(t[0])
        self.noise = noise if noise is not None else noise_model(t, qd)
        self.times = self.noise.times_of(t)
        K = self.required_order = 2 * len(joints) + 3 if order is None else int(order)
        super().__init__(qd[0, 0].copy(), qd[-1, 0].copy(), float(self.times[-1]), K + 1)
        if qd.shape[1] - 1 > K + EXTRA_ORDERS:
            self.notes.append(f"derivatives above order {K + EXTRA_ORDERS} in the file are not used")
            qd = qd[:, :K + EXTRA_ORDERS + 1]
        self.samples = qd
        G = self.given_order = qd.shape[1] - 1
        if G >= K:
            m, other = self._hermite_order(qd, K)
            self.hermite_order = m
            self._position = hermite_pieces(self.times, qd, m)
            self._alternative = hermite_pieces(self.times, qd, other)
            first = G - m
            self.method = (f"Hermite interpolation of the given derivatives {derivative_name(first)}.."
                           f"{derivative_name(G)} (degree {2 * m + 1} in each interval), the lower "
                           f"orders integrated from the samples")
            self.compared = f"Hermite pieces of orders {first}..{G} and {G - other}..{G} compared"
        else:
            degree = K - G + 1 + (K - G) % 2
            self.hermite_order = None
            self._position = self._alternative = None  # built on first use (a log's check
            self._degree = degree                      # reconstructs it instead)
            first = G
            self.method = (f"interpolated {derivative_name(G)} by an exact natural degree-{degree} "
                           f"spline (q is C^{G + degree - 1}): the file gives derivatives up to order "
                           f"{G}, {K} are needed")
            self.compared = f"natural splines of degree {degree} and {degree + 2} compared"
        self._first = first
        if G >= K or len(t) <= CONSISTENCY_SAMPLES:
            self._require_consistent(qd, first)

    @property
    def is_log(self) -> bool:
        """Fewer derivatives given than the interpolation needs: a log, reconstructed for a
        check (:mod:`planner.limits.logs`) and smoothed through its samples."""
        return self.given_order < self.required_order

    @property
    def position(self) -> PolynomialPieces:
        """The interpolant (:class:`PolynomialPieces`)."""
        if self._position is None:
            self._require_enough(self._degree)
            self._position = spline_pieces(self.times, self.samples, self._degree)
        return self._position

    @property
    def alternative(self) -> PolynomialPieces:
        """The other admissible interpolant the uncertainty compares it with."""
        if self._alternative is None:
            self._require_enough(self._degree)
            self._alternative = spline_pieces(self.times, self.samples, self._degree + 2)
        return self._alternative

    def exact_pieces(self) -> PolynomialPieces:
        """The interpolant (see the module docstring)."""
        return self.position

    def require_consistent(self) -> None:
        """Derivative columns must be the derivatives of q (see :meth:`_require_consistent`)."""
        self._require_consistent(self.samples, self._first)

    def _describe(self) -> list[str]:
        source = f" of {str(self.source).replace(chr(92), '/').rsplit('/', 1)[-1]}" if self.source else ""
        how = (f"Hermite order {self.hermite_order}" if self.hermite_order is not None
               else "natural spline")
        return [f"{len(self.times)} samples{source}", f"derivatives 0..{self.given_order} given", how]

    @property
    def breakpoints(self) -> np.ndarray:
        """None declared (empty): q^(K+1) of the interpolant jumps at every sample, but nothing
        evaluates it; the motor torques (from q^(K), continuous) only have kinks there, which
        the check's peak refinement resolves, so the check grid need not hold every sample."""
        return np.array([])

    @property
    def default_tail(self) -> float:
        return 0.0  # samples are not extrapolated

    def derivatives(self, t: np.ndarray, order: int, *, side: str = "right") -> np.ndarray:
        """(len(t), order+1, N): q and its derivatives [rad/s^k] at times t [s] in
        [0, duration]."""
        times = np.asarray(t, dtype=float)
        if times.size and (times.min() < -1e-12 or times.max() > self.duration + 1e-12):
            raise InputError(f"sampled trajectory is defined on [0, {self.duration:g}] s only")
        return super().derivatives(t, order, side=side)

    def _rest_masks(self, t: np.ndarray, side: str) -> tuple[np.ndarray, np.ndarray]:
        none = np.zeros(t.shape, dtype=bool)
        return none, none

    def _evaluate(self, t: np.ndarray, order: int, side: str) -> np.ndarray:
        return self.position.derivatives(np.clip(t, 0.0, self.duration), order, side)

    def comparisons(self) -> list[Comparison]:
        """The pairs of admissible interpolants whose dynamics must agree: this one against
        ``alternative`` at the samples and mid-points, and -- with every derivative given
        (Hermite) and at least 5 samples -- the same Hermite pieces through every other
        sample against the file's own values at the samples left out."""
        t = np.union1d(self.times, mid_points(self.times))
        pairs = [Comparison(self.compared, t, lambda c, k: self.position.derivatives(c, k),
                            lambda c, k: self.alternative.derivatives(c, k))]
        if self.hermite_order is not None and len(self.times) >= 5:
            keep = np.union1d(np.arange(0, len(self.times), 2), [len(self.times) - 1])
            out = np.setdiff1d(np.arange(len(self.times)), keep)
            coarse = hermite_pieces(self.times[keep], self.samples[keep], self.hermite_order)
            file_values = self.samples[out]
            pairs.append(Comparison(
                "the same Hermite pieces through every other sample, at the samples left out, "
                "against the file's values", self.times[out],
                lambda c, k: coarse.derivatives(c, k),
                lambda c, k: file_values[np.searchsorted(self.times[out], c), :k + 1]))
        return pairs

    # -- choices and checks ----------------------------------------------------------

    def _require_enough(self, degree: int) -> None:
        if len(self.times) < degree + 3:
            K, G = self.required_order, self.given_order
            raise InputError(
                f"{len(self.times)} samples are too few: derivatives up to order {K} come from "
                f"{derivative_name(G)} by a degree-{degree} spline checked against a degree-"
                f"{degree + 2} one, which needs at least {degree + 3} samples (or give the "
                f"derivatives up to {derivative_name(K)})")

    def _hermite_order(self, qd: np.ndarray, K: int) -> tuple[int, int]:
        """m for the Hermite pieces, and its neighbour: where the pieces of m and m + 1
        agree best (orders 0..K at the mid-points, relative to each order's scale)."""
        G = qd.shape[1] - 1
        if G == 0 or len(self.times) < 2:
            return 0, 0
        mids = mid_points(self.times)
        scale = _scales(qd[:, :K + 1])
        values = [hermite_pieces(self.times, qd, m).derivatives(mids, K) / scale for m in range(G + 1)]
        gaps = np.array([np.nanmax(np.abs(values[m + 1] - values[m])) for m in range(G)])
        gaps = np.where(np.isfinite(gaps), gaps, np.inf)
        best = int(np.argmin(gaps))  # m = best and best + 1 agree best; the one whose
        below = gaps[best - 1] if best > 0 else np.inf  # other neighbour is closer wins
        above = gaps[best + 1] if best + 1 < G else np.inf
        return (best + 1, best) if above < below else (best, best + 1)

    def _require_consistent(self, qd: np.ndarray, first: int) -> None:
        """The orders below ``first`` are integrated from each interval's start: at the
        interval's end they must meet the next sample (derivative columns that are the
        derivatives of q)."""
        if first == 0:
            return
        end = self.position.derivatives(self.times[1:], first - 1, side="left")
        residual = np.abs(end - qd[1:, :first])  # (P, first, N)
        scale = _scales(qd)
        step = np.diff(self.times)[:, None, None]
        allowed = CONSISTENCY * step * scale[None, 1:first + 1] + 1e-11 * scale[None, :first]
        units = self.noise.units  # the quantum of the values: both ends, the derivative's
        # quantum integrated over one step, and the time error of both ends
        allowed = (allowed + 2 * units[None, :first] + step * units[None, 1:first + 1]
                   + 4 * self.noise.time_error * scale[None, 1:first + 1])
        ratio = residual / allowed
        if not np.all(ratio <= 1):
            i, k, j = np.unravel_index(np.nanargmax(np.where(np.isnan(ratio), np.inf, ratio)), ratio.shape)
            higher = ", ".join(self.labels[o][j] for o in range(k + 1, first + 1))
            raise InputError(
                f"{self.labels[k][j]} is not consistent with its derivatives ({higher}): from "
                f"t = {self.times[i]:.6g} to {self.times[i + 1]:.6g} s it changes by "
                f"{qd[i + 1, k, j] - qd[i, k, j]:.6g}, their integral gives "
                f"{end[i, k, j] - qd[i, k, j]:.6g} (tolerance {100 * CONSISTENCY:g} % of one step "
                f"at the largest |{self.labels[k + 1][j]}|); derivative columns must be the "
                f"time derivatives of q")


def validate_samples(t: np.ndarray, qd: np.ndarray, labels, joints: list[str] | None = None) -> None:
    """Samples t (T,) [s], qd (T, G+1, N) (``labels[k][j]`` names order k of joint j): at least
    two, finite, t strictly increasing, magnitudes within the input limits."""
    t, qd = np.asarray(t, dtype=float), np.asarray(qd, dtype=float)
    joints = joints if joints is not None else labels[0]
    if t.ndim != 1 or len(t) < 2:
        raise InputError(f"need at least 2 time samples, got {t.size}")
    if qd.ndim != 3 or qd.shape[0] != len(t) or qd.shape[2] != len(joints):
        raise InputError(f"positions must have shape ({len(t)}, K+1, {len(joints)}), got {qd.shape}")
    if not np.all(np.isfinite(t)):
        raise InputError(f"t is NaN or inf at sample {int(np.flatnonzero(~np.isfinite(t))[0])}")
    bad = ~np.isfinite(qd)
    if bad.any():
        k, d, j = np.argwhere(bad)[0]
        raise InputError(f"{labels[d][j]} is {qd[k, d, j]} at sample {k} (t = {t[k]:g} s): "
                         f"every value must be a finite number")
    step = np.diff(t)
    if np.any(step <= 0):
        k = int(np.flatnonzero(step <= 0)[0])
        raise InputError(f"t must increase strictly: t[{k}] = {t[k]:g} s, t[{k + 1}] = {t[k + 1]:g} s")
    sample_times(t)  # magnitude, rounding and units of t; magnitudes of the values
    sample_values(t, qd, labels)


def sample_times(t: np.ndarray) -> None:
    """Time stamps t (T,) [s] of a file, finite and increasing: they count from the first
    stamp (stamps since an epoch are fine; their rounding is the noise model's,
    :mod:`planner.samples.noise`), over at most MAX_TIME, with a median step below
    MAX_SAMPLE_STEP (else the message names the value and what to change)."""
    span = t - t[0]
    big = np.flatnonzero(np.abs(span) > _validate.MAX_TIME)
    if big.size:
        k = int(big[0])
        raise InputError(f"t[{k}] = {t[k]:.6g} s, {span[k]:.3g} s after the first stamp: a log may "
                         f"span at most {_validate.MAX_TIME:.0e} s (116 days); give t in seconds")
    if len(t) < 2:
        return
    median = float(np.median(np.diff(t)))
    if median >= MAX_SAMPLE_STEP:
        raise InputError(
            f"t advances by {median:g} per sample (median step, from t = {t[0]:.9g}): samples "
            f"{MAX_SAMPLE_STEP:g} s or more apart cannot resolve elastic motor torques; if t is "
            f"in milliseconds, divide it by 1000 (t must be in seconds)")


def sample_values(t: np.ndarray, qd: np.ndarray, labels: Sequence[Sequence[str]]) -> None:
    """Finite file samples qd (T, G+1, N): |q| <= MAX_POSITION [rad] and |q^(k)| <=
    MAX_DERIVATIVE [rad/s^k]; ``labels[k][j]`` names order k of joint j in the message."""
    bound = np.r_[_validate.MAX_POSITION, np.full(qd.shape[1] - 1, MAX_DERIVATIVE)][None, :, None]
    big = np.argwhere(np.abs(qd) > bound)
    if not big.size:
        return
    k, d, j = (int(i) for i in big[0])
    unit = "rad" if d == 0 else "rad/s" if d == 1 else f"rad/s^{d}"
    sample = f"{labels[d][j]} is {qd[k, d, j]:.6g} {unit} at sample {k} (t = {t[k]:g} s)"
    if d == 0:
        raise InputError(f"{sample}: beyond the {_validate.MAX_POSITION:.0e} rad (about "
                         f"{_validate.MAX_POSITION / (2 * np.pi):,.0f} turns) a joint position may have; is "
                         f"it in degrees, encoder counts or another unit, or corrupt?")
    raise InputError(f"{sample}: beyond {MAX_DERIVATIVE:.0e}, where the inverse dynamics would "
                     f"overflow double precision; is the column in the right unit, or corrupt?")
