"""Trajectory files for the ``limit-check`` command: sampled motions in, feed-forward out.

Input (:func:`load_trajectory`)
    CSV   header row (UTF-8, a byte-order mark is fine), then one row per sample: ``t`` [s],
          one column per joint named ``<joint>`` or ``q_<joint>`` [rad], optionally
          derivative columns ``q_dot_<joint>``, ``q_ddot_<joint>``, ``q_d3_<joint>``, ...
          [rad/s^k] -- each order for every joint or for none, consecutive from q_dot --
          and the other columns an export writes (``theta_``, ``theta_dot_``, ``tau_``,
          ``u_<joint>``; ignored). Any other column, a column naming a joint the robot does
          not have, a duplicate column, or ``<joint>`` and ``q_<joint>`` with different
          values are refused.
    NPZ   ``t`` (T,), ``q`` (T, N), optionally ``qd`` (T, K+1, N) with qd[:, k] the k-th
          derivative (or ``q_dot``, ``q_ddot``, ``q_d3``, ... arrays (T, N), as
          :func:`export_feedforward` writes), optionally ``joint_names`` (N,): columns are
          mapped by these names (a permutation of the robot's joints is reordered, the
          report says so; other names are refused), by position without them.

Interpolation (:class:`SampledTrajectory`), exact polynomials stored as local Taylor
coefficients (:class:`planner.trajectory.PiecewisePolynomial`). With G the highest
derivative order in the file and K = robot.required_order:

* G >= K: two-point Hermite interpolation of the derivative orders l..G (l = G - m),
  built on each interval in the normalised variable u = (t - t_i) / h_i, the orders
  below l integrated from the interval's first sample. The full Hermite (l = 0) is
  hopeless at 1 kHz -- the rounding of q (1e-16) enters q^(K) as 1e-16 / h^K -- so m is
  chosen per file where the interpolants of m and m + 1 agree best.
* G < K: a natural spline of degree d (odd, >= K - G + 1; end conditions: derivatives
  (d+1)/2 .. d-1 of q^(G) vanish, no ringing at rest-to-rest ends) through the q^(G)
  samples, the lower orders integrated from each interval's first sample.

Either way the result is C^K (the lower orders up to the integration residual, which
is checked). Refused, with the column or joint named: derivative columns that are not
the derivatives of q (the integral of the higher orders misses the next sample by more
than 1 % of the change over one step), and samples too coarse (or too imprecise) to fix
the derivatives the robot needs -- two interpolants consistent with the samples (m and
m + 1, or degrees d and d + 2) whose motor torques, velocities, spring torques or
deflections differ by more than 2 % of the limit (or of the value, where that is larger;
the report gives this uncertainty).

Output (:func:`export_feedforward`): ``t = k / rate`` exactly, then ``q``, ``q_dot``,
``q_ddot``, ``theta``, ``theta_dot``, ``tau``, ``u`` per joint (NPZ arrays (T, N) plus
``joint_names``; CSV columns ``<name>_<joint>`` in that order), written to exactly the
path given.
"""

from __future__ import annotations

import csv
import functools
import math
import re
import zipfile
import zlib
from fractions import Fraction
from pathlib import Path
from typing import Any, Sequence

import numpy as np
from scipy.interpolate import make_interp_spline

import dynamics
from dynamics import taylor

from ._checks import MAX_SAMPLES
from .limits import _CHUNK, admissible_ranges, default_tail, signals
from .trajectory import PiecewisePolynomial

FEEDFORWARD = ("q", "q_dot", "q_ddot", "theta", "theta_dot", "tau", "u")
#: exported columns that carry no input (ignored when a file is read back)
OUTPUT_ONLY = ("theta", "theta_dot", "tau", "u")
UNCERTAINTY = 0.02  # refuse when two admissible interpolants differ by more than 2 % of a limit
CONSISTENCY = 0.01  # derivative columns: integration residual, fraction of one step's change
EXTRA_ORDERS = 4  # derivative orders above the robot's K that the Hermite pieces still use


def derivative_name(k: int) -> str:
    """Column prefix of the k-th derivative of q: q, q_dot, q_ddot, q_d3, q_d4, ..."""
    return {0: "q", 1: "q_dot", 2: "q_ddot"}.get(k, f"q_d{k}")


