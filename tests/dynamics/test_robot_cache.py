"""The robot model cache (``dynamics/robot_cache.py``): a robot built from the cache is the robot
read through Drake, bit for bit (its arrays, its constant model, the torques of the elastic and
the rigid inverse dynamics, a check's report); an edited file, a damaged or foreign entry and a
refused description are never served from it; a command whose robot is cached imports no Drake."""

from __future__ import annotations

import dataclasses
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import dynamics
import models
from dynamics import robot_cache

ROOT = Path(__file__).resolve().parents[2]
ROBOTS = [models.path(name) for name in models.names()] + [ROOT / "examples" / "pan_tilt" / "pan_tilt.yaml"]


@pytest.fixture
def cache(tmp_path, monkeypatch) -> Path:
    """An empty cache directory of this test's own."""
    monkeypatch.setenv("ELASTIC_MOTION_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache" / "robots"


def entries(cache: Path) -> list[Path]:
    return sorted(cache.glob("*.robot.pickle")) if cache.exists() else []


def identical(a, b, where: str = "") -> None:
    """``a`` and ``b`` equal to the last bit (arrays: dtype, shape and bytes; dataclasses field
    by field)."""
    if isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and (a.dtype, a.shape) == (b.dtype, b.shape), where
        assert a.tobytes() == b.tobytes(), where
    elif dataclasses.is_dataclass(a):
        assert type(a) is type(b), where
        for field in dataclasses.fields(a):
            identical(getattr(a, field.name), getattr(b, field.name), f"{where}.{field.name}")
    elif isinstance(a, (list, tuple)):
        assert type(a) is type(b) and len(a) == len(b), where
        for k, (x, y) in enumerate(zip(a, b)):
            identical(x, y, f"{where}[{k}]")
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for k in a:
            identical(a[k], b[k], f"{where}[{k!r}]")
    else:
        assert type(a) is type(b) and (a == b or (a != a and b != b)), f"{where}: {a!r} != {b!r}"


def motion(robot: dynamics.ElasticRobot, samples: int = 5) -> np.ndarray:
    """(T, K + 1, N) derivatives of a smooth motion, K the robot's required order."""
    rng = np.random.default_rng(7)
    return rng.uniform(-1.0, 1.0, (samples, robot.required_order + 1, robot.num_joints))


@pytest.mark.parametrize("path", ROBOTS, ids=lambda p: p.stem)
def test_a_robot_from_the_cache_is_the_robot_read_through_drake(cache, path):
    """The first load reads through Drake and stores one entry; the second is built from it
    without a plant, and every attribute, the elastic and rigid torques of a motion and Drake's
    rigid inverse dynamics of its lazily built plant are the first robot's to the last bit.
    With a payload (a plant of its own) too."""
    read = dynamics.ElasticRobot.from_file(path)
    assert read._plant is not None and len(entries(cache)) == 1
    cached = dynamics.ElasticRobot.from_file(path)
    assert cached._plant is None, "not built from the cache"
    state = {k: v for k, v in vars(read).items() if k not in ("_plant", "_context")}
    identical(state, {k: v for k, v in vars(cached).items() if k not in ("_plant", "_context")})
    qd = motion(read)
    for rigid in (False, True):
        identical(dynamics.inverse_dynamics(read.model, qd, rigid=rigid),
                  dynamics.inverse_dynamics(cached.model, qd, rigid=rigid), f"rigid={rigid}")
    identical(read.rigid_joint_torque(qd[:, 0], qd[:, 1], qd[:, 2]),
              cached.rigid_joint_torque(qd[:, 0], qd[:, 1], qd[:, 2]), "Drake's rigid ID")
    if path.stem != "torso2arms":  # a tree: its payload needs a frame named
        heavy = [robot.with_payload(1.5, com=(0.0, 0.01, 0.02)) for robot in (read, cached)]
        assert len(entries(cache)) == 2 and heavy[1]._plant is None
        identical(heavy[0].rigid_joint_torque(qd[:, 0], qd[:, 1], qd[:, 2]),
                  heavy[1].rigid_joint_torque(qd[:, 0], qd[:, 1], qd[:, 2]), "with a payload")
        identical(heavy[0].model, heavy[1].model, "with a payload")


def test_a_check_reports_the_same_from_the_cache(cache, tmp_path):
    """The report of a log's check (planner.check_file) for iiwa14 read through Drake and from
    the cache: the same dictionary."""
    from planner.limits.files import check_file
    from tests.test_startup import positions_log

    log = positions_log(tmp_path / "log.csv", 2.0)
    reports = [check_file(models.load("iiwa14"), log).to_dict() for _ in range(2)]
    assert len(entries(cache)) == 1
    assert reports[0] == reports[1]


def test_an_edited_description_is_read_again(cache, tmp_path, monkeypatch):
    """A changed link mass is a new key: the robot is the edited one, as read without a cache."""
    for f in models.path("planar2").parent.iterdir():
        shutil.copy(f, tmp_path / f.name)
    path, urdf = tmp_path / "planar2.yaml", tmp_path / "planar2.urdf"
    before = dynamics.ElasticRobot.from_file(path)
    urdf.write_text(urdf.read_text().replace('<mass value="2"/>', '<mass value="2.5"/>', 1))
    after = dynamics.ElasticRobot.from_file(path)
    assert after._plant is not None and len(entries(cache)) == 2
    monkeypatch.setenv("ELASTIC_MOTION_CACHE", "off")
    uncached = dynamics.ElasticRobot.from_file(path)
    identical(after.model, uncached.model)
    assert not np.array_equal(after.model.inertia, before.model.inertia)


def test_another_description_of_the_same_bytes_is_another_entry(cache, tmp_path):
    """The same YAML naming a copy of its URDF elsewhere: a robot of that description."""
    for f in models.path("planar2").parent.iterdir():
        shutil.copy(f, tmp_path / f.name)
    (tmp_path / "copy").mkdir()
    shutil.copy(tmp_path / "planar2.urdf", tmp_path / "copy" / "planar2.urdf")
    path = tmp_path / "planar2.yaml"
    assert dynamics.ElasticRobot.from_file(path).description == tmp_path / "planar2.urdf"
    path.write_text(path.read_text().replace("description: planar2.urdf", "description: copy/planar2.urdf"))
    robot = dynamics.ElasticRobot.from_file(path)
    assert robot.description == tmp_path / "copy" / "planar2.urdf" and robot._plant is not None


def test_a_damaged_or_foreign_entry_is_ignored_and_rewritten(cache):
    path = models.path("planar2")
    dynamics.ElasticRobot.from_file(path)
    (entry,) = entries(cache)
    for damage in (entry.read_bytes()[:200], b"not a pickle",
                   robot_cache.pickle.dumps({"key": "another", "state": {}})):
        entry.write_bytes(damage)
        assert dynamics.ElasticRobot.from_file(path)._plant is not None, "served a damaged entry"
        assert dynamics.ElasticRobot.from_file(path)._plant is None, "not rewritten"
    assert entries(cache) == [entry] and not list(cache.glob("*.tmp"))


def test_a_refused_description_leaves_no_entry_and_the_cache_can_be_off(cache, tmp_path, monkeypatch):
    """Drake's strict parser refuses an inertia beyond its tolerance (a warning made an error):
    InputError, no entry; ELASTIC_MOTION_CACHE=off writes none at all."""
    for f in models.path("planar2").parent.iterdir():
        shutil.copy(f, tmp_path / f.name)
    urdf = tmp_path / "planar2.urdf"
    urdf.write_text(urdf.read_text().replace('ixx="0.0012"', f'ixx="{0.0845334 + 1e-12!r}"', 1))
    with pytest.raises(dynamics.InputError, match="Drake cannot parse it"):
        dynamics.ElasticRobot.from_file(tmp_path / "planar2.yaml")
    assert entries(cache) == []
    monkeypatch.setenv("ELASTIC_MOTION_CACHE", "off")
    assert robot_cache.directory() is None
    assert models.load("planar2")._plant is not None and entries(cache) == []


def test_at_most_max_entries_stay(cache, monkeypatch):
    monkeypatch.setattr(robot_cache, "MAX_ENTRIES", 2)
    for name in ("planar2", "arm3", "lbr2"):
        models.load(name)
    assert len(entries(cache)) == 2


@pytest.mark.slow
def test_a_check_whose_robot_is_cached_imports_no_drake(tmp_path):
    """limit-check check of a log in a new process: after one process read iiwa14 (an entry),
    pydrake is not imported, and the output is that of a process with the cache off."""
    from tests.test_startup import limit_check, positions_log

    log = str(positions_log(tmp_path / "log.csv", 2.0))
    env = {"ELASTIC_MOTION_CACHE": str(tmp_path / "cache")}
    probe = ("import atexit, sys\n"
             "atexit.register(lambda: print('DRAKE', type(sys.modules.get('pydrake')).__name__))")
    first = subprocess.run([sys.executable, "-c", "import models; models.load('iiwa14')"], env={**os.environ, **env},
                           capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert first.returncode == 0, first.stderr
    cached = limit_check(["check", log, "--robot", "iiwa14"], probe, env)
    uncached = limit_check(["check", log, "--robot", "iiwa14"], probe, {"ELASTIC_MOTION_CACHE": "off"})
    assert cached.returncode in (0, 1, 4), cached.stderr
    assert cached.stdout.splitlines()[-1] == "DRAKE NoneType"
    assert uncached.stdout.splitlines()[-1] == "DRAKE module"
    assert cached.stdout.splitlines()[:-1] == uncached.stdout.splitlines()[:-1]
