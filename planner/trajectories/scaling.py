"""A trajectory played slower or faster: q_x(t) = q(t / x), with exact derivatives.

    q_x^(k)(t) = x^-k q^(k)(t / x),   duration_x = x duration,   breakpoints_x = x breakpoints.

Why the planner uses it: a Ruckig or TOPP-RA family member at slowness x is built from the
link-side limits v0 / x, a0 / x^2, j0 / x^3 and (Ruckig) the smoothing time x T_s. Both
problems are invariant under that time stretch -- the time-optimal profile for the stretched
limits is the stretched profile, box smoothing commutes with it -- so the member at x *is* the
unit member (x = 1) stretched by x. The search therefore builds the unit member once and
stretches it (``planner.planning.families``) instead of calling Ruckig or TOPP-RA again.

Measured (``tests/trajectories/test_scaling.py``) on lbr2, planar2 and arm3 for x in
[0.37, 7.5], against members rebuilt at x: Ruckig, durations to 1e-15 and derivatives 0..K+1 to
2e-13 of their peaks (rounding). TOPP-RA, durations to 1e-9..4e-7 and derivatives to 1e-6..1e-5:
that is TOPP-RA's own reproducibility, not the stretch -- rebuilding at x = 1 + 1e-7 instead of
1 already changes the duration by 6e-9 and the derivatives by 2e-6. The stretched members are
exact by construction and make the family exactly monotone in x.
"""

from __future__ import annotations

import numpy as np

from .. import _validate
from .base import Trajectory
from .pieces import PolynomialPieces

__all__ = ["TimeScaled"]


class TimeScaled(Trajectory):
    """``unit`` played ``factor`` (x) times slower: q(t) = unit(t / x) [rad], t [s].

    Attributes (besides those of :class:`Trajectory`): ``unit`` (the trajectory at x = 1) and
    ``factor`` x > 0. ``breakpoints`` and ``default_tail`` are those of ``unit`` times x; at
    rest where ``unit`` rests.
    """

    unit: Trajectory
    factor: float

    def __init__(self, unit: Trajectory, factor: float) -> None:
        factor = _validate.positive_number("factor", factor)
        super().__init__(unit.q_start, unit.q_goal, factor * float(unit.duration), unit.smoothness)
        self.unit, self.factor = unit, factor
        self._breakpoints = factor * np.asarray(unit.breakpoints, dtype=float)

    @property
    def breakpoints(self) -> np.ndarray:
        return self._breakpoints.copy()

    def _describe(self) -> list[str]:
        return [f"{type(self.unit).__name__} of {self.unit.duration:.4g} s x {self.factor:.4g}"]

    @property
    def default_tail(self) -> float:
        return self.factor * self.unit.default_tail

    @property
    def feature_width(self) -> float:
        return self.factor * float(getattr(self.unit, "feature_width", 0.0))

    def exact_pieces(self) -> PolynomialPieces | None:
        """The unit's pieces stretched: breakpoints x b, coefficients c_k x^-k (exact up to the
        rounding of the products), or None."""
        unit = self.unit.exact_pieces() if hasattr(self.unit, "exact_pieces") else None
        if unit is None:
            return None
        x = self.factor
        return PolynomialPieces(x * unit.breakpoints,
                                unit.coeffs * x ** -np.arange(unit.degree + 1.0)[None, :, None])

    def _rest_masks(self, t: np.ndarray, side: str) -> tuple[np.ndarray, np.ndarray]:
        none = np.zeros(t.shape, dtype=bool)
        return none, none  # the unit trajectory knows where it rests

    def _evaluate(self, t: np.ndarray, order: int, side: str) -> np.ndarray:
        u = t / self.factor
        # a breakpoint maps back onto the unit's breakpoint exactly (t / x may round off it)
        index = np.minimum(self._breakpoints.searchsorted(t), max(self._breakpoints.size - 1, 0))
        if self._breakpoints.size:
            on = self._breakpoints[index] == t
            u[on] = np.asarray(self.unit.breakpoints, dtype=float)[index[on]]
        scale = self.factor ** -np.arange(order + 1.0)
        out = self.unit.derivatives(u, order, side=side)  # a new array: scaled in place
        out *= scale[None, :, None]
        return out
