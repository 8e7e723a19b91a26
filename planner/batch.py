"""Batch limit checks: many motions of one robot, on an executor (serial, a process pool, or
a Dask cluster), one summary row per motion in input order.

Python::

    rows = planner.check_many("lbr2", ["a.csv", "b.npz", step], executor=None)   # serial
    with planner.batch.local_cluster(2) as client:                  # Dask, 2 worker processes
        rows = planner.check_many(robot, files, executor=client, margin=0.1)
    for index, row in planner.iter_check_many(robot, files, client):  # as results arrive
        ...

Command line (see :func:`add_batch_parser`)::

    limit-check batch FILES... --robot R [--workers N | --scheduler ADDRESS] [--csv OUT] [--json OUT]

pydrake objects do not pickle: what travels to a worker is the robot's *spec*
(:class:`RobotSpec`: a bundled name or a YAML path, drive overrides, later a payload) and the
motion (a file path, or a trajectory object: the toolkit's trajectories are plain
Python/numpy objects). Each worker process loads a robot once per spec (:func:`load_robot`,
an LRU cache) and keeps it.

Row (:class:`Row`): ``file``, ``verdict`` (feasible | violated | undecided | error),
``binding`` (the worst check, e.g. "a2 motor torque"), ``headroom_percent`` (its
``margin_percent``), ``duration`` [s], ``error`` (message, empty when there is none). A bad
file gives an error row with the message ``limit-check check`` prints for it; an internal
error gives one that starts with "internal error:"; neither stops the others.
"""

from __future__ import annotations

import argparse
import atexit
import concurrent.futures
import contextlib
import copy
import csv
import dataclasses
import functools
import hashlib
import json
import logging
import math
import os
import pickle
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Sequence

import yaml

__all__ = ["RobotSpec", "Row", "check_many", "iter_check_many", "load_robot", "local_cluster",
           "connect", "batch_command", "add_batch_parser", "VERDICTS", "FIELDS"]

VERDICTS = ("feasible", "violated", "undecided", "error")
FIELDS = ("file", "verdict", "binding", "headroom_percent", "duration", "error")
#: drive-dependent quantities of a LimitReport (joint ranges are not: "position")
DRIVE_QUANTITIES = ("motor_torque", "motor_velocity", "spring_torque", "deflection")
#: Dask re-runs a task that raised this many times (a worker that dies is a separate matter:
#: the scheduler re-runs its tasks elsewhere, up to ``distributed.scheduler.allowed-failures``)
RETRIES = 2
_LABELS = {"motor_torque": "motor torque", "motor_velocity": "motor velocity",
           "spring_torque": "spring torque", "deflection": "deflection", "position": "joint position"}


def _load_trajectory(path: str | Path, robot: Any) -> Any:
    """The one place this module reaches the planner's trajectory-file reader."""
    from planner.io import load_trajectory

    return load_trajectory(path, robot)


def _input_error(message: str) -> Exception:
    import planner

    return planner.InputError(message)


# ---------------------------------------------------------------------------------------
# the robot spec (what travels to a worker) and the per-process robot cache


def _freeze(drives: dict | Iterable) -> tuple:
    """{joint: {key: value}} (or the frozen form) -> ((joint, ((key, value), ...)), ...)."""
    items = drives.items() if isinstance(drives, dict) else drives
    frozen = []
    for joint, entry in items:
        entry = entry.items() if isinstance(entry, dict) else entry
        frozen.append((str(joint), tuple(sorted((str(k), _plain(v)) for k, v in entry))))
    return tuple(sorted(frozen))


def _plain(value: Any) -> Any:
    """A YAML-writable, hashable value: numbers as float, vectors as tuples, None kept."""
    if value is None or isinstance(value, (str, bool)):
        return value
    if isinstance(value, (list, tuple)) or hasattr(value, "tolist"):
        value = value.tolist() if hasattr(value, "tolist") else value
        return tuple(_plain(v) for v in value) if isinstance(value, (list, tuple)) else float(value)
    return float(value)


