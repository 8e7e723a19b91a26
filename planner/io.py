"""Trajectory files for the ``limit-check`` command: sampled motions in, feed-forward out.

Input (:func:`load_trajectory`)
    CSV   header row; ``t`` [s], one column per joint named ``<joint>`` or ``q_<joint>`` [rad],
          optionally derivative columns ``q_dot_<joint>``, ``q_ddot_<joint>``,
          ``q_d3_<joint>``, ``q_d4_<joint>``, ... [rad/s^k]; other columns are ignored.
    NPZ   ``t`` (T,), ``q`` (T, N), optionally ``qd`` (T, K+1, N) with qd[:, k] the k-th
          derivative (or ``q_dot``/``q_ddot`` arrays, as :func:`export_feedforward` writes).
Samples carrying all derivatives the robot needs are joined by Hermite polynomials that
match every given derivative; otherwise q is interpolated by an odd-degree spline with
degree > robot.required_order.

Output (:func:`export_feedforward`): ``t``, then ``q``, ``q_dot``, ``q_ddot``, ``theta``,
``theta_dot``, ``tau``, ``u`` per joint (NPZ arrays (T, N) plus ``joint_names``; CSV columns
``<name>_<joint>`` in that order).
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np
from scipy.interpolate import BPoly, CubicSpline, make_interp_spline

import dynamics

from .limits import default_tail, time_grid

FEEDFORWARD = ("q", "q_dot", "q_ddot", "theta", "theta_dot", "tau", "u")
_COARSE_TOLERANCE = 1e-3  # spline vs cubic between samples, fraction of the motion's span


def derivative_name(k: int) -> str:
    """Column prefix of the k-th derivative of q: q, q_dot, q_ddot, q_d3, q_d4, ..."""
    return {0: "q", 1: "q_dot", 2: "q_ddot"}.get(k, f"q_d{k}")


class SampledTrajectory:
    """A motion given by samples t (T,) [s], qd (T, K+1, N); time shifted to start at 0.

    ``derivatives(t, order)`` is exact for the interpolant, which is C^smoothness. It is
    not extrapolated: ``default_tail`` is 0 and times outside [0, duration] are refused.
    """

    default_tail = 0.0

    def __init__(self, t: np.ndarray, qd: np.ndarray, smoothness: int):
        t = np.asarray(t, dtype=float)
        qd = np.asarray(qd, dtype=float)
        _validate_samples(t, qd)
        self.start_time = float(t[0])
        self.times = t - t[0]
        self.duration = float(self.times[-1])
        self.num_joints = qd.shape[2]
        self.smoothness = smoothness
        self.q_start, self.q_goal = qd[0, 0].copy(), qd[-1, 0].copy()
        given = qd.shape[1] - 1
        if given >= smoothness:
            # Hermite: degree 2K+1 per interval, every given derivative matched at the samples
            self.method = f"Hermite interpolation of the given derivatives up to order {given}"
            self._pieces = [BPoly.from_derivatives(self.times, qd[:, :, j]) for j in range(self.num_joints)]
            self._spline = None
        else:
            degree = smoothness + 1 if (smoothness + 1) % 2 else smoothness + 2
            if len(t) < degree + 1:
                raise ValueError(f"{len(t)} samples are too few: the robot needs derivatives up to "
                                 f"order {smoothness}, interpolated by a degree-{degree} spline "
                                 f"that needs at least {degree + 1} samples")
            self._spline = make_interp_spline(self.times, qd[:, 0, :], k=degree, axis=0)
            self._check_not_coarse(qd[:, 0, :], degree)
            self.method = (f"interpolated q by an exact degree-{degree} spline (C^{degree - 1}): "
                           f"the samples give derivatives up to order {given}, the robot needs {smoothness}")
        self._cache: dict[int, list] = {}

    def _check_not_coarse(self, q: np.ndarray, degree: int) -> None:
        """Refuse samples so coarse that the spline rings between them (vs a cubic)."""
        mid = 0.5 * (self.times[1:] + self.times[:-1])
        deviation = np.abs(self._spline(mid) - CubicSpline(self.times, q, axis=0)(mid))
        span = np.maximum(np.ptp(q, axis=0), 1e-3)
        k, j = np.unravel_index(np.argmax(deviation / span), deviation.shape)
        if deviation[k, j] > _COARSE_TOLERANCE * span[j]:
            raise ValueError(
                f"samples too coarse for a degree-{degree} spline: between t = {self.times[k]:.6g} "
                f"and {self.times[k + 1]:.6g} s it deviates {deviation[k, j]:.3g} rad from a cubic "
                f"at joint {j + 1}; sample more densely or give the derivatives")

    def derivatives(self, t: np.ndarray, order: int) -> np.ndarray:
        """(len(t), order+1, N): q and its derivatives [rad/s^k] at times t [s]."""
        t = np.asarray(t, dtype=float)
        if t.size and (t.min() < -1e-12 or t.max() > self.duration + 1e-12):
            raise ValueError(f"sampled trajectory is defined on [0, {self.duration:g}] s only")
        t = np.clip(t, 0.0, self.duration)
        if self._spline is not None:
            if order not in self._cache:
                self._cache[order] = [self._spline.derivative(k) if k else self._spline
                                      for k in range(order + 1)]
            return np.stack([s(t) for s in self._cache[order]], axis=1)
        if order not in self._cache:
            self._cache[order] = [[p.derivative(k) if k else p for p in self._pieces]
                                  for k in range(order + 1)]
        return np.stack([np.stack([p(t) for p in ps], axis=-1) for ps in self._cache[order]], axis=1)


def _validate_samples(t: np.ndarray, qd: np.ndarray) -> None:
    if t.ndim != 1 or len(t) < 2:
        raise ValueError(f"need at least 2 time samples, got {t.size}")
    if qd.ndim != 3 or qd.shape[0] != len(t):
        raise ValueError(f"positions must have one row per time sample ({len(t)}), got shape {qd.shape[:1]}")
    if not np.all(np.isfinite(t)):
        raise ValueError(f"t contains NaN or inf at sample {int(np.flatnonzero(~np.isfinite(t))[0])}")
    bad = ~np.isfinite(qd)
    if bad.any():
        k, d, j = np.argwhere(bad)[0]
        raise ValueError(f"{derivative_name(d)} of joint {j + 1} is NaN or inf at sample {k} (t = {t[k]:g} s)")
    step = np.diff(t)
    if np.any(step <= 0):
        k = int(np.flatnonzero(step <= 0)[0])
        raise ValueError(f"t must increase strictly: t[{k}] = {t[k]:g} s, t[{k + 1}] = {t[k + 1]:g} s")


# ---------------------------------------------------------------------------------------
# reading


def _read_csv(path: Path, joints: list[str]) -> tuple[np.ndarray, np.ndarray]:
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"{path}: empty file")
    header = [h.strip() for h in rows[0]]
    body = [r for r in rows[1:] if any(c.strip() for c in r)]
    if not body:
        raise ValueError(f"{path}: no data rows below the header")
    for n, r in enumerate(body):
        if len(r) != len(header):
            raise ValueError(f"{path}: row {n + 2} has {len(r)} fields, the header {len(header)}")
    try:
        data = np.array(body, dtype=float)
    except ValueError as err:
        raise ValueError(f"{path}: not a number: {str(err).split(': ', 1)[-1]}") from None
    column = {name: k for k, name in enumerate(header)}
    if "t" not in column:
        raise ValueError(f"{path}: no 't' column; header is {_listing(header)}")

    def joint_column(prefix: str, joint: str) -> int | None:
        names = [f"{prefix}_{joint}"] + ([joint] if prefix == "q" else [])
        return next((column[n] for n in names if n in column), None)

    missing = [j for j in joints if joint_column("q", j) is None]
    if missing:
        raise ValueError(f"{path}: no column for joint(s) {', '.join(missing)} (expected '<joint>' "
                         f"or 'q_<joint>' for joints {', '.join(joints)}); header is {_listing(header)}")
    orders = []
    while all(joint_column(derivative_name(len(orders)), j) is not None for j in joints):
        orders.append([joint_column(derivative_name(len(orders)), j) for j in joints])
    qd = np.stack([data[:, cols] for cols in orders], axis=1)
    return data[:, column["t"]], qd


def _read_npz(path: Path, joints: list[str]) -> tuple[np.ndarray, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (ValueError, OSError, EOFError) as err:
        raise ValueError(f"{path}: not a readable NPZ file ({err})") from None
    for key in ("t", "q"):
        if key not in arrays:
            raise ValueError(f"{path}: missing array '{key}'; it has {', '.join(arrays) or 'none'}")
    t, q = np.asarray(arrays["t"], dtype=float).ravel(), np.asarray(arrays["q"], dtype=float)
    n = len(joints)
    if q.ndim != 2 or q.shape[1] != n:
        raise ValueError(f"{path}: q must have shape (T, {n}) for joints {', '.join(joints)}, got {q.shape}")
    if "qd" in arrays:
        qd = np.asarray(arrays["qd"], dtype=float)
        if qd.ndim != 3 or qd.shape[0] != len(q) or qd.shape[2] != n:
            raise ValueError(f"{path}: qd must have shape ({len(q)}, K+1, {n}), got {qd.shape}")
        if not np.allclose(qd[:, 0], q, rtol=0, atol=1e-12, equal_nan=True):
            raise ValueError(f"{path}: qd[:, 0] differs from q")
        return t, qd
    derivatives = [q]
    while derivative_name(len(derivatives)) in arrays:
        d = np.asarray(arrays[derivative_name(len(derivatives))], dtype=float)
        if d.shape != q.shape:
            raise ValueError(f"{path}: {derivative_name(len(derivatives))} must have shape {q.shape}, got {d.shape}")
        derivatives.append(d)
    return t, np.stack(derivatives, axis=1)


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
    try:
        if suffix == ".csv":
            t, qd = _read_csv(path, list(robot.joint_names))
        elif suffix == ".npz":
            t, qd = _read_npz(path, list(robot.joint_names))
        else:
            raise ValueError(f"{path}: unknown trajectory format '{suffix}'; use .csv or .npz")
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not a text CSV file") from None
    try:
        return SampledTrajectory(t, qd, robot.required_order)
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None


def read_joint_vectors(path: str | Path, num_joints: int) -> np.ndarray:
    """Waypoints (M, N) [rad] from a CSV (rows of N numbers, optional header) or NPY file."""
    path = Path(path)
    _require_file(path, "waypoint")
    if path.suffix.lower() == ".npy":
        try:
            w = np.load(path, allow_pickle=False)
        except (ValueError, OSError) as err:
            raise ValueError(f"{path}: not a readable NPY file ({err})") from None
    else:
        with path.open(newline="") as f:
            rows = [r for r in csv.reader(f) if any(c.strip() for c in r)]
        try:
            float(rows[0][0]) if rows else None
        except ValueError:
            rows = rows[1:]  # a header
        try:
            w = np.array(rows, dtype=float)
        except ValueError:
            raise ValueError(f"{path}: every row must have {num_joints} numbers") from None
    w = np.atleast_2d(np.asarray(w, dtype=float))
    if w.ndim != 2 or w.shape[1] != num_joints or len(w) == 0:
        raise ValueError(f"{path}: expected rows of {num_joints} joint positions, got shape {w.shape}")
    if not np.all(np.isfinite(w)):
        raise ValueError(f"{path}: waypoints contain NaN or inf")
    return w


# ---------------------------------------------------------------------------------------
# writing


def feedforward(robot: Any, trajectory: Any, rate: float = 1000.0,
                tail: float | None = None) -> dict[str, np.ndarray]:
    """The feed-forward arrays {t: (T,), q..u: (T, N)} sampled at ``rate`` [Hz]."""
    tail = default_tail(trajectory) if tail is None else tail
    t = time_grid(float(trajectory.duration) + tail, rate)
    qd = trajectory.derivatives(t, robot.required_order)
    res = dynamics.inverse_dynamics(robot, qd)
    return {"t": t, "q": qd[:, 0], "q_dot": qd[:, 1], "q_ddot": qd[:, 2], "theta": res.theta,
            "theta_dot": res.theta_dot, "tau": res.tau, "u": res.u}


def export_feedforward(path: str | Path, robot: Any, trajectory: Any, rate: float = 1000.0,
                       tail: float | None = None) -> dict[str, np.ndarray]:
    """Write the feed-forward of ``trajectory`` to ``path`` (.csv or .npz); returns it."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".npz"):
        raise ValueError(f"export file '{path}' must end in .csv or .npz")
    data = feedforward(robot, trajectory, rate, tail)
    joints = list(robot.joint_names)
    if suffix == ".npz":
        np.savez(path, **data, joint_names=np.array(joints))
    else:
        header = ["t"] + [f"{name}_{j}" for name in FEEDFORWARD for j in joints]
        table = np.column_stack([data["t"]] + [data[name] for name in FEEDFORWARD])
        np.savetxt(path, table, delimiter=",", header=",".join(header), comments="", fmt="%.17g")
    return data
