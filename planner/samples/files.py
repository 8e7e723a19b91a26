"""Trajectory files in: sampled motions (CSV, NPZ) and waypoints (CSV, NPY). No dynamics runs here.

Trajectories (:func:`load_trajectory`)
    CSV   header row (UTF-8, a byte-order mark is fine), then one row per sample: ``t`` [s],
          one column per joint named ``<joint>`` or ``q_<joint>`` [rad], optionally
          derivative columns ``q_dot_<joint>``, ``q_ddot_<joint>``, ``q_d3_<joint>``, ...
          [rad/s^k] -- each order for every joint or for none, consecutive from q_dot --
          and the other columns an export writes (``theta_``, ``theta_dot_``, ``tau_``,
          ``u_<joint>``; ignored). Any other column, a column naming a joint the robot does
          not have, a duplicate column, or ``<joint>`` and ``q_<joint>`` with different
          values are refused.
    NPZ   ``t`` (T,), ``q`` (T, N), optionally ``qd`` (T, K+1, N) with qd[:, k] the k-th
          derivative (or ``q_dot``, ``q_ddot``, ``q_d3``, ... arrays (T, N), as
          ``export_feedforward`` writes), optionally ``joint_names`` (N,): columns are
          mapped by these names (a permutation of the robot's joints is reordered, the
          report says so; other names are refused), by position without them.

The samples become a :class:`planner.samples.sampled.SampledTrajectory` (exact
interpolation; see there), with the print precision of each CSV column
(:mod:`planner.samples.precision`: the noise of a log's reconstruction); NPZ arrays are binary
floats (full precision). Whether they are dense enough for the robot's dynamics is measured
by the limit check (the interpolation uncertainty, :mod:`planner.limits.uncertainty`).

    bag   a ROS 2 bag (a rosbag2 folder, .db3 or .mcap): the sensor_msgs/JointState messages
          of one topic, joints mapped by name, t from the header stamps
          (:mod:`planner.samples.bags`).

Waypoints (:func:`read_joint_vectors`): CSV rows (a header row naming the joints maps the
columns by name) or an NPY (M, N) array [rad]. Poses (:func:`read_poses`): CSV rows x, y, z
[m] and optionally roll, pitch, yaw [rad] (a header row, if any, names them), or an NPY (M, 3)
or (M, 6) array.
"""

from __future__ import annotations

import csv
import re
import zipfile
import zlib
from pathlib import Path
from typing import TYPE_CHECKING, Sequence

import numpy as np

from .. import _validate
from .._validate import InputError, is_number
from .input_files import require_array_budget, require_input_file
from .defects import find_defects
from .noise import noise_model, quantization
from .sampled import SampledTrajectory, derivative_name, validate_samples as _validate_stamps
from .bags import is_bag, read_bag
from .csv_table import read_table

from .precision import column_precision

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["MAX_WAYPOINT_BYTES", "OUTPUT_ONLY", "POSE_COLUMNS", "load_trajectory", "read_joint_vectors",
           "read_poses"]

#: exported columns that carry no input (ignored when a file is read back)
OUTPUT_ONLY = ("theta", "theta_dot", "tau", "u")
#: the largest CSV waypoint or pose file [bytes] (about 40,000 waypoints of 7 joints): its cells
#: are parsed as Python strings, some 19 times the file's size in memory
MAX_WAYPOINT_BYTES = 4 * 1024**2


def _order_of(prefix: str) -> int | None:
    """Derivative order of a column prefix (inverse of :func:`derivative_name`)."""
    if prefix in ("q", "q_dot", "q_ddot"):
        return ("q", "q_dot", "q_ddot").index(prefix)
    match = re.fullmatch(r"q_d([1-9][0-9]*)", prefix)
    return int(match.group(1)) if match and int(match.group(1)) >= 3 else None


