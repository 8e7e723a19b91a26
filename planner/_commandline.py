"""What limit-check's commands share: the argparse ``type=`` functions (with limit-check's
messages), an option whose help ends in an example, the options every subcommand has
(``--robot``, ``--margin``, ``--rate``), the one-line message of an error, and SIGTERM and
SIGHUP as an exception (:class:`Terminated`). ``planner.cli`` (check,
plan) and ``planner.batch.commands`` (batch, size) both build on these, and a batch row's
error is the line ``limit-check check`` prints.

This module imports only the standard library, numpy and the validators: building a parser loads
nothing heavy.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import re
import signal
import threading
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

from dynamics.errors import InfeasibleError, SearchError

from ._validate import InputError, parse_number

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["RATE_RANGE", "add", "add_common", "input_message", "integer", "margin",
           "negative_values", "number", "numbers", "one_line", "parse_vector", "ranged", "rate", "Terminated", "termination_raises"]

RATE_RANGE = (10.0, 100_000.0)  # [Hz] accepted by --rate (the check grid itself is >= 1 kHz)


def number(text: str) -> float:
    """An argparse type: a finite number."""
    try:
        value = parse_number("option", text)
    except InputError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def numbers(text: str) -> tuple[float, ...]:
    """An argparse type: comma-separated finite numbers."""
    return tuple(number(x) for x in text.split(","))


_NEGATIVE_VALUES = re.compile(r"-(\d|\.\d|inf|nan)", re.IGNORECASE)


def negative_values(argv: list[str], flags: tuple[str, ...]) -> list[str]:
    """``argv`` with each value of one of ``flags`` that starts with a minus sign (``--goal
    -1,0.5``) joined to its flag (``--goal=-1,0.5``): argparse would read it as an option."""
    out: list[str] = []
    for k, arg in enumerate(argv):
        if out and out[-1] in flags and k and argv[k - 1] == out[-1] and _NEGATIVE_VALUES.match(arg):
            out[-1] = f"{out[-1]}={arg}"
        else:
            out.append(arg)
    return out


def parse_vector(name: str, text: str, robot: ElasticRobot) -> np.ndarray:
    """Comma-separated joint values [rad] in ``text``, one per joint of ``robot``."""
    try:
        values = np.array([parse_number(name, v) for v in text.split(",")], dtype=float)
    except InputError:
        raise InputError(f"{name} must be comma-separated numbers, got '{text}'") from None
    if values.size != robot.num_joints:
        raise InputError(f"{name} has {values.size} values; robot {robot.name} has "
                         f"{robot.num_joints} joints ({', '.join(robot.joint_names)})")
    if not np.all(np.isfinite(values)):
        raise InputError(f"{name} must be finite numbers, got '{text}'")
    return values


def integer(text: str) -> int:
    """An argparse type: an integer."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None


def ranged(low: float, high: float, closed_low: bool, what: str,
           convert: Callable[[str], Any] = number) -> Callable[[str], Any]:
    """An argparse type: ``convert`` the text (a finite number, or :func:`integer`), then
    refuse it unless it is in [low, high) (or (low, high)); ``what`` says what is expected."""
    def parse(text: str) -> Any:
        value = convert(text)
        if not ((value >= low if closed_low else value > low) and value < high):
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}")
        return value
    parse.__name__ = what  # argparse names the type in some messages
    return parse


def rate(text: str) -> float:
    """An argparse type: a sampling rate in RATE_RANGE [Hz]."""
    value = number(text)
    low, high = RATE_RANGE
    if not low <= value <= high:
        raise argparse.ArgumentTypeError(f"must be a sampling rate in [{low:g}, {high:g}] Hz, got {text!r}")
    return value


margin = ranged(0.0, 1.0, True, "a fraction in [0, 1) (0.1 allows 90 % of each limit)")


def add(parser: argparse.ArgumentParser, flag: str, text: str, example: str, **kwargs: Any) -> None:
    """Add option ``flag`` whose help is ``text`` followed by an example (every option has one)."""
    parser.add_argument(flag, help=f"{text}, e.g. {example}", **kwargs)


def add_common(parser: argparse.ArgumentParser, rate_text: str) -> None:
    """``--robot NAME|YAML`` (required), ``--margin FRACTION`` (default 0) and ``--rate HZ``
    (default 1000): the options every subcommand has. ``rate_text`` says what the rate is for;
    ``{range}`` in it stands for the accepted range."""
    low, high = RATE_RANGE
    add(parser, "--robot", "a bundled model (lbr2, planar2, arm3, ...) or a robot YAML file",
        "--robot lbr2 or --robot my_arm/robot.yaml", required=True, metavar="NAME|YAML")
    add(parser, "--margin", "safety margin in [0, 1): 0.1 allows 90 %% of every motor/spring limit "
        "(default 0)", "--margin 0.1", type=margin, default=0.0, metavar="FRACTION")
    add(parser, "--rate", rate_text.format(range=f"[{low:g}, {high:g}] Hz"), "--rate 4000", type=rate,
        default=1000.0, metavar="HZ")


def one_line(err: BaseException) -> str:
    """The first line of the error's message (its type's name when it has none)."""
    text = str(err).strip()
    return text.splitlines()[0] if text else type(err).__name__


def input_message(err: BaseException, what: str) -> str:
    """The message of bad input ``err`` met while reading ``what`` (the robot, a file, a
    request): a missing key is named as missing in ``what`` (an unknown name, also a KeyError,
    says so itself)."""
    message = one_line(err)
    return f"missing {message} in {what}" if isinstance(err, KeyError) and not isinstance(err, InputError) \
        else message


@contextlib.contextmanager
def reading(what: str, errors: tuple = (ValueError, OSError, KeyError)):
    """``errors`` while reading and validating input (``what``: the robot, a file, a request)
    are bad input (an :class:`InputError`, its message from :func:`input_message`); an
    infeasible request or an unreachable search tolerance is not."""
    try:
        yield
    except (InputError, InfeasibleError, SearchError):
        raise
    except errors as err:
        raise InputError(input_message(err, what)) from err


class Terminated(BaseException):
    """SIGTERM or SIGHUP arrived (``signum``): raised in the main thread like a
    KeyboardInterrupt, so that every ``with`` block unwinds (staged outputs and partial files
    removed, a local Dask cluster closed) before the process exits with 128 + signum."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def _raise_terminated(signum: int, _frame: Any) -> None:
    raise Terminated(signum)


@contextlib.contextmanager
def termination_raises():
    """SIGTERM and SIGHUP raise :class:`Terminated` while the command runs (where their handler
    is the default one and this is the main thread: an embedding program's own handlers are
    left alone); the previous handlers are put back after."""
    previous = {}
    if threading.current_thread() is threading.main_thread():
        for name in ("SIGTERM", "SIGHUP"):  # (no SIGHUP on Windows)
            signum = getattr(signal, name, None)
            if signum is not None and signal.getsignal(signum) is signal.SIG_DFL:
                previous[signum] = signal.signal(signum, _raise_terminated)
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
