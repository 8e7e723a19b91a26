"""Logger defects: rows of a log that are not motion, found and left out before anything else.

A controller's logger writes one row (s_i, y_i) per cycle: the stamp and the values of every
given column (q, maybe q_dot, ...). Besides the noise of :mod:`planner.samples.noise` it makes
mistakes that are not motion:

* **stale sample**: a cycle's packet is late and the logger writes the previous measurement
  again, y_i = y_(i-1) in every column while the stamp advances; a **held run** is several in a
  row. Kept, it is a position step of the reconstruction (q stops for a period, then catches
  up): a jump that the motion does not have.
* **row written twice**: the same stamp with the same values (s_i = s_(i-1), y_i = y_(i-1)).
* **stamp repeated with other values**: s_i = s_(i-1), y_i != y_(i-1): which row belongs to
  that time cannot be told.

The model that tells a stale row from a motion that legitimately prints the same numbers:
a value is its column's quantum u_j times an integer (the rounding of
:func:`planner.samples.noise.quantization`), so two values of a joint that moved by d_j >= u_j
between them cannot print alike. Row i repeating row i-1 in every column is **stale** where the
motion there makes that impossible: some joint j moves

    d_j = Tbar_i v_j >= STALE_QUANTA u_j,   v_j = min(|q_j(b) - q_j(p)| / (s_b - s_p), the speeds over the steps before p and after b)

with p the last row before the run of repeats that holds i, b the first row after it, Tbar_i
their mean step. The speeds are estimated from the rows around the run (each off by at most
two quanta over its span; the smallest of the three: at a joint's reversal the speed across is
near zero); the factor STALE_QUANTA = 3 covers that error and sensor noise of about a quantum
(``tests/samples/test_defects.py`` measures the false alarms over seeds). At rest, or where
every joint moves less than that (a slow joint at 5 decimals), a repeat is the motion's own
and is kept.

Handling (:func:`find_defects`, one rule for every reader: CSV, NPZ, ROS 2 bags): stale rows
and rows written twice are left out (the clock behind the stamps then has a dropped sample
there, :mod:`planner.samples.clock`) and the report says so in one line each
(:meth:`LoggerDefects.notes`); a stamp repeated with other values is refused
(:class:`~planner._validate.InputError` naming the rows, the stamp and what is expected), and
so is a held run of more than MAX_HELD rows (the motion there is not in the file). A run that
starts or ends the log is kept (nothing shows the joints moving on its other side).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import InputError

__all__ = ["MAX_HELD", "STALE_QUANTA", "LoggerDefects", "find_defects"]

STALE_QUANTA = 3.0  # a repeat is stale where some joint moves this many quanta per step
MAX_HELD = 5  # the longest held run left out; a longer one is refused
_SHOWN = 4  # stamps named in a note


@dataclass(frozen=True)
class LoggerDefects:
    """The rows of a log left out (module docstring): ``stale`` and ``twice`` (indices into the
    rows as read), ``stamps`` (T,) [s] the rows' stamps as read, ``runs`` the held runs of
    stale rows, ``longest`` the longest."""

    stale: np.ndarray
    twice: np.ndarray
    stamps: np.ndarray
    runs: int = 0
    longest: int = 0

    @property
    def kept(self) -> np.ndarray:
        """(T,) bool: the rows that are samples of the motion."""
        keep = np.ones(len(self.stamps), dtype=bool)
        keep[self.stale] = keep[self.twice] = False
        return keep

    def notes(self, source: str) -> list[str]:
        """One line per kind of defect found in ``source`` (the file), for the report."""
        lines = []
        if len(self.stale):
            runs = (f", in {self.runs} held run(s) of up to {self.longest} rows"
                    if self.longest > 1 else "")
            lines.append(f"{source}: {len(self.stale)} stale sample(s) (each repeats the previous row "
                         f"while the joints move: the logger re-sent a measurement){runs} at t = "
                         f"{_stamps(self.stamps[self.stale])} s{_frame(self.stamps)}: left out")
        if len(self.twice):
            lines.append(f"{source}: {len(self.twice)} row(s) written twice (the stamp and the values "
                         f"of the row before) at t = {_stamps(self.stamps[self.twice])} s{_frame(self.stamps)}: left out")
        return lines

    def __repr__(self) -> str:
        return f"LoggerDefects({len(self.stale)} stale, {len(self.twice)} written twice)"


def _stamps(s: np.ndarray) -> str:
    shown = ", ".join(f"{x:.10g}" for x in s[:_SHOWN])
    return shown + (", ..." if len(s) > _SHOWN else "")


def _frame(stamps: np.ndarray) -> str:
    """How the named stamps read where the report's times (from 0) differ from them."""
    return " (the file's stamps)" if stamps[0] != 0 else ""