def _order_of(prefix: str) -> int | None:
    """Derivative order of a column prefix (inverse of :func:`derivative_name`)."""
    if prefix in ("q", "q_dot", "q_ddot"):
        return ("q", "q_dot", "q_ddot").index(prefix)
    match = re.fullmatch(r"q_d([1-9][0-9]*)", prefix)
    return int(match.group(1)) if match and int(match.group(1)) >= 3 else None


# ---------------------------------------------------------------------------------------
# interpolation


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


def hermite_pieces(t: np.ndarray, qd: np.ndarray, m: int) -> PiecewisePolynomial:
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
    return PiecewisePolynomial(t, np.concatenate([qd[:-1] / fac[:, :G + 1], high], axis=1))


def spline_pieces(t: np.ndarray, qd: np.ndarray, degree: int) -> PiecewisePolynomial:
    """Natural spline of odd ``degree`` through the top order q^(G) of qd (T, G+1, N); the
    orders below G integrated from each interval's start. Degree G + degree."""
    G = qd.shape[1] - 1
    zero = np.zeros(qd.shape[2])
    c = (degree - 1) // 2
    ends = [(k, zero) for k in range(c + 1, degree)]
    spline = make_interp_spline(t, qd[:, G], k=degree, bc_type=(ends, ends) if ends else None, axis=0)
    fac = taylor.factorials(G + degree + 1)
    top = [spline(t[:-1], nu=j) / fac[G + j] for j in range(degree + 1)]
    return PiecewisePolynomial(t, np.concatenate([qd[:-1, :G] / fac[:G, None], np.stack(top, axis=1)], axis=1))


def _mid_points(t: np.ndarray) -> np.ndarray:
    return 0.5 * (t[1:] + t[:-1])


def _scales(qd: np.ndarray) -> np.ndarray:
    """Per order and joint: the largest magnitude among the samples (floored)."""
    s = np.abs(qd).max(axis=0)
    return np.maximum(s, np.maximum(1e-12 * s.max(axis=1, keepdims=True), 1e-300))


