"""Warm numba's on-disk cache: ``python -m planner.warm`` runs limit-check's commands once on
small inputs, so that every compiled kernel they use is compiled and cached now (minutes on a
new checkout) and the first real command afterwards loads them from the cache (no compile).

numba caches a kernel beside its source file (``__pycache__/*.nbi``, ``*.nbc``; or under
``NUMBA_CACHE_DIR``), keyed by the source file's path, size and modification time: a fresh clone
or an edited kernel file starts cold. ``make .venv/.installed`` runs this step after the install,
and ``make demo``, ``make test`` and ``make benchmark`` run it again when a kernel file changed.
It runs, in one process (through :func:`planner.cli.main`, output discarded):

1. ``limit-check plan --robot iiwa14 --goal 1,1,1,1,1,1,1 --export ff.csv`` (every family:
   TOPP-RA, Ruckig, filtered step; the inverse-dynamics kernel);
2. ``limit-check check log.csv --robot iiwa14``, the export's positions at 9 digits (a log:
   the least-squares spline kernels, the jump tests).

Exit status 0 when both ran (whatever their verdict), else the failing command's status (2 bad
input, 3 an internal error).
"""

from __future__ import annotations

import contextlib
import io
import sys
import tempfile
from pathlib import Path

import numpy as np

from .cli import main as limit_check

__all__ = ["COMMANDS", "warm"]

#: the commands run, ``{export}`` and ``{log}`` standing for the files written on the way
COMMANDS = (
    ("plan", "--robot", "iiwa14", "--goal", "1,1,1,1,1,1,1", "--quiet", "--export", "{export}"),
    ("check", "{log}", "--robot", "iiwa14"),
)


def _positions_log(export: Path, log: Path) -> None:
    """The t and q_<joint> columns of an export, positions printed to 9 digits."""
    table = np.genfromtxt(export, delimiter=",", names=True)
    names = [name for name in table.dtype.names if name.startswith("q_") and not name.startswith("q_d")]
    header = "t," + ",".join(name[2:] for name in names)
    rows = np.column_stack([table["t"]] + [table[name] for name in names])
    np.savetxt(log, rows, delimiter=",", header=header, comments="", fmt="%.9g")


def warm() -> int:
    """Run :data:`COMMANDS` once (stdout discarded); 0 if each ran to a verdict (exit 0, 1, 4)."""
    with tempfile.TemporaryDirectory(prefix="limit-check-warm-") as folder:
        files = {"export": Path(folder) / "ff.csv", "log": Path(folder) / "log.csv"}
        for command in COMMANDS:
            if "{log}" in command:
                _positions_log(files["export"], files["log"])
            argv = [part.format(**files) for part in command]
            with contextlib.redirect_stdout(io.StringIO()):
                status = limit_check(argv)
            if status not in (0, 1, 4):
                print(f"planner.warm: limit-check {' '.join(argv)} exited {status}", file=sys.stderr)
                return status
    return 0


if __name__ == "__main__":
    sys.exit(warm())
