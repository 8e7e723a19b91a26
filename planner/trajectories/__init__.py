"""Trajectories with exact derivatives: the protocol, piecewise polynomials, generators
(filtered step, Ruckig, waypoint path + TOPP-RA), exact smoothing, time stretches, other libraries' objects in and pydrake out. Names load on first use."""

from __future__ import annotations

from typing import TYPE_CHECKING

from dynamics._lazy import lazy_namespace

if TYPE_CHECKING:
    from .adapters import ExternalPieces, as_trajectory
    from .base import Hold, Trajectory, default_tail, rate_grid, uniform_grid
    from .filtered_step import FilteredStep
    from .pieces import PiecewiseTrajectory, PolynomialPieces, merge_breakpoints
    from .ruckig_profile import RuckigTrajectory, ruckig_trajectory
    from .scaling import TimeScaled
    from .smoothed import Smoothed, smooth
    from .toppra_path import PathMotion, PathTrajectory, toppra_trajectory
    from .waypoint_path import WaypointPath

_EXPORTS = {
    "ExternalPieces": "adapters", "as_trajectory": "adapters",
    "Hold": "base", "Trajectory": "base", "default_tail": "base", "rate_grid": "base",
    "uniform_grid": "base",
    "FilteredStep": "filtered_step",
    "PiecewiseTrajectory": "pieces", "PolynomialPieces": "pieces", "merge_breakpoints": "pieces",
    "RuckigTrajectory": "ruckig_profile", "ruckig_trajectory": "ruckig_profile",
    "TimeScaled": "scaling",
    "Smoothed": "smoothed", "smooth": "smoothed",
    "PathMotion": "toppra_path", "PathTrajectory": "toppra_path", "toppra_trajectory": "toppra_path",
    "WaypointPath": "waypoint_path",
}
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_namespace(__name__, globals(), _EXPORTS)