class SampledTrajectory:
    """A motion given by samples t (T,) [s], qd (T, G+1, N); time shifted to start at 0.

    ``derivatives(t, order)`` is exact for the interpolant (C^K, K = robot.required_order,
    see the module docstring). It is not extrapolated: ``default_tail`` is 0 and times
    outside [0, duration] are refused. ``labels[k][j]`` names the file's data of order k
    and joint j in messages; ``notes`` (reordered columns, ...) go into the report.
    Attributes: ``position`` (the PiecewisePolynomial), ``method`` (what was done),
    ``uncertainty`` (fraction of a limit by which two admissible interpolants differ).
    """

    default_tail = 0.0

    def __init__(self, t: np.ndarray, qd: np.ndarray, robot: Any, *,
                 labels: Sequence[Sequence[str]] | None = None, notes: Sequence[str] = ()):
        t = np.asarray(t, dtype=float)
        qd = np.asarray(qd, dtype=float)
        joints = list(robot.joint_names)
        self.labels = labels or [[f"{derivative_name(k)} of joint {j}" for j in joints]
                                 for k in range(qd.shape[1] if qd.ndim == 3 else 1)]
        _validate_samples(t, qd, joints, self.labels)
        self.notes = list(notes)
        self.start_time = float(t[0])
        self.times = t - t[0]
        self.duration = float(self.times[-1])
        self.num_joints = qd.shape[2]
        K = robot.required_order
        self.smoothness = K + 1
        self.q_start, self.q_goal = qd[0, 0].copy(), qd[-1, 0].copy()
        given = qd.shape[1] - 1
        if given > K + EXTRA_ORDERS:
            self.notes.append(f"derivatives above order {K + EXTRA_ORDERS} in the file are not used")
            qd = qd[:, :K + EXTRA_ORDERS + 1]
        G = qd.shape[1] - 1
        if G >= K:
            m, other = self._hermite_order(qd, K)
            self.position = hermite_pieces(self.times, qd, m)
            alternative = hermite_pieces(self.times, qd, other)
            first = G - m
            self.method = (f"Hermite interpolation of the given derivatives {derivative_name(first)}.."
                           f"{derivative_name(G)} (degree {2 * m + 1} in each interval), the lower "
                           f"orders integrated from the samples")
            compared = f"Hermite pieces of orders {first}..{G} and {G - other}..{G} compared"
        else:
            degree = K - G + 1 + (K - G) % 2
            if len(t) < degree + 3:
                raise ValueError(
                    f"{len(t)} samples are too few: robot {robot.name} needs derivatives up to "
                    f"order {K}; from {derivative_name(G)} they come from a degree-{degree} spline "
                    f"checked against a degree-{degree + 2} one, which needs at least {degree + 3} "
                    f"samples (or give the derivatives up to {derivative_name(K)})")
            self.position = spline_pieces(self.times, qd, degree)
            alternative = spline_pieces(self.times, qd, degree + 2)
            first = G
            self.method = (f"interpolated {derivative_name(G)} by an exact natural degree-{degree} "
                           f"spline (q is C^{G + degree - 1}): the file gives derivatives up to order "
                           f"{G}, robot {robot.name} needs {K}")
            compared = f"natural splines of degree {degree} and {degree + 2} compared"
        self._check_consistency(qd, first)
        self.uncertainty, compared = self._check_uncertainty(
            robot, alternative, compared, qd, m if G >= K else None)
        self.method += (f"; interpolation uncertainty {100 * self.uncertainty:.2g} % of a limit "
                        f"({compared})")

    def derivatives(self, t: np.ndarray, order: int, side: str = "right") -> np.ndarray:
        """(len(t), order+1, N): q and its derivatives [rad/s^k] at times t [s]."""
        t = np.asarray(t, dtype=float)
        if t.size and (t.min() < -1e-12 or t.max() > self.duration + 1e-12):
            raise ValueError(f"sampled trajectory is defined on [0, {self.duration:g}] s only")
        return self.position.derivatives(np.clip(t, 0.0, self.duration), order, side)

    # -- choices and checks ----------------------------------------------------------

    def _hermite_order(self, qd: np.ndarray, K: int) -> tuple[int, int]:
        """m for the Hermite pieces, and its neighbour: where the pieces of m and m + 1
        agree best (orders 0..K at the mid-points, relative to each order's scale)."""
        G = qd.shape[1] - 1
        if G == 0 or len(self.times) < 2:
            return 0, 0
        mids = _mid_points(self.times)
        scale = _scales(qd[:, :K + 1])
        values = [hermite_pieces(self.times, qd, m).derivatives(mids, K) / scale for m in range(G + 1)]
        gaps = np.array([np.nanmax(np.abs(values[m + 1] - values[m])) for m in range(G)])
        gaps = np.where(np.isfinite(gaps), gaps, np.inf)
        best = int(np.argmin(gaps))  # m = best and best + 1 agree best; the one whose
        below = gaps[best - 1] if best > 0 else np.inf  # other neighbour is closer wins
        above = gaps[best + 1] if best + 1 < G else np.inf
        return (best + 1, best) if above < below else (best, best + 1)

    def _check_consistency(self, qd: np.ndarray, first: int) -> None:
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
        ratio = residual / allowed
        if not np.all(ratio <= 1):
            i, k, j = np.unravel_index(np.nanargmax(np.where(np.isnan(ratio), np.inf, ratio)), ratio.shape)
            higher = ", ".join(self.labels[o][j] for o in range(k + 1, first + 1))
            raise ValueError(
                f"{self.labels[k][j]} is not consistent with its derivatives ({higher}): from "
                f"t = {self.times[i]:.6g} to {self.times[i + 1]:.6g} s it changes by "
                f"{qd[i + 1, k, j] - qd[i, k, j]:.6g}, their integral gives "
                f"{end[i, k, j] - qd[i, k, j]:.6g} (tolerance {100 * CONSISTENCY:g} % of one step "
                f"at the largest |{self.labels[k + 1][j]}|); derivative columns must be the "
                f"time derivatives of q")

    def _check_uncertainty(self, robot: Any, other: PiecewisePolynomial, compared: str,
                           qd: np.ndarray, m: int | None) -> tuple[float, str]:
        """How far two admissible interpolants differ in the limited quantities, as a
        fraction of the limit (or of the value where that is larger): this one against
        ``other`` at the samples and mid-points, and -- with every derivative given (m not
        None) -- the samples left out by the same interpolant through every other sample
        against the file's own values there. Refused above UNCERTAINTY."""
        K = robot.required_order
        t = np.union1d(self.times, _mid_points(self.times))
        worst = _gap(robot, t, lambda c: self.position.derivatives(c, K), lambda c: other.derivatives(c, K))
        worst += (compared,)
        if m is not None and len(self.times) >= 5:
            keep = np.union1d(np.arange(0, len(self.times), 2), [len(self.times) - 1])
            out = np.setdiff1d(np.arange(len(self.times)), keep)
            coarse = hermite_pieces(self.times[keep], qd[keep], m)
            left_out = _gap(robot, self.times[out], lambda c: coarse.derivatives(c, K),
                            lambda c: qd[out][np.searchsorted(self.times[out], c), :K + 1])
            if left_out[0] > worst[0]:
                worst = left_out + (f"the same Hermite pieces through every other sample, at the "
                                    f"samples left out, against the file's values",)
        value, quantity, j, when, how = worst
        if not value <= UNCERTAINTY:
            G = qd.shape[1] - 1
            more = ", ".join(f"{derivative_name(k)}_<joint>" for k in range(G + 1, K + 1))
            raise ValueError(
                f"samples too coarse (or too imprecise) for the derivatives up to order {K} that "
                f"robot {robot.name} needs: two interpolants consistent with them ({how}) "
                f"give {quantity.replace('_', ' ')}s of joint {robot.joint_names[j]} that differ by "
                f"{100 * value:.3g} % of its limit (or of the value, if larger) near t = {when:.6g} s "
                f"(more than {100 * UNCERTAINTY:g} %); sample more densely or more precisely"
                + (f", or add the derivative columns {more}" if more else ""))
        return value, how


