"""The planner's argument validators, shared by every layer of it: numbers, joint vectors,
waypoints and the robot argument of a library call, and the budgets that more than one layer
holds a value to.

The number rules (``number``, ``positive_number``, ``non_negative_number``) are the lower layer's,
:mod:`dynamics.arguments`, handed on here. Each function returns the value in the form the code
uses (a float array, a float, an int) or raises :class:`dynamics.errors.InputError` (a ``ValueError``) whose message names the argument
and says what was expected. Text (command-line options, CSV cells) is a number when
:func:`parse_number` reads it, here once, so that "a number" means the same everywhere. The
budgets: no grid of more than ``MAX_SAMPLES`` samples is evaluated (memory and time), no joint
position beyond ``MAX_POSITION`` and no time span beyond ``MAX_TIME`` is accepted.

The rules with one owner live beside it: input files and NPZ headers in
:mod:`planner.samples.input_files`, time stamps and file values in
:mod:`planner.samples.sampled`, joint ranges in :mod:`planner.limits.ranges`, command-line
vectors in :mod:`planner._commandline`, drive values (robot YAML, catalogues) in
:mod:`dynamics.values`.

This module imports only numpy, the standard library and the error module: the command line can
use it without loading the dynamics.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from dynamics.arguments import non_negative_number, number, positive_number
from dynamics.errors import InputError, UnknownNameError, unknown_name

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["InputError", "MAX_LOG_SAMPLES", "MAX_POSITION", "MAX_SAMPLES", "MAX_TIME", "UnknownNameError",
           "integer", "is_number", "joint_positions", "joint_vector", "margin_fraction", "max_rate",
           "non_negative_number", "number", "parse_number", "positive_limit", "positive_number",
           "require_robot", "require_sample_budget", "unknown_name", "waypoints"]

MAX_SAMPLES = 2_000_000  # a check or export grid larger than this is refused (memory, time)
#: a log (samples with fewer derivatives than the robot needs) may have twice as many: its check
#: streams them (the grid is the log's own samples) instead of holding every result
MAX_LOG_SAMPLES = 2 * MAX_SAMPLES
#: the largest |joint position| [rad] accepted anywhere (about 16,000 turns): beyond it a value
#: is a unit error (degrees, encoder counts) or corrupt, and double precision leaves less than
#: 1e-11 rad for the motion
MAX_POSITION = 1e5
#: the longest time span [s] of a motion: a trajectory file's stamps, a TOPP-RA duration (116 days)
MAX_TIME = 1e7


# ---------------------------------------------------------------------------------------
# numbers


def margin_fraction(value: Any) -> float:
    """The margin: a fraction in [0, 1) (0.1 allows 90 % of each motor/spring limit)."""
    x = number("margin", value)
    if not 0.0 <= x < 1.0:  # also refuses nan
        raise InputError(f"margin must be a fraction in [0, 1) (0.1 allows 90 % of each limit), "
                         f"got {value!r}")
    return x


def integer(name: str, value: Any, minimum: int) -> int:
    """An integer >= minimum (an integral float is accepted, a bool or a string is not)."""
    try:
        ok = not isinstance(value, (bool, str)) and int(value) == value and value >= minimum
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise InputError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def parse_number(name: str, text: str) -> float:
    """The number written in ``text`` (a command-line option or a CSV cell); nan and inf are
    numbers here, the caller decides whether they are allowed."""
    try:
        return float(text)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {text!r}") from None


def is_number(text: str) -> bool:
    """Whether ``text`` is a number for :func:`parse_number`."""
    try:
        parse_number("text", text)
    except InputError:
        return False
    return True


# ---------------------------------------------------------------------------------------
# joint vectors and waypoints [rad]


def joint_vector(name: str, value: Any, num_joints: int | None = None) -> np.ndarray:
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


def joint_positions(name: str, value: Any, num_joints: int | None = None) -> np.ndarray:
    """A :func:`joint_vector` of joint positions [rad]: also |q| <= MAX_POSITION."""
    array = joint_vector(name, value, num_joints)
    _require_positions(name, array)
    return array


def _require_positions(name: str, array: np.ndarray) -> None:
    big = np.argwhere(np.abs(array) > MAX_POSITION)
    if big.size:
        index = tuple(int(i) for i in big[0])
        label = f"{name}[{']['.join(str(i) for i in index)}]"
        raise InputError(f"{label} = {array[index]:.6g} rad is beyond the {MAX_POSITION:.0e} rad "
                         f"(about {MAX_POSITION / (2 * np.pi):,.0f} turns) a joint position may "
                         f"have: is it in degrees, encoder counts or another unit?")


def waypoints(value: Any, num_joints: int | None = None, *, minimum: int = 2,
              name: str = "waypoints", joint_names: Sequence[str] | None = None) -> np.ndarray:
    """Joint positions (M, N) [rad], one row per waypoint, M >= ``minimum``, all finite.

    ``num_joints``: the N required (None: any N >= 1); ``joint_names`` name the columns in the
    message about a non-finite value.
    """
    shape = f"(M, {num_joints})" if num_joints is not None else "(M, N)"
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise InputError(f"{name} must be an {shape} array of joint positions [rad], one row per "
                         f"waypoint, not ragged or non-numeric input; got {value!r:.200}") from error
    if array.ndim != 2 or array.shape[1] < 1 or (num_joints is not None and array.shape[1] != num_joints):
        raise InputError(f"{name} must be an {shape} array of joint positions [rad], i.e. a 2-D "
                         f"array (waypoints x joints), one row per waypoint; got shape {array.shape}")
    if array.shape[0] < minimum:
        raise InputError(f"need at least {minimum} waypoints with at least one joint, got shape "
                         f"{array.shape}")
    bad = np.argwhere(~np.isfinite(array))
    if bad.size:
        (i, j), v = bad[0], array[tuple(bad[0])]
        joint = joint_names[j] if joint_names is not None else j + 1
        raise InputError(f"{name}[{i}][{j}] = {v} is not finite (waypoint {i + 1}, joint {joint} "
                         f"is {v}); waypoints must be finite")
    _require_positions(name, array)
    return array


def positive_limit(name: str, value: Any, num_joints: int) -> np.ndarray:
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


# ---------------------------------------------------------------------------------------
# robots and sample budgets


def require_robot(robot: Any) -> None:
    """``robot`` must look like an ``ElasticRobot`` (joints, names, required order)."""
    if not all(hasattr(robot, a) for a in ("num_joints", "required_order", "joint_names")):
        raise InputError(f"robot must be an ElasticRobot (e.g. models.load('lbr2') or "
                         f"dynamics.ElasticRobot.from_file(path)), got {robot!r}")


def max_rate(span: float) -> float:
    """The highest rate [Hz] whose grid over ``span`` [s] stays within MAX_SAMPLES."""
    return MAX_SAMPLES / max(span, 1e-300)


def require_sample_budget(samples: float, grid: str, remedy: str) -> None:
    """Refuse a grid of more than MAX_SAMPLES samples: ``grid`` says which grid ("rate=1e+09
    Hz over 2.4 s"), ``remedy`` what to change."""
    if samples > MAX_SAMPLES:
        raise InputError(f"{grid} gives {samples:.3g} samples, more than the {MAX_SAMPLES:,} "
                         f"allowed: {remedy}")
