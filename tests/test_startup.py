"""A command that starts fast: limit-check's ``plan`` and ``check`` import only what they use,
and after the warm step (``python -m planner.warm``, run by ``make``) they run the kernels
compiled ahead of time (``dynamics/native.py``): numba is not imported, nothing is compiled, and
the output is the JIT kernels' to the last digit. No timing here: the start-up time is measured
in ``examples/benchmark_startup.py``."""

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
          "'scipy.stats', 'scipy.optimize', 'scipy.sparse', 'scipy.special', 'matplotlib', 'matplotlib.pyplot', 'numpy.f2py', "
          "'ruckig', 'numba') if type(sys.modules.get(m)).__name__ == 'module')))")  # imported, not a stand-in
NATIVE = ("import atexit\nfrom dynamics import native\n"
          "atexit.register(lambda: print('NATIVE', sorted(native.native_modules())))")


def modules_of(done: subprocess.CompletedProcess) -> str:
    assert done.returncode in (0, 1, 4), done.stderr
    return next(line for line in done.stdout.splitlines() if line.startswith("MODULES"))


def aot_built() -> bool:
    """Whether the warm step's AOT build of the kernel files is current (else the JIT kernels run)."""
    code = ("from dynamics import native\nfrom planner.warm import KERNELS\nimport importlib\n"
            "[importlib.import_module(module) for module in KERNELS]\n"
            "print(len(native.native_modules()) == len(KERNELS))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300)
    return done.stdout.strip() == "True"


@pytest.mark.slow
def test_check_of_a_log_loads_no_planner_library_no_scipy_interpolate_and_no_numba(tmp_path):
    if not aot_built():
        pytest.skip("no current AOT build of the kernels (python -m planner.warm): numba runs them")
    done = limit_check(["check", str(positions_log(tmp_path / "log.csv", 2.0)), "--robot", "iiwa14"], LOADED)
    assert modules_of(done) == "MODULES []"


@pytest.mark.slow
def test_plan_defers_matplotlib_scipy_interpolate_and_numba():
    """toppra and Ruckig load (every family is searched); matplotlib and pyplot, which toppra
    imports, scipy.interpolate (toppra's spline paths) and scipy.sparse (its ECOS wrapper),
    scipy.special (planner._special imports its ufuncs alone) and numpy.f2py stay stand-ins that
    never run; the kernels are the AOT ones."""
    if not aot_built():
        pytest.skip("no current AOT build of the kernels (python -m planner.warm): numba runs them")
    done = limit_check(PLAN, LOADED)
    assert modules_of(done) == "MODULES ['ruckig', 'toppra']"


def test_the_planners_special_functions_are_scipy_specials():
    """planner._special's functions (imported without the scipy.special package) are the very
    objects scipy.special gives."""
    import scipy.special

    from planner import _special
    for name in _special.__all__:
        assert getattr(_special, name) is getattr(scipy.special, name), name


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
def test_after_the_warm_step_plan_and_check_run_the_aot_kernels(tmp_path):
    """``python -m planner.warm`` (what make runs after the install) builds the kernels ahead of
    time: each command runs them (the kernel files it uses load their AOT extension), imports no
    numba and so compiles nothing (numba's JIT kernels stay warm in its cache for the fallback)."""
    warm = subprocess.run([sys.executable, "-m", "planner.warm"], capture_output=True, text=True, cwd=ROOT,
                          timeout=1800)
    assert warm.returncode == 0, warm.stderr
    if "AOT build failed" in warm.stderr or "no AOT build" in warm.stderr:
        pytest.skip(f"the AOT build is not possible here: {warm.stderr.strip()[-300:]}")
    uses = {"plan": ["dynamics.kernel", "planner.trajectories.kernels"],
            "check": ["dynamics.kernel", "planner.samples.csv_kernel", "planner.samples.jump_kernels",
                      "planner.samples.spline_kernels", "planner.trajectories.kernels"]}
    for argv in (PLAN, ["check", str(positions_log(tmp_path / "log.csv")), "--robot", "iiwa14"]):
        done = limit_check(argv, f"{LOADED}\n{NATIVE}")
        assert "'numba'" not in modules_of(done), f"limit-check {argv[0]} imported numba"
        native = next(line for line in done.stdout.splitlines() if line.startswith("NATIVE"))
        assert native == f"NATIVE {uses[argv[0]]}", done.stdout[-400:]


@pytest.mark.slow
def test_the_aot_kernels_print_what_the_jit_kernels_print(tmp_path):
    """The plan's printed lines and its export, and a check's report, with the AOT kernels and
    with numba's (``ELASTIC_MOTION_JIT=1``): identical to the last character."""
    if not aot_built():
        pytest.skip("no current AOT build of the kernels (python -m planner.warm)")
    log = str(positions_log(tmp_path / "log.csv", 3.0))
    outputs = {}
    for mode, env in (("aot", {}), ("jit", {"ELASTIC_MOTION_JIT": "1"})):
        export = tmp_path / f"{mode}.csv"
        plan = limit_check([*PLAN[:-1], "--export", str(export)], env=env)
        check = limit_check(["check", log, "--robot", "iiwa14"], env=env)
        assert plan.returncode in (0, 1, 4) and check.returncode in (0, 1, 4), plan.stderr + check.stderr
        outputs[mode] = (plan.stdout.replace(str(export), "EXPORT"), export.read_bytes(), check.stdout)
    assert outputs["aot"] == outputs["jit"]
