"""The controller clock behind a log's time stamps.

A controller samples its joints on a nominal period T; the time stamps a log carries scatter
about that clock (a stamp is taken after the sample by a thread, a bag's header stamp by a
driver, printed stamps are rounded, stamps since the epoch are float64-rounded). The clock is

    tau_i = t_0 + n_i T,   n_i = sum_j<i round((s_(j+1) - s_j) / T_0)   (integer ticks; a gap: a dropped sample)

with (t_0, T) the least-squares line through the ticks and the stamps s_i (T_0 the median step).
Its residual s_i - tau_i is the stamps' jitter. A clock exists when every step advances by a
whole number of ticks and no stamp is more than MAX_OFFSET of a period from the line -- but for
a few **displaced** stamps (at most MAX_DISPLACED of them): a stamp late or early by up to most
of a period (a logger thread that woke late), between neighbours on the clock, is given the
tick its neighbours leave it (steps advancing by 2 then 0 ticks, or 0 then 2, are 1 and 1:
it is not a dropped sample followed by a repeated one), and is left out of the line and the
jitter (:attr:`Clock.displaced`). Whether the values follow the clock or their stamps is the
data's to say (:mod:`planner.samples.noise`): a value latched on time with a late stamp follows
the clock, one latched late follows its stamp.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["MAX_DISPLACED", "MAX_OFFSET", "Clock", "fit_clock"]

MAX_OFFSET = 0.25  # periods: a stamp farther from the clock's line is displaced (or there is no clock)
MAX_DISPLACED = 0.01  # the share of the stamps that may be displaced: more, and there is no clock


@dataclass(frozen=True)
class Clock:
    """A uniform clock tau_i = ``start`` + ``ticks``_i ``period`` [s] (relative to the first
    stamp); ``jitter`` [s] the std of the stamps about it, ``largest`` [s] their largest
    distance from it, ``dropped`` the ticks without a sample, ``period_std`` [s] the
    standard error of the period (jitter / sqrt(sum (n_i - mean n)^2)): the clock's times
    are then off by a time scale of relative std period_std / period; ``displaced`` the
    indices of the stamps more than MAX_OFFSET of a period off it (module docstring), left out
    of ``jitter`` and ``largest``, ``offset`` [s] their distances from their ticks (positive:
    late), ``late_values`` (bool, per displaced stamp) whose values follow the stamp rather
    than the tick (decided by the values: :func:`planner.samples.noise.time_base`)."""

    period: float
    start: float
    ticks: np.ndarray
    jitter: float
    largest: float
    dropped: int
    period_std: float = 0.0
    displaced: np.ndarray | None = None
    offset: np.ndarray | None = None
    late_values: np.ndarray | None = None

    @property
    def exact(self) -> bool:
        """The stamps lie on the clock to 1e-6 of a period (they are its times, as given)."""
        return self.largest <= 1e-6 * self.period

    @property
    def times(self) -> np.ndarray:
        """The clock's times of the samples [s], from the first sample's."""
        tau = self.start + self.period * self.ticks
        if self.late_values is not None and self.late_values.any():
            tau = tau.copy()
            tau[self.displaced[self.late_values]] += self.offset[self.late_values]
        return tau - tau[0]

    def stamped(self, stamps: np.ndarray) -> np.ndarray:
        """The times [s] from the first of an exact clock's ``stamps`` (T,): the stamps as
        given, but a displaced stamp whose values follow its tick at the tick's time."""
        times = np.asarray(stamps, dtype=float) - float(stamps[0])
        if self.displaced is not None:
            on_tick = self.displaced if self.late_values is None else self.displaced[~self.late_values]
            times = times.copy()
            times[on_tick] = self.start + self.period * self.ticks[on_tick]  # (the fit's frame: from stamps[0])
        return times

    def describe(self) -> str:
        dropped = f", {self.dropped} dropped sample(s)" if self.dropped else ""
        if self.displaced is not None and len(self.displaced):
            late = 0 if self.late_values is None else int(self.late_values.sum())
            values = (f"; the values of {late} follow their stamps, the others their ticks" if late
                      else "; their values follow their ticks")
            dropped += (f", {len(self.displaced)} stamp(s) more than {MAX_OFFSET:g} of a period off "
                        f"it (sample {', '.join(str(int(i)) for i in self.displaced[:4])}"
                        f"{', ...' if len(self.displaced) > 4 else ''}: each between neighbours on "
                        f"it, given the tick between theirs{values})")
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
    pair = np.flatnonzero(((advance[:-1] == 2) & (advance[1:] == 0)) | ((advance[:-1] == 0) & (advance[1:] == 2)))
    advance[pair] = advance[pair + 1] = 1  # a stamp displaced by more than half a period
    if np.any(advance < 1):
        return None
    ticks = np.concatenate([[0], np.cumsum(advance)])
    n = ticks.astype(float)
    inlier = np.ones(len(s), dtype=bool)
    for _ in range(2):  # the line, then the line through the stamps on it
        (start, period), *_ = np.linalg.lstsq(
            np.vstack([np.ones(int(inlier.sum())), n[inlier] - n[inlier].mean()]).T, s[inlier], rcond=None)
        start -= period * n[inlier].mean()
        residual = s - (start + period * n)
        inlier = np.abs(residual) <= MAX_OFFSET * period
        if inlier.all():
            break
    displaced = np.flatnonzero(~inlier)
    neighbours = np.concatenate([displaced - 1, displaced + 1])
    if (len(displaced) > MAX_DISPLACED * len(s) or np.any(np.isin(neighbours, displaced))
            or np.any(displaced == 0) or np.any(displaced == len(s) - 1)):
        return None  # not a few displaced stamps between neighbours on the clock: no clock
    largest = float(np.abs(residual[inlier]).max())
    jitter = float(np.sqrt(np.sum(residual[inlier] ** 2) / max(int(inlier.sum()) - 2, 1)))
    return Clock(float(period), float(start), ticks, jitter, largest,
                 int(ticks[-1] - ticks[0] + 1 - len(ticks)),
                 jitter / float(np.sqrt(np.sum((n[inlier] - n[inlier].mean()) ** 2))),
                 displaced if len(displaced) else None,
                 residual[displaced] if len(displaced) else None)