def find_defects(stamps: np.ndarray, qd: np.ndarray, units: np.ndarray,
                 labels: list[list[str]] | None = None) -> LoggerDefects:
    """The logger defects (module docstring) of rows ``stamps`` (T,) [s], ``qd`` (T, G+1, N)
    whose q columns have the quanta ``units`` (N,); a stamp repeated with other values raises
    :class:`InputError` (``labels[k][j]`` names column k of joint j)."""
    s = np.asarray(stamps, dtype=float)
    same_values = np.all(qd[1:] == qd[:-1], axis=(1, 2))
    same_stamp = s[1:] == s[:-1]
    clash = np.flatnonzero(same_stamp & ~same_values)
    if clash.size:
        i = int(clash[0]) + 1
        k, j = (int(x[0]) for x in np.nonzero(qd[i] != qd[i - 1]))
        name = labels[k][j] if labels else f"column {k} of joint {j}"
        raise InputError(
            f"rows {i} and {i + 1} (samples {i - 1} and {i}) share the stamp t = {s[i]:.10g} s but "
            f"differ ({name}: {qd[i - 1, k, j]:.10g} and {qd[i, k, j]:.10g}): a stamp repeated with "
            f"other values cannot be placed in time; expected one row per stamp, stamps "
            f"increasing strictly (drop one of the rows, or fix the logger's stamps)")
    twice = np.flatnonzero(same_stamp & same_values) + 1
    repeat = np.concatenate([[False], same_values & ~same_stamp])
    fresh = np.flatnonzero(~repeat & ~np.concatenate([[False], same_stamp]))
    names = labels[0] if labels else [f"joint {j + 1}" for j in range(qd.shape[2])]
    stale, runs, longest = _stale_rows(s, qd[:, 0], np.asarray(units, float), repeat, fresh, names)
    return LoggerDefects(stale, twice, s, runs, longest)


def _stale_rows(s: np.ndarray, q: np.ndarray, units: np.ndarray, repeat: np.ndarray,
                fresh: np.ndarray, names: list[str]) -> tuple[np.ndarray, int, int]:
    """(indices of the stale rows, their runs, the longest run) among the ``repeat`` rows of
    q (T, N) at ``s`` (T,): the runs where some joint moves STALE_QUANTA quanta per step, its
    speeds from the ``fresh`` rows (indices, increasing) around them; ``names`` (N,) the
    joints' q columns, for the message."""
    if not repeat.any():
        return np.zeros(0, dtype=np.int64), 0, 0
    edge = np.diff(np.concatenate([[0], repeat.astype(np.int8), [0]]))
    first, end = np.flatnonzero(edge == 1), np.flatnonzero(edge == -1)  # run: rows first..end-1
    k = np.searchsorted(fresh, first - 1)  # fresh[k]: the row before the run (row 0 is fresh)

    def speed(m: np.ndarray) -> np.ndarray:
        """(runs, N) |q'| [rad/s] from fresh row m to m + 1 (0 where there is none: a run that
        starts or ends the log is at rest as far as anyone can tell)."""
        ok = (m >= 0) & (m + 1 < len(fresh))
        a, b = fresh[np.clip(m, 0, len(fresh) - 1)], fresh[np.clip(m + 1, 0, len(fresh) - 1)]
        v = np.abs(q[b] - q[a]) / np.maximum(s[b] - s[a], 1e-300)[:, None]
        return np.where(ok[:, None], v, 0.0)

    v = np.min([speed(k - 1), speed(k), speed(k + 1)], axis=0)  # before, across, after the run
    last = fresh[np.minimum(k + 1, len(fresh) - 1)]
    last = np.where(k + 1 < len(fresh), last, end - 1)  # a run that ends the log: its last row
    step = (s[last] - s[first - 1]) / np.maximum(last - first + 1, 1)  # the mean step there
    moving = np.max(v * step[:, None] / np.maximum(units, 1e-300)[None, :], axis=1) >= STALE_QUANTA
    if not moving.any():
        return np.zeros(0, dtype=np.int64), 0, 0
    length = end - first
    held = np.flatnonzero(moving & (length > MAX_HELD))
    if held.size:
        r = int(held[0])
        j = int(np.argmax(v[r] * step[r] / np.maximum(units, 1e-300)))
        raise InputError(
            f"rows {first[r] + 1}..{end[r]} (t = {s[first[r]]:.10g} .. {s[end[r] - 1]:.10g} s) repeat "
            f"row {first[r]} in every column, {length[r]} times, while {names[j]} moves "
            f"{v[r, j] * step[r] / units[j]:.3g} quanta a step around them: the logger held a "
            f"measurement for {length[r]} samples, and the motion there is not in the file; expected "
            f"at most {MAX_HELD} stale rows in a row (check that part of the log separately)")
    rows = np.concatenate([np.arange(a, e) for a, e in zip(first[moving], end[moving])])
    return rows.astype(np.int64), int(moving.sum()), int(length[moving].max())