def _gap(robot: Any, t: np.ndarray, first, second) -> tuple[float, str, int, float]:
    """Largest |x_first - x_second| / max(limit, |x|) over the limited quantities x at
    times t: (value, quantity, joint, time). ``first``, ``second``: t -> derivatives."""
    ranges = [r for r in admissible_ranges(robot) if r.quantity != "position"]
    worst = (0.0, "motor_torque", 0, float(t[0]) if len(t) else 0.0)
    for start in range(0, len(t), _CHUNK):
        chunk = t[start:start + _CHUNK]
        a, b = signals(robot, first(chunk)), signals(robot, second(chunk))
        for r in ranges:  # relative to the limit, or to the value where that is larger
            x, y = a[r.quantity], b[r.quantity]
            gap = np.abs(x - y) / np.maximum(r.half, np.maximum(np.abs(x), np.abs(y)))
            gap = np.where(np.isnan(gap), np.inf, gap)
            k, j = np.unravel_index(np.argmax(gap), gap.shape)
            if gap[k, j] > worst[0]:
                worst = (float(gap[k, j]), r.quantity, int(j), float(chunk[k]))
    return worst


def _validate_samples(t: np.ndarray, qd: np.ndarray, joints: list[str], labels) -> None:
    if t.ndim != 1 or len(t) < 2:
        raise ValueError(f"need at least 2 time samples, got {t.size}")
    if qd.ndim != 3 or qd.shape[0] != len(t) or qd.shape[2] != len(joints):
        raise ValueError(f"positions must have shape ({len(t)}, K+1, {len(joints)}), got {qd.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError(f"t is NaN or inf at sample {int(np.flatnonzero(~np.isfinite(t))[0])}")
    bad = ~np.isfinite(qd)
    if bad.any():
        k, d, j = np.argwhere(bad)[0]
        raise ValueError(f"{labels[d][j]} is {qd[k, d, j]} at sample {k} (t = {t[k]:g} s): "
                         f"every value must be a finite number")
    step = np.diff(t)
    if np.any(step <= 0):
        k = int(np.flatnonzero(step <= 0)[0])
        raise ValueError(f"t must increase strictly: t[{k}] = {t[k]:g} s, t[{k + 1}] = {t[k + 1]:g} s")


# ---------------------------------------------------------------------------------------
# reading


def _read_text_rows(path: Path) -> list[tuple[int, list[str]]]:
    """(line number, cells) of a CSV file (UTF-8, BOM allowed); blank and '#' comment
    lines dropped."""
    try:
        with path.open(newline="", encoding="utf-8-sig") as f:
            text = f.read()
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not a text CSV file (binary, or not UTF-8)") from None
    if "\x00" in text:
        raise ValueError(f"{path}: not a text CSV file (it contains NUL bytes)")
    rows = [(n + 1, [c.strip() for c in r]) for n, r in enumerate(csv.reader(text.splitlines()))]
    return [(n, r) for n, r in rows if any(r) and not r[0].startswith("#")]


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _numbers(path: Path, rows: list[tuple[int, list[str]]], header: list[str]) -> np.ndarray:
    """The table of rows as floats; a bad cell is named by line and column."""
    for n, r in rows:
        if len(r) != len(header):
            raise ValueError(f"{path}: line {n} has {len(r)} fields, the header {len(header)}")
    try:
        return np.array([r for _, r in rows], dtype=float).reshape(len(rows), len(header))
    except ValueError:
        for n, r in rows:
            for c, cell in enumerate(r):
                if not _is_number(cell):
                    raise ValueError(f"{path}: line {n}, column '{header[c]}': "
                                     f"{cell!r} is not a number") from None
        raise


def _separator_hint(header: list[str]) -> str:
    if len(header) == 1:
        for sep, name in ((";", "semicolons"), ("\t", "tabs"), (" ", "spaces")):
            if sep in header[0]:
                return f" (it seems separated by {name}; columns must be separated by commas)"
    return ""


def _split_column(name: str, joints: list[str]) -> tuple[str, str] | None:
    """(prefix, joint) with name == joint or prefix + '_' + joint, the longest joint first."""
    for joint in sorted(joints, key=len, reverse=True):
        if name == joint:
            return "", joint
        if name.endswith("_" + joint) and len(name) > len(joint) + 1:
            return name[:-len(joint) - 1], joint
    return None


def _unknown_column(path: Path, name: str, robot_name: str, joints: list[str]) -> ValueError:
    listing = ", ".join(joints)
    match = re.fullmatch(r"(q_ddot|q_dot|q_d[0-9]+|theta_dot|theta|tau|u|q)_(.+)", name)
    if match:
        return ValueError(f"{path}: column '{name}' names joint '{match.group(2)}', which robot "
                          f"{robot_name} does not have (its joints: {listing})")
    return ValueError(
        f"{path}: column '{name}' is not 't', a joint of robot {robot_name} ({listing}; as "
        f"'<joint>' or 'q_<joint>'), a derivative column (q_dot_<joint>, q_ddot_<joint>, "
        f"q_d3_<joint>, ...) or an exported column (theta_, theta_dot_, tau_, u_<joint>)")


def _read_csv(path: Path, robot_name: str, joints: list[str]):
    rows = _read_text_rows(path)
    if not rows:
        raise ValueError(f"{path}: empty file")
    header, body = rows[0][1], rows[1:]
    if all(_is_number(c) for c in header):
        raise ValueError(f"{path}: no header row; the first row must name the columns: t, then "
                         f"<joint> or q_<joint> for the joints {', '.join(joints)}")
    if not body:
        raise ValueError(f"{path}: no data rows below the header")
    seen: dict[str, int] = {}
    for c, name in enumerate(header):
        if name in seen:
            raise ValueError(f"{path}: column '{name}' appears twice (columns {seen[name] + 1} "
                             f"and {c + 1}); every column name must be unique")
        seen[name] = c
    if "t" not in seen:
        raise ValueError(f"{path}: no 't' column (time [s]){_separator_hint(header)}; the header "
                         f"is {_listing(header)}")
    data = _numbers(path, body, header)
    columns: dict[tuple[int, int], list[int]] = {}  # (order, joint) -> header indices
    for c, name in enumerate(header):
        if name == "t":
            continue
        split = _split_column(name, joints)
        order = None if split is None else (0 if split[0] == "" else _order_of(split[0]))
        if split is not None and order is None and split[0] in OUTPUT_ONLY:
            continue  # theta_/tau_/... columns of an export: not input
        if order is None:
            raise _unknown_column(path, name, robot_name, joints)
        columns.setdefault((order, joints.index(split[1])), []).append(c)
    for (order, j), cs in columns.items():  # <joint> and q_<joint>
        if len(cs) > 1 and not np.array_equal(data[:, cs[0]], data[:, cs[1]]):
            raise ValueError(f"{path}: columns '{header[cs[0]]}' and '{header[cs[1]]}' both give "
                             f"joint {joints[j]}'s position but differ; keep one of them")
    missing = [joints[j] for j in range(len(joints)) if (0, j) not in columns]
    if missing:
        raise ValueError(f"{path}: no column for joint(s) {', '.join(missing)} (expected '<joint>' "
                         f"or 'q_<joint>' for the joints {', '.join(joints)} of robot "
                         f"{robot_name}){_separator_hint(header)}; the header is {_listing(header)}")
    orders = sorted({order for order, _ in columns})
    for order in orders:
        have = [joints[j] for j in range(len(joints)) if (order, j) in columns]
        if len(have) != len(joints):
            raise ValueError(
                f"{path}: {derivative_name(order)} columns for joint(s) {', '.join(have)} only: "
                f"give {derivative_name(order)}_<joint> for every joint of robot {robot_name} "
                f"({', '.join(joints)}) or for none")
    if orders != list(range(len(orders))):
        gap = next(k for k in range(len(orders) + 1) if k not in orders)
        raise ValueError(f"{path}: {derivative_name(orders[-1])} columns without "
                         f"{derivative_name(gap)} columns: derivative orders must be consecutive")
    qd = np.stack([data[:, [columns[(k, j)][0] for j in range(len(joints))]] for k in orders], axis=1)
    labels = [[f"{derivative_name(k)} of joint {joints[j]} (column {header[columns[(k, j)][0]]})"
               for j in range(len(joints))] for k in orders]
    return data[:, seen["t"]], qd, labels, []


def _npz_arrays(path: Path) -> dict[str, np.ndarray]:
    try:
        archive = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError, zipfile.BadZipFile) as err:
        raise ValueError(f"{path}: not a readable NPZ file ({err})") from None
    if not isinstance(archive, np.lib.npyio.NpzFile):
        raise ValueError(f"{path}: not an NPZ archive (a single array); save it with np.savez")
    arrays = {}
    with archive:
        for key in archive.files:
            try:
                arrays[key] = archive[key]
            except ValueError:
                raise ValueError(f"{path}: array '{key}' holds Python objects; arrays must be "
                                 f"numbers (joint_names: strings)") from None
            except (OSError, EOFError, zipfile.BadZipFile, zlib.error) as err:
                raise ValueError(f"{path}: array '{key}' cannot be read ({err})") from None
    return arrays