@dataclass(frozen=True)
class RobotSpec:
    """A robot as workers can rebuild it: ``source`` (a bundled model's name or an absolute
    YAML path), ``drives`` (overrides of the YAML's joint entries, frozen
    ((joint, ((key, value), ...)), ...); a value None removes the key) and ``payload``
    (reserved for robots that take a payload; used through ``robot.with_payload(payload)``
    where the robot has it). Hashable: it keys the per-process robot cache."""

    source: str
    drives: tuple = ()
    payload: Any = None

    @classmethod
    def of(cls, robot: Any) -> "RobotSpec":
        """A spec from a RobotSpec, a bundled name, a YAML path or an ``ElasticRobot`` (its
        ``source`` YAML: workers reload it from there, in-memory changes do not travel)."""
        if isinstance(robot, RobotSpec):
            return robot
        if isinstance(robot, (str, os.PathLike)):
            import models

            text = os.fspath(robot)
            if text in models.names():
                return cls(text)
            path = Path(text)
            if path.suffix.lower() in (".yaml", ".yml") or path.exists():
                return cls(str(path.resolve()))
            raise _input_error(f"unknown robot '{text}': neither a bundled model "
                               f"({', '.join(models.names())}) nor a YAML file")
        source = getattr(robot, "source", None)
        if source is None or not hasattr(robot, "joint_names"):
            raise _input_error(f"robot must be an ElasticRobot, a RobotSpec, a bundled model's name "
                               f"or a robot YAML path, got {type(robot).__name__}")
        return cls(str(Path(source).resolve()), payload=getattr(robot, "payload", None))

    def with_drives(self, drives: dict) -> "RobotSpec":
        """The same robot with these joint entries changed ({joint: {key: value}}), merged
        over the spec's own overrides."""
        merged = {j: dict(e) for j, e in self.drives}
        for joint, entry in drives.items():
            merged.setdefault(joint, {}).update(entry)
        return dataclasses.replace(self, drives=_freeze(merged))

    @property
    def yaml_path(self) -> Path:
        """The base YAML file (a bundled name resolved)."""
        import models

        return models.path(self.source) if self.source in models.names() else Path(self.source)

    @property
    def name(self) -> str:
        return self.yaml_path.stem

    def yaml_data(self) -> dict:
        """The robot YAML with the drive overrides applied and ``description`` made absolute
        (the file can be written anywhere)."""
        path = self.yaml_path
        if not path.is_file():
            raise FileNotFoundError(f"robot file '{path}' not found")
        data = yaml.safe_load(path.read_text())
        if not isinstance(data, dict) or not isinstance(data.get("joints"), list):
            raise ValueError(f"{path}: expected a robot YAML with a 'joints' list")
        if isinstance(data.get("description"), str):
            data["description"] = str((path.parent / data["description"]).resolve())
        entries = {e.get("name"): e for e in data["joints"] if isinstance(e, dict)}
        for joint, changes in self.drives:
            if joint not in entries:
                raise ValueError(f"{path}: drive change for joint '{joint}', which the robot does "
                                 f"not have (joints: {', '.join(map(str, entries))})")
            for key, value in changes:
                if value is None:
                    entries[joint].pop(key, None)
                else:
                    entries[joint][key] = list(value) if isinstance(value, tuple) else value
        return data

    def write_yaml(self, path: str | Path) -> Path:
        """Write :meth:`yaml_data` to ``path``; returns it."""
        path = Path(path)
        text = (f"# {self.name} with changed drives (from {self.yaml_path}); written by "
                f"planner.batch.RobotSpec\n" + yaml.safe_dump(self.yaml_data(), sort_keys=False))
        path.write_text(text)
        return path


_scratch: list[str] = []


def _scratch_dir() -> Path:
    """This process's directory for robot YAMLs with changed drives (removed at exit)."""
    if not _scratch:
        _scratch.append(tempfile.mkdtemp(prefix="limit-check-drives-"))
        atexit.register(shutil.rmtree, _scratch[0], True)
    return Path(_scratch[0])


