"""The planner's argument validators: every check of a caller's value lives here, once.

Each function returns the value in the form the code uses (a float array, a float, an int) or
raises :class:`dynamics.errors.InputError` (a ``ValueError``) whose message names the argument
and says what was expected.  Text (command-line options, CSV cells) is parsed here too, so that
"a number" means the same everywhere.  Also the budgets, each in one place: no grid of more
than ``MAX_SAMPLES`` samples is evaluated (memory and time); no input file larger than
``MAX_INPUT_BYTES`` is read, and no NPZ/NPY array whose header declares more is loaded (the
headers are read first); input files must be regular files (a FIFO or ``/dev/zero`` would block
or never end); joint positions beyond ``MAX_POSITION``, file derivatives beyond
``MAX_DERIVATIVE`` and time stamps beyond ``MAX_TIME`` or too coarsely rounded for their steps
are refused with a message that names the value.

This module imports only numpy, the standard library and the error module: the command line can
use it without loading the dynamics.
"""

from __future__ import annotations

import os
import stat
import zipfile
from typing import IO, TYPE_CHECKING, Any, Sequence

import numpy as np

from dynamics.errors import InputError, UnknownNameError, unknown_name

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["InputError", "MAX_DERIVATIVE", "MAX_INPUT_BYTES", "MAX_LOG_SAMPLES", "MAX_NPZ_MEMBERS", "MAX_POSITION", "MAX_SAMPLES",
           "MAX_SAMPLE_STEP", "MAX_TIME", "POSITION_ROUNDING", "TIME_PRECISION", "degrees_hint",
           "UnknownNameError", "integer", "is_number", "joint_positions", "joint_vector",
           "margin_fraction", "max_rate", "non_negative_time", "number", "parse_number",
           "parse_vector", "positive_limit", "positive_number", "range_violation",
           "require_array_budget", "require_input_file", "require_robot",
           "require_sample_budget", "sample_times", "sample_values", "unknown_name", "waypoints"]

MAX_SAMPLES = 2_000_000  # a check or export grid larger than this is refused (memory, time)
#: a log (samples with fewer derivatives than the robot needs) may have twice as many: its check
#: streams them (the grid is the log's own samples) instead of holding every result
MAX_LOG_SAMPLES = 2 * MAX_SAMPLES
#: the largest input file read [bytes] (a CSV's size; an NPZ's or NPY's size and the sum of
#: the array sizes its headers declare): 2 GiB, 268 M float64 values, e.g. 3.6 M samples of
#: 12 joints with q and 5 derivatives. The CSV reader needs about 6 times the file's size.
MAX_INPUT_BYTES = 2 * 1024**3
#: the most members an NPZ archive may have (an export has nine)
MAX_NPZ_MEMBERS = 10_000
#: the largest |joint position| [rad] accepted anywhere (about 16,000 turns): beyond it a value
#: is a unit error (degrees, encoder counts) or corrupt, and double precision leaves less than
#: 1e-11 rad for the motion
MAX_POSITION = 1e5
#: the largest |derivative| [rad/s^k] a trajectory file may give: products of such values in the
#: inverse dynamics would overflow double precision
MAX_DERIVATIVE = 1e100
#: the largest |time stamp| [s] of a trajectory file (116 days)
MAX_TIME = 1e7
#: time stamps must be stored to this fraction of the smallest step (their rounding, half an
#: ulp of the largest |t|, enters every derivative)
TIME_PRECISION = 1e-7
#: a median time step of this many seconds or more is refused: no elastic motor torque is
#: resolved by such samples; it is how a file with t in milliseconds looks
MAX_SAMPLE_STEP = 1.0
#: joint positions this fraction of the range's width (at least 1 rad) beyond a bound are
#: rounding, not a violation: smoothing a profile that ends at a bound overshoots it by ~3e-13 rad
POSITION_ROUNDING = 1e-12


# ---------------------------------------------------------------------------------------
# numbers