def _numeric(path: Path, key: str, array: np.ndarray) -> np.ndarray:
    if array.dtype.kind not in "biuf":
        raise ValueError(f"{path}: array '{key}' has dtype {array.dtype} ({'strings' if array.dtype.kind in 'US' else 'not real numbers'}); "
                         f"expected real numbers")
    return np.asarray(array, dtype=float)


def _joint_order(path: Path, arrays: dict, robot_name: str, joints: list[str]) -> tuple[list[int] | None, list[str]]:
    """Column permutation from the file's ``joint_names`` (None: by position), and notes."""
    if "joint_names" not in arrays:
        return None, []
    names = arrays["joint_names"]
    if names.dtype.kind not in "US" or names.ndim != 1:
        raise ValueError(f"{path}: joint_names must be a 1-D array of strings, got dtype "
                         f"{names.dtype} and shape {names.shape}")
    names = [str(n) for n in names]
    if names == joints:
        return None, []
    unknown = [n for n in names if n not in joints]
    repeated = sorted({n for n in names if names.count(n) > 1})
    missing = [j for j in joints if j not in names]
    if unknown or repeated or missing:
        what = "; ".join(part for part in (
            unknown and f"unknown {', '.join(unknown)}", repeated and f"repeated {', '.join(repeated)}",
            missing and f"missing {', '.join(missing)}") if part)
        raise ValueError(f"{path}: joint_names ({', '.join(names)}) do not match the joints of robot "
                         f"{robot_name} ({', '.join(joints)}): {what}")
    note = (f"{path}: columns reordered by the file's joint_names ({', '.join(names)}) to the "
            f"robot's joint order ({', '.join(joints)})")
    return [names.index(j) for j in joints], [note]


