"""The commands' output: rows as a table, CSV or JSON as they arrive (on the streams of
``planner.io.outputs.Outputs``, whose files appear only complete); the progress line on stderr
(:class:`Progress`)."""

from __future__ import annotations

import csv
import json
import sys
import time
from pathlib import Path
from typing import Any, Sequence, TextIO

from .rows import FIELDS, VERDICTS, Row

__all__ = ["CsvRows", "JsonRows", "Progress", "TableRows"]


def _cell(value: Any) -> str:
    return "" if value is None else repr(value) if isinstance(value, float) else str(value)


class CsvRows:
    """The rows as CSV (a header row of FIELDS), each written as it comes."""

    def __init__(self, stream: TextIO):
        self.writer = csv.writer(stream, lineterminator="\n")
        self.writer.writerow(FIELDS)
        self.stream = stream

    def row(self, row: Row) -> None:
        self.writer.writerow([_cell(getattr(row, f)) for f in FIELDS])
        self.stream.flush()

    def close(self) -> None:
        pass


class JsonRows:
    """A JSON array of row objects, one per line (written as the rows come)."""

    def __init__(self, stream: TextIO):
        self.stream, self.first = stream, True
        stream.write("[")

    def row(self, row: Row) -> None:
        self.stream.write(("\n" if self.first else ",\n") + json.dumps(row.to_dict()))
        self.stream.flush()
        self.first = False

    def close(self) -> None:
        self.stream.write("\n]\n" if not self.first else "]\n")
        self.stream.flush()


class TableRows:
    """The rows as a readable table, the file column as wide as the longest label."""

    def __init__(self, stream: TextIO, labels: Sequence[str]):
        self.stream = stream
        self.width = max([len("file")] + [len(s) for s in labels])
        head = f"{'file'.ljust(self.width)}  {'verdict':9}  {'binding':24}  {'headroom':>9}  {'duration':>10}  error"
        stream.write(head + "\n" + "-" * len(head) + "\n")
        stream.flush()

    def row(self, row: Row) -> None:
        headroom = "" if row.headroom_percent is None else f"{row.headroom_percent:.2f} %"
        duration = "" if row.duration is None else f"{row.duration:.4g} s"
        self.stream.write(f"{row.file.ljust(self.width)}  {row.verdict:9}  {row.binding:24}  "
                          f"{headroom:>9}  {duration:>10}  {row.error}".rstrip() + "\n")
        self.stream.flush()

    def close(self) -> None:
        pass


class Progress:
    """One progress line on stderr: redrawn in place on a terminal, else a line every
    ``interval`` seconds and one at the end."""

    def __init__(self, total: int, what: str, stream: TextIO | None = None, quiet: bool = False,
                 interval: float = 5.0):
        self.stream = stream or sys.stderr
        self.total, self.what, self.quiet, self.interval = total, what, quiet, interval
        self.counts = {v: 0 for v in VERDICTS}
        self.start = self.last = time.perf_counter()
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    @property
    def done(self) -> int:
        return sum(self.counts.values())

    def line(self) -> str:
        elapsed = time.perf_counter() - self.start
        parts = ", ".join(f"{n} {v}" for v, n in self.counts.items() if n)
        return (f"limit-check {self.what}: {self.done}/{self.total} checked"
                + (f" ({parts})" if parts else "") + f", {elapsed:.1f} s, "
                f"{self.done / elapsed if elapsed > 0 else 0.0:.2f} checks/s")

    def restart(self) -> None:
        """Start the clock (and draw the line) now: after the cluster is up."""
        self.start = self.last = time.perf_counter()
        self.update()

    def clear(self) -> None:
        if self.tty and not self.quiet:
            self.stream.write("\r\x1b[K")

    def update(self, verdict: str | None = None) -> None:
        if verdict is not None:
            self.counts[verdict] += 1
        if self.quiet:
            return
        now = time.perf_counter()
        if self.tty:
            self.stream.write("\r\x1b[K" + self.line())
            self.stream.flush()
        elif now - self.last >= self.interval:
            self.stream.write(self.line() + "\n")
            self.stream.flush()
            self.last = now

    def finish(self) -> None:
        if not self.quiet:
            self.stream.write(("\r\x1b[K" if self.tty else "") + self.line() + "\n")
            self.stream.flush()
