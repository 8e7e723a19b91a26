"""Peaks of the utilization: candidates on the grid, zoom refinement, violation intervals.

The maximum of each joint's utilization is found on the check grid and then refined: the
dynamics is re-evaluated on a fine local grid between the grid neighbours of each candidate
maximum, and the bracket around the best local sample is narrowed 4-fold per level (zoom)
until the samples around it differ by less than 1e-6. The reported peak is always the largest
*evaluated* sample and its time: never an extrapolation (a parabola through samples overshoots
where the signal has a kink).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from .ranges import AdmissibleRange

__all__ = ["JUMP", "candidates", "refined_peaks", "sampled_peak", "violation_intervals",
           "window_values"]

_REFINE_POINTS = 21  # local samples per candidate peak, spanning +-1 grid step
_CANDIDATE_BAND = 0.05  # refine local maxima within 5 % of the sampled maximum ...
_MAX_CANDIDATES = 4  # ... at most this many per joint and quantity
_ZOOM_BAND = 0.02  # windows within 2 % of the best of their joint and quantity are zoomed
_ZOOM_OFFSETS = np.array([-3.0, -2.0, -1.0, 1.0, 2.0, 3.0]) / 4.0  # new samples per level,
                                     # in units of the current spacing h (then h /= 4)
_ZOOM_LEVELS = 12  # at most; the zoom stops earlier once ...
_ZOOM_SPREAD = 1e-6  # ... the samples within +-3h/4 of the best are this close to it
JUMP = 1e-9  # [s] a sample this long before a breakpoint gives the left-hand limit


def candidates(rho: np.ndarray) -> list[np.ndarray]:
    """Per column of rho (T, M): the grid indices of its local maxima within the candidate
    band of its max, largest first (at most _MAX_CANDIDATES)."""
    edge = np.full((1, rho.shape[1]), -np.inf)
    padded = np.concatenate((edge, rho, edge))
    chosen = (rho >= padded[:-2]) & (rho >= padded[2:]) & (rho >= (1.0 - _CANDIDATE_BAND) * rho.max(axis=0))
    out = []
    for column in range(rho.shape[1]):
        index = np.flatnonzero(chosen[:, column])
        out.append(index[np.argsort(rho[index, column])[::-1][:_MAX_CANDIDATES]])
    return out


def window_values(local: dict[str, np.ndarray], ranges: list[AdmissibleRange], w_range: np.ndarray,
                   w_joint: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Utilization and value (W, P) of each window's own quantity and joint, from signals
    evaluated at the W x P times of the windows (row-major)."""
    w = len(w_range)
    rho, value = np.empty((w, 0)), np.empty((w, 0))
    for r_index, r in enumerate(ranges):
        mine = np.flatnonzero(w_range == r_index)
        if not mine.size:
            continue
        joint = w_joint[mine]
        x = local[r.quantity].reshape(w, -1, local[r.quantity].shape[-1])[mine, :, joint]
        if not rho.size:
            rho, value = np.empty((w, x.shape[1])), np.empty((w, x.shape[1]))
        value[mine] = x
        rho[mine] = r.utilization(x, joint)
    return rho, value


def _at_unique(evaluate: Callable[[np.ndarray], dict[str, np.ndarray]],
               times: np.ndarray) -> tuple[dict[str, np.ndarray], int]:
    """``evaluate`` at ``times``, each distinct time once, and the number of distinct times:
    windows of different quantities and joints around the same grid point ask for the same
    times, and one evaluation gives every quantity of every joint (a sample's values do not
    depend on the others evaluated with it)."""
    unique, inverse = np.unique(times, return_inverse=True)
    return {quantity: values[inverse] for quantity, values in evaluate(unique).items()}, unique.size