def _read_npz(path: Path, robot_name: str, joints: list[str]):
    arrays = _npz_arrays(path)
    for key in ("t", "q"):
        if key not in arrays:
            raise ValueError(f"{path}: missing array '{key}'; it has {', '.join(arrays) or 'none'}")
    t, q = _numeric(path, "t", arrays["t"]), _numeric(path, "q", arrays["q"])
    n = len(joints)
    if t.ndim != 1:
        raise ValueError(f"{path}: t must have shape (T,), got {t.shape}")
    order, notes = _joint_order(path, arrays, robot_name, joints)
    if q.ndim != 2 or q.shape != (len(t), n):
        raise ValueError(f"{path}: q must have shape ({len(t)}, {n}) (T samples, the joints "
                         f"{', '.join(joints)} of robot {robot_name}), got {q.shape}")
    series = [q]
    while derivative_name(len(series)) in arrays:
        key = derivative_name(len(series))
        d = _numeric(path, key, arrays[key])
        if d.shape != q.shape:
            raise ValueError(f"{path}: {key} must have the shape of q {q.shape}, got {d.shape}")
        series.append(d)
    qd = np.stack(series, axis=1)
    array_of = [f"{derivative_name(k)}[:, {{c}}]" for k in range(len(series))]
    if "qd" in arrays:
        full = _numeric(path, "qd", arrays["qd"])
        if full.ndim != 3 or full.shape[0] != len(t) or full.shape[2] != n:
            raise ValueError(f"{path}: qd must have shape ({len(t)}, K+1, {n}), got {full.shape}")
        for k in range(min(full.shape[1], len(series))):
            if not np.allclose(full[:, k], qd[:, k], rtol=1e-12, atol=1e-12 * np.abs(qd[:, k]).max()):
                raise ValueError(f"{path}: qd[:, {k}] differs from the array {derivative_name(k)}")
        qd = full
        array_of = [f"qd[:, {k}, {{c}}]" for k in range(qd.shape[1])]
    column = order or list(range(n))
    labels = [[f"{derivative_name(k)} of joint {joints[j]} (array {array_of[k].format(c=column[j])})"
               for j in range(n)] for k in range(qd.shape[1])]
    return t, qd[:, :, column], labels, notes