@functools.lru_cache(maxsize=16)
def load_robot(spec: RobotSpec) -> Any:
    """The ``ElasticRobot`` of a spec, built once per process and spec (LRU cache of 16).

    A spec with drive overrides is written as a modified copy of its YAML (absolute
    description path) to a scratch directory of this process and loaded from there: the
    robot keeps its name (the file keeps the YAML's stem)."""
    import dynamics

    if spec.drives:
        digest = hashlib.sha1(repr(spec.drives).encode()).hexdigest()[:16]
        folder = _scratch_dir() / digest
        folder.mkdir(exist_ok=True)
        robot = dynamics.ElasticRobot.from_file(spec.write_yaml(folder / f"{spec.name}.yaml"))
    else:
        robot = dynamics.ElasticRobot.from_file(spec.yaml_path)
    if spec.payload is not None:
        if not hasattr(robot, "with_payload"):
            raise _input_error("this version's robots take no payload (RobotSpec.payload must be None)")
        robot = robot.with_payload(spec.payload)
    return robot


# ---------------------------------------------------------------------------------------
# one check (runs on a worker)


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
class _Outcome:
    """What a task returns: the row and, when asked for, every check as
    (joint, quantity, margin_percent, feasible)."""

    row: Row
    checks: tuple = ()


def _one_line(err: BaseException) -> str:
    text = str(err).strip()
    return text.splitlines()[0] if text else type(err).__name__


def _bad_input(err: BaseException, what: str) -> str:
    """The message ``limit-check check`` prints for bad input (its ``_input`` context)."""
    message = _one_line(err)
    return f"missing {message} in {what}" if isinstance(err, KeyError) else message


def _verdict(report: Any) -> str:
    verdict = getattr(report, "verdict", None)
    if verdict in VERDICTS[:3]:
        return verdict
    return "feasible" if report.feasible else "violated"


def _check_task(robot: Any, motion: Any, label: str, margin: float, rate: float,
                detail: bool = False) -> _Outcome:
    """Check one motion; never raises (every failure is an error row).

    ``robot``: a RobotSpec (loaded through the process's cache) or, in this process, the
    robot itself. ``motion``: an absolute file path (``label`` is the path as the user gave
    it, used in messages as ``limit-check check`` would) or a trajectory object."""
    import planner

    try:
        try:
            robot = load_robot(robot) if isinstance(robot, RobotSpec) else robot
        except (ValueError, OSError, KeyError) as err:
            return _Outcome(Row(label, "error", error=_bad_input(err, "robot")))
        if isinstance(motion, str):
            given = str(Path(label))
            try:
                trajectory = _load_trajectory(motion, robot)
            except (ValueError, OSError, KeyError) as err:
                message = _bad_input(err, f"trajectory file {label}")
                return _Outcome(Row(label, "error", error=message.replace(motion, given)))
        else:
            trajectory = motion
        try:
            report = planner.check_limits(robot, trajectory, margin=margin, rate=rate)
        except planner.InputError as err:
            return _Outcome(Row(label, "error", error=_bad_input(err, "the check request")))
        worst = report.worst
        row = Row(label, _verdict(report), f"{worst.joint} {_LABELS.get(worst.quantity, worst.quantity)}",
                  float(worst.margin_percent), float(trajectory.duration), "")
        checks = tuple((c.joint, c.quantity, float(c.margin_percent), bool(c.feasible))
                       for c in report.checks) if detail else ()
        return _Outcome(row, checks)
    except Exception as err:  # a bug, not the file's fault: say so, go on with the others
        return _Outcome(Row(label, "error", error=f"internal error: {type(err).__name__}: {_one_line(err)}"))


# ---------------------------------------------------------------------------------------
# motions and executors


def _portable(trajectory: Any) -> Any:
    """The trajectory, or a shallow copy without the attributes that do not pickle (a Ruckig
    trajectory keeps its ``ruckig.Trajectory``; the check uses none of them)."""
    try:
        pickle.dumps(trajectory)
        return trajectory
    except Exception:
        pass
    clone = copy.copy(trajectory)
    for key, value in list(vars(clone).items()):
        try:
            pickle.dumps(value)
        except Exception:
            delattr(clone, key)
    return clone


def _motions(motions: Iterable[Any], ship: bool) -> list[tuple[Any, str]]:
    """(payload, label) per motion: a path as an absolute path string (label: as given), a
    trajectory object as itself (made picklable when it travels; label motion[i])."""
    out = []
    for i, m in enumerate(motions):
        if isinstance(m, (str, os.PathLike)):
            out.append((str(Path(m).absolute()), os.fspath(m)))
        elif hasattr(m, "derivatives") and hasattr(m, "duration"):
            out.append((_portable(m) if ship else m, f"motion[{i}]"))
        else:
            raise _input_error(f"motion {i} must be a trajectory file path or a trajectory object, "
                               f"got {type(m).__name__}")
    return out


