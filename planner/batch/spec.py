"""What travels to a worker: the robot as its spec, and the motions.

pydrake objects do not pickle: a robot travels as its :class:`RobotSpec` (a bundled name or a
YAML path, drive overrides, a payload), and each worker process builds the robot once per spec
(:func:`load_robot`, an LRU cache) and keeps it. A robot with changed drives is a modified
copy of its YAML in a scratch directory of the process. Motions travel as absolute file paths
or as trajectory objects (the toolkit's trajectories are plain Python/numpy objects; what does
not pickle is left behind, :func:`motion_payloads`).
"""

from __future__ import annotations

import atexit
import copy
import dataclasses
import functools
import hashlib
import os
import pickle
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

import numpy as np
import yaml

import dynamics
import models
from dynamics.payload import make_payload
from dynamics.values import read_yaml

from .._commandline import input_message
from .._validate import InputError
from ..samples.bags import is_bag
from ..samples.input_files import require_input_file
from ..trajectories.adapters import DrakeTrajectory, as_trajectory

__all__ = ["RobotSpec", "load_checked", "load_robot", "motion_payloads", "require_motion_files"]


def _freeze(drives: dict | Iterable) -> tuple:
    """{joint: {key: value}} (or the frozen form) -> ((joint, ((key, value), ...)), ...)."""
    items = drives.items() if isinstance(drives, dict) else drives
    frozen = []
    for joint, entry in items:
        entry = entry.items() if isinstance(entry, dict) else entry
        frozen.append((str(joint), tuple(sorted((str(k), _plain(v)) for k, v in entry))))
    return tuple(sorted(frozen))


def _plain(value: Any) -> Any:
    """A YAML-writable, hashable value: numbers as float, vectors as tuples, mappings (a
    friction entry) as sorted (key, value) pairs, None kept."""
    if value is None or isinstance(value, (str, bool)):
        return value
    if isinstance(value, dict):
        return tuple(sorted((str(k), _plain(v)) for k, v in value.items()))
    if isinstance(value, (list, tuple)) or hasattr(value, "tolist"):
        value = value.tolist() if hasattr(value, "tolist") else value
        return tuple(_plain(v) for v in value) if isinstance(value, (list, tuple)) else float(value)
    return float(value)


@dataclass(frozen=True)
class RobotSpec:
    """A robot as workers can rebuild it: ``source`` (a bundled model's name or an absolute
    YAML path), ``drives`` (overrides of the YAML's joint entries, frozen
    ((joint, ((key, value), ...)), ...); a value None removes the key) and ``payloads`` (None:
    those of the YAML; else exactly these, each ``(mass, com, inertia, frame)`` with com 3 and
    inertia 9 numbers: ``robot.payloads``, made hashable). Hashable: it keys the per-process robot
    cache."""

    source: str
    drives: tuple = ()
    payloads: tuple | None = None

    @classmethod
    def of(cls, robot: Any) -> "RobotSpec":
        """A spec from a RobotSpec, a bundled name, a YAML path or an ``ElasticRobot`` (its
        ``source`` YAML: workers reload it from there, in-memory changes do not travel)."""
        if isinstance(robot, RobotSpec):
            return robot
        if isinstance(robot, (str, os.PathLike)):
            text = os.fspath(robot)
            path = models.locate(text)  # InputError: neither a bundled name nor a YAML file
            return cls(text if text in models.names() else str(path.resolve()))
        source = getattr(robot, "source", None)
        if source is None or not hasattr(robot, "joint_names"):
            raise InputError(f"robot must be an ElasticRobot, a RobotSpec, a bundled model's name "
                             f"or a robot YAML path, got {type(robot).__name__}")
        payloads = tuple((float(p.mass), tuple(map(float, p.com)), tuple(map(float, np.ravel(p.inertia))), p.frame)
                         for p in robot.payloads)
        return cls(str(Path(source).resolve()), payloads=payloads)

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
        return models.path(self.source) if self.source in models.names() else Path(self.source)

    @property
    def name(self) -> str:
        return self.yaml_path.stem

    def yaml_data(self) -> dict:
        """The robot YAML with the drive overrides applied and ``description`` made absolute
        (the file can be written anywhere)."""
        path = self.yaml_path
        data = read_yaml(path, "robot file")  # bounded, as the robot reads it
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
                    entries[joint][key] = (dict(value) if key.endswith("_friction") else list(value)
                                           if isinstance(value, tuple) else value)
        return data

    def yaml_text(self, comment: str) -> str:
        """:meth:`yaml_data` as YAML text, after the line ``# comment``."""
        return f"# {comment}\n" + yaml.safe_dump(self.yaml_data(), sort_keys=False)

    def write_yaml(self, path: str | Path) -> Path:
        """Write :meth:`yaml_data` to ``path``; returns it."""
        path = Path(path)
        path.write_text(self.yaml_text(f"{self.name} with changed drives (from {self.yaml_path}); "
                                       f"written by planner.batch.RobotSpec"))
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
    if spec.drives:
        digest = hashlib.sha1(repr(spec.drives).encode()).hexdigest()[:16]
        folder = _scratch_dir() / digest
        folder.mkdir(exist_ok=True)
        robot = dynamics.ElasticRobot.from_file(spec.write_yaml(folder / f"{spec.name}.yaml"))
    else:
        robot = dynamics.ElasticRobot.from_file(spec.yaml_path)
    if spec.payloads is not None:
        robot = robot.with_payloads([make_payload(f"{spec.name} payload", mass, com, np.reshape(inertia, (3, 3)),
                                                  frame) for mass, com, inertia, frame in spec.payloads])
    return robot


def load_checked(spec: RobotSpec, what: str) -> Any:
    """:func:`load_robot`, where a robot that cannot be built is bad input about ``what`` (one
    error before any check, rather than an error row per motion)."""
    try:
        return load_robot(spec)
    except (ValueError, OSError, KeyError) as err:
        raise InputError(input_message(err, what)) from None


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


def require_motion_files(motions: Iterable[Any]) -> None:
    """Every motion given as a path names something that can be read: a ROS 2 bag, or a regular
    file within the input budget (:func:`planner.samples.input_files.require_input_file`).
    Raises ``InputError`` naming the first that cannot, before any engine starts: drive sizing
    stops on a motion it cannot read, so it need not wait for a Dask cluster to say so."""
    for m in motions:
        if isinstance(m, (str, os.PathLike)) and not is_bag(m):
            try:
                require_input_file(m, "trajectory")
            except (InputError, OSError) as err:
                raise InputError(f"motion {os.fspath(m)}: {err}") from None


def motion_payloads(motions: Iterable[Any], ship: bool) -> list[tuple[Any, str]]:
    """(payload, label) per motion: a path as an absolute path string (label: as given), a
    trajectory object as itself (made picklable when it travels, ``ship``; label motion[i])."""
    out = []
    for i, m in enumerate(motions):
        if isinstance(m, (str, os.PathLike)):
            out.append((str(Path(m).absolute()), os.fspath(m)))
        else:
            try:
                m = as_trajectory(m)  # pydrake, Ruckig, TOPP-RA objects: read here
            except InputError as err:
                raise InputError(f"motion {i} must be a trajectory file path or a trajectory "
                                 f"object: {err}") from None
            if ship and isinstance(m, DrakeTrajectory):
                raise InputError(f"motion {i}: a {m.kind} is evaluated through pydrake, which does "
                                 f"not travel to workers: check it in this process (executor=None)")
            out.append((_portable(m) if ship else m, f"motion[{i}]"))
    return out
