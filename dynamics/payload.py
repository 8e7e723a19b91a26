"""A payload or tool: a rigid body welded to a frame of the robot description.

``mass`` [kg] > 0; ``com`` (3,) [m], the centre of mass in the frame's coordinates; ``inertia``
(3, 3) [kg m^2] about the centre of mass, in the frame's axes (zero: a point mass); ``frame`` a
frame of the description (a link or a ``<frame>``).  ``description.weld_payload`` adds it to a
plant before the plant is finalized, so every consumer (the elastic model, Drake's plant, the rotor
plant, the limits and the planner) sees it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .values import number

__all__ = ["Payload", "make_payload"]


@dataclass(frozen=True)
class Payload:
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    frame: str

    def __repr__(self) -> str:
        return f"Payload({self.mass:g} kg at {self.frame}, com={self.com.tolist()})"


def make_payload(where: str, mass, com=(0.0, 0.0, 0.0), inertia=None, frame: str | None = None) -> Payload:
    """A validated payload; ``where`` starts every message (a file or ``with_payload``).  The
    frame name is checked by the robot, which knows its frames."""
    m = number(mass)
    if m is None or m <= 0:
        raise InputError(f"{where}: payload 'mass' must be a positive number [kg], got {mass!r}")
    c = [number(x) for x in com] if isinstance(com, (list, tuple, np.ndarray)) and len(com) == 3 else [None]
    if None in c:
        raise InputError(f"{where}: payload 'com' must be 3 finite numbers [m] in the frame, got {com!r}")
    if inertia is None:
        J = np.zeros((3, 3))
    else:
        rows = np.asarray(inertia, dtype=object)
        values = [number(x) for x in rows.ravel()] if rows.shape == (3, 3) else [None]
        if None in values:
            raise InputError(f"{where}: payload 'inertia' must be a 3x3 matrix of finite numbers [kg m^2] "
                             f"about the centre of mass, got {inertia!r}")
        J = np.array(values, dtype=float).reshape(3, 3)
        scale = max(float(np.max(np.abs(J))), 1e-300)
        if np.max(np.abs(J - J.T)) > 1e-9 * scale:
            raise InputError(f"{where}: payload 'inertia' must be symmetric, got {J.tolist()}")
        J = (J + J.T) / 2
        moments = np.linalg.eigvalsh(J)
        tol = 1e-9 * scale
        if moments[0] < -tol:
            raise InputError(f"{where}: payload 'inertia' must be positive semidefinite; its principal "
                             f"moments are {moments.tolist()}")
        a, b, c3 = moments
        if a + b < c3 - tol:
            raise InputError(f"{where}: payload 'inertia' violates the triangle inequality (principal "
                             f"moments {moments.tolist()}: the two smaller must add up to at least the largest)")
    if frame is not None and not isinstance(frame, str):
        raise InputError(f"{where}: payload 'frame' must be a frame name, got {frame!r}")
    return Payload(mass=m, com=np.array(c, dtype=float), inertia=J, frame=frame)