def _is_dask_client(executor: Any) -> bool:
    if type(executor).__module__.split(".")[0] != "distributed":
        return False
    import distributed

    return isinstance(executor, distributed.Client)


def _lost(label: str, err: BaseException) -> _Outcome:
    return _Outcome(Row(label, "error", error=f"internal error: {type(err).__name__}: {_one_line(err)}"))


def _run(executor: Any, tasks: Sequence[tuple]) -> Iterator[tuple[int, _Outcome]]:
    """Run ``_check_task(*task)`` for every task on the executor; yield (index, outcome) as
    they complete (in order when serial). A task the engine loses for good (a worker that
    keeps dying, a cancelled future) gives an internal-error row."""
    if executor is None:
        for i, task in enumerate(tasks):
            yield i, _check_task(*task)
        return
    if _is_dask_client(executor):
        import distributed

        futures = {}
        for i, task in enumerate(tasks):
            future = executor.submit(_check_task, *task, pure=False, retries=RETRIES,
                                     key=f"limit-check-{i}-{os.urandom(6).hex()}")
            futures[future.key] = (i, future)
        try:
            for future in distributed.as_completed([f for _, f in futures.values()]):
                i, _ = futures.pop(future.key)
                try:
                    outcome = future.result()
                except Exception as err:
                    outcome = _lost(tasks[i][2], err)
                future.release()
                yield i, outcome
        finally:
            for _, future in futures.values():  # stopped early: do not leave work behind
                future.cancel()
        return
    if isinstance(executor, concurrent.futures.Executor):
        index = {executor.submit(_check_task, *task): i for i, task in enumerate(tasks)}
        try:
            for future in concurrent.futures.as_completed(index):
                i = index.pop(future)
                try:
                    outcome = future.result()
                except Exception as err:  # e.g. BrokenProcessPool
                    outcome = _lost(tasks[i][2], err)
                yield i, outcome
        finally:
            for future in index:
                future.cancel()
        return
    raise _input_error(f"executor must be None (serial), a concurrent.futures.Executor or a "
                       f"distributed.Client, got {type(executor).__name__}")


def _options(margin: float, rate: float) -> tuple[float, float]:
    """Validate margin and rate here, once, as check_limits would (then no row gets it wrong)."""
    try:
        margin, rate = float(margin), float(rate)
    except (TypeError, ValueError):
        raise _input_error(f"margin and rate must be numbers, got {margin!r}, {rate!r}") from None
    if not (math.isfinite(margin) and 0.0 <= margin < 1.0):
        raise _input_error(f"margin must be a fraction in [0, 1), got {margin!r}")
    if not (math.isfinite(rate) and rate > 0):
        raise _input_error(f"rate must be a positive number [Hz], got {rate!r}")
    return margin, rate


def _tasks(robot: Any, motions: Iterable[Any], executor: Any, margin: float, rate: float,
           detail: bool = False) -> list[tuple]:
    margin, rate = _options(margin, rate)
    serial = executor is None
    if serial and hasattr(robot, "joint_names"):
        spec = robot  # serial: the robot object itself, as given
    else:
        spec = RobotSpec.of(robot)
    return [(spec, payload, label, margin, rate, detail) for payload, label in _motions(motions, not serial)]


def iter_check_many(robot: Any, motions: Iterable[Any], executor: Any = None, *,
                    margin: float = 0.0, rate: float = 1000.0) -> Iterator[tuple[int, Row]]:
    """Check every motion; yield ``(index, Row)`` as results arrive (completion order; in
    input order when serial). Arguments as :func:`check_many`."""
    for i, outcome in _run(executor, _tasks(robot, motions, executor, margin, rate)):
        yield i, outcome.row


