"""Input validation shared by the planner (clear messages)."""

from __future__ import annotations

from typing import Any

import numpy as np


MAX_SAMPLES = 2_000_000  # a check or export grid larger than this is refused (memory, time)


class InputError(ValueError):
    """Bad input to the planner: a value, shape or option that the caller has to change
    (the message names it).  Other exceptions from the planner are not the caller's fault."""


def joint_vector(name: str, value, num_joints: int | None = None) -> np.ndarray:
    """A finite 1-D float vector [rad], optionally of a given length."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise InputError(f"{name} must be a vector of joint values, got {value!r}") from error
    if array.ndim != 1 or array.size == 0:
        raise InputError(f"{name} must be a non-empty 1-D vector of joint values, "
                         f"got shape {array.shape}")
    if num_joints is not None and array.size != num_joints:
        raise InputError(f"{name} has {array.size} entries, expected {num_joints} (one per joint)")
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise InputError(f"{name}[{bad[0]}] = {array[bad[0]]} is not finite")
    return array


def positive_limit(name: str, value, num_joints: int) -> np.ndarray:
    """A scalar or per-joint limit, broadcast to (num_joints,), finite and > 0."""
    if value is None:
        raise InputError(f"{name} is required (scalar or one value per joint)")
    array = np.asarray(value, dtype=float)
    if array.ndim == 0:
        array = np.full(num_joints, float(array))
    array = joint_vector(name, array, num_joints)
    bad = np.flatnonzero(array <= 0)
    if bad.size:
        raise InputError(f"{name}[{bad[0]}] = {array[bad[0]]} must be positive")
    return array


def number(name: str, value: Any) -> float:
    """``value`` as a float; strings, booleans and None are refused (ValueError naming ``name``)."""
    if value is None or isinstance(value, (str, bytes, bool, np.bool_)):
        raise InputError(f"{name} must be a number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError) as error:
        raise InputError(f"{name} must be a number, got {value!r}") from error


def positive_number(name: str, value: Any, unit: str = "") -> float:
    """A finite number > 0."""
    x = number(name, value)
    if not (np.isfinite(x) and x > 0):
        raise InputError(f"{name} must be a positive finite number{unit and f' [{unit}]'}, got {value!r}")
    return x


def margin_fraction(value: Any) -> float:
    """The margin: a fraction in [0, 1) (0.1 allows 90 % of each motor/spring limit)."""
    x = number("margin", value)
    if not 0.0 <= x < 1.0:  # also refuses nan
        raise InputError(f"margin must be a fraction in [0, 1) (0.1 allows 90 % of each limit), "
                         f"got {value!r}")
    return x


def require_robot(robot: Any) -> None:
    if not all(hasattr(robot, a) for a in ("num_joints", "required_order", "joint_names")):
        raise InputError(f"robot must be an ElasticRobot (e.g. models.load('lbr2') or "
                         f"dynamics.ElasticRobot.from_file(path)), got {robot!r}")


def integer(name: str, value, minimum: int) -> int:
    """An integer >= minimum."""
    try:
        ok = not isinstance(value, bool) and int(value) == value and value >= minimum
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise InputError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def robot_velocity_limit(max_velocity, robot):
    """Link-side velocity limit: given, or robot.max_motor_velocity / robot.reduction."""
    if max_velocity is None and robot is not None:
        return np.asarray(robot.max_motor_velocity, float) / np.asarray(robot.reduction, float)
    return max_velocity
