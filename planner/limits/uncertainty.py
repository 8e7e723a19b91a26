"""How well a sampled trajectory (a file) fixes the dynamics between its samples.

Two interpolants consistent with the same samples (:meth:`SampledTrajectory.comparisons`:
Hermite pieces of neighbouring orders or natural splines of neighbouring degrees, and the same
pieces through every other sample against the samples left out) are run through the elastic
inverse dynamics; their largest difference in a limited quantity, as a fraction of its limit
(or of the value, where that is larger), is the interpolation uncertainty. Samples whose
uncertainty exceeds UNCERTAINTY (2 %) are too coarse (or too imprecise) for the derivatives
the robot needs and are refused.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .._validate import InputError
from ..samples.sampled import Comparison, SampledTrajectory, derivative_name
from .evaluation import evaluate
from .ranges import admissible_ranges
from .report import Uncertainty

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["UNCERTAINTY", "interpolation_uncertainty"]

UNCERTAINTY = 0.02  # refuse when two admissible interpolants differ by more than 2 % of a limit


def _gap(robot: ElasticRobot, comparison: Comparison) -> tuple[float, str, int, float]:
    """Largest |x_first - x_second| / max(limit, |x|) over the limited quantities x at the
    comparison's times: (value, quantity, joint, time [s])."""
    t = comparison.t
    worst = (0.0, "motor_torque", 0, float(t[0]) if len(t) else 0.0)
    if not len(t):
        return worst
    a = evaluate(robot, comparison.first, t).signals()
    b = evaluate(robot, comparison.second, t).signals()
    for r in admissible_ranges(robot):
        if r.quantity == "position":
            continue
        x, y = a[r.quantity], b[r.quantity]  # relative to the limit, or to the larger value
        gap = np.abs(x - y) / np.maximum(r.half, np.maximum(np.abs(x), np.abs(y)))
        gap = np.where(np.isnan(gap), np.inf, gap)
        k, j = np.unravel_index(np.argmax(gap), gap.shape)
        if gap[k, j] > worst[0]:
            worst = (float(gap[k, j]), r.quantity, int(j), float(t[k]))
    return worst


def interpolation_uncertainty(robot: ElasticRobot, trajectory: SampledTrajectory) -> Uncertainty:
    """The interpolation uncertainty of ``trajectory`` (see the module docstring); raises
    :class:`InputError` naming the joint, quantity and time when it exceeds UNCERTAINTY."""
    worst = None
    for comparison in trajectory.comparisons():
        gap = _gap(robot, comparison)
        if worst is None or gap[0] > worst[0]:
            worst = gap + (comparison.how,)
    value, quantity, j, when, how = worst
    if not value <= UNCERTAINTY:
        K, G = trajectory.required_order, trajectory.given_order
        more = ", ".join(f"{derivative_name(k)}_<joint>" for k in range(G + 1, K + 1))
        where = f"{trajectory.source}: " if trajectory.source else ""
        raise InputError(
            f"{where}samples too coarse (or too imprecise) for the derivatives up to order {K} "
            f"that robot {robot.name} needs: two interpolants consistent with them ({how}) "
            f"give {quantity.replace('_', ' ')}s of joint {robot.joint_names[j]} that differ by "
            f"{100 * value:.3g} % of its limit (or of the value, if larger) near t = {when:.6g} s "
            f"(more than {100 * UNCERTAINTY:g} %); sample more densely or more precisely"
            + (f", or add the derivative columns {more}" if more else ""))
    return Uncertainty(value, how)