def check_many(robot: Any, motions: Iterable[Any], executor: Any = None, *,
               margin: float = 0.0, rate: float = 1000.0) -> list[Row]:
    """Check every motion against the robot's limits; one :class:`Row` per motion, in input
    order, with the verdict ``check_limits`` (and ``limit-check check``) gives it.

    ``robot``: an ElasticRobot (workers reload it from its ``source`` YAML), a bundled name,
    a YAML path or a :class:`RobotSpec`. ``motions``: trajectory file paths (CSV, NPZ)
    and/or trajectory objects. ``executor``: None runs the checks one after the other in
    this process (with the robot object itself); a ``concurrent.futures.Executor`` (e.g. a
    ProcessPoolExecutor) or a ``distributed.Client`` (:func:`local_cluster`,
    :func:`connect`) runs them there. ``margin``, ``rate`` as for ``check_limits``.
    A motion that cannot be read or checked gives an error row; the others go on."""
    tasks = _tasks(robot, motions, executor, margin, rate)
    rows: list[Row | None] = [None] * len(tasks)
    for i, outcome in _run(executor, tasks):
        rows[i] = outcome.row
    return rows  # type: ignore[return-value]


def in_order(results: Iterable[tuple[int, Any]]) -> Iterator[tuple[int, Any]]:
    """Re-order (index, value) pairs that arrive in any order: yield each as soon as it and
    every one before it are there."""
    waiting: dict[int, Any] = {}
    following = 0
    for i, value in results:
        waiting[i] = value
        while following in waiting:
            yield following, waiting.pop(following)
            following += 1


# ---------------------------------------------------------------------------------------
# clusters


#: Dask settings for the workers of :func:`local_cluster` (for workers of your own, see the
#: README: a Dask config file with the same two keys). distributed's nannies start workers
#: with MALLOC_TRIM_THRESHOLD_=65536; setting it turns off glibc's dynamic mmap threshold, so
#: every large temporary array of a check became a fresh mmap with its page faults: 1.4x the
#: CPU time per check (measured on lbr2). None leaves glibc's default. The statistical
#: profiler (a stack sample every 10 ms) costs a few per cent more; it is off.
WORKER_CONFIG = {"distributed.worker.profile.enabled": False,
                 "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}


def _quiet_logs() -> None:
    for name in ("distributed", "tornado", "bokeh"):
        logging.getLogger(name).setLevel(logging.CRITICAL)


@contextlib.contextmanager
def local_cluster(n_workers: int | None = None) -> Iterator[Any]:
    """A Dask ``LocalCluster`` of ``n_workers`` (default os.cpu_count()) single-threaded
    worker processes on 127.0.0.1, no dashboard, logs silenced; yields its Client."""
    import dask
    import distributed

    _quiet_logs()
    workers = n_workers or os.cpu_count() or 1
    # for the cluster's whole life (a nanny restarting a killed worker reads it again)
    with dask.config.set(WORKER_CONFIG), \
            distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                     host="127.0.0.1", dashboard_address=None,
                                     silence_logs=logging.CRITICAL) as cluster, \
            distributed.Client(cluster) as client:
        yield client


@contextlib.contextmanager
def connect(address: str, timeout: float = 10.0) -> Iterator[Any]:
    """A Client of the Dask scheduler at ``address`` (e.g. tcp://host:8786)."""
    import distributed

    _quiet_logs()
    try:
        client = distributed.Client(address, timeout=timeout)
    except (OSError, TimeoutError, ValueError) as err:
        raise _input_error(f"cannot connect to the Dask scheduler at {address}: {_one_line(err)}") from None
    with client:
        yield client


@contextlib.contextmanager
def executor_from_args(args: argparse.Namespace) -> Iterator[Any]:
    """--scheduler ADDRESS -> Client; --workers 0 -> None (this process); --workers N (default
    os.cpu_count()) -> a LocalCluster of N processes."""
    if getattr(args, "scheduler", None):
        with connect(args.scheduler, getattr(args, "timeout", 10.0)) as client:
            yield client
    elif args.workers == 0:
        yield None
    else:
        with local_cluster(args.workers or os.cpu_count() or 1) as client:
            yield client


# ---------------------------------------------------------------------------------------
# output


class AtomicFile:
    """A text file that appears only complete: written to a temporary file in the target's
    directory, moved over the target by ``commit()`` (os.replace); ``discard()`` removes it."""

    def __init__(self, path: str | Path, option: str):
        self.path = Path(path)
        try:
            fd, self._temp = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".tmp",
                                              dir=self.path.parent if str(self.path.parent) else ".")
        except OSError as err:
            raise _input_error(f"cannot write {option} {path}: {err.strerror or err}") from None
        self.file = os.fdopen(fd, "w", newline="", encoding="utf-8")

    def commit(self) -> None:
        self.file.flush()
        os.fsync(self.file.fileno())
        self.file.close()
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(self._temp, 0o666 & ~umask)  # mkstemp made it 0600; a plain file is not
        os.replace(self._temp, self.path)

    def discard(self) -> None:
        if not self.file.closed:
            self.file.close()
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self._temp)


