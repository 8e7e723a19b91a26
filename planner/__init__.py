"""Smooth trajectories, elastic limit checks and fastest feasible plans for elastic-joint robots.

The public API is loaded on first use (PEP 562), so that ``import planner`` and the
``limit-check`` command line stay cheap: ``planner.check_limits`` loads the check layer (and
Drake), ``planner.filtered_step`` only the trajectory generators.

Layers, each importing only the ones before it (``tests/test_layout.py``):
``planner.trajectories`` < ``planner.limits`` < ``planner.planning`` < ``planner.simulation``
(closed-loop simulation in Drake) < ``planner.io`` <
``planner.batch`` (many checks on Dask, drive sizing) < ``planner.plotting`` < ``planner.cli``.
``planner.__version__`` is the toolkit's version.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from dynamics._lazy import lazy_namespace
from dynamics._version import version

if TYPE_CHECKING:
    from dynamics.errors import InfeasibleError, InputError, SearchError, UnknownNameError

    from .limits.check import check_limits
    from .limits.files import check_file
    from .limits.report import LimitCheck, LimitReport
    from .planning.request import plan
    from .planning.retime import retime
    from .planning.search import Plan
    from .trajectories.adapters import as_trajectory
    from .trajectories.base import Trajectory
    from .trajectories.smoothed import smooth
    from .trajectories.filtered_step import filtered_step
    from .trajectories.ruckig_profile import ruckig_trajectory
    from .trajectories.toppra_path import toppra_trajectory
    from .batch.executors import check_many, iter_check_many
    from .batch.sizing import size_drives
    from .batch.spec import RobotSpec
    from .simulation.closed_loop import simulate
    from .simulation.result import Simulation

_EXPORTS = {
    "InputError": "_validate",
    "InfeasibleError": "planning.search",
    "SearchError": "planning.search",
    "UnknownNameError": "_validate",
    "Trajectory": "trajectories.base",
    "filtered_step": "trajectories.filtered_step",
    "ruckig_trajectory": "trajectories.ruckig_profile",
    "toppra_trajectory": "trajectories.toppra_path",
    "LimitCheck": "limits.report",
    "LimitReport": "limits.report",
    "check_limits": "limits.check",
    "check_file": "limits.files",
    "Plan": "planning.search",
    "plan": "planning.request",
    "retime": "planning.retime",
    "smooth": "trajectories.smoothed",
    "as_trajectory": "trajectories.adapters",
    "RobotSpec": "batch.spec",
    "check_many": "batch.executors",
    "iter_check_many": "batch.executors",
    "size_drives": "batch.sizing",
    "simulate": "simulation.closed_loop",
    "Simulation": "simulation.result",
}
_SUBPACKAGES = ("trajectories", "samples", "limits", "planning", "simulation", "io", "batch", "plotting", "cli")

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_namespace(__name__, globals(), _EXPORTS, _SUBPACKAGES,
                                      {"__version__": version})  # pyproject's, as dynamics'