def _require_file(path: Path, kind: str) -> None:
    if path.is_dir():
        raise IsADirectoryError(f"{kind} file '{path}' is a directory")
    if not path.is_file():
        raise FileNotFoundError(f"{kind} file '{path}' not found")


def _listing(names: list[str], shown: int = 8) -> str:
    return ", ".join(names[:shown]) + (f", ... ({len(names)} columns)" if len(names) > shown else "")


def load_trajectory(path: str | Path, robot: Any) -> SampledTrajectory:
    """Read a CSV or NPZ trajectory for ``robot``; see the module docstring for formats."""
    path = Path(path)
    _require_file(path, "trajectory")
    suffix = path.suffix.lower()
    joints = list(robot.joint_names)
    if suffix == ".csv":
        t, qd, labels, notes = _read_csv(path, robot.name, joints)
    elif suffix == ".npz":
        t, qd, labels, notes = _read_npz(path, robot.name, joints)
    else:
        raise ValueError(f"{path}: unknown trajectory format '{suffix}'; use .csv or .npz")
    try:
        return SampledTrajectory(t, qd, robot, labels=labels, notes=notes)
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None


def read_joint_vectors(path: str | Path, joints: int | Sequence[str]) -> np.ndarray:
    """Waypoints (M, N) [rad] from a CSV or NPY file.

    CSV: one joint vector per row; with a header row naming the joints (``<joint>`` or
    ``q_<joint>``, any order) the columns are mapped by name, without one by position.
    ``joints``: the robot's joint names (or just their number: then no names are known).
    """
    path = Path(path)
    _require_file(path, "waypoint")
    names = None if isinstance(joints, (int, np.integer)) else list(joints)
    n = len(names) if names is not None else int(joints)
    if path.suffix.lower() == ".npy":
        try:
            w = np.load(path, allow_pickle=False)
        except (ValueError, OSError, EOFError) as err:
            raise ValueError(f"{path}: not a readable NPY file of numbers ({err})") from None
        if not isinstance(w, np.ndarray):
            raise ValueError(f"{path}: not a single NPY array")
        w = _numeric(path, "waypoints", w)
    else:
        rows = _read_text_rows(path)
        if not rows:
            raise ValueError(f"{path}: no waypoints (empty file)")
        if all(_is_number(c) for c in rows[0][1]):
            w = _numbers(path, rows, [f"{k + 1}" for k in range(len(rows[0][1]))])
        else:
            header, body = rows[0][1], rows[1:]
            w = _numbers(path, body, header)
            w = w[:, _waypoint_columns(path, header, names)]
    w = np.atleast_2d(np.asarray(w, dtype=float))
    if w.ndim != 2 or w.shape[1] != n or len(w) == 0:
        raise ValueError(f"{path}: expected rows of {n} joint positions"
                         + (f" ({', '.join(names)})" if names else "") + f", got shape {w.shape}")
    bad = np.argwhere(~np.isfinite(w))
    if bad.size:
        raise ValueError(f"{path}: waypoint {bad[0][0] + 1}, joint "
                         f"{names[bad[0][1]] if names else bad[0][1] + 1} is {w[tuple(bad[0])]}; "
                         f"waypoints must be finite")
    return w


