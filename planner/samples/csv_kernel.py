"""A compiled reader of plain decimal CSV rows (numba, built ahead of time as the other kernel
files are: :mod:`dynamics.native`), exact where it answers.

:func:`parse_decimals` reads bytes of lines of ``columns`` comma-separated cells, each a plain
decimal ``[+-]digits[.digits][e[+-]digits]``, into float64 by Clinger's fast path: a decimal
m x 10^e with an integer m < 2^53 and |e| <= 22 is m times or divided by 10^|e|, both exact
doubles, so one IEEE operation rounds it correctly -- the same double as Python's ``float``
and numpy's ``loadtxt`` (correctly rounded parsers). Anything else -- more than 15-16
significant digits, a larger exponent, spaces, quotes, ``nan``, a blank or comment line, a
short row, a lone carriage return -- makes it answer None, and the caller parses the block as
before (:mod:`planner.samples.csv_table`, which names what is wrong). An hour of log at 1 kHz
(29 M cells) takes about 1 s instead of 8.
"""

from __future__ import annotations

import numpy as np

from dynamics.native import njit

__all__ = ["parse_decimals"]

_EXACT_POWERS = np.array([10.0 ** k for k in range(23)])  # 10^0..10^22: exact doubles
_LARGEST = 2 ** 53  # integers up to this are exact doubles


@njit(cache=True, nogil=True, error_model="numpy")
def _parse(buf, columns, powers, out):
    """Rows parsed into out (rows, columns), or -1 where the fast path does not apply."""
    n, i, row, rows = len(buf), 0, 0, out.shape[0]
    while i < n:
        if row >= rows:
            return -1
        for c in range(columns):
            negative = False
            if buf[i] == 45 or buf[i] == 43:  # '-' '+'
                negative = buf[i] == 45
                i += 1
            mantissa, digits, scale, seen = 0, 0, 0, False
            fraction = False
            while i < n:
                if buf[i] == 46 and not fraction:  # '.'
                    fraction = True
                    i += 1
                    continue
                if not 48 <= buf[i] <= 57:
                    break
                digit = buf[i] - 48
                if mantissa != 0 or digit != 0:  # leading zeros are not digits of m
                    digits += 1
                if digits > 18:  # m would pass 2^53 anyway
                    return -1
                mantissa = mantissa * 10 + digit
                scale -= 1 if fraction else 0
                seen = True
                i += 1
            if not seen:
                return -1
            if i < n and (buf[i] == 101 or buf[i] == 69):  # 'e' 'E'
                i += 1
                sign = 1
                if i < n and (buf[i] == 45 or buf[i] == 43):
                    sign = -1 if buf[i] == 45 else 1
                    i += 1
                exponent, any_digit = 0, False
                while i < n and 48 <= buf[i] <= 57:
                    exponent = exponent * 10 + (buf[i] - 48)
                    if exponent > 1000:
                        return -1
                    any_digit = True
                    i += 1
                if not any_digit:
                    return -1
                scale += sign * exponent
            if mantissa > _LARGEST or scale > 22 or scale < -22:
                if mantissa != 0:
                    return -1
                scale = 0
            value = float(mantissa)
            value = value * powers[scale] if scale >= 0 else value / powers[-scale]
            out[row, c] = -value if negative else value
            if c < columns - 1:  # a comma must follow
                if i >= n or buf[i] != 44:
                    return -1
                i += 1
        if i < n and buf[i] == 13:  # '\r\n'
            i += 1
            if i >= n or buf[i] != 10:
                return -1
        if i < n:
            if buf[i] != 10:
                return -1
            i += 1
        row += 1
    return row


def parse_decimals(text: str, rows: int, columns: int) -> np.ndarray | None:
    """(rows, columns) float64 of ``text``, ``rows`` lines of ``columns`` plain decimal cells
    each (module docstring), or None where the fast path does not apply to every cell."""
    try:
        buf = np.frombuffer(text.encode("ascii"), dtype=np.uint8)
    except UnicodeEncodeError:
        return None
    out = np.empty((rows, columns))
    return out if _parse(buf, columns, _EXACT_POWERS, out) == rows else None