def _cell(value: Any) -> str:
    return "" if value is None else repr(value) if isinstance(value, float) else str(value)


class _CsvSink:
    def __init__(self, stream):
        self.writer = csv.writer(stream, lineterminator="\n")
        self.writer.writerow(FIELDS)
        self.stream = stream

    def row(self, row: Row) -> None:
        self.writer.writerow([_cell(getattr(row, f)) for f in FIELDS])
        self.stream.flush()

    def close(self) -> None:
        pass


class _JsonSink:
    """A JSON array of row objects, one per line (written as the rows come)."""

    def __init__(self, stream):
        self.stream, self.first = stream, True
        stream.write("[")

    def row(self, row: Row) -> None:
        self.stream.write(("\n" if self.first else ",\n") + json.dumps(row.to_dict()))
        self.stream.flush()
        self.first = False

    def close(self) -> None:
        self.stream.write("\n]\n" if not self.first else "]\n")
        self.stream.flush()


class _TableSink:
    def __init__(self, stream, labels: Sequence[str]):
        self.stream = stream
        self.width = max([len("file")] + [len(s) for s in labels])
        head = f"{'file'.ljust(self.width)}  {'verdict':9}  {'binding':24}  {'headroom':>9}  {'duration':>10}  error"
        stream.write(head + "\n" + "-" * len(head) + "\n")
        stream.flush()

    def row(self, row: Row) -> None:
        headroom = "" if row.headroom_percent is None else f"{row.headroom_percent:.2f} %"
        duration = "" if row.duration is None else f"{row.duration:.4g} s"
        self.stream.write(f"{row.file.ljust(self.width)}  {row.verdict:9}  {row.binding:24}  "
                          f"{headroom:>9}  {duration:>10}  {row.error}".rstrip() + "\n")
        self.stream.flush()

    def close(self) -> None:
        pass


class Progress:
    """One progress line on stderr: redrawn in place on a terminal, else a line every
    ``interval`` seconds and one at the end."""

    def __init__(self, total: int, what: str, stream=None, quiet: bool = False, interval: float = 5.0):
        self.stream = stream or sys.stderr
        self.total, self.what, self.quiet, self.interval = total, what, quiet, interval
        self.counts = {v: 0 for v in VERDICTS}
        self.start = self.last = time.perf_counter()
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    @property
    def done(self) -> int:
        return sum(self.counts.values())

    def line(self) -> str:
        elapsed = time.perf_counter() - self.start
        parts = ", ".join(f"{n} {v}" for v, n in self.counts.items() if n)
        return (f"limit-check {self.what}: {self.done}/{self.total} checked"
                + (f" ({parts})" if parts else "") + f", {elapsed:.1f} s, "
                f"{self.done / elapsed if elapsed > 0 else 0.0:.2f} checks/s")

    def restart(self) -> None:
        """Start the clock (and draw the line) now: after the cluster is up."""
        self.start = self.last = time.perf_counter()
        self.update()

    def clear(self) -> None:
        if self.tty and not self.quiet:
            self.stream.write("\r\x1b[K")

    def update(self, verdict: str | None = None) -> None:
        if verdict is not None:
            self.counts[verdict] += 1
        if self.quiet:
            return
        now = time.perf_counter()
        if self.tty:
            self.stream.write("\r\x1b[K" + self.line())
            self.stream.flush()
        elif now - self.last >= self.interval:
            self.stream.write(self.line() + "\n")
            self.stream.flush()
            self.last = now

    def finish(self) -> None:
        if not self.quiet:
            self.stream.write(("\r\x1b[K" if self.tty else "") + self.line() + "\n")
            self.stream.flush()


def exit_status(rows: Iterable[Row]) -> int:
    """0 every motion feasible, 1 some violated or undecided (and no error), 2 some error row."""
    verdicts = {r.verdict for r in rows}
    return 2 if "error" in verdicts else 1 if verdicts - {"feasible"} else 0


