"""The toolkit's trajectories out, as pydrake ``Trajectory`` objects (``Trajectory.as_pydrake()``).

* piecewise-polynomial trajectories (Ruckig, logs' reconstructions, smoothed motions, other
  libraries' pieces, time stretches of these): a ``PiecewisePolynomial`` built from the exact
  local coefficients (one ``pydrake.polynomial.Polynomial`` per joint and piece, in the piece's
  local time, as Drake stores segments), breaks = the pieces' breakpoints: the same numbers,
  evaluated by Drake;
* every other trajectory (filtered steps, TOPP-RA compositions, ...): :class:`PydrakeTrajectory`,
  a Python subclass of ``pydrake.trajectories.Trajectory`` whose ``value``,
  ``EvalDerivative`` and ``MakeDerivative`` call the toolkit's exact derivatives.

Both are (N, 1) trajectories on [0, duration] [s], usable wherever Drake takes a Trajectory
(``TrajectorySource``, ...). Outside that span Drake's ``PiecewisePolynomial`` holds the end
values but extrapolates the end segments' derivatives; :class:`PydrakeTrajectory` rests there,
as the toolkit's protocol does.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["as_pydrake", "piecewise_polynomial"]


def piecewise_polynomial(pieces: Any) -> Any:
    """A pydrake ``PiecewisePolynomial`` of :class:`PolynomialPieces` (exact coefficients)."""
    from pydrake.polynomial import Polynomial
    from pydrake.trajectories import PiecewisePolynomial

    n = pieces.coeffs.shape[2]
    matrices = []
    for p in range(pieces.num_pieces):
        matrix = np.empty((n, 1), dtype=object)
        for j in range(n):
            matrix[j, 0] = Polynomial(np.ascontiguousarray(pieces.coeffs[p, :, j]))
        matrices.append(matrix)
    return PiecewisePolynomial(matrices, list(map(float, pieces.breakpoints)))


def _subclass() -> type:
    from pydrake.trajectories import Trajectory as DrakeBase

    class PydrakeTrajectory(DrakeBase):
        """A toolkit trajectory (derivative ``offset`` of it) as a pydrake Trajectory."""

        def __init__(self, trajectory: Any, offset: int = 0) -> None:
            DrakeBase.__init__(self)
            self.trajectory, self.offset = trajectory, int(offset)

        def _at(self, t: float, k: int) -> np.ndarray:
            order = self.offset + int(k)
            return self.trajectory.derivatives(np.array([float(t)]), order)[0, order][:, None]

        def do_rows(self) -> int:
            return int(self.trajectory.num_joints)

        def do_cols(self) -> int:
            return 1

        def do_start_time(self) -> float:
            return 0.0

        def do_end_time(self) -> float:
            return float(self.trajectory.duration)

        def do_value(self, t: float) -> np.ndarray:
            return self._at(t, 0)

        def do_has_derivative(self) -> bool:
            return True

        def DoEvalDerivative(self, t: float, derivative_order: int) -> np.ndarray:  # noqa: N802
            return self._at(t, derivative_order)

        def DoMakeDerivative(self, derivative_order: int) -> Any:  # noqa: N802
            return PydrakeTrajectory(self.trajectory, self.offset + int(derivative_order))

        def __deepcopy__(self, memo: dict) -> Any:  # what Drake's Clone() calls
            return PydrakeTrajectory(self.trajectory, self.offset)

        def __repr__(self) -> str:
            what = f"d^{self.offset}/dt^{self.offset} of " if self.offset else ""
            return f"PydrakeTrajectory({what}{self.trajectory!r})"

    return PydrakeTrajectory


_CLASS: list[type] = []


def as_pydrake(trajectory: Any) -> Any:
    """``trajectory`` as a pydrake Trajectory (module docstring)."""
    pieces = trajectory.exact_pieces() if hasattr(trajectory, "exact_pieces") else None
    if pieces is not None:
        return piecewise_polynomial(pieces)
    if not _CLASS:
        _CLASS.append(_subclass())
    return _CLASS[0](trajectory)
