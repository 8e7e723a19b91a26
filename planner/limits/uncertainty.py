"""How well a checked motion is known: the ``Uncertainty`` protocol and the models behind it.

``check_limits`` asks :func:`uncertainty_of` what to check. A motion known exactly (a
generator, pydrake / Ruckig / TOPP-RA objects, a smoothed motion of pieces) has no uncertainty:
its peaks are exact. Otherwise the model names the ``trajectory`` to check and, once it is
checked, the band of every peak (:meth:`Uncertainty.bands`):

* :class:`Interpolation` -- a file with every derivative the robot needs: its exact
  interpolant; two interpolants consistent with the samples (Hermite pieces of neighbouring
  orders, the same pieces through every other sample) differ in the limited quantities by
  ``value`` (a fraction of the limit, or of the value where that is larger): each band is the
  peak +- that; more than UNCERTAINTY (2 %) is refused (too coarse samples);
* :class:`~planner.limits.logs.Reconstruction` -- a log (fewer derivatives): its least-squares
  reconstruction, bands from its noise model, the jumps its samples show;
* :class:`~planner.limits.smoothed_logs.Smoothing` -- a log smoothed exactly (``--smooth``):
  checked exactly, bands for how well the samples fix that smoothing.

A log too long for one grid is checked the same way, its grid streamed
(:mod:`planner.limits.streamed`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from .._validate import InputError
from ..samples.sampled import Comparison, SampledTrajectory, derivative_name
from .evaluation import evaluate
from .ranges import admissible_ranges
from .report import Band, Bands

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

    from .report import LimitReport

__all__ = ["UNCERTAINTY", "Interpolation", "Uncertainty", "uncertainty_of"]

UNCERTAINTY = 0.02  # refuse when two admissible interpolants differ by more than 2 % of a limit


class Uncertainty(Protocol):
    """How well a checked motion is known (module docstring)."""

    kind: str           # "interpolation" | "reconstruction" | "smoothing"
    trajectory: Any     # what is checked
    method: str         # how the samples became it (one line)

    def bands(self, robot: ElasticRobot, report: LimitReport) -> Bands: ...


def uncertainty_of(robot: ElasticRobot, trajectory: Any, margin: float = 0.0) -> Uncertainty | None:
    """The uncertainty model of ``trajectory`` for ``robot`` (module docstring), or None."""
    if getattr(trajectory, "of_samples", False):  # a smoothed log
        from .smoothed_logs import Smoothing

        return Smoothing(robot, trajectory, margin)
    if isinstance(trajectory, SampledTrajectory):
        if trajectory.given_order < robot.required_order:
            from .logs import Reconstruction

            return Reconstruction(robot, trajectory, margin)
        return Interpolation(robot, trajectory)
    return None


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


class Interpolation:
    """The interpolation uncertainty of a file with every derivative (module docstring):
    ``value`` (a fraction of a limit), ``compared`` (which interpolants)."""

    kind = "interpolation"

    def __init__(self, robot: ElasticRobot, trajectory: SampledTrajectory) -> None:
        self.trajectory = trajectory
        worst = None
        for comparison in trajectory.comparisons():
            gap = _gap(robot, comparison)
            if worst is None or gap[0] > worst[0]:
                worst = gap + (comparison.how,)
        value, quantity, j, when, how = worst
        if not value <= UNCERTAINTY:
            K, G = robot.required_order, trajectory.given_order
            more = ", ".join(f"{derivative_name(k)}_<joint>" for k in range(G + 1, K + 1))
            where = f"{trajectory.source}: " if trajectory.source else ""
            raise InputError(
                f"{where}samples too coarse (or too imprecise) for the derivatives up to order {K} "
                f"that robot {robot.name} needs: two interpolants consistent with them ({how}) "
                f"give {quantity.replace('_', ' ')}s of joint {robot.joint_names[j]} that differ by "
                f"{100 * value:.3g} % of its limit (or of the value, if larger) near t = {when:.6g} s "
                f"(more than {100 * UNCERTAINTY:g} %); sample more densely or more precisely"
                + (f", or add the derivative columns {more}" if more else ""))
        self.value, self.compared = value, how
        self.method = (f"{trajectory.method}; interpolation uncertainty {100 * value:.2g} % of a "
                       f"limit ({how})")

    def __repr__(self) -> str:
        compared = self.compared if len(self.compared) <= 120 else self.compared[:117] + "..."
        return f"Interpolation({100 * self.value:.2g} % of a limit; {compared})"

    def bands(self, robot: ElasticRobot, report: LimitReport) -> Bands:
        """Each peak +- the interpolation uncertainty (of the limit, or of the value if larger)."""
        bands = []
        for c in report.checks:
            rho = (100.0 - c.margin_percent) / 100.0
            e = self.value * max(1.0, rho) if c.quantity != "position" else 0.0
            bands.append(Band(c.joint, c.quantity, rho, max(rho - e, 0.0), rho + e,
                              c.allowed_percent / 100.0, c.time, c.time, 1.0))
        t = self.trajectory
        shift = f", times relative to its first sample t = {t.start_time:g} s" if t.start_time else ""
        note = (f"trajectory {t.source or 'samples'}: {len(t.times)} samples over {t.duration:g} s{shift}; "
                f"{t.method}; interpolation uncertainty {100 * self.value:.2g} % of a limit ({self.compared})")
        return Bands(bands, [], [note], t.noise.describe())