def _read_text_rows(path: Path) -> list[tuple[int, list[str]]]:
    """(line number, cells) of a CSV file (UTF-8, BOM allowed); blank and '#' comment
    lines dropped."""
    try:
        with path.open(newline="", encoding="utf-8-sig") as f:
            text = f.read()
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text CSV file (binary, or not UTF-8)") from None
    if "\x00" in text:
        raise InputError(f"{path}: not a text CSV file (it contains NUL bytes)")
    rows = [(n + 1, [c.strip() for c in r]) for n, r in enumerate(csv.reader(text.splitlines()))]
    return [(n, r) for n, r in rows if any(r) and not r[0].startswith("#")]


def _numbers(path: Path, rows: list[tuple[int, list[str]]], header: list[str]) -> np.ndarray:
    """The table of rows as floats; a bad cell is named by line and column."""
    for n, r in rows:
        if len(r) != len(header):
            raise InputError(f"{path}: line {n} has {len(r)} fields, the header {len(header)}")
    try:
        return np.array([r for _, r in rows], dtype=float).reshape(len(rows), len(header))
    except ValueError:
        for n, r in rows:
            for c, cell in enumerate(r):
                if not is_number(cell):
                    raise InputError(f"{path}: line {n}, column '{header[c]}': "
                                     f"{cell!r} is not a number") from None
        raise


def _separator_hint(header: list[str]) -> str:
    if len(header) == 1:
        for sep, name in ((";", "semicolons"), ("\t", "tabs"), (" ", "spaces")):
            if sep in header[0]:
                return f" (it seems separated by {name}; columns must be separated by commas)"
    return ""


def _split_column(name: str, joints: list[str]) -> tuple[str, str] | None:
    """(prefix, joint) with name == joint or prefix + '_' + joint, the longest joint first."""
    for joint in sorted(joints, key=len, reverse=True):
        if name == joint:
            return "", joint
        if name.endswith("_" + joint) and len(name) > len(joint) + 1:
            return name[:-len(joint) - 1], joint
    return None


def _unknown_column(path: Path, name: str, robot_name: str, joints: list[str]) -> InputError:
    listing = ", ".join(joints)
    match = re.fullmatch(r"(q_ddot|q_dot|q_d[0-9]+|theta_dot|theta|tau|u|q)_(.+)", name)
    if match:
        return InputError(f"{path}: column '{name}' names joint '{match.group(2)}', which robot "
                          f"{robot_name} does not have (its joints: {listing})")
    return InputError(
        f"{path}: column '{name}' is not 't', a joint of robot {robot_name} ({listing}; as "
        f"'<joint>' or 'q_<joint>'), a derivative column (q_dot_<joint>, q_ddot_<joint>, "
        f"q_d3_<joint>, ...) or an exported column (theta_, theta_dot_, tau_, u_<joint>)")


def _csv_header(path: Path, joints: list[str], header: list[str]) -> dict[str, int]:
    """Column name -> index; a header that names no columns, repeats one or lacks t is refused."""
    if all(is_number(c) for c in header):
        raise InputError(f"{path}: no header row; the first row must name the columns: t, then "
                         f"<joint> or q_<joint> for the joints {', '.join(joints)}")
    seen: dict[str, int] = {}
    for c, name in enumerate(header):
        if name in seen:
            raise InputError(f"{path}: column '{name}' appears twice (columns {seen[name] + 1} "
                             f"and {c + 1}); every column name must be unique")
        seen[name] = c
    if "t" not in seen:
        raise InputError(f"{path}: no 't' column (time [s]){_separator_hint(header)}; the header "
                         f"is {_listing(header)}")
    return seen


