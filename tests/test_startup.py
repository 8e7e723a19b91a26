"""A command that starts fast: limit-check's ``plan`` and ``check`` import only what they use,
and after the warm step (``python -m planner.warm``, run by ``make``) they compile no numba kernel.
No timing here: the start-up time is measured in ``examples/benchmark_startup.py``."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
ENTRY = "import sys; from planner.cli import main; sys.exit(main())"
PLAN = ["plan", "--robot", "iiwa14", "--goal", "1,1,1,1,1,1,1", "--quiet"]
JOINTS = [f"iiwa_joint_{k}" for k in range(1, 8)]


def positions_log(path: Path, seconds: float = 10.0) -> Path:
    """A positions-only iiwa14 log at 1 kHz: slow sines (0.2 Hz, 0.3 rad), 9 digits."""
    t = np.arange(int(seconds * 1000) + 1) / 1000.0
    q = 0.3 * np.sin(2 * np.pi * 0.2 * t[:, None] + np.arange(7)[None, :])
    np.savetxt(path, np.column_stack([t, q]), delimiter=",", header="t," + ",".join(JOINTS),
               comments="", fmt="%.9g")
    return path


def limit_check(argv: list[str], prelude: str = "", env: dict | None = None) -> subprocess.CompletedProcess:
    """limit-check in a new process (``prelude``: Python run before it; ``env`` added)."""
    code = f"{prelude}\n{ENTRY}" if prelude else ENTRY
    return subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True,
                          cwd=ROOT, env={**os.environ, **(env or {})}, timeout=900)


LOADED = ("import atexit, sys\n"
          "atexit.register(lambda: print('MODULES', sorted(m for m in ('toppra', 'scipy.interpolate', "
          "'scipy.stats', 'scipy.optimize', 'matplotlib', 'matplotlib.pyplot', 'numpy.f2py', 'ruckig') "
          "if type(sys.modules.get(m)).__name__ == 'module')))")  # imported, and not a deferred stand-in


def modules_of(done: subprocess.CompletedProcess) -> str:
    assert done.returncode in (0, 1, 4), done.stderr
    return next(line for line in done.stdout.splitlines() if line.startswith("MODULES"))


@pytest.mark.slow
def test_check_of_a_log_loads_no_planner_library_and_no_scipy_interpolate(tmp_path):
    done = limit_check(["check", str(positions_log(tmp_path / "log.csv", 2.0)), "--robot", "iiwa14"], LOADED)
    assert modules_of(done) == "MODULES []"


@pytest.mark.slow
def test_plan_defers_matplotlib_that_toppra_imports():
    """toppra and Ruckig load (every family is searched); matplotlib and pyplot, which toppra
    imports, and numpy.f2py, which scipy imports, stay stand-ins that never run."""
    done = limit_check(PLAN, LOADED)
    assert modules_of(done) == "MODULES ['ruckig', 'scipy.interpolate', 'scipy.optimize', 'toppra']"


def test_a_deferred_module_runs_in_place_on_first_use():
    """The stand-in becomes the module (one object, as an import would give); its package too."""
    code = ("import sys\nfrom dynamics._lazy import defer_import\ndefer_import('email.mime.text')\n"
            "stand_in, parent = sys.modules['email.mime.text'], sys.modules['email.mime']\n"
            "import email.mime.text as text\nassert text is stand_in\n"
            "assert type(text).__name__ == '_Deferred' and type(parent).__name__ == '_Deferred'\n"
            "from email.mime.base import MIMEBase\n"
            "assert issubclass(text.MIMEText, MIMEBase)\nassert sys.modules['email.mime.text'] is stand_in\n"
            "assert type(text).__name__ == 'module' and parent.base.MIMEBase is MIMEBase\n"
            "print(text.MIMEText('x')['Content-Type'])")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert done.stdout.strip() == 'text/plain; charset="us-ascii"', done.stderr


@pytest.mark.slow
def test_after_the_warm_step_plan_and_check_compile_nothing(tmp_path):
    """``python -m planner.warm`` (what make runs after the install) leaves numba's cache warm
    for the two commands: each loads its kernels from the cache and compiles none."""
    warm = subprocess.run([sys.executable, "-m", "planner.warm"], capture_output=True, text=True, cwd=ROOT,
                          timeout=1800)
    assert warm.returncode == 0, warm.stderr
    for argv in (PLAN, ["check", str(positions_log(tmp_path / "log.csv")), "--robot", "iiwa14"]):
        done = limit_check(argv, env={"NUMBA_DEBUG_CACHE": "1"})
        assert done.returncode in (0, 1, 4), done.stderr
        assert done.stdout.count("[cache] data saved") == 0, f"limit-check {argv[0]} compiled a kernel"
        assert done.stdout.count("[cache] data loaded") >= 3, done.stdout[:400]
