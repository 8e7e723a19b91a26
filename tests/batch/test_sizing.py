"""Drive sizing (planner.batch.sizing, `limit-check size`) on planar2, where the answer follows
from direct checks: j1 needs a faster motor, j2's only candidate has a heavy rotor that raises
j1's motor torque (rotor 2 spins on link 1: the axes are parallel), so a j1 drive that passes
alone fails together with it."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
import yaml

import dynamics
import models
import planner
from planner import batch, cli
from planner.io import export_feedforward, load_trajectory

ROOT = Path(__file__).resolve().parents[2]
BASE = dict(reduction=120, rotor_inertia=3.0e-5, stiffness=2.0e3)  # planar2's j1 drive
CATALOGUE = {
    "drives": [
        {"name": "j1-slow", **BASE, "max_motor_torque": 0.5, "max_motor_velocity": 400, "cost": 50, "mass": 0.5},
        {"name": "j1-tight", **BASE, "max_motor_torque": 0.379, "max_motor_velocity": 600, "cost": 100, "mass": 2.0},
        {"name": "j1-strong", **BASE, "max_motor_torque": 0.6, "max_motor_velocity": 600, "cost": 150, "mass": 1.0},
        {"name": "j1-light", **BASE, "max_motor_torque": 0.55, "max_motor_velocity": 600, "cost": 200, "mass": 0.8},
    ],
    "joints": {
        "j1": ["j1-light", "j1-strong", "j1-slow", "j1-tight"],  # listed out of order on purpose
        "j2": [{"name": "j2-heavy", "reduction": 100, "rotor_inertia": 3.0e-4, "stiffness": 1.0e3,
                "max_motor_torque": 2.5, "max_motor_velocity": 600, "cost": 80, "mass": 1.5}],
    },
}


@pytest.fixture(scope="module")
def motions():
    return [planner.filtered_step([0.0, 0.0], [1.0, 1.0], duration=1.0),
            planner.filtered_step([0.0, 0.0], [-0.5, 1.0], duration=2.0)]


def _robot_with(tmp_path: Path, drives: dict) -> dynamics.ElasticRobot:
    """planar2 with these joint entries, written and loaded independently of planner.batch."""
    source = models.path("planar2")
    data = yaml.safe_load(source.read_text())
    data["description"] = str((source.parent / data["description"]).resolve())
    for entry in data["joints"]:
        entry.update({k: v for k, v in drives.get(entry["name"], {}).items()
                      if k not in ("name", "cost", "mass", "source")})
    folder = tmp_path / f"robot{len(list(tmp_path.iterdir()))}"
    folder.mkdir()
    (folder / "planar2.yaml").write_text(yaml.safe_dump(data))
    return dynamics.ElasticRobot.from_file(folder / "planar2.yaml")


def _drive(name):
    return next(d for d in CATALOGUE["drives"] if d["name"] == name)


HEAVY = CATALOGUE["joints"]["j2"][0]


def test_the_expected_answer_from_direct_checks(motions, tmp_path):
    """The facts the sizing must find, checked with check_limits on hand-made robots."""
    def j1_ok(robot):
        return all(c.feasible for m in motions for c in planner.check_limits(robot, m).checks
                   if c.joint == "j1" and c.quantity != "position")

    base = models.load("planar2")
    assert not planner.check_limits(base, motions[0]).feasible
    assert not j1_ok(_robot_with(tmp_path, {"j1": _drive("j1-slow")}))       # too slow
    assert j1_ok(_robot_with(tmp_path, {"j1": _drive("j1-tight")}))          # passes alone ...
    tight_heavy = _robot_with(tmp_path, {"j1": _drive("j1-tight"), "j2": HEAVY})
    assert not planner.check_limits(tight_heavy, motions[0]).check("j1", "motor_torque").feasible  # ... not with j2-heavy
    for name in ("j1-strong", "j1-light"):
        robot = _robot_with(tmp_path, {"j1": _drive(name), "j2": HEAVY})
        assert all(planner.check_limits(robot, m).feasible for m in motions)


def test_cheapest_feasible_drives_verified_together(motions, tmp_path):
    result = planner.size_drives("planar2", motions, CATALOGUE)
    assert result.feasible
    j1, j2 = result.choices["j1"], result.choices["j2"]
    assert (j1.candidate.name, j2.candidate.name) == ("j1-strong", "j2-heavy")
    assert [(t.candidate.name, t.stage, t.passed) for t in j1.trials] == [
        ("j1-slow", "alone", False), ("j1-tight", "alone", True), ("j1-tight", "combined", False)]
    assert result.total_cost == 230 and result.total_mass == pytest.approx(2.5)
    assert any("j1: j1-tight" not in n and "next candidate j1-strong" in n for n in result.notes)
    # the reported margins are those of direct checks of the chosen robot, min over motions
    robot = _robot_with(tmp_path, {"j1": _drive("j1-strong"), "j2": HEAVY})
    reports = [planner.check_limits(robot, m) for m in motions]
    for joint, choice in result.choices.items():
        for quantity, value in choice.margins.items():
            assert value == pytest.approx(min(r.check(joint, quantity).margin_percent for r in reports), abs=1e-9)
    assert [r.verdict for r in result.rows] == ["feasible", "feasible"]
    assert [r.verdict for r in result.baseline] == ["violated", "feasible"]  # the 2 s motion is fine as it is
    written = dynamics.ElasticRobot.from_file(result.spec.write_yaml(tmp_path / "sized.yaml"))
    assert list(written.max_motor_torque) == [0.6, 2.5] and list(written.rotor_inertia) == [3.0e-5, 3.0e-4]
    assert "FEASIBLE" in result.table() and "j1-strong" in result.table()


def test_lightest_objective_and_fallbacks(motions):
    result = planner.size_drives("planar2", motions, CATALOGUE, objective="mass")
    assert result.feasible and result.choices["j1"].candidate.name == "j1-light"
    assert [t.candidate.name for t in result.choices["j1"].trials] == ["j1-slow", "j1-light"]
    # a candidate without a cost: that joint is ordered by mass, and the result says so
    data = json.loads(json.dumps(CATALOGUE))
    del data["drives"][3]["cost"]
    result = planner.size_drives("planar2", motions, data)
    assert result.choices["j1"].ordered_by == "mass" and result.choices["j1"].candidate.name == "j1-light"
    assert any("ordered by mass" in n for n in result.notes)


def test_no_feasible_candidate(motions):
    data = {"joints": {"j1": [_drive("j1-slow")]}}
    result = planner.size_drives("planar2", motions, data)
    assert not result.feasible and result.choices["j1"].candidate is None
    assert any("no candidate" in n for n in result.notes)
    assert "NONE FEASIBLE" in result.table()


@pytest.mark.parametrize("change, message", [
    ({"joints": {"j9": [_drive("j1-slow")]}}, "joint\\(s\\) j9 not in robot planar2"),
    ({"joints": {"j1": ["nope"]}}, "'nope' is not in 'drives'"),
    ({"joints": {"j1": [{**_drive("j1-slow"), "colour": "red"}]}}, "unknown key"),
    ({"joints": {"j1": [{"name": "x", "reduction": 100}]}}, "missing rotor_inertia"),
    ({"joints": {"j1": [{**_drive("j1-slow"), "stiffness": -1}]}}, "'stiffness' must be a positive number"),
    ({"joints": {"j1": [_drive("j1-slow"), _drive("j1-slow")]}}, "listed twice"),
    ({"joint": {}}, "expected a mapping with 'joints'"),
])
def test_bad_catalogues(motions, change, message):
    with pytest.raises(planner.InputError, match=message):
        planner.size_drives("planar2", motions[:1], change)


def test_size_command(motions, tmp_path, capsys):
    catalogue = tmp_path / "drives.yaml"
    catalogue.write_text(yaml.safe_dump(CATALOGUE))
    files = []
    for i, m in enumerate(motions):
        export_feedforward(tmp_path / f"m{i}.csv", models.load("planar2"), m)
        files.append(str(tmp_path / f"m{i}.csv"))
    out, sized = tmp_path / "result.json", tmp_path / "sized.yaml"
    code = cli.main(["size", "--robot", "planar2", "--motions", *files, "--catalogue", str(catalogue),
                     "--workers", "0", "--json", str(out), "--output", str(sized)])
    text = capsys.readouterr()
    assert code == 0, text.err
    assert "j1-strong" in text.out and "FEASIBLE" in text.out
    data = json.loads(out.read_text())
    assert data["feasible"] and [j["candidate"] for j in data["joints"]] == ["j1-strong", "j2-heavy"]
    robot = dynamics.ElasticRobot.from_file(sized)
    assert all(planner.check_limits(robot, load_trajectory(f, robot)).feasible for f in files)
    # no candidate works: exit 1; a bad motion: exit 2, one line
    catalogue.write_text(yaml.safe_dump({"joints": {"j1": [_drive("j1-slow")]}}))
    assert cli.main(["size", "--robot", "planar2", "--motions", *files, "--catalogue", str(catalogue),
                     "--workers", "0", "--quiet"]) == 1
    capsys.readouterr()
    assert cli.main(["size", "--robot", "planar2", "--motions", str(tmp_path / "none.csv"),
                     "--catalogue", str(catalogue), "--workers", "0"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[-1].startswith("limit-check: error: motion ") and "not found" in err[-1]
    assert not any("Traceback" in line for line in err)


def test_unreadable_motion_refused_before_any_cluster(tmp_path, capsys, monkeypatch):
    """A motion that cannot be read stops the sizing (exit 2, one line naming it) before a
    local Dask cluster is started for --workers 2 (which takes seconds), in the library too."""
    def no_cluster(*args, **kwargs):
        raise AssertionError("a cluster was started for a sizing whose motion cannot be read")

    monkeypatch.setattr(batch.executors, "local_cluster", no_cluster)
    catalogue = tmp_path / "catalogue.yaml"
    catalogue.write_text(yaml.safe_dump({"joints": {"j1": [_drive("j1-slow")]}}))
    os.mkfifo(tmp_path / "fifo.csv")  # reading it would block
    for motion, message in (("none.csv", "not found"), ("fifo.csv", "not a regular file")):
        path = str(tmp_path / motion)
        assert cli.main(["size", "--robot", "planar2", "--motions", path, "--catalogue", str(catalogue),
                         "--workers", "2"]) == 2
        err = capsys.readouterr().err.splitlines()
        assert err[-1].startswith(f"limit-check: error: motion {path}: ") and message in err[-1], err
        assert not any("Traceback" in line for line in err)
        with pytest.raises(planner.InputError, match=message):
            planner.size_drives("planar2", [path], catalogue)


def test_example_catalogue_fits_lbr2():
    catalogue = batch.Catalogue.from_file(ROOT / "examples" / "lbr2_drives_catalogue.yaml")
    robot = models.load("lbr2")
    assert set(catalogue.joints) == set(robot.joint_names)
    for joint, candidates in catalogue.joints.items():
        assert len(candidates) >= 2
        for c in candidates:
            assert c.source and c.cost is not None and c.mass is not None, (joint, c.name)
            assert 50 <= c.reduction <= 160
