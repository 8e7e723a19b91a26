"""One motion's check and its summary row: the job a worker runs (:func:`check_task`).

Row (:class:`Row`): ``file``, ``verdict`` (feasible | violated | undecided | error),
``binding`` (the worst check, e.g. "a2 motor torque"), ``headroom_percent`` (its
``margin_percent``), ``duration`` [s], ``error`` (message, empty when there is none). The
verdict, binding and headroom are those of ``check_limits`` (and of a serial ``limit-check
check``); a bad file gives an error row with the message ``limit-check check`` prints for it,
an internal error one that starts with "internal error:"; neither stops the other motions.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .._commandline import input_message, one_line
from .._validate import InputError
from ..samples.files import load_trajectory
from ..limits.check import check_limits
from ..limits.ranges import QUANTITIES
from .spec import RobotSpec, load_robot

__all__ = ["DRIVE_QUANTITIES", "FIELDS", "VERDICTS", "Outcome", "Row", "check_task", "lost_row"]

VERDICTS = ("feasible", "violated", "undecided", "error")
FIELDS = ("file", "verdict", "binding", "headroom_percent", "duration", "error")
#: drive-dependent quantities of a LimitReport (joint ranges are not: "position")
DRIVE_QUANTITIES = tuple(q for q in QUANTITIES if q != "position")


@dataclass(frozen=True)
class Row:
    """One motion's summary. ``headroom_percent`` and ``duration`` are None on error rows;
    ``binding`` is "" there and ``error`` is "" on the others."""

    file: str
    verdict: str
    binding: str = ""
    headroom_percent: float | None = None
    duration: float | None = None
    error: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {name: getattr(self, name) for name in FIELDS}


@dataclass(frozen=True)
class Outcome:
    """What a task returns: the row and, when asked for, every check as
    (joint, quantity, margin_percent, feasible)."""

    row: Row
    checks: tuple = ()


def _error(label: str, message: str) -> Outcome:
    return Outcome(Row(label, "error", error=message))


def lost_row(label: str, err: BaseException) -> Outcome:
    """The error row of a bug, or of a task the engine lost for good."""
    return _error(label, f"internal error: {type(err).__name__}: {one_line(err)}")


def check_task(robot: Any, motion: Any, label: str, margin: float, rate: float,
               detail: bool = False, topic: str | None = None) -> Outcome:
    """Check one motion; never raises (every failure is an error row).

    ``robot``: a RobotSpec (loaded through the process's cache) or, in this process, the
    robot itself. ``motion``: an absolute file path (``label`` is the path as the user gave
    it, used in messages as ``limit-check check`` would) or a trajectory object. ``detail``:
    also return every check (the drive sizing needs them)."""
    try:
        try:
            robot = load_robot(robot) if isinstance(robot, RobotSpec) else robot
        except (ValueError, OSError, KeyError) as err:
            return _error(label, input_message(err, "robot"))
        if isinstance(motion, str):
            try:
                trajectory = load_trajectory(motion, robot, topic=topic)
            except (ValueError, OSError, KeyError) as err:
                message = input_message(err, f"trajectory file {label}")
                return _error(label, message.replace(motion, str(Path(label))))
        else:
            trajectory = motion
        try:
            report = check_limits(robot, trajectory, margin=margin, rate=rate)
        except InputError as err:
            return _error(label, input_message(err, "the check request"))
        worst = report.worst
        row = Row(label, report.verdict, f"{worst.joint} {QUANTITIES[worst.quantity][1]}",
                  float(worst.margin_percent), float(trajectory.duration), "")
        checks = tuple((c.joint, c.quantity, float(c.margin_percent), bool(c.feasible))
                       for c in report.checks) if detail else ()
        return Outcome(row, checks)
    except Exception as err:  # a bug, not the file's fault: say so, go on with the others
        return lost_row(label, err)
