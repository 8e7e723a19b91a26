"""What a closed-loop simulation shows (:class:`Simulation`), and the figures computed from its
time series (:func:`figures`), alone or side by side (:func:`comparison_table`).

Definitions, on the logged samples t_k (k / rate, and the end), with q_d(t) the planned
motion, q_goal its end, q_rest where the closed loop comes to rest (its equilibrium with
the references of the end held), p(q) the position of the tool frame's origin in the world [m]:

* ``tracking_error`` (N,) [rad]: max_k |q(t_k) - q_d(t_k)|, over the motion and the settling;
* ``residual_vibration`` (N,) [rad]: max over t_k >= duration of |q(t_k) - q_goal|;
* ``static_error`` (N,) [rad]: |q_rest - q_goal|, what stays once the vibration has died out
  (e.g. the springs' static deflection that a rigid feed-forward leaves uncompensated);
* ``tool_error`` [m]: max_k |p(q(t_k)) - p(q_d(t_k))|; ``tool_vibration`` [m]: max over
  t_k >= duration of |p(q(t_k)) - p(q_goal)|; ``tool_static_error`` [m]: |p(q_rest) - p(q_goal)|;
* ``settling_time`` [s]: time after the end of the motion from which every joint stays within
  ``tolerance`` [rad] of its rest q_rest (0: within it at the end; inf: not within the
  samples) -- how long the vibration lasts; ``static_error`` says whether that rest is the goal;
* ``saturated``: whether a motor torque command exceeded its limit at a sample;
  ``saturation`` {joint: [(t0, t1), ...]} the spans where it did (ends interpolated).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from ..limits.peaks import violation_intervals

__all__ = ["Simulation", "comparison_table", "figures"]

#: the figures of a simulation (fields of :class:`Simulation` and keys of its dict)
FIGURES = ("tracking_error", "residual_vibration", "static_error", "tool_error", "tool_vibration",
           "tool_static_error", "settling_time", "saturated", "saturation")
SERIES = ("t", "q", "q_desired", "theta", "tau", "tool_distance")


@dataclass(frozen=True)
class Simulation:
    """A simulated motion of an elastic-joint robot under motor PD control with feed-forward
    (``planner.simulate``). Figures as defined in ``planner.simulation.result``; time series
    on the logged samples: ``t`` (T,) [s], ``q``, ``q_desired`` (T, N) [rad], ``theta``
    (T, N) [rad at the motor shaft], ``tau`` (T, N) [Nm, as applied, after saturation],
    ``q_goal``, ``q_rest`` (N,) [rad] the motion's end and where the loop comes to rest,
    ``tool_distance`` (T,) [m] = |p(q) - p(q_d)|. ``kp``, ``kd`` (N,) the gains used
    [Nm/rad, Nm s/rad at the motor shaft]; ``steps`` and ``evaluations`` the integrator's
    steps and derivative evaluations; ``notes`` what
    the run noticed (a start that is not at rest)."""

    robot: str
    joints: list[str]
    feedforward: str
    duration: float
    settle: float
    frame: str
    tolerance: float
    q_goal: np.ndarray
    q_rest: np.ndarray
    tracking_error: np.ndarray
    residual_vibration: np.ndarray
    static_error: np.ndarray
    tool_error: float
    tool_vibration: float
    tool_static_error: float
    settling_time: float
    saturated: bool
    saturation: dict[str, list[tuple[float, float]]]
    t: np.ndarray = field(repr=False)
    q: np.ndarray = field(repr=False)
    q_desired: np.ndarray = field(repr=False)
    theta: np.ndarray = field(repr=False)
    tau: np.ndarray = field(repr=False)
    tool_distance: np.ndarray = field(repr=False)
    kp: np.ndarray = field(repr=False)
    kd: np.ndarray = field(repr=False)
    accuracy: float = 0.0
    steps: int = 0
    evaluations: int = 0
    notes: list[str] = field(default_factory=list)

    def __repr__(self) -> str:
        settled = (f"settles in {self.settling_time:.3g} s" if math.isfinite(self.settling_time)
                   else f"not within {self.tolerance:g} rad after {self.settle:g} s")
        return (f"Simulation({self.feedforward!r}, {self.robot}, {self.duration:.4g} s + {self.settle:g} s, "
                f"tracking {np.max(self.tracking_error):.3g} rad, tool {1e3 * self.tool_error:.3g} mm, "
                f"vibration {1e3 * self.tool_vibration:.3g} mm ({1e3 * self.tool_static_error:.3g} mm static), "
                f"{settled}"
                f"{', SATURATED' if self.saturated else ''})")

    def to_dict(self, series: bool = True) -> dict[str, Any]:
        """The fields by name, arrays as lists (``series=False``: without the time series);
        ``settling_time`` None where it is inf. JSON-ready."""
        out = {"robot": self.robot, "joints": list(self.joints), "feedforward": self.feedforward,
               "duration": self.duration, "settle": self.settle, "frame": self.frame,
               "tolerance": self.tolerance, "accuracy": self.accuracy, "steps": self.steps,
               "evaluations": self.evaluations,
               "q_goal": self.q_goal.tolist(), "q_rest": self.q_rest.tolist(), "notes": list(self.notes),
               "kp": self.kp.tolist(), "kd": self.kd.tolist()}
        for name in FIGURES:
            value = getattr(self, name)
            if name == "saturation":
                value = {j: [list(span) for span in spans] for j, spans in value.items()}
            elif name == "settling_time":
                value = value if math.isfinite(value) else None
            out[name] = value.tolist() if isinstance(value, np.ndarray) else value
        if series:
            out.update({name: getattr(self, name).tolist() for name in SERIES})
        return out

    def table(self) -> str:
        """Readable: the figures (:func:`comparison_table` of this one simulation)."""
        return comparison_table([self])


def figures(t: np.ndarray, q: np.ndarray, q_desired: np.ndarray, q_goal: np.ndarray, q_rest: np.ndarray,
            duration: float, tool: np.ndarray, tool_desired: np.ndarray, tool_ends: np.ndarray,
            command: np.ndarray, limit: np.ndarray, joints: Sequence[str], tolerance: float) -> dict[str, Any]:
    """The figures (module docstring) of the samples ``t`` (T,): joint positions ``q``,
    ``q_desired`` (T, N) [rad], ``q_goal`` and ``q_rest`` (N,); tool positions ``tool``,
    ``tool_desired`` (T, 3) and ``tool_ends`` (2, 3) at q_goal and q_rest [m]; the torque
    ``command`` (T, N) [Nm] before saturation at ``limit`` (N,)."""
    after = t >= duration - 1e-12
    if not after.any():
        after = t == t[-1]
    unsettled = np.flatnonzero(after & (np.max(np.abs(q - q_rest), axis=1) > tolerance))
    if unsettled.size == 0:
        settling = 0.0
    elif unsettled[-1] == len(t) - 1:
        settling = math.inf
    else:
        settling = max(float(t[unsettled[-1] + 1]) - duration, 0.0)
    distance = np.linalg.norm(tool - tool_desired, axis=1)
    rho = np.abs(command) / limit
    saturation = {joint: violation_intervals(t, rho[:, j], 1.0) for j, joint in enumerate(joints)}
    return {
        "tracking_error": np.max(np.abs(q - q_desired), axis=0),
        "residual_vibration": np.max(np.abs(q[after] - q_goal), axis=0),
        "static_error": np.abs(q_rest - q_goal),
        "tool_error": float(np.max(distance)),
        "tool_vibration": float(np.max(np.linalg.norm(tool[after] - tool_ends[0], axis=1))),
        "tool_static_error": float(np.linalg.norm(tool_ends[1] - tool_ends[0])),
        "settling_time": settling,
        "saturated": bool(np.any(rho > 1.0)),
        "saturation": {joint: spans for joint, spans in saturation.items() if spans},
        "tool_distance": distance,
    }


def comparison_table(simulations: Sequence[Simulation]) -> str:
    """The figures of simulations of one motion side by side, one column each (e.g. elastic
    and rigid feed-forward): per joint the tracking error, residual vibration and static error
    [rad], then the tool's [mm], the settling time [s] and saturation."""
    first = simulations[0]
    head = (f"robot {first.robot}: {first.duration:.4g} s motion + {first.settle:g} s settling, "
            f"tool frame {first.frame}, settled = every joint within {first.tolerance:g} rad of where it "
            f"comes to rest")
    rows = [("", *(f"{s.feedforward} feed-forward" for s in simulations))]
    for name, label in (("tracking_error", "tracking error"), ("residual_vibration", "residual vibration"),
                        ("static_error", "static error")):
        for j, joint in enumerate(first.joints):
            rows.append((f"{joint} {label} [rad]", *(f"{getattr(s, name)[j]:.3g}" for s in simulations)))
    rows += [("tool error [mm]", *(f"{1e3 * s.tool_error:.4g}" for s in simulations)),
             ("tool vibration after the end [mm]", *(f"{1e3 * s.tool_vibration:.4g}" for s in simulations)),
             ("tool static error [mm]", *(f"{1e3 * s.tool_static_error:.4g}" for s in simulations)),
             ("settling time [s]", *(f"{s.settling_time:.3g}" if math.isfinite(s.settling_time)
                                     else f"> {s.settle:g}" for s in simulations)),
             ("motor torque saturated", *(_saturation(s) for s in simulations))]
    widths = [max(len(r[k]) for r in rows) for k in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join([head, "", *lines])


def _saturation(s: Simulation) -> str:
    if not s.saturated:
        return "no"
    joint, spans = next(iter(s.saturation.items()))
    more = f" +{len(s.saturation) - 1} joint(s)" if len(s.saturation) > 1 else ""
    return f"yes: {joint} from {spans[0][0]:.4f} s{more}"
