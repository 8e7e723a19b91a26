"""The number rules of a library call's arguments, one function each, for every layer (the
planner's validators, ``planner._validate``, hand these on): a number, a positive finite number,
a finite number >= 0.

A value given in a file (robot YAML, a drive catalogue) is read by ``values.py`` instead, where
numeric text such as ``1e-4`` counts as a number. Each function returns the value as a float or
raises :class:`~dynamics.errors.InputError` naming the argument, the value and what was
expected. This module imports only numpy, the standard library and the error module: the
command line can use it without loading the dynamics.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .errors import InputError

__all__ = ["non_negative_number", "number", "positive_number"]


def number(name: str, value: Any) -> float:
    """``value`` as a float; strings, booleans and None are refused (naming ``name``)."""
    if value is None or isinstance(value, (str, bytes, bool, np.bool_)):
        raise InputError(f"{name} must be a number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError) as error:
        raise InputError(f"{name} must be a number, got {value!r}") from error


def positive_number(name: str, value: Any, unit: str = "") -> float:
    """A finite number > 0 (``unit`` is named in the message, e.g. "Hz")."""
    x = number(name, value)
    if not (math.isfinite(x) and x > 0):
        raise InputError(f"{name} must be a positive finite number{_unit(unit)}, got {value!r}")
    return x


def non_negative_number(name: str, value: Any, unit: str = "") -> float:
    """A finite number >= 0 (``unit`` is named in the message, e.g. "s")."""
    x = number(name, value)
    if not (math.isfinite(x) and x >= 0):
        raise InputError(f"{name} must be a finite number >= 0{_unit(unit)}, got {value!r}")
    return x


def _unit(unit: str) -> str:
    return f" [{unit}]" if unit else ""