def refined_peaks(evaluate: Callable[[np.ndarray], dict[str, np.ndarray]], t: np.ndarray,
                   grid: dict[str, np.ndarray], ranges: list[AdmissibleRange], *,
                   grid_rho: dict[str, np.ndarray] | None = None
                  ) -> tuple[dict[tuple[str, int], tuple[float, float, float]], int]:
    """Refine every (quantity, joint) peak with batched local evaluations (``grid``: the
    signals at ``t``; ``grid_rho``: their utilization per quantity where the caller has it).

    Each candidate grid maximum k gets a window between its grid neighbours (not across a
    jump at a breakpoint), sampled at _REFINE_POINTS; the best windows are then zoomed:
    around the best sample b (spacing h), the samples b + h * _ZOOM_OFFSETS are evaluated,
    the best of all becomes b and h /= 4. Every reported value is an evaluated sample.
    Returns {(quantity, joint): (rho_peak, t_peak, value)} and the number of samples.
    """
    windows = []  # (quantity index, joint, grid index)
    for r_index, r in enumerate(ranges):
        limited = np.flatnonzero(np.isfinite(r.half))
        rho = grid_rho[r.quantity] if grid_rho is not None else r.utilization(grid[r.quantity])
        for j, found in zip(limited, candidates(rho[:, limited])):
            windows += [(r_index, j, k) for k in found]
    if not windows:
        return {}, 0
    w_range, w_joint, w_index = (np.array(a) for a in zip(*windows))
    lo = t[np.maximum(w_index - 1, 0)]  # the neighbouring grid points, but not across
    hi = t[np.minimum(w_index + 1, len(t) - 1)]  # a jump at a breakpoint (b - JUMP, b)
    lo = np.where(t[w_index] - lo <= 2 * JUMP, t[w_index], lo)
    hi = np.where(hi - t[w_index] <= 2 * JUMP, t[w_index], hi)
    local_t = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, _REFINE_POINTS)
    local, samples = _at_unique(evaluate, local_t.ravel())
    rho, value = window_values(local, ranges, w_range, w_joint)
    rows = np.arange(len(windows))
    k = rho.argmax(axis=1)
    best_rho, best_t, best_value = rho[rows, k], local_t[rows, k], value[rows, k]

    # zoom into the windows that can still decide the peak of their joint and quantity
    key = w_range * (w_joint.max() + 1) + w_joint
    top = np.full(key.max() + 1, -np.inf)
    np.maximum.at(top, key, best_rho)
    active = (best_rho >= (1.0 - _ZOOM_BAND) * top[key]) & (hi > lo)
    h = (hi - lo) / (_REFINE_POINTS - 1)
    for _ in range(_ZOOM_LEVELS):
        zoom = np.flatnonzero(active)
        if not zoom.size:
            break
        zt = np.clip(best_t[zoom, None] + h[zoom, None] * _ZOOM_OFFSETS, lo[zoom, None], hi[zoom, None])
        local, count = _at_unique(evaluate, zt.ravel())
        z_rho, z_value = window_values(local, ranges, w_range[zoom], w_joint[zoom])
        samples += count
        m = z_rho.argmax(axis=1)
        z_rows = np.arange(len(zoom))
        spread = best_rho[zoom] - z_rho.min(axis=1)  # before the update: old best vs the new
        better = z_rho[z_rows, m] > best_rho[zoom]
        update = zoom[better]
        best_rho[update] = z_rho[z_rows, m][better]
        best_t[update] = zt[z_rows, m][better]
        best_value[update] = z_value[z_rows, m][better]
        h[zoom] /= 4.0
        active[zoom] = np.abs(spread) > _ZOOM_SPREAD * np.maximum(best_rho[zoom], 1e-300)

    peaks: dict[tuple[str, int], tuple[float, float, float]] = {}
    for w in range(len(windows)):
        key_w = (ranges[w_range[w]].quantity, int(w_joint[w]))
        if key_w not in peaks or best_rho[w] > peaks[key_w][0]:
            peaks[key_w] = (float(best_rho[w]), float(best_t[w]), float(best_value[w]))
    return peaks, samples


def sampled_peak(t: np.ndarray, rho: np.ndarray, value: np.ndarray) -> tuple[float, float, float]:
    k = int(rho.argmax())
    return float(rho[k]), float(t[k]), float(value[k])


def violation_intervals(t: np.ndarray, rho: np.ndarray, allowed: float) -> list[tuple[float, float]]:
    """Intervals of t where rho > allowed; ends interpolated linearly between samples."""
    over = rho > allowed
    if not over.any():
        return []
    edges = np.diff(over.astype(int))
    starts = list(np.flatnonzero(edges == 1) + 1)
    ends = list(np.flatnonzero(edges == -1))
    if over[0]:
        starts.insert(0, 0)
    if over[-1]:
        ends.append(len(t) - 1)

    def crossing(k0: int, k1: int) -> float:  # rho crosses `allowed` between samples k0, k1
        return float(t[k0] + (allowed - rho[k0]) / (rho[k1] - rho[k0]) * (t[k1] - t[k0]))

    return [(crossing(a - 1, a) if a > 0 else float(t[0]),
             crossing(b, b + 1) if b < len(t) - 1 else float(t[-1]))
            for a, b in zip(starts, ends)]
