"""Logged samples: read (CSV, NPZ, ROS 2 bags, their precision), their noise model (the
quantization, the clock), interpolation (files with every derivative) and reconstruction
(least-squares splines, their covariance, the jumps the samples show). No dynamics runs
here. Names load on first use."""

from __future__ import annotations

from typing import TYPE_CHECKING

from dynamics._lazy import lazy_namespace

if TYPE_CHECKING:
    from .files import OUTPUT_ONLY, load_trajectory, read_joint_vectors
    from .sampled import SampledTrajectory, derivative_name

_EXPORTS = {
    "OUTPUT_ONLY": "files", "load_trajectory": "files", "read_joint_vectors": "files",
    "SampledTrajectory": "sampled", "derivative_name": "sampled",
}
_MODULES = ("bags", "clock", "csv_table", "files", "jump_kernels", "jumps", "lsq_spline", "noise", "precision",
            "reconstruction", "sampled", "spline_kernels")
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_namespace(__name__, globals(), _EXPORTS, _MODULES)
