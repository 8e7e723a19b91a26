"""The feed-forward export: motor torques, motor angles and spring torques for a controller.

``t = k / rate`` exactly (:func:`planner.trajectories.base.rate_grid`), then ``q``, ``q_dot``,
``q_ddot``, ``theta``, ``theta_dot``, ``tau``, ``u`` per joint (NPZ arrays (T, N) plus
``joint_names``; CSV columns ``<name>_<joint>`` in that order), written to exactly the path
given. When a limit report of the same trajectory already holds the elastic model at every
export time -- its check grid has a point within 1e-9 of a step of each t_k, e.g. a file
checked and exported at the same rate -- its arrays are reused and no dynamics runs (the
values are those at the grid points, which differ from k / rate by rounding, < 1e-12 s).
The file is written atomically (:mod:`planner.io.outputs`): complete or not at all.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._validate import InputError
from . import outputs
from ..limits.evaluation import evaluate
from ..limits.report import LimitReport
from ..samples.files import OUTPUT_ONLY
from ..trajectories.base import default_tail, rate_grid

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["FEEDFORWARD", "OUTPUT_ONLY", "export_feedforward", "feedforward"]

FEEDFORWARD = ("q", "q_dot", "q_ddot", "theta", "theta_dot", "tau", "u")


MATCH = 1e-9  # an export time within this fraction of a step of a check-grid point is that point


def _from_report(report: LimitReport | None, t: np.ndarray, rate: float) -> dict[str, np.ndarray] | None:
    """The feed-forward at ``t`` [s] from the report's grid, if each t is a grid point (to
    MATCH of a step); None otherwise."""
    if report is None or report.elastic is None or not len(t):
        return None
    grid = report.t
    above = np.clip(np.searchsorted(grid, t), 1, len(grid) - 1)
    index = np.where(np.abs(grid[above] - t) < np.abs(grid[above - 1] - t), above, above - 1)
    if np.max(np.abs(grid[index] - t)) > MATCH / rate:
        return None
    e, m = report.elastic, report.motion[index]
    return {"t": t, "q": m[:, 0], "q_dot": m[:, 1], "q_ddot": m[:, 2], "theta": e.theta[index],
            "theta_dot": e.theta_dot[index], "tau": e.tau[index], "u": e.u[index]}


def feedforward(robot: ElasticRobot, trajectory: Any, rate: float = 1000.0,
                tail: float | None = None, *, report: LimitReport | None = None) -> dict[str, np.ndarray]:
    """The feed-forward arrays {t: (T,), q..u: (T, N)} on t = k / rate [s] over
    [0, duration + tail] (tail default: the trajectory's ``default_tail``). ``report``: a limit
    report of ``trajectory`` whose arrays are used where its grid holds every export time."""
    tail = default_tail(trajectory) if tail is None else tail
    t = rate_grid(float(trajectory.duration) + tail, rate)
    reused = _from_report(report, t, rate)
    if reused is not None:
        return reused
    grid = evaluate(robot, trajectory.derivatives, t)
    res, m = grid.elastic, grid.motion
    return {"t": t, "q": m[:, 0], "q_dot": m[:, 1], "q_ddot": m[:, 2], "theta": res.theta,
            "theta_dot": res.theta_dot, "tau": res.tau, "u": res.u}


def export_feedforward(path: str | Path, robot: ElasticRobot, trajectory: Any, rate: float = 1000.0,
                       tail: float | None = None, *,
                       report: LimitReport | None = None) -> dict[str, np.ndarray]:
    """Write the feed-forward of ``trajectory`` (:func:`feedforward`) to exactly ``path``
    (.csv or .npz); returns the arrays written. The file appears only when complete
    (:func:`planner.io.outputs.atomic_file`); a path that is the trajectory's file or the
    robot's YAML or description is refused (InputError)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".npz"):
        raise InputError(f"export file '{path}' must end in .csv or .npz")
    outputs.check_output(path, "export file")
    outputs.refuse_inputs(path, outputs.file_inputs(robot, trajectory), "export file")
    data = feedforward(robot, trajectory, rate, tail, report=report)
    joints = list(robot.joint_names)
    if suffix == ".npz":  # a file object: np.savez adds no '.npz' to the name
        with outputs.atomic_file(path, "wb", what="export file") as f:
            np.savez(f, **data, joint_names=np.array(joints))
    else:
        header = ["t"] + [f"{name}_{j}" for name in FEEDFORWARD for j in joints]
        table = np.column_stack([data["t"]] + [data[name] for name in FEEDFORWARD])
        with outputs.atomic_file(path, "w", what="export file", encoding="utf-8", newline="") as f:
            np.savetxt(f, table, delimiter=",", header=",".join(header), comments="", fmt="%.17g")
    return data
