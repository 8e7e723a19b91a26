"""The inverse dynamics of a real log's reconstructed motion against the joint torques the robot
measured: a Franka Emika Panda's identification run (C. Gaz, M. Cognetti, A. Oliva et al.,
RA-L 2019; https://github.com/marcocognetti/FrankaEmikaPandaDynModel, commit
24d85ce4e648e2e894c832bfeee9b16711eb1a1a, folder matlab/data/Exciting_Traj/Trajectory_1/rbt_log:
positions, velocities and link-side torques tau_J at about 1 kHz). That repository is GPL-3.0,
so its data are not shipped here: clone it and pass the folder.

    python examples/measured_torques.py PATH/TO/rbt_log

The positions-only log is checked with ``planner.check_file`` (models/panda, no payload); the
elastic model's spring torque and the rigid model's joint torque [Nm] on the check's grid are
compared with the measured tau_J at the log's stamps, leaving out 0.1 s around every jump the
check reports and 0.2 s at either end. Friction on the motor side does not enter tau_J (the
torque sensors sit behind the gear); link-side friction and the model's inertial errors do.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

import models
import planner


def words(folder: Path, name: str) -> list[str]:
    return (folder / f"exciting_traj_{name}.txt").read_text().split()


def main(folder: Path) -> None:
    robot = models.load("panda")
    stamps = words(folder, "time")
    q = np.array(words(folder, "positions")).reshape(len(stamps), 7)
    measured = np.array(words(folder, "torques"), float).reshape(len(stamps), 7)
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "panda_exciting_traj_1.csv"   # the numbers' text as given: t, q per joint
        log.write_text(",".join(["t", *robot.joint_names]) + "\n" +
                       "\n".join(",".join([s, *row]) for s, row in zip(stamps, q)) + "\n")
        report = planner.check_file(robot, log)
    t = np.array(stamps, float)
    step = np.diff(t)
    stale = int(np.sum(np.all(np.diff(q.astype(float), axis=0) == 0.0, axis=1)))
    print(f"{len(t)} samples over {t[-1] - t[0]:.3f} s; stamp steps median {1e3 * np.median(step):.3g} ms, "
          f"std {1e3 * step.std():.3g} ms, {1e3 * step.min():.3g}..{1e3 * step.max():.3g} ms; "
          f"{stale} samples repeat the one before (all seven joints)")
    print(report.noise)
    print(f"verdict {report.verdict}; {len(report.jumps)} jump(s)" + "".join(f"\n  {j}" for j in report.jumps))
    times = t - t[0]
    keep = (times > 0.2) & (times < times[-1] - 0.2)
    for jump in report.uncertainty.fits.jumps:
        keep &= np.abs(times - jump.time) > 0.1
    print(f"{keep.sum()} samples compared; measured tau_J rms [Nm]: "
          + " ".join(f"{x:.2f}" for x in np.sqrt(np.mean(measured[keep] ** 2, axis=0))))
    difference = report.signals("elastic")["spring_torque"] - report.signals("rigid")["spring_torque"]
    print("elastic - rigid rms [Nm]: " + " ".join(f"{x:.3f}" for x in np.sqrt(np.mean(difference ** 2, axis=0))))
    for model in ("elastic", "rigid"):
        torque = report.signals(model)["spring_torque"]
        estimate = np.column_stack([np.interp(times, report.t, torque[:, j]) for j in range(7)])
        error = (estimate - measured)[keep]
        correlation = [np.corrcoef(estimate[keep, j], measured[keep, j])[0, 1] for j in range(7)]
        print(f"{model:8s} rms error [Nm]: " + " ".join(f"{x:.2f}" for x in np.sqrt(np.mean(error ** 2, axis=0))))
        print(f"{model:8s} mean error [Nm]: " + " ".join(f"{x:+.2f}" for x in error.mean(axis=0)))
        print(f"{model:8s} correlation:     " + " ".join(f"{x:.3f}" for x in correlation))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(Path(sys.argv[1]))
