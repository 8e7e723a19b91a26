"""What the limit check compares: the limited quantities and their admissible ranges.

For every joint i and quantity x the check measures the *utilization*

    rho(t) = |x(t) - c| / h,

the distance from the centre c of the admissible range in units of its half width h
(c = 0, h = limit for the symmetric limits |tau| <= tau_max [Nm], |theta_dot| <= omega_max
[rad/s], |u| <= u_max [Nm], |q - theta/N| <= delta_max [rad]; c, h from
[joint_lower, joint_upper] [rad] for q). A quantity passes when max_t rho <= 1 - margin (joint
ranges are hard geometric limits and take no margin).

Joint positions within POSITION_ROUNDING of the range's width (at least 1e-12 rad) beyond a bound
count as at the bound (rho = 1): a motion to a goal exactly at a joint limit overshoots it by
rounding only (smoothing a Ruckig profile: measured at most 3.3e-13 rad for moves across the
whole range of the bundled robots), which is no violation; 1e-9 rad beyond still is.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .._validate import margin_fraction, unknown_name

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["LIMIT_ATTRIBUTE", "POSITION_ROUNDING", "QUANTITIES", "AdmissibleRange",
           "admissible_ranges", "degrees_hint", "quantity_key", "range_violation"]

#: joint positions this fraction of the range's width (at least 1 rad) beyond a bound are
#: rounding, not a violation: smoothing a profile that ends at a bound overshoots it by ~3e-13 rad
POSITION_ROUNDING = 1e-12

#: quantity -> (unit, label); the order is the order of the report
QUANTITIES: dict[str, tuple[str, str]] = {
    "motor_torque": ("Nm", "motor torque"),
    "motor_velocity": ("rad/s", "motor velocity"),
    "spring_torque": ("Nm", "spring torque"),
    "deflection": ("rad", "deflection"),
    "position": ("rad", "joint position"),
}
#: quantity -> the ElasticRobot attribute (N,) holding its limit (positions: the joint range)
LIMIT_ATTRIBUTE = {
    "motor_torque": "max_motor_torque",
    "motor_velocity": "max_motor_velocity",
    "spring_torque": "max_joint_torque",
    "deflection": "max_deflection",
}


def quantity_key(name: str) -> str:
    """The key of QUANTITIES that ``name`` means: the key itself or its label, in any case, with
    spaces, hyphens or underscores ("motor torque", "Motor-Torque", "joint position"); else an
    :class:`~dynamics.errors.UnknownNameError` that lists the keys."""
    if isinstance(name, str):
        spelled = "_".join(name.lower().replace("-", " ").replace("_", " ").split())
        for key, (_, label) in QUANTITIES.items():
            if spelled in (key, label.replace(" ", "_")):
                return key
    raise unknown_name("quantity", name, QUANTITIES, "the quantities are")


@dataclass(frozen=True)
class AdmissibleRange:
    """Admissible range of one quantity for all joints: centre c, half width h (N,) in the
    quantity's unit, the allowed utilization 1 - margin (1 for positions), and the rounding
    (N,) beyond h that still counts as at the bound (0 but for positions)."""

    quantity: str
    centre: np.ndarray
    half: np.ndarray
    allowed: float
    rounding: np.ndarray | float = 0.0

    def __repr__(self) -> str:
        finite = self.half[np.isfinite(self.half)]
        if self.quantity == "position":
            bounded = np.isfinite(self.half)
            low, high = (self.centre - self.half)[bounded], (self.centre + self.half)[bounded]
            span = f"ranges within [{low.min():.3g}, {high.max():.3g}] rad" if finite.size else "no ranges"
        else:
            unit = QUANTITIES[self.quantity][0]
            span = f"limits {finite.min():.3g}..{finite.max():.3g} {unit}" if finite.size else "no limits"
        return (f"AdmissibleRange({self.quantity}, {self.half.size} joints ({finite.size} limited), "
                f"{span}, allowed {100 * self.allowed:.3g} %)")

    def utilization(self, x: np.ndarray, joints: np.ndarray | None = None) -> np.ndarray:
        """rho = |x - c| / h for values x (..., N), or x (M, P) of the joints (M,); 1 where
        |x - c| exceeds h by no more than the rounding."""
        centred, rounds = self._kind
        centre, half = self.centre, self.half
        if joints is not None:
            centre, half = centre[joints, None], half[joints, None]
        distance = np.abs(x - centre) if centred else np.abs(x)
        rho = distance / half
        if not rounds:  # limits of magnitudes: nothing rounds onto the bound
            return rho
        rounding = np.broadcast_to(self.rounding, self.half.shape)
        if joints is not None:
            rounding = rounding[joints, None]
        return np.where((distance > half) & (distance <= half + rounding), 1.0, rho)

    @functools.cached_property
    def _kind(self) -> tuple[bool, bool]:
        """(any centre is nonzero, any rounding is nonzero): the work utilization can skip."""
        return bool(np.any(self.centre)), bool(np.any(self.rounding))

    def limit(self, joint: int, value: float) -> float:
        """The nominal limit of ``joint`` on the side of ``value`` (a magnitude, or for
        positions the bound itself)."""
        if self.quantity == "position":
            return float(self.centre[joint] + np.copysign(self.half[joint], value - self.centre[joint]))
        return float(self.half[joint])


def admissible_ranges(robot: ElasticRobot, margin: float = 0.0) -> list[AdmissibleRange]:
    """The ranges the check compares against, in QUANTITIES order; joints without a limit get
    h = inf. ``margin`` is a fraction in [0, 1)."""
    margin = margin_fraction(margin)
    n = robot.num_joints
    ranges = []
    for quantity, attribute in LIMIT_ATTRIBUTE.items():
        limit = np.asarray(getattr(robot, attribute), dtype=float).reshape(n)
        half = np.where(np.isfinite(limit) & (limit > 0), limit, np.inf)
        ranges.append(AdmissibleRange(quantity, np.zeros(n), half, 1.0 - margin))
    lower = np.asarray(robot.joint_lower, dtype=float).reshape(n)
    upper = np.asarray(robot.joint_upper, dtype=float).reshape(n)
    bounded = np.isfinite(lower) & np.isfinite(upper) & (upper > lower)
    centre = np.where(bounded, 0.5 * (lower + upper), 0.0)
    half = np.where(bounded, 0.5 * (upper - lower), np.inf)
    rounding = np.where(bounded, POSITION_ROUNDING * np.maximum(upper - lower, 1.0), 0.0)
    ranges.append(AdmissibleRange("position", centre, half, 1.0, rounding))
    return ranges


def degrees_hint(robot: ElasticRobot, q: np.ndarray, what: str = "the log") -> str | None:
    """A hint for joint positions ``q`` (T, N) [rad] that only make sense in degrees: some
    sample outside its joint's range (or |q| > 2 pi), and every sample within its range once
    divided by 57.3 -- the whole log, not its start and goal only; else None."""
    q = np.asarray(q, dtype=float)
    lower, upper = np.asarray(robot.joint_lower), np.asarray(robot.joint_upper)
    low, high = q.min(axis=0), q.max(axis=0)
    outside = (low < lower) | (high > upper) | (np.maximum(-low, high) > 2 * np.pi)
    radians_low, radians_high = low / 57.29577951308232, high / 57.29577951308232
    if not np.any(outside) or not np.all((radians_low >= lower) & (radians_high <= upper)):
        return None
    j = int(np.flatnonzero(outside)[0])
    return (f"{what} looks like degrees: joint {robot.joint_names[j]} reaches {low[j]:.4g}..{high[j]:.4g}, "
            f"outside its range [{lower[j]:.4g}, {upper[j]:.4g}] rad, while in radians every joint of "
            f"every sample is within its range; give the positions (and derivatives) in radians")


def range_violation(robot: ElasticRobot, label: str, q: np.ndarray) -> str | None:
    """The message for the first joint of ``q`` [rad] outside its range (beyond the rounding
    POSITION_ROUNDING tolerates), or None; with a hint when the values look like degrees (some
    |q| > 2 pi, and q / 57.3 in range)."""
    lower, upper = np.asarray(robot.joint_lower), np.asarray(robot.joint_upper)
    rounding = np.where(upper > lower, POSITION_ROUNDING * np.maximum(upper - lower, 1.0), 0.0)
    bad = np.flatnonzero((q < lower - rounding) | (q > upper + rounding))
    if not bad.size:
        return None
    j, hint = bad[0], ""
    radians = np.asarray(q, dtype=float) / 57.29577951308232
    if np.any(np.abs(q) > 2 * np.pi) and np.all((radians >= lower) & (radians <= upper)):
        hint = f" (the values look like degrees: in radians they are {', '.join(f'{x:.4g}' for x in radians)})"
    return (f"{label}: joint {robot.joint_names[j]} = {q[j]:.6g} rad is outside its range "
            f"[{lower[j]:.6g}, {upper[j]:.6g}] rad{hint}")
