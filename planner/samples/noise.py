"""The noise model of a log: what its numbers can tell, stated in every report.

A log gives stamps s_i and values y_(g,i) of q^(g), g = 0..G. The model:

* **quantization**: y_(g,i) = q^(g)(tau_i) + e_(g,i) with e uniform in +-u_g/2, Var e = u_g^2 / 12,
  independent between samples (the motion dithers the rounding); u_g per column is the decimal
  or encoder grid its values lie on (the rounding unit of printed numbers however their text
  reads), else the print precision (:func:`planner.samples.precision.column_precision`), the
  float32 spacing where they are float32 numbers, else the float64 spacing (:func:`quantization`);
* **time**: the values were latched at tau_i, either on the controller's clock behind the
  stamps (:mod:`planner.samples.clock`) or at the stamps themselves; which of the two the
  values follow is decided by the values (:func:`time_base`: the likelihood of a smooth fit
  under either, each with its own errors). A time error dt_i of a value moves it by q'(tau_i) dt_i (errors in
  variables): the stamps' own rounding (where the values follow the stamps) and a stated
  jitter S (``time_jitter``, std [s]) add (max |q'|)^2 (rounding^2 / 12 + S^2) to Var e_0;
* **excess**: scatter beyond this model (sensor noise) seen in the reconstruction's residual
  at every knot spacing scales the noise of that joint (``excess``; the report says so);
* **floor**: no std is below 10^-RESOLVED of its column's largest value (a float64
  reconstruction resolves about 12 significant digits: 17-digit exports are fitted to that).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .clock import Clock, _seconds, fit_clock
from .precision import GRID_MIN_STEPS, float32_quantum, grid_quantum

__all__ = ["EPOCH", "NoiseModel", "noise_model", "quantization", "time_base"]

EPOCH = 1e8  # [s] a first stamp beyond this (1973) counts from the epoch
RESOLVED = 12  # significant digits a reconstruction resolves in float64 (a finer quantum counts as this)
_BASE_SAMPLES = 200_000  # the time base is decided on this many samples at most
_BASE_SPACINGS = (6, 12, 24)  # knot spacings [samples] of the fits that decide it
_BASE_DEGREE = 7
_BLOCK = 65_536  # samples per block of the differences


@dataclass(frozen=True)
class NoiseModel:
    """The noise of a log's samples (module docstring).

    ``units`` (G+1, N) the quantum of every column [rad/s^g], ``kinds`` how each order's was
    found, ``digits`` the significant digits of the q columns (printed logs; else None),
    ``stamp_unit`` [s] the stamps' own rounding, ``clock`` the clock behind the stamps (None:
    they follow none), ``time_base`` ("clock" or "stamps") the times the values follow,
    ``time_jitter`` [s] a stated std of the values' times about them, ``speed`` (N,) the
    largest |q'| [rad/s] of each joint, ``excess`` (N,) the scatter beyond the model (1: none),
    ``epoch`` the first stamp [s] where the stamps count from the epoch, ``scales`` (G+1, N)
    the largest |value| of every column (the floor of the noise: RESOLVED digits)."""

    units: np.ndarray
    kinds: tuple[str, ...]
    digits: tuple[int, ...] | None
    stamp_unit: float
    clock: Clock | None
    time_base: str
    speed: np.ndarray
    time_jitter: float = 0.0
    excess: np.ndarray | None = None
    epoch: float | None = None
    scales: np.ndarray | None = None

    @property
    def time_error(self) -> float:
        """Std [s] of the time at which each value is placed (module docstring)."""
        rounding = self.stamp_unit ** 2 / 12.0 if self.time_base == "stamps" else 0.0
        return float(np.sqrt(rounding + self.time_jitter ** 2))

    @property
    def sigma(self) -> np.ndarray:
        """(G+1, N): the std of every column's error [rad/s^g]."""
        sigma = self.units ** 2 / 12.0
        sigma[0] = sigma[0] + (self.speed * self.time_error) ** 2
        floor = 0.0 if self.scales is None else (10.0 ** -RESOLVED * self.scales) ** 2
        sigma = np.sqrt(np.maximum(np.maximum(sigma, floor), 1e-300))
        return sigma if self.excess is None else sigma * self.excess[None, :]

    @property
    def time_scale(self) -> float:
        """The relative std of the time scale of the times the values follow (the clock's
        period error; 0 for stamps, which carry their rounding per sample instead)."""
        if self.time_base == "clock" and self.clock is not None and not self.clock.exact:
            return self.clock.period_std / self.clock.period
        return 0.0

    def times_of(self, stamps: np.ndarray) -> np.ndarray:
        """The times [s] from 0 the values follow, for their ``stamps``."""
        if self.time_base == "clock" and self.clock is not None:
            return self.clock.stamped(stamps) if self.clock.exact else self.clock.times
        return np.asarray(stamps, dtype=float) - float(stamps[0])

    def with_excess(self, excess: np.ndarray) -> NoiseModel:
        return dataclasses.replace(self, excess=np.maximum(np.asarray(excess, float), 1.0))

    def describe(self) -> str:
        """One line for the report."""
        values = "; ".join(f"{name} {kind} (u = {np.max(u):.2g})" for name, kind, u in
                           zip(("q", "q_dot", "q_ddot", "q_d3"), self.kinds, self.units))
        if self.time_base == "clock" and self.clock is not None:
            time = f"times from {self.clock.describe()}, the values follow it"
        elif self.clock is not None:
            time = (f"times from the stamps (the values follow them, not {self.clock.describe()}); "
                    f"stamp rounding {_seconds(self.stamp_unit)}")
        else:
            time = f"times from the stamps (no uniform clock behind them; rounding {_seconds(self.stamp_unit)})"
        extra = [f"stated time jitter {_seconds(self.time_jitter)} rms"] if self.time_jitter else []
        if self.excess is not None and np.any(self.excess > 1.0):
            extra.append(f"scatter beyond it x{np.max(self.excess):.3g} (from the fit's residual)")
        if self.epoch is not None:
            extra.append(f"stamps since the epoch, from {self.epoch:.6f} s on")
        return "noise model: " + "; ".join([values, time, *extra]) + " (uniform rounding, std u/sqrt(12))"

    def __repr__(self) -> str:
        return f"NoiseModel({', '.join(self.kinds)}; {self.time_base})"


