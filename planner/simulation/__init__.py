"""Closed-loop simulation of elastic-joint robots in Drake: the feed-forward of a trajectory as
a Drake system (``systems``), the diagram with the rotor plant and motor PD control and its
run (``closed_loop``: ``simulate``), and what it shows (``result``: ``Simulation``). The
plant, the drive forces and the controller are ``dynamics.drake_systems``. Names load on first
use."""

from __future__ import annotations

from typing import TYPE_CHECKING

from dynamics._lazy import lazy_namespace

if TYPE_CHECKING:
    from .closed_loop import ACCURACY, FEEDFORWARDS, INTEGRATOR, INTEGRATORS, MAX_STEP, simulate
    from .result import Simulation, comparison_table, figures
    from .systems import FeedForwardSource

_EXPORTS = {
    "ACCURACY": "closed_loop", "FEEDFORWARDS": "closed_loop", "INTEGRATOR": "closed_loop",
    "INTEGRATORS": "closed_loop",
    "MAX_STEP": "closed_loop", "simulate": "closed_loop",
    "Simulation": "result", "comparison_table": "result", "figures": "result",
    "FeedForwardSource": "systems",
}
_MODULES = ("closed_loop", "result", "systems")
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_namespace(__name__, globals(), _EXPORTS, _MODULES)
