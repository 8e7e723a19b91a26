"""Bad robot files and bad derivative arrays give clear errors that name the file, joint or value."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
import yaml

import dynamics
import models


@pytest.fixture
def planar2(tmp_path):
    """A writable copy of the bundled planar2 model; returns (yaml path, parsed yaml)."""
    source = models.path("planar2").parent
    for f in source.iterdir():
        shutil.copy(f, tmp_path / f.name)
    path = tmp_path / "planar2.yaml"
    return path, yaml.safe_load(path.read_text())


def write(path, data) -> None:
    path.write_text(yaml.safe_dump(data))


def test_missing_and_unreadable_files(tmp_path, planar2):
    with pytest.raises(FileNotFoundError, match="nope.yaml"):
        dynamics.ElasticRobot.from_file(tmp_path / "nope.yaml")
    (tmp_path / "bad.yaml").write_text("joints: [unclosed\n")
    with pytest.raises(ValueError, match="bad.yaml: not valid YAML"):
        dynamics.ElasticRobot.from_file(tmp_path / "bad.yaml")
    (tmp_path / "binary.yaml").write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises((ValueError, OSError), match="binary.yaml"):
        dynamics.ElasticRobot.from_file(tmp_path / "binary.yaml")
    path, data = planar2
    data["description"] = "missing.urdf"
    write(path, data)
    with pytest.raises(FileNotFoundError, match="missing.urdf"):
        dynamics.ElasticRobot.from_file(path)
    (tmp_path / "broken.urdf").write_text("<robot name='x'><link name='a'></robot>")
    data["description"] = "broken.urdf"
    write(path, data)
    with pytest.raises(ValueError, match="broken.urdf"):
        dynamics.ElasticRobot.from_file(path)


def test_joint_names_must_match_the_description(planar2):
    path, data = planar2
    data["joints"][1]["name"] = "elbow_typo"
    write(path, data)
    with pytest.raises(ValueError, match="joint 'elbow_typo' is not in planar2.urdf"):
        dynamics.ElasticRobot.from_file(path)
    path, data = path, yaml.safe_load(path.read_text())
    del data["joints"][1]
    write(path, data)
    with pytest.raises(ValueError, match="has no drivetrain entry"):
        dynamics.ElasticRobot.from_file(path)


def test_joints_listed_tip_to_base_are_refused(planar2):
    path, data = planar2
    data["joints"].reverse()
    write(path, data)
    with pytest.raises(ValueError, match="base to tip"):
        dynamics.ElasticRobot.from_file(path)


def test_non_revolute_joint_is_refused(planar2):
    path, data = planar2
    urdf = path.parent / "planar2.urdf"
    name = data["joints"][1]["name"]
    text = urdf.read_text()
    assert f'name="{name}" type="revolute"' in text
    urdf.write_text(text.replace(f'name="{name}" type="revolute"', f'name="{name}" type="prismatic"'))
    with pytest.raises(ValueError, match=f"joint '{name}' is prismatic.*only revolute"):
        dynamics.ElasticRobot.from_file(path)


@pytest.mark.parametrize("key, value", [
    ("reduction", 0), ("stiffness", -1.0), ("rotor_inertia", "heavy"), ("max_motor_torque", float("nan")),
    ("max_motor_velocity", True), ("max_joint_torque", -5), ("max_deflection", 0.0),
])
def test_non_positive_parameters_are_refused(planar2, key, value):
    path, data = planar2
    data["joints"][0][key] = value
    write(path, data)
    with pytest.raises(ValueError, match=f"joint 1 '{data['joints'][0]['name']}': '{key}' must be a positive number"):
        dynamics.ElasticRobot.from_file(path)


def test_schema_errors(planar2):
    path, data = planar2
    data["joints"][0]["stifness"] = 1e4
    write(path, data)
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['stifness'\]"):
        dynamics.ElasticRobot.from_file(path)
    del data["joints"][0]["stifness"]
    del data["joints"][0]["reduction"]
    write(path, data)
    with pytest.raises(ValueError, match="missing reduction"):
        dynamics.ElasticRobot.from_file(path)
    data = yaml.safe_load(models.path("planar2").read_text())
    data["joints"][0]["rotor_axis"] = [0, 0, 2]
    write(path, data)
    with pytest.raises(ValueError, match="'rotor_axis' must be a unit vector"):
        dynamics.ElasticRobot.from_file(path)
    data["joints"][0]["rotor_axis"] = [0, 1]
    write(path, data)
    with pytest.raises(ValueError, match="'rotor_axis' must be a list of 3 finite numbers"):
        dynamics.ElasticRobot.from_file(path)
    data = yaml.safe_load(models.path("planar2").read_text())
    data["gravity"] = [0, 0, "down"]
    write(path, data)
    with pytest.raises(ValueError, match="'gravity' must be a list of 3 finite numbers"):
        dynamics.ElasticRobot.from_file(path)
    write(path, {"description": "planar2.urdf", "joints": []})
    with pytest.raises(ValueError, match="'joints' must be a non-empty list"):
        dynamics.ElasticRobot.from_file(path)


def test_yaml_numbers_without_a_dot_are_numbers(planar2):
    """YAML 1.1 reads 3e-5 as a string; the loader takes it as the number it obviously is."""
    path, _ = planar2
    text = path.read_text()
    assert "rotor_inertia: 3.0e-5" in text
    path.write_text(text.replace("rotor_inertia: 3.0e-5", "rotor_inertia: 3e-5"))
    assert yaml.safe_load(path.read_text())["joints"][0]["rotor_inertia"] == "3e-5"
    assert dynamics.ElasticRobot.from_file(path).rotor_inertia[0] == 3e-5


def test_bad_derivative_arrays():
    robot = models.load("planar2")
    K = robot.required_order
    good = np.zeros((4, K + 1, 2))
    with pytest.raises(ValueError, match=r"shape \(T, K\+1, 2\).*got shape \(4, 7\)"):
        dynamics.inverse_dynamics(robot, good[:, :, 0])
    with pytest.raises(ValueError, match=r"shape \(T, K\+1, 2\)"):
        dynamics.inverse_dynamics(robot, np.zeros((4, K + 1, 3)))
    for bad in (np.nan, np.inf):
        qd = good.copy()
        qd[2, 3, 1] = bad
        with pytest.raises(ValueError, match="NaN or inf: sample 2, derivative 3, joint 'j2'"):
            dynamics.inverse_dynamics(robot, qd)


def test_a_mimic_joint_is_refused(planar2):
    """A URDF <mimic> makes Drake add a coupler constraint (q_j2 = 2 q_j1 + 0.1) that its inverse
    dynamics and the elastic model ignore: the robot loaded, and gave torques for motions that
    break the coupling. Refused, naming both joints."""
    path, _ = planar2
    urdf = path.parent / "planar2.urdf"
    text = urdf.read_text()
    end = text.index("</joint>", text.index('<joint name="j2"'))
    urdf.write_text(text[:end] + '<mimic joint="j1" multiplier="2" offset="0.1"/>' + text[end:])
    with pytest.raises(ValueError, match=r"planar2.urdf: joint 'j2' mimics joint 'j1' .*give each joint its own drive"):
        dynamics.ElasticRobot.from_file(path)