def _read_csv(path: Path, robot_name: str, joints: list[str]):
    header, data, text = read_table(path, lambda h: _csv_header(path, joints, h))
    seen = _csv_header(path, joints, header)
    if not len(data):
        raise InputError(f"{path}: no data rows below the header")
    columns: dict[tuple[int, int], list[int]] = {}  # (order, joint) -> header indices
    for c, name in enumerate(header):
        if name == "t":
            continue
        split = _split_column(name, joints)
        order = None if split is None else (0 if split[0] == "" else _order_of(split[0]))
        if split is not None and order is None and split[0] in OUTPUT_ONLY:
            continue  # theta_/tau_/... columns of an export: not input
        if order is None:
            raise _unknown_column(path, name, robot_name, joints)
        columns.setdefault((order, joints.index(split[1])), []).append(c)
    for (order, j), cs in columns.items():  # <joint> and q_<joint>
        if len(cs) > 1 and not np.array_equal(data[:, cs[0]], data[:, cs[1]]):
            raise InputError(f"{path}: columns '{header[cs[0]]}' and '{header[cs[1]]}' both give "
                             f"joint {joints[j]}'s position but differ; keep one of them")
    missing = [joints[j] for j in range(len(joints)) if (0, j) not in columns]
    if missing:
        raise InputError(f"{path}: no column for joint(s) {', '.join(missing)} (expected '<joint>' "
                         f"or 'q_<joint>' for the joints {', '.join(joints)} of robot "
                         f"{robot_name}){_separator_hint(header)}; the header is {_listing(header)}")
    orders = sorted({order for order, _ in columns})
    for order in orders:
        have = [joints[j] for j in range(len(joints)) if (order, j) in columns]
        if len(have) != len(joints):
            raise InputError(
                f"{path}: {derivative_name(order)} columns for joint(s) {', '.join(have)} only: "
                f"give {derivative_name(order)}_<joint> for every joint of robot {robot_name} "
                f"({', '.join(joints)}) or for none")
    if orders != list(range(len(orders))):
        gap = next(k for k in range(len(orders) + 1) if k not in orders)
        raise InputError(f"{path}: {derivative_name(orders[-1])} columns without "
                         f"{derivative_name(gap)} columns: derivative orders must be consecutive")
    qd = np.stack([data[:, [columns[(k, j)][0] for j in range(len(joints))]] for k in orders], axis=1)
    labels = [[f"{derivative_name(k)} of joint {joints[j]} (column {header[columns[(k, j)][0]]})"
               for j in range(len(joints))] for k in orders]
    precision = _precision(text, data, [[columns[(k, j)][0] for j in range(len(joints))] for k in orders],
                           seen["t"])
    return data[:, seen["t"]], qd, labels, [], precision


def _precision(text: list[list[str]], data, columns: list[list[int]], t_column: int) -> dict:
    """The print precision of the columns (:mod:`planner.samples.precision`) from the text cells
    ``text`` (rows): rounding units (orders, N), the digits of the q columns, the unit of t."""
    units = np.zeros((len(columns), len(columns[0])))
    digits = []
    for k, row in enumerate(columns):
        for j, c in enumerate(row):
            d, units[k, j] = column_precision([r[c] for r in text], data[:, c])
            if k == 0:
                digits.append(d)
    return {"printed": units, "digits": digits,
            "stamp_unit": column_precision([r[t_column] for r in text], data[:, t_column])[1]}


def _npz_arrays(path: Path) -> dict[str, np.ndarray]:
    require_array_budget(path)  # the headers' declared sizes, before loading
    try:
        archive = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError, zipfile.BadZipFile) as err:
        raise InputError(f"{path}: not a readable NPZ file ({err})") from None
    if not isinstance(archive, np.lib.npyio.NpzFile):
        raise InputError(f"{path}: not an NPZ archive (a single array); save it with np.savez")
    arrays = {}
    with archive:
        for key in archive.files:
            try:  # the headers are read: Python objects are refused there
                arrays[key] = archive[key]
            except (ValueError, OSError, EOFError, zipfile.BadZipFile, zlib.error) as err:
                raise InputError(f"{path}: array '{key}' cannot be read, truncated or damaged "
                                 f"({str(err)[:200]})") from None
    return arrays


def _numeric(path: Path, key: str, array: np.ndarray) -> np.ndarray:
    if array.dtype.kind not in "biuf":
        raise InputError(f"{path}: array '{key}' has dtype {array.dtype} ({'strings' if array.dtype.kind in 'US' else 'not real numbers'}); "
                         f"expected real numbers")
    return np.asarray(array, dtype=float)


