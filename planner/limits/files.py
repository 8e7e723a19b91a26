"""``check_file(robot, path, ...)``: the limit check of a trajectory file, as one library call.

It reads the file (:func:`planner.samples.load_trajectory`: CSV, NPZ or ROS 2 bag, with its
noise model), smooths it exactly where asked (``smooth``: :func:`planner.smooth` to the robot's
``required_order + 1``, boxes of ``smooth_width``), checks it (:func:`check_limits`: whether it
is interpolated, reconstructed or smoothed is the uncertainty model's to say) and returns the
report with its :class:`~planner.limits.report.Source` (the file, its samples, how it became
the checked trajectory, which ``report.source.trajectory`` is: what an export writes), and a
units hint first among its notes where the whole log only makes sense in degrees
(:func:`planner.degrees_hint`; time stamps in milliseconds are refused with their
hint, stamps since the epoch count from the first, the noise model says so).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING

from .._commandline import input_message
from .._validate import InputError, margin_fraction
from ..samples.files import load_trajectory
from ..trajectories.smoothed import smooth as smooth_motion
from .check import check_limits
from .ranges import degrees_hint
from .report import LimitReport, Source

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["check_file"]


def check_file(robot: ElasticRobot, path: str | Path, *, margin: float = 0.0, rate: float = 1000.0,
               smooth: bool = False, smooth_width: float | None = None, topic: str | None = None,
               time_jitter: float | None = None, progress: bool = False) -> LimitReport:
    """The limit check of the trajectory file ``path`` for ``robot`` (module docstring):
    ``margin`` (fraction), ``rate`` [Hz] as :func:`check_limits`; ``smooth``, ``smooth_width``
    [s] the exact smoothing; ``topic`` a ROS 2 bag's JointState topic; ``time_jitter`` [s] a
    stated std of the logged values' times (errors in variables, :mod:`planner.samples.noise`);
    ``progress``: a long log's check prints progress lines on stderr. Bad input raises
    :class:`InputError` naming the file and what is wrong."""
    if smooth_width is not None and not smooth:
        raise InputError("--smooth-width needs --smooth (check_file: smooth_width needs smooth=True)")
    margin = margin_fraction(margin)
    try:  # a file that cannot be read is bad input, whatever the reader raised
        samples = load_trajectory(path, robot, topic=topic, time_jitter=time_jitter)
    except (ValueError, OSError, KeyError) as err:
        if isinstance(err, InputError):
            raise
        raise InputError(input_message(err, f"trajectory file {path}")) from err
    motion = smooth_motion(samples, robot.required_order + 1, width=smooth_width) if smooth else samples
    report = check_limits(robot, motion, margin=margin, rate=rate, progress=progress)
    hints = [h for h in (degrees_hint(robot, samples.samples[:, 0], f"{path}: the log"),) if h]
    model = report.uncertainty
    source = Source(str(path), len(samples.times), model.method if model is not None else samples.method,
                    float(getattr(motion, "smoothing_time", 0.0)),
                    model.trajectory if model is not None else motion)
    return dataclasses.replace(report, notes=[*hints, *report.notes, *samples.notes], source=source)