def _waypoint_columns(path: Path, header: list[str], names: list[str] | None) -> list[int]:
    """Header indices of the robot's joints, by name."""
    if names is None:
        raise ValueError(f"{path}: a header row ({', '.join(header)}) needs the robot's joint names")
    index: dict[str, int] = {}
    for c, cell in enumerate(header):
        joint = cell[2:] if cell.startswith("q_") and cell[2:] in names else cell
        if joint not in names:
            raise ValueError(f"{path}: header column '{cell}' names no joint of the robot "
                             f"({', '.join(names)}); name the columns by joint, or leave the "
                             f"header out to map them by position")
        if joint in index:
            raise ValueError(f"{path}: joint {joint} has two columns ({header[index[joint]]}, {cell})")
        index[joint] = c
    missing = [j for j in names if j not in index]
    if missing:
        raise ValueError(f"{path}: no column for joint(s) {', '.join(missing)}")
    return [index[j] for j in names]


# ---------------------------------------------------------------------------------------
# writing


def export_times(span: float, rate: float) -> np.ndarray:
    """t_k = k / rate [s] for k = 0, 1, ... while t_k <= span (to 1e-9 of a step).

    The end of the span is included when it lies on this grid; otherwise the last sample
    is less than one step before it (for plans: inside the tail at rest)."""
    count = int(np.floor(span * rate + 1e-9)) + 1
    if count > MAX_SAMPLES:
        raise ValueError(f"--rate {rate:g} Hz over {span:g} s gives {count:,} samples, more than "
                         f"{MAX_SAMPLES:,}: use a lower rate")
    return np.arange(count) / rate


def feedforward(robot: Any, trajectory: Any, rate: float = 1000.0,
                tail: float | None = None) -> dict[str, np.ndarray]:
    """The feed-forward arrays {t: (T,), q..u: (T, N)} on t = k / rate [s] over
    [0, duration + tail] (see :func:`export_times`)."""
    tail = default_tail(trajectory) if tail is None else tail
    t = export_times(float(trajectory.duration) + tail, rate)
    parts = {name: [] for name in FEEDFORWARD}
    for start in range(0, len(t), _CHUNK):
        qd = trajectory.derivatives(t[start:start + _CHUNK], robot.required_order)
        res = dynamics.inverse_dynamics(robot, qd)
        for name, value in zip(FEEDFORWARD, (qd[:, 0], qd[:, 1], qd[:, 2], res.theta,
                                             res.theta_dot, res.tau, res.u)):
            parts[name].append(np.asarray(value))
    return {"t": t, **{name: np.concatenate(v) for name, v in parts.items()}}


def export_feedforward(path: str | Path, robot: Any, trajectory: Any, rate: float = 1000.0,
                       tail: float | None = None) -> dict[str, np.ndarray]:
    """Write the feed-forward of ``trajectory`` to exactly ``path`` (.csv or .npz)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".npz"):
        raise ValueError(f"export file '{path}' must end in .csv or .npz")
    data = feedforward(robot, trajectory, rate, tail)
    joints = list(robot.joint_names)
    try:
        if suffix == ".npz":
            with path.open("wb") as f:  # a file object: np.savez adds no '.npz' to the name
                np.savez(f, **data, joint_names=np.array(joints))
        else:
            header = ["t"] + [f"{name}_{j}" for name in FEEDFORWARD for j in joints]
            table = np.column_stack([data["t"]] + [data[name] for name in FEEDFORWARD])
            with path.open("w", newline="", encoding="utf-8") as f:
                np.savetxt(f, table, delimiter=",", header=",".join(header), comments="", fmt="%.17g")
    except OSError as err:
        raise OSError(f"cannot write export file '{path}': {err.strerror or err}") from None
    return data