def _joint_order(path: Path, arrays: dict, robot_name: str, joints: list[str]) -> tuple[list[int] | None, list[str]]:
    """Column permutation from the file's ``joint_names`` (None: by position), and notes."""
    if "joint_names" not in arrays:
        return None, []
    names = arrays["joint_names"]
    if names.dtype.kind not in "US" or names.ndim != 1:
        raise InputError(f"{path}: joint_names must be a 1-D array of strings, got dtype "
                         f"{names.dtype} and shape {names.shape}")
    names = [str(n) for n in names]
    if names == joints:
        return None, []
    unknown = [n for n in names if n not in joints]
    repeated = sorted({n for n in names if names.count(n) > 1})
    missing = [j for j in joints if j not in names]
    if unknown or repeated or missing:
        what = "; ".join(part for part in (
            unknown and f"unknown {', '.join(unknown)}", repeated and f"repeated {', '.join(repeated)}",
            missing and f"missing {', '.join(missing)}") if part)
        raise InputError(f"{path}: joint_names ({', '.join(names)}) do not match the joints of robot "
                         f"{robot_name} ({', '.join(joints)}): {what}")
    note = (f"{path}: columns reordered by the file's joint_names ({', '.join(names)}) to the "
            f"robot's joint order ({', '.join(joints)})")
    return [names.index(j) for j in joints], [note]


def _read_npz(path: Path, robot_name: str, joints: list[str]):
    arrays = _npz_arrays(path)
    for key in ("t", "q"):
        if key not in arrays:
            raise InputError(f"{path}: missing array '{key}'; it has {', '.join(arrays) or 'none'}")
    single = arrays["q"].dtype == np.float32  # float32 storage: its spacing is the quantum
    t, q = _numeric(path, "t", arrays["t"]), _numeric(path, "q", arrays["q"])
    n = len(joints)
    if t.ndim != 1:
        raise InputError(f"{path}: t must have shape (T,), got {t.shape}")
    order, notes = _joint_order(path, arrays, robot_name, joints)
    if q.ndim != 2 or q.shape != (len(t), n):
        raise InputError(f"{path}: q must have shape ({len(t)}, {n}) (T samples, the joints "
                         f"{', '.join(joints)} of robot {robot_name}), got {q.shape}")
    series = [q]
    while derivative_name(len(series)) in arrays:
        key = derivative_name(len(series))
        d = _numeric(path, key, arrays[key])
        if d.shape != q.shape:
            raise InputError(f"{path}: {key} must have the shape of q {q.shape}, got {d.shape}")
        series.append(d)
    qd = np.stack(series, axis=1)
    array_of = [f"{derivative_name(k)}[:, {{c}}]" for k in range(len(series))]
    if "qd" in arrays:
        full = _numeric(path, "qd", arrays["qd"])
        if full.ndim != 3 or full.shape[0] != len(t) or full.shape[2] != n:
            raise InputError(f"{path}: qd must have shape ({len(t)}, K+1, {n}), got {full.shape}")
        for k in range(min(full.shape[1], len(series))):
            if not np.allclose(full[:, k], qd[:, k], rtol=1e-12, atol=1e-12 * np.abs(qd[:, k]).max()):
                raise InputError(f"{path}: qd[:, {k}] differs from the array {derivative_name(k)}")
        qd = full
        array_of = [f"qd[:, {k}, {{c}}]" for k in range(qd.shape[1])]
    column = order or list(range(n))
    labels = [[f"{derivative_name(k)} of joint {joints[j]} (array {array_of[k].format(c=column[j])})"
               for j in range(n)] for k in range(qd.shape[1])]
    return t, qd[:, :, column], labels, notes, {"single": bool(single)}


def _require_file(path: Path, kind: str) -> None:
    require_input_file(path, kind)  # a regular file within the input budget


def _listing(names: list[str], shown: int = 8) -> str:
    return ", ".join(names[:shown]) + (f", ... ({len(names)} columns)" if len(names) > shown else "")