# ---------------------------------------------------------------------------------------
# the command


BATCH_HELP = """\
Check many trajectory files (CSV or NPZ, as for `limit-check check`; a directory stands
for its *.csv and *.npz files, sorted) against the limits of one robot, each on its own:
one summary row per file, in input order, printed as the results arrive, with a progress
line on stderr. The checks run on a local Dask cluster of --workers processes on this
machine (default: one per CPU; --workers 0 checks in this process), or on the Dask
cluster whose scheduler --scheduler names (its workers need this package installed and
the robot and trajectory files at the same paths).

Rows: file, verdict (feasible | violated | undecided | error), binding (the worst check,
e.g. "a2 motor torque"), headroom_percent (its headroom to the nominal limit), duration
[s], error (the message `limit-check check` gives for the file; "internal error: ..." for
a bug). A bad file gives an error row and never stops the others. --csv OUT writes these
columns, --json OUT a JSON array of objects with these keys (OUT "-" is stdout, instead of
the table); files are written complete or not at all.

exit status: 0 every file feasible, 1 some violated or undecided (none in error), 2 some
error row, or bad input (an option or the robot: one line "limit-check: error: ..."),
3 an internal error of the command itself.

examples:
  limit-check batch programs/*.csv --robot lbr2
  limit-check batch library/ --robot my_arm/robot.yaml --workers 8 --csv rows.csv
  limit-check batch a.npz b.npz --robot lbr2 --scheduler tcp://scheduler.example:8786 --json -
"""


def _option_type(convert: Callable[[str], Any], accept: Callable[[Any], bool], what: str, kind: str = "a number"):
    """An argparse type: ``convert`` the text, then refuse it unless ``accept``."""
    def parse(text: str):
        try:
            value = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {kind}, got {text!r}") from None
        if not accept(value):
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}")
        return value
    parse.__name__ = what
    return parse


_positive_int = _option_type(int, lambda v: v >= 0, "a non-negative integer", "an integer")
_fraction = _option_type(float, lambda v: math.isfinite(v) and 0.0 <= v < 1.0,
                         "a fraction in [0, 1) (0.1 allows 90 % of each limit)")
_rate = _option_type(float, lambda v: math.isfinite(v) and 10.0 <= v <= 100_000.0,
                     "a sampling rate in [10, 100000] Hz")
_seconds = _option_type(float, lambda v: math.isfinite(v) and v > 0, "a positive number of seconds")


def add_engine_options(parser: argparse.ArgumentParser) -> None:
    """--robot, --margin, --rate, --workers | --scheduler, --quiet (shared with `size`)."""
    parser.add_argument("--robot", required=True, metavar="NAME|YAML",
                        help="a bundled model (lbr2, planar2, arm3, ...) or a robot YAML file, e.g. --robot lbr2")
    parser.add_argument("--margin", type=_fraction, default=0.0, metavar="FRACTION",
                        help="safety margin in [0, 1): 0.1 allows 90 %% of every motor/spring limit (default 0), "
                             "e.g. --margin 0.1")
    parser.add_argument("--rate", type=_rate, default=1000.0, metavar="HZ",
                        help="check grid rate in [10, 100000] Hz (default 1000; never below 1000 for the check), "
                             "e.g. --rate 4000")
    engine = parser.add_mutually_exclusive_group()
    engine.add_argument("--workers", type=_positive_int, default=None, metavar="N",
                        help=f"worker processes of the local Dask cluster (default: one per CPU, here "
                             f"{os.cpu_count() or 1}); 0 checks in this process, e.g. --workers 4")
    engine.add_argument("--scheduler", metavar="ADDRESS",
                        help="use the Dask cluster of this scheduler instead, e.g. tcp://host:8786")
    parser.add_argument("--timeout", type=_seconds, default=10.0, metavar="S",
                        help="seconds to wait for the --scheduler to answer (default 10), e.g. --timeout 30")
    parser.add_argument("--quiet", action="store_true", help="no progress line on stderr")


