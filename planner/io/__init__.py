"""Files: the feed-forward out; sampled trajectories and waypoints in (read by
:mod:`planner.samples`, named here too). Names load on first use."""

from __future__ import annotations

from typing import TYPE_CHECKING

from dynamics._lazy import lazy_namespace

if TYPE_CHECKING:
    from .export import FEEDFORWARD, OUTPUT_ONLY, export_feedforward, feedforward
    from ..samples.files import load_trajectory, read_joint_vectors, read_poses

_EXPORTS = {
    "FEEDFORWARD": "export", "OUTPUT_ONLY": "export", "export_feedforward": "export",
    "feedforward": "export", "load_trajectory": ".samples.files",
    "read_joint_vectors": ".samples.files", "read_poses": ".samples.files",
}
_MODULES = ("export",)
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_namespace(__name__, globals(), _EXPORTS, _MODULES)
