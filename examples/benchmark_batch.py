"""Throughput of batch limit checks (planner.check_many): checks per second in this process
and on a local Dask cluster of 1 and 2 worker processes (`make benchmark`).

The library: 20 trajectory files of lbr2 (CSV feed-forward exports of filtered steps of
1.5-3.4 s to random goals, written to out/benchmark_batch/), each read, interpolated and
checked as `limit-check check` would. The cluster start is not timed; every worker has loaded
the robot (one warm-up check each) before the clock starts.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

import models
import planner
from planner import batch
from planner.io import export_feedforward

ROOT = Path(__file__).resolve().parent.parent
COUNT = 20


def library(folder: Path) -> list[str]:
    folder.mkdir(parents=True, exist_ok=True)
    robot = models.load("lbr2")
    rng = np.random.default_rng(12)
    files = []
    for k in range(COUNT):
        path = folder / f"motion_{k:02d}.csv"
        if not path.exists():
            goal = rng.uniform(-1.5, 1.5, robot.num_joints)
            export_feedforward(path, robot, planner.filtered_step(np.zeros(robot.num_joints), goal,
                                                                  duration=1.5 + 0.1 * k))
        files.append(str(path))
    return files


def timed(files: list[str], executor) -> tuple[float, float, list]:
    """Wall time, CPU seconds per check (of this process, or summed over the workers' processes:
    it does not depend on what else runs on the machine) and the rows."""
    def cpu() -> float:
        if executor is None:
            return time.process_time()
        return sum(executor.run(time.process_time).values())
    start, used = time.perf_counter(), cpu()
    rows = planner.check_many("lbr2", files, executor=executor)
    return time.perf_counter() - start, (cpu() - used) / len(files), rows


def main() -> int:
    files = library(ROOT / "out" / "benchmark_batch")
    planner.check_many("lbr2", files[:1])  # warm up this process
    print(f"batch checks of {COUNT} lbr2 trajectory files (CSV, 1.5-3.4 s each at 1 kHz), "
          f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f} before:")
    seconds, cpu, reference = timed(files, None)
    print(f"  serial, this process : {seconds:6.2f} s  {COUNT / seconds:5.2f} checks/s  "
          f"({cpu:.2f} CPU s per check)")
    serial = seconds
    for workers in sorted({1, min(2, batch.available_cpus())}):  # never more workers than CPUs
        with batch.local_cluster(workers) as client:
            planner.check_many("lbr2", files[:workers], executor=client)  # load the robot everywhere
            seconds, cpu, rows = timed(files, client)
        assert rows == reference, "the cluster's rows differ from the serial ones"
        print(f"  Dask, {workers} worker{'s' if workers > 1 else ' '}      : {seconds:6.2f} s  "
              f"{COUNT / seconds:5.2f} checks/s  (x{serial / seconds:.2f} of serial; {cpu:.2f} CPU s "
              f"per check: at most {workers / cpu:.2f} checks/s on {workers} free CPU{'s' if workers > 1 else ''})")
    print(f"  (load average {os.getloadavg()[0]:.1f} after; other processes on this machine share its CPUs)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
