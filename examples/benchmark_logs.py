"""Benchmark: the check of logs (planner.check_file), as a ratio to the Drake-loop yardstick.

    .venv/bin/python examples/benchmark_logs.py [--hour] [--repeat 5]

1. A 10 s, 1 kHz, positions-only log of iiwa14 moves (9 digits, 10,001 samples): the whole
   ``planner.check_file`` (read, noise model, reconstruction, jumps, check, bands), interleaved
   round by round with the yardstick -- a Python loop over Drake's rigid ``CalcInverseDynamics``
   on 2000 lbr2 states (``examples/benchmark_dynamics.py``; 27.3 ms on the machine of the
   README's figures) -- and their ratio (target: 0.5 s there, a ratio of 18).
2. ``--hour``: an hour of the same moves (3,600,001 samples, 9 digits, about 310 MB), one check
   (target: 60 s there, a ratio of 2,200) and its peak memory.
3. ``limit-check batch``'s engine (``planner.check_many``) on 12 such 10 s logs, one worker per
   CPU of a local Dask cluster: checks per second (target: 4 on 2 cores).

The machine is shared: the ratios, not the seconds, carry from one run to another.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time
from pathlib import Path

import numpy as np

import models
import planner

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "examples"))
from benchmark_dynamics import interleaved  # noqa: E402  (rounds that share the machine's load)
from tests.io.test_logs_more import steps_motion  # noqa: E402  (the moves of the log tests)

FOLDER = ROOT / "out" / "benchmark_logs"


def write_log(path: Path, seconds: float) -> Path:
    """iiwa14 moves at 1 kHz over ``seconds``, positions at 9 digits (written once)."""
    if path.exists():
        return path
    robot = models.load("iiwa14")
    motion = steps_motion([0.6] * 7, max(int(seconds / 3.0), 1), every=3.0, duration=2.7)
    count = int(round(seconds * 1000)) + 1
    with open(path, "w") as f:
        f.write("t," + ",".join(robot.joint_names) + "\n")
        for a in range(0, count, 50_000):
            t = np.arange(a, min(a + 50_000, count)) / 1000.0
            q = motion.derivatives(np.minimum(t, motion.duration), 0)[:, 0]
            f.write("\n".join(f"{x:.3f}," + ",".join(f"{v:.9g}" for v in row) for x, row in zip(t, q)) + "\n")
    return path


def yardstick():
    """The Drake loop of examples/benchmark_dynamics.py: rigid inverse dynamics of 2000 lbr2
    states in a Python loop over Drake's CalcInverseDynamics."""
    robot = models.load("lbr2")
    rng = np.random.default_rng(0)
    qd = rng.normal(size=(2000, 3, robot.num_joints))
    qd[:, 0] = rng.uniform(-np.pi, np.pi, (2000, robot.num_joints))
    return lambda: robot.rigid_joint_torque(qd[:, 0], qd[:, 1], qd[:, 2])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--hour", action="store_true", help="also check an hour of log (minutes)")
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    FOLDER.mkdir(parents=True, exist_ok=True)
    robot = models.load("iiwa14")
    ten = write_log(FOLDER / "ten_seconds.csv", 10.0)
    drake = yardstick()
    _, rounds = interleaved({"check": lambda: planner.check_file(robot, ten), "drake": drake}, args.repeat)
    check = float(np.median([r["check"] for r in rounds]))
    loop = float(np.median([r["drake"] for r in rounds]))
    ratio = float(np.median([r["check"] / r["drake"] for r in rounds]))
    report = planner.check_file(robot, ten)
    print(f"log checks on {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}:")
    print(f"  10 s, 1 kHz, 9 digits, positions only: {check:6.3f} s  (Drake loop {1e3 * loop:.1f} ms; "
          f"ratio {ratio:.1f}, target <= 18: 0.5 s at the README's 27.3 ms) -> {report.summary()[:60]}")
    if args.hour:
        hour = write_log(FOLDER / "hour.csv", 3600.0)
        before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        start = time.perf_counter()
        long = planner.check_file(robot, hour)
        seconds = time.perf_counter() - start
        loop = float(np.median([_timed(drake) for _ in range(5)]))
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        print(f"  an hour, 3,600,001 samples:            {seconds:6.1f} s  (ratio {seconds / loop:.0f}, target <= "
              f"2200: 60 s at 27.3 ms); peak RSS {max(peak, before) / 1024:.0f} MiB -> {long.summary()[:60]}")
    files = [str(write_log(FOLDER / f"log_{k:02d}.csv", 10.0)) for k in range(12)]
    from planner import batch

    workers = os.cpu_count() or 1
    with batch.local_cluster(workers) as client:
        planner.check_many("iiwa14", files[:workers], executor=client)  # warm every worker up
        start = time.perf_counter()
        rows = planner.check_many("iiwa14", files, executor=client)
        seconds = time.perf_counter() - start
    loop = float(np.median([_timed(drake) for _ in range(5)]))
    print(f"  batch of {len(files)} such logs, {workers} workers: {len(files) / seconds:5.2f} checks/s "
          f"({seconds * loop ** -1 / len(files):.1f} Drake loops per check; target 4 checks/s on 2 cores) "
          f"verdicts {sorted({r.verdict for r in rows})}")
    return 0


def _timed(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


if __name__ == "__main__":
    sys.exit(main())
