"""The print precision of logged numbers: how many significant digits a column of text shows.

A value printed with d significant digits (``f"{x:.{d}g}"``, a controller's ``%.6g``) carries
a rounding error uniform in +-half a unit of its last digit; a fixed-point column (``%.6f``)
one of its last decimal place. Per column: d = the most significant digits any cell shows
(trailing zeros are often dropped, so single cells understate it) and D = the finest decimal
place any cell shows; the rounding unit of a cell x is max(10^(floor(log10|x|) - d + 1),
10^-D), and the column's unit is the largest over its cells (the noise model of
:mod:`planner.limits.logs` uses it as the column's sigma = unit / sqrt(12)).
"""

from __future__ import annotations

import re
from typing import Sequence

import numpy as np

__all__ = ["column_precision"]

_NUMBER = re.compile(r"^[+-]?(\d*)(?:\.(\d*))?(?:[eE]([+-]?\d+))?$")


def column_precision(cells: Sequence[str], values: np.ndarray) -> tuple[int, float]:
    """(significant digits d, rounding unit of the column) of text ``cells`` whose numbers
    are ``values``; (17, float precision) where no cell says more."""
    digits, finest = 0, -400
    for cell in cells:
        match = _NUMBER.match(cell.strip())
        if not match:
            continue
        whole, fraction, exponent = match.group(1) or "", match.group(2) or "", int(match.group(3) or 0)
        mantissa = (whole + fraction).lstrip("0")
        digits = max(digits, len(mantissa))
        finest = max(finest, len(fraction) - exponent)
    values = np.abs(np.asarray(values, dtype=float))
    top = float(values.max()) if values.size else 0.0
    if digits == 0 or top == 0.0:
        return 17, 2.2e-16 * top
    digits = min(digits, 17)
    unit = 10.0 ** (np.floor(np.log10(top)) - digits + 1)
    return digits, float(max(unit, 10.0 ** -finest, 1.1e-16 * top))
