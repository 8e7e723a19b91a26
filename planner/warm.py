"""Warm the compiled kernels: ``python -m planner.warm`` runs limit-check's commands once on
small inputs with numba's JIT kernels, so that every kernel they use is compiled and cached now
(minutes on a new checkout), then compiles those kernels ahead of time
(:func:`dynamics.native.build`: a C extension per kernel file, built with gcc, another minute or
two): the first real command afterwards imports no numba and compiles nothing.

numba caches a kernel beside its source file (``__pycache__/*.nbi``, ``*.nbc``; or under
``NUMBA_CACHE_DIR``), keyed by the source file's path, size and modification time: a fresh clone
or an edited kernel file starts cold. ``make .venv/.installed`` runs this step after the install,
and ``make demo``, ``make test`` and ``make benchmark`` run it again when a kernel file changed.
It runs, in one process (through :func:`planner.cli.main`, output discarded):

1. ``limit-check plan --robot iiwa14 --goal 1,1,1,1,1,1,1 --export ff.csv`` (every family:
   TOPP-RA, Ruckig, filtered step; the inverse-dynamics kernel);
2. ``limit-check check log.csv --robot iiwa14``, the export's positions at 9 digits (a log:
   the least-squares spline kernels, the jump tests).

Then every bundled robot is loaded once, which stores it in the robot model cache
(``dynamics/robot_cache.py``: a later command builds it without importing Drake), and the AOT
build of the kernel files the commands used (:data:`KERNELS`); a failed build
(no C compiler, a numba without ``numba.pycc``) is reported on stderr and leaves the JIT kernels
in use. Exit status 0 when both commands ran (whatever their verdict), else the failing
command's status (2 bad input, 3 an internal error).
"""

from __future__ import annotations

import contextlib
import io
import sys
import tempfile
from pathlib import Path

import numpy as np

import models
from dynamics import native

from .cli import main as limit_check

__all__ = ["COMMANDS", "KERNELS", "warm"]

#: the kernel files (modules) the commands use, compiled ahead of time after the commands ran
KERNELS = ("dynamics.kernel", "planner.trajectories.kernels", "planner.samples.spline_kernels",
           "planner.samples.jump_kernels", "planner.samples.csv_kernel")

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


def warm(build: bool = True) -> int:
    """Run :data:`COMMANDS` once with the JIT kernels (stdout discarded), load every bundled
    robot (the robot model cache), then (``build``) build
    :data:`KERNELS` ahead of time; 0 if each command ran to a verdict (exit 0, 1, 4)."""
    native.use_jit()  # the kernel files are imported by the commands: numba's kernels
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
    for name in models.names():  # into the robot model cache
        models.load(name)
    if build:
        for line in native.build(tuple(module for module in KERNELS if module in sys.modules)):
            print(f"planner.warm: {line}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(warm())