def _kind(x: np.ndarray, unit: float, what: str) -> str:
    """How a column's quantum reads: "9 significant digits", "5 decimals", an encoder grid."""
    if what.startswith("decimal grid"):
        decimals = int(round(-np.log10(unit)))
        if grid_quantum(x) == (unit, what):  # every value on it: fixed-point
            return f"{decimals} decimals"
        top = float(np.abs(x).max())
        return f"{int(np.floor(np.log10(top))) + decimals + 1} significant digits"
    return what


def _decade_grid(x: np.ndarray, top: float) -> tuple[float, str] | None:
    """The grid of the distinct values ``x`` (sorted) of the highest decade (10^k <= |x| <
    10^(k+1), printed alike by %g) that has enough of them to show one."""
    if not top > 0:
        return None
    decade = 10.0 ** np.floor(np.log10(top))
    for _ in range(3):
        part = x[(np.abs(x) >= decade) & (np.abs(x) < 10 * decade)]  # distinct, as x is
        if part.size > GRID_MIN_STEPS:
            return grid_quantum(part)
        decade /= 10.0
    return None


def quantization(values: np.ndarray, printed: np.ndarray | None = None, single: bool = False
                 ) -> tuple[np.ndarray, tuple[str, ...]]:
    """(units (G+1, N), kinds per order) of columns ``values`` (T, G+1, N) (module docstring):
    the decimal or encoder grid the values of each column's top decade (10^k <= |x|) lie on (the rounding
    unit of printed numbers, whatever their text shows: trailing zeros dropped, or more digits
    than the sensor has), else ``printed`` (G+1, N) the print precision of a text log, the
    float32 spacing for float32 numbers (``single``: stored so), else the float64 spacing."""
    _, orders, joints = values.shape
    units = np.zeros((orders, joints))
    kinds = []
    for g in range(orders):
        found = set()
        for j in range(joints):
            x = np.unique(values[:, g, j])  # the distinct values: every test below is on them
            top = float(np.abs(x).max())
            grid = _decade_grid(x, top)
            if grid is not None:
                unit, kind = grid[0], _kind(x, *grid)
            elif printed is not None:
                unit, kind = float(printed[g, j]), "printed"
            else:
                unit, kind = 0.0, "float64"
            single_unit = float32_quantum(x, unit) if (single or printed is not None) else None
            if single_unit is not None and single_unit > unit:
                unit, kind = single_unit, "float32"
            if unit == 0.0:
                unit = float(np.spacing(top + 1e-300))
            units[g, j] = unit
            found.add(kind)
        kinds.append(" / ".join(sorted(found)))
    return units, tuple(kinds)


def _deviance(t: np.ndarray, q: np.ndarray, sigma: np.ndarray) -> float:
    """-2 log-likelihood per sample (chi^2 + log sigma^2, Gaussian) of the best smooth fit of
    q (T, N) at the _BASE_SPACINGS, errors of std ``sigma`` (N,)."""
    from .lsq_spline import fit_spline

    step = float(np.median(np.diff(t)))
    best = np.inf
    for spacing in _BASE_SPACINGS:
        h = spacing * step
        if (t[-1] - t[0]) / h < 2 * _BASE_DEGREE + 2:
            continue
        fit = fit_spline(t, q[:, None, :], sigma[None, :], h, _BASE_DEGREE, covariance=False)
        best = min(best, float(np.mean(fit.residual[0] ** 2 + np.log(sigma ** 2))))
    return best


