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

from typing import Sequence

import numpy as np

__all__ = ["column_precision"]



def _cell_precision(cell: str) -> tuple[int, int]:
    """(significant digits, finest decimal place) a number's text shows; (0, -400) for text
    that is no plain number."""
    text = cell.strip().lstrip("+-").lower()
    mantissa, _, exponent = text.partition("e")
    whole, _, fraction = mantissa.partition(".")
    if not (whole + fraction).isdigit() or (exponent and not exponent.lstrip("+-").isdigit()):
        return 0, -400
    return len((whole + fraction).lstrip("0")), len(fraction) - int(exponent or 0)


def _plain_precision(cells: list[str]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(significant digits, finest decimal place, plain) per cell, as :func:`_cell_precision`
    reads them, for the cells that are plain ASCII decimals ``[+-]digits[.digits]`` (``plain``:
    the others are left to it), all cells at once."""
    if not cells:
        return np.zeros(0, int), np.zeros(0, int), np.zeros(0, bool)
    text = np.array(cells, dtype=str)
    c = text.view(np.uint32).reshape(len(cells), -1) if text.itemsize else np.zeros((len(cells), 0), np.uint32)
    digit, point = (c >= 48) & (c <= 57), c == 46
    sign = (c == 43) | (c == 45)
    plain = np.all(digit | point | sign | (c == 0), axis=1) & (point.sum(axis=1) <= 1)
    plain &= ~sign[:, 1:].any(axis=1) & digit.any(axis=1)
    fraction = (digit & (np.cumsum(point, axis=1) > 0)).sum(axis=1)
    significant = (digit & (np.cumsum(digit & (c != 48), axis=1) > 0)).sum(axis=1)
    return significant, fraction, plain


def column_precision(cells: Sequence[str], values: np.ndarray) -> tuple[int, float]:
    """(significant digits d, rounding unit of the column) of text ``cells`` whose numbers
    are ``values``; (17, float precision) where no cell says more."""
    cells = list(cells)
    digits_of, finest_of, plain = _plain_precision(cells)
    found = [_cell_precision(cells[i]) for i in np.flatnonzero(~plain)]  # exponents, spaces, ...
    if plain.any():
        found.append((int(digits_of[plain].max()), int(finest_of[plain].max())))
    digits = max((d for d, _ in found), default=0)
    finest = max((f for _, f in found), default=-400)
    values = np.abs(np.asarray(values, dtype=float))
    top = float(values.max()) if values.size else 0.0
    if digits == 0 or top == 0.0:
        return 17, 2.2e-16 * top
    digits = min(digits, 17)
    unit = 10.0 ** (np.floor(np.log10(top)) - digits + 1)
    return digits, float(max(unit, 10.0 ** -finest, 1.1e-16 * top))


#: the grids a binary column is tested for (coarsest first): decimal places 10^-d and the
#: steps 2 pi / 2^b of b-bit encoders (a link-side reading of a motor encoder is finer still:
#: then the values show no grid and count as float precision)
DECIMAL_GRIDS = tuple(10.0 ** -d for d in range(0, 13))
ENCODER_GRIDS = tuple(2 * np.pi / 2.0 ** b for b in range(8, 33))
GRID_TOLERANCE = 1e-3  # a multiple of the step to this fraction of it
GRID_MIN_STEPS = 8     # distinct differences needed to claim a grid
GRID_SCREEN = 4096     # differences every grid is tried on first (the test of all decides)


def grid_quantum(values: np.ndarray) -> tuple[float, str] | None:
    """(u, description) of the coarsest grid -- a decimal place or an encoder step -- on which
    every value of ``values`` lies (up to a common offset: an encoder's zero), or None: every
    difference between distinct values is a whole multiple of u, to GRID_TOLERANCE of u plus
    the values' float rounding. Finer than the values' float precision is no grid."""
    x = np.asarray(values, dtype=float).ravel()
    if not np.all(x[1:] > x[:-1]):  # distinct and sorted already: np.unique's answer
        x = np.unique(x)
    if x.size <= GRID_MIN_STEPS:
        return None
    d = np.diff(x)
    rounding = 4.0 * np.spacing(np.abs(x).max())
    grids = sorted([(u, f"decimal grid {u:.0e}") for u in DECIMAL_GRIDS]
                   + [(u, f"encoder grid 2 pi / 2^{b}") for b, u in zip(range(8, 33), ENCODER_GRIDS)],
                   reverse=True)
    screen = d[::max(len(d) // GRID_SCREEN, 1)]  # a grid most differences miss fails here already
    for u, what in grids:
        if u <= 8.0 * rounding:
            break
        if _on_grid(screen, u, rounding) and _on_grid(d, u, rounding):
            return u, what
    return None


def _on_grid(d: np.ndarray, u: float, rounding: float) -> bool:
    """Every difference ``d`` a whole multiple (at least 1) of ``u`` (grid_quantum's test)."""
    r = d / u
    return bool(np.all(np.abs(r - np.round(r)) <= GRID_TOLERANCE + rounding / u) and np.all(np.round(r) >= 1))


def float32_quantum(values: np.ndarray, unit: float = 0.0) -> float | None:
    """The float32 spacing at the largest |value| when every value is a float32 (rounded to
    ``unit``, the print precision, for printed numbers), else None."""
    x = np.asarray(values, dtype=float).ravel()
    if not x.size:
        return None
    single = x.astype(np.float32).astype(float)
    spacing = float(np.spacing(np.float32(np.abs(x).max())))
    if unit >= 0.25 * spacing:  # printed coarser than float32: nothing to tell
        return None
    return spacing if np.all(np.abs(single - x) <= 0.5 * unit + 1e-300) else None
