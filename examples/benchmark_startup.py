"""Benchmark: how fast ``limit-check`` answers in a new process (imports, numba's cache, the work).

    .venv/bin/python examples/benchmark_startup.py [--repeat 7] [--base DIR]

Two commands, each run ``--repeat`` times in fresh processes (``python -c "from planner.cli
import main; main()"``, what the ``limit-check`` script runs), interleaved round by round so that
they share the machine's load of the moment (target: each <= 1.0 s wall median on 2 cores):

* ``plan``:  ``limit-check plan --robot iiwa14 --goal 1,1,1,1,1,1,1 --quiet`` (every family:
  TOPP-RA, Ruckig, filtered step);
* ``check``: ``limit-check check ten_seconds.csv --robot iiwa14``, the 10 s, 1 kHz, positions-only
  iiwa14 log of ``examples/benchmark_logs.py``.

Per command: median and min of the wall time and of the process's CPU time (user + system:
less sensitive to the load of other processes than the wall time), then one more run of each
with ``python -X importtime`` and ``NUMBA_DEBUG_CACHE=1``: the import time per top-level package
(self times summed), the kernel files that ran their ahead-of-time build (``dynamics/native.py``,
made by the warm step ``python -m planner.warm``), the numba kernels loaded from the cache and
the ones compiled (both 0 when every kernel used is an AOT one), and whether Drake was imported
(not by a ``check`` whose robot the robot model cache holds: the warm step fills it). ``--base DIR`` also runs another checkout of the package
(e.g. ``git worktree add /tmp/base main``) in the same rounds, with ``PYTHONPATH=DIR``, for an
old-vs-new comparison under the same load.
"""

from __future__ import annotations

import argparse
import collections
import os
import re
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "examples"))
from benchmark_logs import FOLDER, write_log  # noqa: E402  (the same 10 s log)

ENTRY = "import sys; from planner.cli import main; sys.exit(main())"
GROUPS = ("numpy", "scipy", "matplotlib", "numba", "llvmlite", "pydrake", "toppra", "ruckig", "yaml",
          "dynamics", "models", "planner")


def commands(log: Path) -> dict[str, list[str]]:
    return {"plan": ["plan", "--robot", "iiwa14", "--goal", "1,1,1,1,1,1,1", "--quiet"],
            "check": ["check", str(log), "--robot", "iiwa14"]}


def run(argv: list[str], source: Path | None, *flags: str, env: dict | None = None,
        prelude: str = "") -> tuple[float, float, str]:
    """One fresh process (``prelude``: Python run before the command): (wall [s], CPU user +
    system [s], stderr + stdout)."""
    env = {**os.environ, **(env or {})}
    if source is not None:
        env["PYTHONPATH"] = str(source)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    code = f"{prelude}\n{ENTRY}" if prelude else ENTRY
    done = subprocess.run([sys.executable, *flags, "-c", code, *argv], capture_output=True, text=True,
                          env=env, cwd=source or ROOT)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode not in (0, 1, 4):
        raise SystemExit(f"benchmark_startup: {' '.join(argv)} exited {done.returncode}: {done.stderr[-400:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, done.stderr + done.stdout


#: printed at the exit of the breakdown's run: the kernel files that use their AOT build
NATIVE = ("import atexit, sys; atexit.register(lambda: print('AOT', len(getattr(sys.modules.get("
          "'dynamics.native'), 'native_modules', dict)()), 'DRAKE', int('pydrake' in sys.modules)))")


def breakdown(argv: list[str], source: Path | None) -> tuple[dict[str, float], int, int, int, bool]:
    """Import self time [s] per top-level package, kernel files run AOT, numba kernels loaded
    from the cache, compiled, whether Drake was imported (not for a check whose robot is in the
    robot model cache, ``dynamics/robot_cache.py``)."""
    env = {"NUMBA_DEBUG_CACHE": "1"}
    _, _, out = run(argv, source, "-X", "importtime", env=env, prelude=NATIVE)
    groups: dict[str, float] = collections.Counter()
    for self_us, name in re.findall(r"^import time:\s+(\d+) \|\s+\d+ \| *(\S+)", out, re.MULTILINE):
        top = name.split(".")[0]
        groups[top if top in GROUPS else "other"] += int(self_us) * 1e-6
    aot = re.search(r"^AOT (\d+) DRAKE (\d)$", out, re.MULTILINE)
    return (dict(groups), int(aot.group(1)) if aot else 0, out.count("[cache] data loaded"),
            out.count("[cache] data saved"), bool(aot and aot.group(2) == "1"))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeat", type=int, default=7, help="fresh processes per command (default 7)")
    parser.add_argument("--base", type=Path, default=None, help="another checkout to compare in the same rounds")
    args = parser.parse_args()
    FOLDER.mkdir(parents=True, exist_ok=True)
    argvs = commands(write_log(FOLDER / "ten_seconds.csv", 10.0))
    sources = {"": None} | ({" (base)": args.base.resolve()} if args.base else {})
    cases = {f"{name}{tag}": (argv, source) for name, argv in argvs.items() for tag, source in sources.items()}
    for argv, source in cases.values():  # warm the file system cache (and refuse a cold numba cache)
        run(argv, source)
    load = [os.getloadavg()[0]]
    times: dict[str, list[tuple[float, float]]] = {case: [] for case in cases}
    for _ in range(args.repeat):
        for case, (argv, source) in cases.items():
            times[case].append(run(argv, source)[:2])
        load.append(os.getloadavg()[0])
    print(f"limit-check in a new process, {args.repeat} runs each, {os.cpu_count()} CPUs, load average "
          f"{min(load):.1f}..{max(load):.1f} during the runs:")
    for case, (argv, _) in cases.items():
        wall, cpu = np.array(times[case]).T
        print(f"  {case:13s} wall median {np.median(wall):5.2f} s, min {wall.min():5.2f} s; CPU median "
              f"{np.median(cpu):5.2f} s, min {cpu.min():5.2f} s   (limit-check {' '.join(argv[:1])} ...)")
    print("import time per package (self times, one run with -X importtime; s), numba kernels:")
    for case, (argv, source) in cases.items():
        groups, aot, loaded, compiled, drake = breakdown(argv, source)
        parts = ", ".join(f"{name} {seconds:.2f}" for name, seconds in
                          sorted(groups.items(), key=lambda item: -item[1]) if seconds >= 0.01)
        print(f"  {case:13s} total {sum(groups.values()):.2f}: {parts}; kernel files AOT: {aot}; numba: "
              f"{loaded} loaded from the cache, {compiled} compiled; Drake {'imported' if drake else 'not imported'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