def time_base(stamps: np.ndarray, q: np.ndarray, units: np.ndarray, stamp_unit: float
              ) -> tuple[np.ndarray, Clock | None, str]:
    """(times from 0 [s], the clock behind ``stamps`` or None, "clock" or "stamps"): the
    clock's times where the values q (T, N) (quanta ``units`` (N,)) are at least as likely on
    them as on the stamps with their own rounding ``stamp_unit`` [s] (module docstring)."""
    stamps = np.asarray(stamps, dtype=float)
    clock = fit_clock(stamps)
    relative = stamps - stamps[0]
    if clock is None:
        return relative, None, "stamps"
    sigma = np.maximum(units / np.sqrt(12.0), 1e-300)
    if clock.displaced is not None:
        clock = _displaced_values(clock, q, sigma)
    if clock.exact:  # the stamps are the clock (kept as given: exact values)
        return clock.stamped(stamps), clock, "clock"
    times = clock.times
    n = min(len(times), _BASE_SAMPLES)
    speed = np.abs(np.diff(q[:n], axis=0) / np.diff(relative[:n])[:, None]).max(axis=0)
    stamped = np.sqrt(sigma ** 2 + (speed * stamp_unit) ** 2 / 12.0)  # the stamps' rounding too
    on_clock = _deviance(times[:n], q[:n], sigma)
    on_stamps = _deviance(relative[:n], q[:n], stamped)
    return (times, clock, "clock") if on_clock <= on_stamps else (relative, clock, "stamps")


def _displaced_values(clock: Clock, q: np.ndarray, sigma: np.ndarray) -> Clock:
    """The clock with ``late_values``: for each displaced stamp (:mod:`planner.samples.clock`),
    whether its values q_i (N,) are likelier at the stamp than at the tick -- the chi^2 (errors
    of std ``sigma`` (N,)) of q_i against the cubic through the four nearest other samples on
    the clock, at either time (where the stamp's time lies between its neighbours')."""
    times = clock.times
    late = np.zeros(len(clock.displaced), dtype=bool)
    for k, (i, offset) in enumerate(zip(clock.displaced, clock.offset)):
        near = [j for j in (i - 2, i - 1, i + 1, i + 2) if 0 <= j < len(times)]
        stamp = times[i] + offset
        if not times[i - 1] < stamp < times[i + 1]:
            continue
        x = times[near] - times[i]
        basis = np.vander(x, min(len(near), 4))
        coefficients = np.linalg.lstsq(basis, q[near], rcond=None)[0]
        at = lambda dt: np.vander(np.array([dt]), basis.shape[1]) @ coefficients  # noqa: E731
        late[k] = (np.sum(((q[i] - at(offset)[0]) / sigma) ** 2)
                   < np.sum(((q[i] - at(0.0)[0]) / sigma) ** 2))
    return dataclasses.replace(clock, late_values=late)


def largest_speed(t: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(N,) the largest |q'| [rad/s] of the samples' differences (per joint)."""
    if len(t) < 2:
        return np.zeros(q.shape[1])
    return np.max([np.abs(np.diff(q[a:a + _BLOCK + 1], axis=0) / np.diff(t[a:a + _BLOCK + 1])[:, None]).max(axis=0)
                   for a in range(0, len(t) - 1, _BLOCK)], axis=0)  # in blocks: no (T, N) temporaries


def noise_model(stamps: np.ndarray, qd: np.ndarray, *, printed: np.ndarray | None = None,
                digits=None, single: bool = False, stamp_unit: float = 0.0,
                time_jitter: float = 0.0,
                quanta: tuple[np.ndarray, tuple[str, ...]] | None = None) -> NoiseModel:
    """The noise model of samples ``qd`` (T, G+1, N) at ``stamps`` (T,) [s] (module docstring):
    ``printed`` (G+1, N) the print precision of a text log (None: binary floats, ``single``:
    float32), ``stamp_unit`` [s] the stamps' printed precision, ``time_jitter`` [s] a stated
    std of the values' times; ``quanta`` the :func:`quantization` of these columns where it is
    known already."""
    stamps = np.asarray(stamps, dtype=float)
    units, kinds = quantization(qd, printed, single) if quanta is None else quanta
    stamp_unit = max(float(stamp_unit), float(np.spacing(np.abs(stamps).max())))
    times, clock, base = time_base(stamps, qd[:, 0], units[0], stamp_unit)
    epoch = float(stamps[0]) if stamps[0] > EPOCH else None
    return NoiseModel(units, kinds, None if digits is None else tuple(int(d) for d in digits),
                      stamp_unit, clock, base, largest_speed(times, qd[:, 0]), float(time_jitter),
                      None, epoch, np.abs(qd).max(axis=0))
