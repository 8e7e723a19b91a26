"""The controller clock behind a log's time stamps.

A controller samples its joints on a nominal period T; the time stamps a log carries scatter
about that clock (a stamp is taken after the sample by a thread, a bag's header stamp by a
driver, printed stamps are rounded, stamps since the epoch are float64-rounded). The clock is

    tau_i = t_0 + n_i T,   n_i = sum_j<i round((s_(j+1) - s_j) / T_0)   (integer ticks; a gap: a dropped sample)

with (t_0, T) the least-squares line through the ticks and the stamps s_i (T_0 the median step).
Its residual s_i - tau_i is the stamps' jitter. A clock exists when every step advances by a
whole number of ticks and no stamp is more than MAX_OFFSET of a period from the line; whether
the values follow it or their stamps is the data's to say (:mod:`planner.samples.noise`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["MAX_OFFSET", "Clock", "fit_clock"]

MAX_OFFSET = 0.25  # periods: a stamp farther from the clock's line means there is no clock


@dataclass(frozen=True)
class Clock:
    """A uniform clock tau_i = ``start`` + ``ticks``_i ``period`` [s] (relative to the first
    stamp); ``jitter`` [s] the std of the stamps about it, ``largest`` [s] their largest
    distance from it, ``dropped`` the ticks without a sample, ``period_std`` [s] the
    standard error of the period (jitter / sqrt(sum (n_i - mean n)^2)): the clock's times
    are then off by a time scale of relative std period_std / period."""

    period: float
    start: float
    ticks: np.ndarray
    jitter: float
    largest: float
    dropped: int
    period_std: float = 0.0

    @property
    def exact(self) -> bool:
        """The stamps lie on the clock to 1e-6 of a period (they are its times, as given)."""
        return self.largest <= 1e-6 * self.period

    @property
    def times(self) -> np.ndarray:
        """The clock's times of the samples [s], from the first sample's."""
        tau = self.start + self.period * self.ticks
        return tau - tau[0]

    def describe(self) -> str:
        dropped = f", {self.dropped} dropped sample(s)" if self.dropped else ""
        if self.exact:
            return f"a {_seconds(self.period)} clock (the stamps on it{dropped})"
        return (f"a {_seconds(self.period)} clock (stamps within {_seconds(self.largest)} of it, "
                f"jitter {_seconds(self.jitter)} rms{dropped})")

    def __repr__(self) -> str:
        return f"Clock({_seconds(self.period)}, jitter {_seconds(self.jitter)}, {len(self.ticks)} samples)"


def _seconds(x: float) -> str:
    for scale, unit in ((1.0, "s"), (1e-3, "ms"), (1e-6, "us"), (1e-9, "ns")):
        if abs(x) >= scale or unit == "ns":
            return f"{x / scale:.3g} {unit}"
    return f"{x:g} s"


def fit_clock(stamps: np.ndarray) -> Clock | None:
    """The clock of ``stamps`` (T,) [s] (increasing), or None where they follow none (module
    docstring)."""
    s = np.asarray(stamps, dtype=float) - float(stamps[0])
    if len(s) < 3:
        return None
    step = float(np.median(np.diff(s)))
    if not step > 0:
        return None
    advance = np.round(np.diff(s) / step).astype(np.int64)  # per step: no drift of T_0 accumulates
    if np.any(advance < 1):
        return None
    ticks = np.concatenate([[0], np.cumsum(advance)])
    n = ticks.astype(float)
    a = np.vstack([np.ones_like(n), n - n.mean()]).T
    (start, period), *_ = np.linalg.lstsq(a, s, rcond=None)
    start -= period * n.mean()
    residual = s - (start + period * n)
    largest = float(np.abs(residual).max())
    if largest > MAX_OFFSET * period:
        return None
    jitter = float(np.sqrt(np.sum(residual ** 2) / max(len(s) - 2, 1)))
    return Clock(float(period), float(start), ticks, jitter, largest,
                 int(ticks[-1] - ticks[0] + 1 - len(ticks)),
                 jitter / float(np.sqrt(np.sum((n - n.mean()) ** 2))))