def number(name: str, value: Any) -> float:
    """``value`` as a float; strings, booleans and None are refused (naming ``name``)."""
    if value is None or isinstance(value, (str, bytes, bool, np.bool_)):
        raise InputError(f"{name} must be a number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError) as error:
        raise InputError(f"{name} must be a number, got {value!r}") from error


def positive_number(name: str, value: Any, unit: str = "") -> float:
    """A finite number > 0 (``unit`` is named in the message, e.g. "Hz")."""
    x = number(name, value)
    if not (np.isfinite(x) and x > 0):
        raise InputError(f"{name} must be a positive finite number{unit and f' [{unit}]'}, got {value!r}")
    return x


def non_negative_time(name: str, value: Any) -> float:
    """A finite time >= 0 [s]."""
    x = number(name, value)
    if not (np.isfinite(x) and x >= 0):
        raise InputError(f"{name} must be a finite non-negative time [s], got {value!r}")
    return x


def margin_fraction(value: Any) -> float:
    """The margin: a fraction in [0, 1) (0.1 allows 90 % of each motor/spring limit)."""
    x = number("margin", value)
    if not 0.0 <= x < 1.0:  # also refuses nan
        raise InputError(f"margin must be a fraction in [0, 1) (0.1 allows 90 % of each limit), "
                         f"got {value!r}")
    return x


def integer(name: str, value: Any, minimum: int) -> int:
    """An integer >= minimum (an integral float is accepted, a bool or a string is not)."""
    try:
        ok = not isinstance(value, (bool, str)) and int(value) == value and value >= minimum
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise InputError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def parse_number(name: str, text: str) -> float:
    """The number written in ``text`` (a command-line option or a CSV cell); nan and inf are
    numbers here, the caller decides whether they are allowed."""
    try:
        return float(text)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {text!r}") from None


def is_number(text: str) -> bool:
    """Whether ``text`` is a number for :func:`parse_number`."""
    try:
        parse_number("text", text)
    except InputError:
        return False
    return True


# ---------------------------------------------------------------------------------------
# joint vectors and waypoints [rad]


def joint_vector(name: str, value: Any, num_joints: int | None = None) -> np.ndarray:
    """A finite 1-D float vector [rad], optionally of a given length."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise InputError(f"{name} must be a vector of joint values, got {value!r}") from error
    if array.ndim != 1 or array.size == 0:
        raise InputError(f"{name} must be a non-empty 1-D vector of joint values, "
                         f"got shape {array.shape}")
    if num_joints is not None and array.size != num_joints:
        raise InputError(f"{name} has {array.size} entries, expected {num_joints} (one per joint)")
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise InputError(f"{name}[{bad[0]}] = {array[bad[0]]} is not finite")
    return array


def joint_positions(name: str, value: Any, num_joints: int | None = None) -> np.ndarray:
    """A :func:`joint_vector` of joint positions [rad]: also |q| <= MAX_POSITION."""
    array = joint_vector(name, value, num_joints)
    _require_positions(name, array)
    return array


def _require_positions(name: str, array: np.ndarray) -> None:
    big = np.argwhere(np.abs(array) > MAX_POSITION)
    if big.size:
        index = tuple(int(i) for i in big[0])
        label = f"{name}[{']['.join(str(i) for i in index)}]"
        raise InputError(f"{label} = {array[index]:.6g} rad is beyond the {MAX_POSITION:.0e} rad "
                         f"(about {MAX_POSITION / (2 * np.pi):,.0f} turns) a joint position may "
                         f"have: is it in degrees, encoder counts or another unit?")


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


def waypoints(value: Any, num_joints: int | None = None, *, minimum: int = 2,
              name: str = "waypoints", joint_names: Sequence[str] | None = None) -> np.ndarray:
    """Joint positions (M, N) [rad], one row per waypoint, M >= ``minimum``, all finite.

    ``num_joints``: the N required (None: any N >= 1); ``joint_names`` name the columns in the
    message about a non-finite value.
    """
    shape = f"(M, {num_joints})" if num_joints is not None else "(M, N)"
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise InputError(f"{name} must be an {shape} array of joint positions [rad], one row per "
                         f"waypoint, not ragged or non-numeric input; got {value!r:.200}") from error
    if array.ndim != 2 or array.shape[1] < 1 or (num_joints is not None and array.shape[1] != num_joints):
        raise InputError(f"{name} must be an {shape} array of joint positions [rad], i.e. a 2-D "
                         f"array (waypoints x joints), one row per waypoint; got shape {array.shape}")
    if array.shape[0] < minimum:
        raise InputError(f"need at least {minimum} waypoints with at least one joint, got shape "
                         f"{array.shape}")
    bad = np.argwhere(~np.isfinite(array))
    if bad.size:
        (i, j), v = bad[0], array[tuple(bad[0])]
        joint = joint_names[j] if joint_names is not None else j + 1
        raise InputError(f"{name}[{i}][{j}] = {v} is not finite (waypoint {i + 1}, joint {joint} "
                         f"is {v}); waypoints must be finite")
    _require_positions(name, array)
    return array


def positive_limit(name: str, value: Any, num_joints: int) -> np.ndarray:
    """A scalar or per-joint limit, broadcast to (num_joints,), finite and > 0."""
    if value is None:
        raise InputError(f"{name} is required (scalar or one value per joint)")
    array = np.asarray(value, dtype=float)
    if array.ndim == 0:
        array = np.full(num_joints, float(array))
    array = joint_vector(name, array, num_joints)
    bad = np.flatnonzero(array <= 0)
    if bad.size:
        raise InputError(f"{name}[{bad[0]}] = {array[bad[0]]} must be positive")
    return array


# ---------------------------------------------------------------------------------------
# robots and sample budgets


def require_robot(robot: Any) -> None:
    """``robot`` must look like an ``ElasticRobot`` (joints, names, required order)."""
    if not all(hasattr(robot, a) for a in ("num_joints", "required_order", "joint_names")):
        raise InputError(f"robot must be an ElasticRobot (e.g. models.load('lbr2') or "
                         f"dynamics.ElasticRobot.from_file(path)), got {robot!r}")


def max_rate(span: float) -> float:
    """The highest rate [Hz] whose grid over ``span`` [s] stays within MAX_SAMPLES."""
    return MAX_SAMPLES / max(span, 1e-300)


def require_sample_budget(samples: float, grid: str, remedy: str) -> None:
    """Refuse a grid of more than MAX_SAMPLES samples: ``grid`` says which grid ("rate=1e+09
    Hz over 2.4 s"), ``remedy`` what to change."""
    if samples > MAX_SAMPLES:
        raise InputError(f"{grid} gives {samples:.3g} samples, more than the {MAX_SAMPLES:,} "
                         f"allowed: {remedy}")


# ---------------------------------------------------------------------------------------
# input files and the values in them


def require_input_file(path: str | os.PathLike, kind: str) -> int:
    """``path`` must be an existing regular file of at most MAX_INPUT_BYTES; returns its size.
    ``kind`` names it ("trajectory", "waypoint"). Nothing is opened: a FIFO or a device is
    refused as "not a regular file" (reading it could block or never end)."""
    try:
        info = os.stat(path)
    except FileNotFoundError:
        if os.path.islink(path):
            raise FileNotFoundError(f"{kind} file '{path}' is a symbolic link to '{os.readlink(path)}', "
                                    f"which does not exist") from None
        raise FileNotFoundError(f"{kind} file '{path}' not found") from None
    except OSError as err:
        raise OSError(f"{kind} file '{path}' cannot be read: {err.strerror or err}") from None
    if stat.S_ISDIR(info.st_mode):
        raise IsADirectoryError(f"{kind} file '{path}' is a directory")
    if not stat.S_ISREG(info.st_mode):
        what = ("a FIFO" if stat.S_ISFIFO(info.st_mode) else "a device" if
                stat.S_ISCHR(info.st_mode) or stat.S_ISBLK(info.st_mode) else "a special file")
        raise InputError(f"{kind} file '{path}' is not a regular file ({what}); give a file on disk")
    if info.st_size > MAX_INPUT_BYTES:
        raise InputError(f"{kind} file '{path}' has {_size(info.st_size)}, more than the "
                         f"{_size(MAX_INPUT_BYTES)} an input file may have (MAX_INPUT_BYTES)")
    return int(info.st_size)


def _size(count: int) -> str:
    for unit, scale in (("GiB", 1024**3), ("MiB", 1024**2), ("KiB", 1024)):
        if count >= scale:
            return f"{count / scale:.3g} {unit}"
    return f"{count} bytes"


def _declared(stream: IO[bytes], label: str) -> tuple[tuple[int, ...], np.dtype]:
    """Shape and dtype an NPY header declares, read without loading the data."""
    fmt = np.lib.format
    try:
        version = fmt.read_magic(stream)
        if version == (1, 0):
            shape, _, dtype = fmt.read_array_header_1_0(stream)
        elif version == (2, 0):
            shape, _, dtype = fmt.read_array_header_2_0(stream)
        else:
            raise ValueError(f"NPY format version {version[0]}.{version[1]} is not supported")
    except (ValueError, OSError, EOFError, zipfile.BadZipFile, SyntaxError) as err:
        raise InputError(f"{label}: not a readable NPY array ({err})") from None
    return tuple(int(n) for n in shape), np.dtype(dtype)


def _array_bytes(shape: tuple[int, ...], dtype: np.dtype) -> int:
    count = 1
    for n in shape:
        count *= n
    return count * dtype.itemsize


def require_array_budget(path: str | os.PathLike) -> None:
    """Read the headers of an NPZ archive's (or an NPY file's) arrays, without loading them:
    every member must be an NPY array (numpy reads any member that starts like one as an
    array, whatever its name, and hands out the others as raw bytes); arrays of Python objects
    are refused, and so are declared sizes whose sum exceeds MAX_INPUT_BYTES (a huge header, a
    compressed bomb), naming the array and its size."""
    total, members = 0, []
    try:
        if zipfile.is_zipfile(path):
            with zipfile.ZipFile(path) as archive:
                infos = archive.infolist()
                if len(infos) > MAX_NPZ_MEMBERS:
                    raise InputError(f"{path}: an NPZ archive of {len(infos):,} members, more than the "
                                     f"{MAX_NPZ_MEMBERS:,} an input file may have")
                for info in infos:
                    key = info.filename[:-4] if info.filename.endswith(".npy") else info.filename
                    with archive.open(info) as stream:
                        if stream.read(len(np.lib.format.MAGIC_PREFIX)) != np.lib.format.MAGIC_PREFIX:
                            raise InputError(f"{path}: member '{key[:80]}' is not an NPY array (raw bytes); "
                                             f"an NPZ input holds arrays only (np.savez)")
                    with archive.open(info) as stream:
                        shape, dtype = _declared(stream, f"{path}: array '{key[:80]}'")
                    members.append((key, shape, dtype, _array_bytes(shape, dtype)))
        else:
            with open(path, "rb") as stream:
                shape, dtype = _declared(stream, str(path))
            members.append(("the array", shape, dtype, _array_bytes(shape, dtype)))
    except (OSError, zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, ValueError, NotImplementedError) as err:
        if isinstance(err, InputError):
            raise
        raise InputError(f"{path}: not a readable NPZ/NPY file ({err})") from None
    for key, shape, dtype, size in members:
        if dtype.hasobject:
            raise InputError(f"{path}: array '{key[:80]}' holds Python objects; arrays must be numbers "
                             f"(joint_names: strings)")
        total += size
        if total > MAX_INPUT_BYTES:
            raise InputError(f"{path}: array '{key[:80]}' declares shape {shape} of {dtype}, {_size(size)}; "
                             f"the arrays of an input file may hold at most {_size(MAX_INPUT_BYTES)} "
                             f"(MAX_INPUT_BYTES): not loaded")


def sample_times(t: np.ndarray) -> None:
    """Time stamps t (T,) [s] of a file, finite and increasing: they count from the first
    stamp (stamps since an epoch are fine; their rounding is the noise model's,
    :mod:`planner.samples.noise`), over at most MAX_TIME, with a median step below
    MAX_SAMPLE_STEP (else the message names the value and what to change)."""
    span = t - t[0]
    big = np.flatnonzero(np.abs(span) > MAX_TIME)
    if big.size:
        k = int(big[0])
        raise InputError(f"t[{k}] = {t[k]:.6g} s, {span[k]:.3g} s after the first stamp: a log may "
                         f"span at most {MAX_TIME:.0e} s (116 days); give t in seconds")
    if len(t) < 2:
        return
    median = float(np.median(np.diff(t)))
    if median >= MAX_SAMPLE_STEP:
        raise InputError(
            f"t advances by {median:g} per sample (median step, from t = {t[0]:.9g}): samples "
            f"{MAX_SAMPLE_STEP:g} s or more apart cannot resolve elastic motor torques; if t is "
            f"in milliseconds, divide it by 1000 (t must be in seconds)")


def sample_values(t: np.ndarray, qd: np.ndarray, labels: Sequence[Sequence[str]]) -> None:
    """Finite file samples qd (T, G+1, N): |q| <= MAX_POSITION [rad] and |q^(k)| <=
    MAX_DERIVATIVE [rad/s^k]; ``labels[k][j]`` names order k of joint j in the message."""
    bound = np.r_[MAX_POSITION, np.full(qd.shape[1] - 1, MAX_DERIVATIVE)][None, :, None]
    big = np.argwhere(np.abs(qd) > bound)
    if not big.size:
        return
    k, d, j = (int(i) for i in big[0])
    unit = "rad" if d == 0 else "rad/s" if d == 1 else f"rad/s^{d}"
    sample = f"{labels[d][j]} is {qd[k, d, j]:.6g} {unit} at sample {k} (t = {t[k]:g} s)"
    if d == 0:
        raise InputError(f"{sample}: beyond the {MAX_POSITION:.0e} rad (about "
                         f"{MAX_POSITION / (2 * np.pi):,.0f} turns) a joint position may have; is "
                         f"it in degrees, encoder counts or another unit, or corrupt?")
    raise InputError(f"{sample}: beyond {MAX_DERIVATIVE:.0e}, where the inverse dynamics would "
                     f"overflow double precision; is the column in the right unit, or corrupt?")


def degrees_hint(robot: ElasticRobot, q: np.ndarray, what: str = "the log") -> str | None:
    """A hint for joint positions ``q`` (T, N) [rad] that only make sense in degrees: some
    sample outside its joint's range (or |q| > 2 pi), and every sample within its range once
    divided by 57.3 -- the whole log, not its start and goal only; else None."""
    q = np.asarray(q, dtype=float)
    lower, upper = np.asarray(robot.joint_lower), np.asarray(robot.joint_upper)
    low, high = q.min(axis=0), q.max(axis=0)
    outside = (low < lower) | (high > upper) | (np.maximum(-low, high) > 2 * np.pi)
    radians_low, radians_high = low / 57.29577951308232, high / 57.29577951308232
    if not np.any(outside) or not np.all((radians_low >= lower) & (radians_high <= upper)):
        return None
    j = int(np.flatnonzero(outside)[0])
    return (f"{what} looks like degrees: joint {robot.joint_names[j]} reaches {low[j]:.4g}..{high[j]:.4g}, "
            f"outside its range [{lower[j]:.4g}, {upper[j]:.4g}] rad, while in radians every joint of "
            f"every sample is within its range; give the positions (and derivatives) in radians")


def range_violation(robot: ElasticRobot, label: str, q: np.ndarray) -> str | None:
    """The message for the first joint of ``q`` [rad] outside its range (beyond the rounding
    POSITION_ROUNDING tolerates), or None; with a hint when the values look like degrees (some
    |q| > 2 pi, and q / 57.3 in range)."""
    lower, upper = np.asarray(robot.joint_lower), np.asarray(robot.joint_upper)
    rounding = np.where(upper > lower, POSITION_ROUNDING * np.maximum(upper - lower, 1.0), 0.0)
    bad = np.flatnonzero((q < lower - rounding) | (q > upper + rounding))
    if not bad.size:
        return None
    j, hint = bad[0], ""
    radians = np.asarray(q, dtype=float) / 57.29577951308232
    if np.any(np.abs(q) > 2 * np.pi) and np.all((radians >= lower) & (radians <= upper)):
        hint = f" (the values look like degrees: in radians they are {', '.join(f'{x:.4g}' for x in radians)})"
    return (f"{label}: joint {robot.joint_names[j]} = {q[j]:.6g} rad is outside its range "
            f"[{lower[j]:.6g}, {upper[j]:.6g}] rad{hint}")
