"""One evaluation of a trajectory: derivatives once, the elastic and the rigid model from them.

At a set of sample times the derivatives of q are computed once, to the order K =
robot.required_order the elastic model needs; the elastic inverse dynamics uses all of them and
the rigid model (theta = N q, rotor terms kept) the first three orders of the same array. Samples
are processed in chunks of CHUNK (bounded working memory). This is the planner's only loop over
``dynamics.inverse_dynamics``: the limit check, its peak refinement, the interpolation
uncertainty of sampled files and the feed-forward export all evaluate through it.

It is also where overflow stops: every derivative it evaluates and every signal it returns is
finite and at most MAX_VALUE in magnitude (in SI units), or an InputError names the
derivative or quantity, the joint, the time and the value. Beyond that a value is no physical
quantity but an overflow in waiting (the checks square and multiply the signals): a motion too
rough for the derivatives the robot needs, or a robot whose values are out of scale.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import numpy as np

from dynamics.errors import InputError
from dynamics.inverse import InverseDynamicsResult, inverse_dynamics

from .ranges import QUANTITIES

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["CHUNK", "Derivatives", "Evaluation", "MAX_VALUE", "evaluate", "rigid_model", "signals", "signals_of"]

CHUNK = 10_000  # samples per inverse-dynamics call (bounds the working memory)
#: the largest |value| evaluated [SI units]: a derivative of q [rad/s^k], a motor torque [Nm],
#: ... (the MAX_DERIVATIVE that trajectory files are held to; a square stays far from overflow)
MAX_VALUE = 1e100

#: (t [s], order) -> derivatives (len(t), order+1, N) [rad/s^k], e.g. ``trajectory.derivatives``
Derivatives = Callable[[np.ndarray, int], np.ndarray]


def signals_of(result: InverseDynamicsResult, q: np.ndarray) -> dict[str, np.ndarray]:
    """The limited quantities of one result as {quantity: (T, N)} (``ranges.QUANTITIES``)."""
    return {
        "motor_torque": np.asarray(result.tau),
        "motor_velocity": np.asarray(result.theta_dot),
        "spring_torque": np.asarray(result.u),
        "deflection": np.asarray(result.deflection),
        "position": q,
    }


@dataclass(frozen=True)
class Evaluation:
    """The dynamics at sample times ``t`` (T,) [s]: ``motion`` (T, 3, N) holds q, q_dot,
    q_ddot [rad, rad/s, rad/s^2]; ``elastic`` and ``rigid`` the inverse-dynamics results (None
    where that model was not asked for)."""

    t: np.ndarray
    motion: np.ndarray
    elastic: InverseDynamicsResult | None
    rigid: InverseDynamicsResult | None

    def __repr__(self) -> str:
        models = [m for m in ("elastic", "rigid") if getattr(self, m) is not None]
        return (f"Evaluation({len(self.t)} samples x {self.motion.shape[-1]} joints, "
                f"{' + '.join(models) or 'no model'})")

    def signals(self, model: str = "elastic") -> dict[str, np.ndarray]:
        """{quantity: (T, N)} of the ``"elastic"`` or ``"rigid"`` model."""
        return signals_of(getattr(self, model), self.motion[:, 0])


def _first_beyond(x: np.ndarray) -> tuple | None:
    """The index of the first entry of ``x`` that is not finite or beyond MAX_VALUE, or None
    (one pass over ``x`` when there is none)."""
    if np.max(np.abs(x), initial=0.0) <= MAX_VALUE:  # False for NaN too
        return None
    return tuple(int(i) for i in np.argwhere(~(np.abs(x) <= MAX_VALUE))[0])


def _require_bounded(robot: ElasticRobot, t: np.ndarray, qd: np.ndarray,
                     results: list[InverseDynamicsResult | None] = ()) -> None:
    """Refuse derivatives ``qd`` (T, K+1, N) at ``t`` or signals of ``results`` beyond
    MAX_VALUE (module docstring), naming the first."""
    where = _first_beyond(qd)
    if where is not None:
        k, d, j = where
        unit = "rad" if d == 0 else "rad/s" if d == 1 else f"rad/s^{d}"
        raise InputError(
            f"derivative {d} of q of joint {robot.joint_names[j]} is {qd[where]:.3g} {unit} at t = "
            f"{t[k]:.6g} s: beyond {MAX_VALUE:.0e}, where the elastic inverse dynamics overflows; robot "
            f"{robot.name} needs derivatives of q up to order {qd.shape[1] - 1}, and this motion (or "
            f"a log's reconstruction: too few samples or digits for that order) is too rough for them")
    for result in results:
        if result is None:
            continue
        for quantity, values in signals_of(result, qd[:, 0]).items():
            where = _first_beyond(values)
            if where is not None:
                unit, label = QUANTITIES[quantity]
                model = "rigid model's " if result.rigid else ""
                k, j = where
                raise InputError(
                    f"the {model}{label} of joint "
                    f"{robot.joint_names[j]} is {values[where]:.3g} {unit} at t = {t[k]:.6g} s: "
                    f"{'not finite' if not np.isfinite(values[where]) else f'beyond {MAX_VALUE:.0e}'} "
                    f"(an overflow, no physical value): is a value of robot {robot.name} (a stiffness, "
                    f"a mass, a payload) or of the motion far out of scale?")


def _join(parts: list[InverseDynamicsResult]) -> InverseDynamicsResult:
    if len(parts) == 1:
        return parts[0]
    joined = {f.name: np.concatenate([getattr(p, f.name) for p in parts])
              for f in dataclasses.fields(parts[0]) if f.name != "rigid"}
    return dataclasses.replace(parts[0], **joined)


def evaluate(robot: ElasticRobot, derivatives: Derivatives, t: np.ndarray, *,
             elastic: bool = True, rigid: bool = False) -> Evaluation:
    """Evaluate ``derivatives`` at ``t`` once (order K if ``elastic``, else 2) and run the
    elastic and/or the rigid model on that array, CHUNK samples at a time."""
    t = np.asarray(t, dtype=float)
    order = robot.required_order if elastic else 2
    motion, elastic_parts, rigid_parts = [], [], []
    for start in range(0, max(len(t), 1), CHUNK):
        qd = derivatives(t[start:start + CHUNK], order)
        _require_bounded(robot, t[start:start + CHUNK], qd)
        motion.append(qd[:, :3])
        parts = [inverse_dynamics(robot.model, qd) if elastic else None,
                 inverse_dynamics(robot.model, qd[:, :3], rigid=True) if rigid else None]
        _require_bounded(robot, t[start:start + CHUNK], qd[:, :1], parts)
        if elastic:
            elastic_parts.append(parts[0])
        if rigid:
            rigid_parts.append(parts[1])
    return Evaluation(t, np.concatenate(motion), _join(elastic_parts) if elastic else None,
                      _join(rigid_parts) if rigid else None)


def _given(qd: np.ndarray) -> Derivatives:
    """Derivative samples as a :data:`Derivatives` source over their indices."""
    return lambda index, order: qd[index.astype(int), :order + 1]


def rigid_model(robot: ElasticRobot, motion: np.ndarray) -> InverseDynamicsResult:
    """The rigid model on given q, q_dot, q_ddot samples ``motion`` (T, 3, N) (the rigid
    column of a report whose elastic part was computed without it)."""
    return evaluate(robot, _given(motion), np.arange(len(motion)), elastic=False, rigid=True).rigid


def signals(robot: ElasticRobot, qd: np.ndarray, *, rigid: bool = False) -> dict[str, np.ndarray]:
    """The inverse dynamics of the derivative samples ``qd`` (T, K+1, N) as {quantity: (T, N)}."""
    qd = np.asarray(qd, dtype=float)
    return evaluate(robot, _given(qd), np.arange(len(qd)), elastic=not rigid,
                    rigid=rigid).signals("rigid" if rigid else "elastic")
