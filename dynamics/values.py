"""Reading numbers from robot files and arguments (shared by ``robot.py`` and ``payload.py``)."""

from __future__ import annotations

import math

__all__ = ["number"]


def number(value) -> float | None:
    """A finite float, or None.  Accepts numeric strings: YAML 1.1 reads ``1e-4`` (no dot) as text."""
    if isinstance(value, bool):
        return None
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None
