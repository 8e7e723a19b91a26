"""A CSV table of numbers read in bounded memory: the header, the values, a sample of the text.

The file is read in blocks of BLOCK_LINES lines; each block is parsed into its part of the float
array (the whole table is held once, as float64: 8 bytes a cell, about the size of the text):
plain decimals by a compiled reader that gives the same correctly rounded doubles
(:mod:`planner.samples.csv_kernel`), else by numpy's C reader, and only a block that numpy
refuses -- quoted cells, a bad cell, a short row -- goes through the ``csv`` module, which
names the line and column of what is wrong. Blank lines and lines starting with '#' are skipped, a UTF-8 byte-order mark is fine.

No line may be longer than MAX_LINE_CHARS (1 Mi characters, some 50,000 columns): the cells of a
line are Python strings, about 19 times the line's size in memory (a 17 MB header row cost
320 MB); a header row is read at most that far.

The print precision (:mod:`planner.samples.precision`) is read from the text of the first
PRECISION_LINES rows and of every SAMPLE_EVERY-th row after them (the most digits any cell
shows: with 500 rows the chance that every one of them ends in a dropped trailing zero is nil).
"""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

from .._validate import InputError, is_number

__all__ = ["BLOCK_LINES", "MAX_LINE_CHARS", "SAMPLE_EVERY", "read_table"]

BLOCK_LINES = 100_000
PRECISION_LINES = 500
SAMPLE_EVERY = 50
MAX_LINE_CHARS = 1024**2
READ_CHARS = 4 * 1024**2  # characters read from the file at a time


def _long_line(path: Path, number: int) -> InputError:
    return InputError(f"{path}: line {number} is longer than {MAX_LINE_CHARS:,} characters; a row of "
                      f"a trajectory file is a few hundred (is it a CSV file, with line breaks?)")


def _cells(line: str) -> list[str]:
    if '"' not in line:  # no quoting: the csv module would split it the same way
        return [c.strip() for c in line.rstrip("\r\n").split(",")]
    return [c.strip() for c in next(csv.reader([line]))]


def _sample(lines: list[str], first: bool) -> list[str]:
    """The lines of a block the precision is read from."""
    start = PRECISION_LINES if first else 0
    return lines[:start] + lines[start::SAMPLE_EVERY]


def _slow_block(path: Path, lines: list[str], first_line: int, header: list[str]) -> np.ndarray:
    """The block through the csv module: blank and comment lines dropped, a bad row or cell
    named by its line (``first_line`` is the file line of lines[0]) and column."""
    rows = []
    for offset, line in enumerate(lines):
        cells = _cells(line) if line.strip() else []
        if not any(cells) or cells[0].startswith("#"):
            continue
        n = first_line + offset
        if len(cells) != len(header):
            raise InputError(f"{path}: line {n} has {len(cells)} fields, the header {len(header)}")
        for c, cell in enumerate(cells):
            if not is_number(cell):
                raise InputError(f"{path}: line {n}, column '{header[c]}': {cell!r} is not a number")
        rows.append([float(c) for c in cells])
    return np.array(rows, dtype=float).reshape(len(rows), len(header))


def _block(path: Path, lines: list[str], first_line: int, header: list[str]) -> np.ndarray:
    text = "".join(lines)
    if "\x00" in text:
        raise InputError(f"{path}: not a text CSV file (it contains NUL bytes)")
    if '"' not in text and "'" not in text:
        from .csv_kernel import parse_decimals  # numba: loaded with the first table read

        values = parse_decimals(text, len(lines), len(header))  # the doubles loadtxt gives, 8x faster
        if values is not None:
            return values
        try:
            values = np.loadtxt(io.StringIO(text), delimiter=",", comments="#", ndmin=2, dtype=float)
            if values.size == 0:
                return np.empty((0, len(header)))
            if values.shape[1] == len(header):
                return values
        except ValueError:
            pass
    return _slow_block(path, lines, first_line, header)


def _lines(handle) -> Iterator[list[str]]:
    """The remaining lines of text file ``handle`` (opened with newline=""), READ_CHARS at a
    time, split as iterating the file splits them (at '\\n', '\\r\\n' or '\\r', ends kept;
    split in C: a Python step per line cost a third of an hour-long log's reading)."""
    rest = ""
    while True:
        chunk = handle.read(READ_CHARS)
        if not chunk:
            break
        text = rest + chunk
        cut = text.rfind("\n") + 1 or text.rfind("\r", 0, len(text) - 1) + 1  # a '\r' last may precede '\n'
        if cut == 0 and len(text) <= MAX_LINE_CHARS:
            rest = text
            continue
        cut = cut or len(text)  # a line longer than the bound: read_table refuses it
        text, rest = text[:cut], text[cut:]
        yield io.StringIO(text, newline="").readlines()
    if rest:
        yield io.StringIO(rest, newline="").readlines()


def read_table(path: Path, check_header: Callable[[list[str]], None] | None = None
               ) -> tuple[list[str], np.ndarray, list[list[str]]]:
    """(header cells, values (T, C), the text cells of the rows the precision is read from);
    ``check_header(header)`` runs before the rows are parsed (it raises on a bad header)."""
    try:
        handle = path.open(newline="", encoding="utf-8-sig")
        with handle:
            header, line_number = None, 0
            for line in iter(lambda: handle.readline(MAX_LINE_CHARS + 1), ""):  # at most the bound
                line_number += 1
                if len(line) > MAX_LINE_CHARS:
                    raise _long_line(path, line_number)
                if "\x00" in line:
                    raise InputError(f"{path}: not a text CSV file (it contains NUL bytes)")
                cells = _cells(line) if line.strip() else []
                if any(cells) and not cells[0].startswith("#"):
                    header = cells
                    break
            if header is None:
                raise InputError(f"{path}: empty file")
            if check_header is not None:
                check_header(header)
            blocks, samples, lines, first = [], [], [], line_number + 1
            for part in _lines(handle):
                longest = max(map(len, part))
                if longest > MAX_LINE_CHARS:
                    raise _long_line(path, first + len(lines) + [len(x) for x in part].index(longest))
                lines += part
                while len(lines) >= BLOCK_LINES:
                    block, lines = lines[:BLOCK_LINES], lines[BLOCK_LINES:]
                    blocks.append(_block(path, block, first, header))
                    samples.append(_sample(block, not samples))
                    first += BLOCK_LINES
            if lines:
                blocks.append(_block(path, lines, first, header))
                samples.append(_sample(lines, not samples))
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text CSV file (binary, or not UTF-8)") from None
    values = np.concatenate(blocks) if blocks else np.empty((0, len(header)))
    del blocks
    text = [_cells(x) for part in samples for x in part if x.strip()]
    text = [c for c in text if any(c) and not c[0].startswith("#") and len(c) == len(header)]
    return header, values, text