def add_batch_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``batch`` to limit-check's subparsers; ``args.handler`` is :func:`batch_command`."""
    parser = subparsers.add_parser("batch", help="check many trajectory files (on a Dask cluster)",
                                   description=BATCH_HELP,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("files", nargs="+", metavar="FILE", help="trajectory files (.csv, .npz) or directories")
    add_engine_options(parser)
    parser.add_argument("--csv", metavar="OUT", help="write the rows as CSV to OUT ('-': stdout), e.g. --csv rows.csv")
    parser.add_argument("--json", metavar="OUT",
                        help="write the rows as a JSON array to OUT ('-': stdout), e.g. --json rows.json")
    parser.set_defaults(handler=batch_command)
    return parser


def _expand(files: Sequence[str]) -> list[str]:
    out = []
    for f in files:
        p = Path(f)
        if p.is_dir():
            found = sorted(str(c) for c in p.iterdir() if c.suffix.lower() in (".csv", ".npz") and c.is_file())
            if not found:
                raise _input_error(f"directory {f} has no .csv or .npz files")
            out.extend(found)
        else:
            out.append(f)
    return out


def _robot_spec_checked(text: str) -> RobotSpec:
    """The spec of --robot, loaded once here so that a bad robot is one error, not N rows."""
    spec = RobotSpec.of(text)
    try:
        load_robot(spec)
    except (ValueError, OSError, KeyError) as err:
        raise _input_error(_bad_input(err, f"robot {text}")) from None
    return spec


def report_errors(command: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    """Bad input -> one line "limit-check: error: ..." on stderr and exit status 2."""
    @functools.wraps(command)
    def wrapper(args: argparse.Namespace) -> int:
        import planner

        try:
            return command(args)
        except planner.InputError as err:
            print(f"limit-check: error: {_one_line(err)}", file=sys.stderr)
            return 2
    return wrapper


@report_errors
def batch_command(args: argparse.Namespace) -> int:
    """``limit-check batch``: returns the exit status (see BATCH_HELP)."""
    files = _expand(args.files)
    spec = _robot_spec_checked(args.robot)
    outputs: list[tuple[Any, AtomicFile | None]] = []
    table_to_stdout = "-" not in (args.csv, args.json)
    try:
        for option, path, sink in (("--csv", args.csv, _CsvSink), ("--json", args.json, _JsonSink)):
            if path == "-":
                outputs.append((sink(sys.stdout), None))
            elif path:
                target = AtomicFile(path, option)
                outputs.append((sink(target.file), target))
        if table_to_stdout:
            outputs.append((_TableSink(sys.stdout, files), None))
        progress = Progress(len(files), "batch", quiet=args.quiet)
        rows: list[Row] = []
        with executor_from_args(args) as executor:
            progress.restart()
            tasks = _tasks(spec, files, executor, args.margin, args.rate)
            arrived = ((i, o.row) for i, o in _run(executor, tasks))
            for _, row in in_order(_counted(arrived, progress)):
                progress.clear()
                for sink, _ in outputs:
                    sink.row(row)
                rows.append(row)
                progress.update()
        for sink, _ in outputs:
            sink.close()
        for _, target in outputs:
            if target is not None:
                target.commit()
        progress.finish()
    finally:
        for _, target in outputs:
            if target is not None:
                target.discard()
    return exit_status(rows)


def _counted(results: Iterable[tuple[int, Row]], progress: Progress) -> Iterator[tuple[int, Row]]:
    for i, row in results:
        progress.update(row.verdict)
        yield i, row


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):
        print(f"limit-check: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    """A parser of just ``batch`` and ``size`` (for :func:`main`)."""
    from .sizing import add_size_parser

    parser = _Parser(prog="limit-check", description="Batch limit checks and drive sizing.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="{batch,size}")
    add_batch_parser(sub)
    add_size_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """``batch`` and ``size`` on their own (before limit-check has them: ``python -c "import
    sys, planner.batch as b; sys.exit(b.main())" batch ...``); exit statuses as limit-check's
    (3 an internal error, LIMIT_CHECK_DEBUG=1 for the traceback)."""
    try:
        try:
            args = build_parser().parse_args(argv)
        except SystemExit as done:
            return int(done.code or 0)
        return args.handler(args)
    except KeyboardInterrupt:
        print("limit-check: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except Exception as err:
        if os.environ.get("LIMIT_CHECK_DEBUG"):
            raise
        print(f"limit-check: internal error: {type(err).__name__}: {_one_line(err)}", file=sys.stderr)
        return 3