def load_trajectory(path: str | Path, robot: ElasticRobot, *, topic: str | None = None,
                    time_jitter: float | None = None) -> SampledTrajectory:
    """Read a CSV, NPZ or ROS 2 bag trajectory for ``robot`` (formats: the module docstring;
    bags: :mod:`planner.samples.bags`, ``topic`` their JointState topic) with its noise model
    (:mod:`planner.samples.noise`; ``time_jitter`` [s]: a stated std of the values' times);
    bad files raise :class:`InputError` naming the file and the column, array, topic or joint."""
    jitter = 0.0 if time_jitter is None else _validate.non_negative_number("time_jitter", time_jitter, "s")
    path = Path(path)
    joints = list(robot.joint_names)
    suffix = path.suffix.lower()
    if is_bag(path):
        t, qd, labels, notes, precision = read_bag(path, robot.name, joints, topic)
        return _sampled(path, robot, t, qd, labels, notes, precision, jitter)
    if path.is_dir():
        raise InputError(f"{path}: a directory, but not a ROS 2 bag (it has no metadata.yaml)")
    if topic is not None:
        raise InputError(f"{path}: --topic (topic=) applies to ROS 2 bags only, not to {suffix or 'this'} files")
    _require_file(path, "trajectory")
    if suffix == ".csv":
        t, qd, labels, notes, precision = _read_csv(path, robot.name, joints)
    elif suffix == ".npz":
        t, qd, labels, notes, precision = _read_npz(path, robot.name, joints)
    else:
        raise InputError(f"{path}: unknown trajectory format '{suffix}'; use .csv, .npz or a ROS 2 "
                         f"bag (a folder with metadata.yaml, .db3, .mcap)")
    return _sampled(path, robot, t, qd, labels, notes, precision, jitter)


def _sampled(path: Path, robot: ElasticRobot, t, qd, labels, notes, precision,
             jitter: float) -> SampledTrajectory:
    try:
        t, qd, quanta, notes = _without_defects(path, t, qd, labels, notes, precision)
        _validate_stamps(t, qd, labels)
        noise = noise_model(t, qd, time_jitter=jitter, quanta=quanta, **precision)
        return SampledTrajectory(t, qd, order=robot.required_order, joint_names=robot.joint_names,
                                 labels=labels, notes=notes, source=str(path), noise=noise)
    except ValueError as err:  # the samples' own validation (and scipy's, for odd data)
        raise InputError(f"{path}: {err}") from None


def _without_defects(path: Path, t, qd, labels, notes, precision):
    """The rows that are samples of the motion (the logger's defects left out, with a note:
    :mod:`planner.samples.defects`, one rule for every reader), the quantization of their
    columns, the notes."""
    t, qd = np.asarray(t, float), np.asarray(qd, float)
    quanta = None
    if (len(t) > 2 and qd.ndim == 3 and qd.shape[0] == len(t) and np.all(np.isfinite(t))
            and np.all(np.diff(t) >= 0) and np.all(np.isfinite(qd))):  # else the samples'
        # validation names what is wrong
        quanta = quantization(qd, precision.get("printed"), precision.get("single", False))
        defects = find_defects(t, qd, quanta[0][0], labels)
        if len(defects.stale) or len(defects.twice):
            keep = defects.kept
            t, qd, notes = t[keep], qd[keep], [*notes, *defects.notes(str(path))]
    return t, qd, quanta, notes


