"""A payload or tool: a rigid body welded to a frame of the robot description.

``mass`` [kg] > 0; ``com`` (3,) [m], the centre of mass in the frame's coordinates; ``inertia``
(3, 3) [kg m^2] about the centre of mass, in the frame's axes (zero: a point mass); ``frame`` a
frame of the description (a link or a ``<frame>``).  ``description.weld_payload`` adds it to a
plant before the plant is finalized, so every consumer (the elastic model, Drake's plant, the rotor
plant, the limits and the planner) sees it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .values import excerpt, inertia_problem, number

__all__ = ["Payload", "make_payload"]


@dataclass(frozen=True)
class Payload:
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    frame: str

    def __repr__(self) -> str:
        return f"Payload({self.mass:g} kg at {self.frame}, com={self.com.tolist()})"


#: the largest payload mass [kg], distance of its centre of mass from its frame [m] and
#: principal moment [kg m^2]: beyond any tool or part a robot carries, well inside double
#: precision (a centre of mass at 1e300 m overflowed the check)
MAX_MASS, MAX_COM, MAX_INERTIA = 1e6, 1e3, 1e6


def make_payload(where: str, mass, com=(0.0, 0.0, 0.0), inertia=None, frame: str | None = None) -> Payload:
    """A validated payload; ``where`` starts every message (a file or ``with_payload``).  The
    frame name is checked by the robot, which knows its frames."""
    m = number(mass)
    if m is None or m <= 0:
        raise InputError(f"{where}: payload 'mass' must be a positive number [kg], got {excerpt(mass)}")
    if m > MAX_MASS:
        raise InputError(f"{where}: payload 'mass' {m:g} kg is more than the {MAX_MASS:g} kg accepted; "
                         f"give it in kg")
    c = [number(x) for x in com] if isinstance(com, (list, tuple, np.ndarray)) and len(com) == 3 else [None]
    if None in c:
        raise InputError(f"{where}: payload 'com' must be 3 finite numbers [m] in the frame, got {excerpt(com)}")
    if math.hypot(*c) > MAX_COM:
        raise InputError(f"{where}: payload 'com' {excerpt(com)} is {math.hypot(*c):.4g} m from its frame, "
                         f"more than the {MAX_COM:g} m accepted; give it in metres")
    if inertia is None:
        J = np.zeros((3, 3))
    else:
        rows = np.asarray(inertia, dtype=object)
        values = [number(x) for x in rows.ravel()] if rows.shape == (3, 3) else [None]
        if None in values:
            raise InputError(f"{where}: payload 'inertia' must be a 3x3 matrix of finite numbers [kg m^2] "
                             f"about the centre of mass, got {excerpt(inertia)}")
        J = np.array(values, dtype=float).reshape(3, 3)
        problem = inertia_problem(J)
        if problem:
            raise InputError(f"{where}: payload 'inertia' {problem}")
        J = (J + J.T) / 2
        if np.max(np.abs(J)) > MAX_INERTIA:
            raise InputError(f"{where}: payload 'inertia' has entries up to {np.max(np.abs(J)):.4g} kg m^2, "
                             f"more than the {MAX_INERTIA:g} accepted; give it in kg m^2")
    if frame is not None and not isinstance(frame, str):
        raise InputError(f"{where}: payload 'frame' must be a frame name, got {excerpt(frame)}")
    return Payload(mass=m, com=np.array(c, dtype=float), inertia=J, frame=frame)
