"""Fastest feasible plans: trajectory families over a time scale, the search, ``plan``.
Names load on first use (the search function is ``planner.planning.search.search``: the
package attribute ``search`` is its module)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from dynamics._lazy import lazy_namespace

if TYPE_CHECKING:
    from .families import PLAN_SMOOTHING, Family, link_side_limits
    from .poses import Pose, PoseSolution, pose_error, solve_pose, solve_poses
    from .request import METHODS, OutsideRangeError, PlanRequest, plan, solve
    from .retime import RetimeRequest, retime
    from .search import MAX_EVALUATIONS, Alternative, Member, InfeasibleError, Plan, SearchError

_EXPORTS = {
    "PLAN_SMOOTHING": "families", "Family": "families", "link_side_limits": "families",
    "Pose": "poses", "PoseSolution": "poses", "pose_error": "poses", "solve_pose": "poses",
    "solve_poses": "poses",
    "METHODS": "request", "OutsideRangeError": "request", "PlanRequest": "request", "plan": "request",
    "solve": "request", "RetimeRequest": "retime", "retime": "retime",
    "MAX_EVALUATIONS": "search", "Alternative": "search", "Member": "search", "InfeasibleError": "search", "Plan": "search",
    "SearchError": "search",
}
_MODULES = ("families", "poses", "request", "search")
__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_namespace(__name__, globals(), _EXPORTS, _MODULES)