def _rows_of_numbers(path: Path, kind: str) -> tuple[np.ndarray, list[str] | None]:
    """The table (M, C) of a CSV or NPY file of ``kind`` ("waypoint", "pose"), and the CSV's
    header row (None: the first row is numbers, or an NPY file)."""
    size = require_input_file(path, kind)
    if path.suffix.lower() == ".npy":
        require_array_budget(path)
        try:
            w = np.load(path, allow_pickle=False)
        except (ValueError, OSError, EOFError) as err:
            raise InputError(f"{path}: not a readable NPY file of numbers ({err})") from None
        if not isinstance(w, np.ndarray):
            raise InputError(f"{path}: not a single NPY array")
        return np.atleast_2d(_numeric(path, f"{kind}s", w)), None
    if size > MAX_WAYPOINT_BYTES:
        raise InputError(f"{path}: a {kind} file of {size:,} bytes, more than the {MAX_WAYPOINT_BYTES:,} "
                         f"accepted (MAX_WAYPOINT_BYTES); give fewer {kind}s")
    rows = _read_text_rows(path)
    if not rows:
        raise InputError(f"{path}: no {kind}s (empty file)")
    if all(is_number(c) for c in rows[0][1]):
        return _numbers(path, rows, [f"{k + 1}" for k in range(len(rows[0][1]))]), None
    header, body = rows[0][1], rows[1:]
    return _numbers(path, body, header), header


def read_joint_vectors(path: str | Path, joints: int | Sequence[str]) -> np.ndarray:
    """Waypoints (M, N) [rad] from a CSV or NPY file.

    CSV: one joint vector per row; with a header row naming the joints (``<joint>`` or
    ``q_<joint>``, any order) the columns are mapped by name, without one by position.
    ``joints``: the robot's joint names (or just their number: then no names are known).
    """
    path = Path(path)
    names = None if isinstance(joints, (int, np.integer)) else list(joints)
    n = len(names) if names is not None else int(joints)
    w, header = _rows_of_numbers(path, "waypoint")
    if header is not None:
        w = w[:, _waypoint_columns(path, header, names)]
    return _validate.waypoints(np.atleast_2d(np.asarray(w, dtype=float)), n, minimum=1,
                               name=f"{path}: waypoints", joint_names=names)


POSE_COLUMNS = ("x", "y", "z", "roll", "pitch", "yaw")


def read_poses(path: str | Path) -> np.ndarray:
    """Poses (M, 3) or (M, 6) from a CSV or NPY file: one per row, x, y, z [m] of the frame's
    origin in the world, optionally roll, pitch, yaw [rad] (Drake's RollPitchYaw); a CSV header
    row, if any, names these columns in this order."""
    path = Path(path)
    poses, header = _rows_of_numbers(path, "pose")
    if header is not None and tuple(h.lower() for h in header) not in (POSE_COLUMNS[:3], POSE_COLUMNS):
        raise InputError(f"{path}: header {','.join(header)}: pose columns are x,y,z or "
                         f"x,y,z,roll,pitch,yaw (in that order)")
    if poses.ndim != 2 or poses.shape[1] not in (3, 6) or not len(poses):
        raise InputError(f"{path}: poses must be rows of x,y,z [m] or x,y,z,roll,pitch,yaw [m, rad], "
                         f"got an array of shape {poses.shape}")
    bad = np.argwhere(~np.isfinite(poses))
    if bad.size:
        m, c = (int(i) for i in bad[0])
        raise InputError(f"{path}: pose {m + 1}, {POSE_COLUMNS[c]} = {poses[m, c]} is not finite")
    return poses


def _waypoint_columns(path: Path, header: list[str], names: list[str] | None) -> list[int]:
    """Header indices of the robot's joints, by name."""
    if names is None:
        raise InputError(f"{path}: a header row ({', '.join(header)}) needs the robot's joint names")
    index: dict[str, int] = {}
    for c, cell in enumerate(header):
        joint = cell[2:] if cell.startswith("q_") and cell[2:] in names else cell
        if joint not in names:
            raise InputError(f"{path}: header column '{cell}' names no joint of the robot "
                             f"({', '.join(names)}); name the columns by joint, or leave the "
                             f"header out to map them by position")
        if joint in index:
            raise InputError(f"{path}: joint {joint} has two columns ({header[index[joint]]}, {cell})")
        index[joint] = c
    missing = [j for j in names if j not in index]
    if missing:
        raise InputError(f"{path}: no column for joint(s) {', '.join(missing)}")
    return [index[j] for j in names]


