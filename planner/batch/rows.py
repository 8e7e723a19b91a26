"""One motion's check and its summary row: the job a worker runs (:func:`check_task`).

Row (:class:`Row`): ``file``, ``verdict`` (feasible | violated | undecided | error),
``binding`` (the worst check, e.g. "a2 motor torque"; for a log whose samples show a jump,
the jump, e.g. "a2 q_ddot jumps at t = 0.5000 s"), ``headroom_percent`` (the worst check's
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
from ..limits.check import check_limits
from ..limits.files import check_file
from ..limits.ranges import QUANTITIES
from ..limits.report import VERDICTS as CHECK_VERDICTS
from ..samples.sampled import derivative_name
from .spec import RobotSpec, load_robot

__all__ = ["DRIVE_QUANTITIES", "FIELDS", "VERDICTS", "Outcome", "Row", "check_task", "lost_row", "unchecked_row"]

VERDICTS = (*CHECK_VERDICTS, "error")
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


def unchecked_row(label: str, why: str) -> Outcome:
    """The error row of a motion the engine could not check at all (``why``: the reason)."""
    return _error(label, f"not checked: {why}")


def lost_row(label: str, err: BaseException) -> Outcome:
    """The error row of a bug, or of a task the engine lost for good."""
    return _error(label, f"internal error: {type(err).__name__}: {one_line(err)}")


def _binding(report: Any) -> str:
    """The worst check ("a2 motor torque"), or the first jump the samples show."""
    jumps = report.reconstruction.jumps if report.reconstruction is not None else []
    if jumps:
        jump = jumps[0]
        return f"{report.joints[jump.joint]} {derivative_name(jump.order)} jumps at t = {jump.time:.4f} s"
    worst = report.worst
    return f"{worst.joint} {QUANTITIES[worst.quantity][1]}"


def check_task(robot: Any, motion: Any, label: str, margin: float, rate: float,
               detail: bool = False, topic: str | None = None, smooth: bool = False) -> Outcome:
    """Check one motion; never raises (every failure is an error row).

    ``robot``: a RobotSpec (loaded through the process's cache) or, in this process, the
    robot itself. ``motion``: an absolute file path (``label`` is the path as the user gave
    it, used in messages as ``limit-check check`` would) or a trajectory object. ``detail``:
    also return every check (the drive sizing needs them); ``smooth``: a file is checked
    smoothed (:func:`~planner.limits.files.check_file`)."""
    try:
        try:
            robot = load_robot(robot) if isinstance(robot, RobotSpec) else robot
        except (ValueError, OSError, KeyError) as err:
            return _error(label, input_message(err, "robot"))
        try:
            if isinstance(motion, str):
                report = check_file(robot, motion, margin=margin, rate=rate, smooth=smooth, topic=topic)
            else:
                report = check_limits(robot, motion, margin=margin, rate=rate)
        except (ValueError, OSError, KeyError) as err:
            if not isinstance(motion, str):
                return _error(label, input_message(err, "the check request"))
            message = input_message(err, f"trajectory file {label}")
            return _error(label, message.replace(motion, str(Path(label))))
        row = Row(label, report.verdict, _binding(report), float(report.worst.margin_percent),
                  float(report.duration), "")
        checks = tuple((c.joint, c.quantity, float(c.margin_percent), bool(c.feasible))
                       for c in report.checks) if detail else ()
        return Outcome(row, checks)
    except Exception as err:  # a bug, not the file's fault: say so, go on with the others
        return lost_row(label, err)
