"""Payloads: ``robot.with_payload`` and the YAML ``payload:`` against Drake plants of independently
written URDFs in which the payload is a link on a fixed joint, the rotor plant and its forward
simulation, the planner, and bad input."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

import dynamics
import models
import planner
from dynamics.drives import joint_friction
from dynamics.verification import (drake_inverse_dynamics, drake_plant, random_states, rel_err, rotor_plant_errors,
                                   simulate_tracking_error)

INERTIA = np.array([[0.012, 0.001, -0.002], [0.001, 0.010, 0.0005], [-0.002, 0.0005, 0.008]])  # [kg m^2]


def payload_urdf(robot, directory: Path, parent: str, mass: float, com, inertia, xyz="0 0 0", rpy="0 0 0") -> Path:
    """The robot's description with the payload as a link welded to ``parent`` at (xyz, rpy),
    transmissions removed (Drake would add reflected inertia); written here, not by the toolkit."""
    text = re.sub(r"<transmission\b.*?</transmission>", "", robot.description.read_text(), flags=re.S)
    I = np.asarray(inertia)  # noqa: E741
    link = (f'<link name="test_payload"><inertial><origin xyz="{com[0]} {com[1]} {com[2]}" rpy="0 0 0"/>'
            f'<mass value="{mass}"/><inertia ixx="{I[0, 0]}" iyy="{I[1, 1]}" izz="{I[2, 2]}" ixy="{I[0, 1]}" '
            f'ixz="{I[0, 2]}" iyz="{I[1, 2]}"/></inertial></link>'
            f'<joint name="test_payload_weld" type="fixed"><parent link="{parent}"/><child link="test_payload"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/></joint></robot>')
    path = directory / f"payload_{robot.description.name}"
    path.write_text(text.replace("</robot>", link))
    return path


def drake_rigid(urdf: Path, robot, qd: np.ndarray) -> np.ndarray:
    return drake_inverse_dynamics(drake_plant(urdf, robot.gravity), robot.joint_names, qd)


def rotor_terms(robot, qd, res) -> np.ndarray:
    S, C = dynamics.couplings(robot.model, qd[:, 0], qd[:, 1])
    return np.einsum("tij,tj->ti", S, res.theta_ddot) + np.einsum("tij,tj->ti", C, res.theta_dot)


@pytest.mark.parametrize("name, frame, parent, xyz, rpy", [
    ("lbr2", None, "link7", "0 0 0", "0 0 0"),  # default: the tip link
    ("iiwa14", "iiwa_frame_ee", "iiwa_link_ee", "0.09 0 0", "3.141592653589793 0 1.570796326794897"),  # a <frame>
    ("panda", "panda_link8", "panda_link8", "0 0 0", "0 0 0"),  # a flange on a fixed joint
])
def test_payload_equals_drake_with_the_payload_welded_as_a_body(tmp_path, name, frame, parent, xyz, rpy):
    """Rigid inverse dynamics of the robot with payload = Drake's of the URDF with the payload link
    (1e-10); the rigid variant's u minus the rotor terms too; elastic and rotor plant agree."""
    robot = models.load(name)
    mass, com = 3.5, (0.01, -0.02, 0.06)
    loaded = robot.with_payload(mass, com=com, inertia=INERTIA, frame=frame)
    urdf = payload_urdf(robot, tmp_path, parent, mass, com, INERTIA, xyz, rpy)
    qd = random_states(robot, 2, 8, seed=5)
    reference = drake_rigid(urdf, robot, qd)
    assert rel_err(loaded.rigid_joint_torque(qd[:, 0], qd[:, 1], qd[:, 2]), reference) <= 1e-10
    res = dynamics.inverse_dynamics(loaded, qd, rigid=True)
    friction = joint_friction(loaded.model, qd[:, 1])  # the YAML's link-side friction (panda's)
    assert rel_err(res.u - rotor_terms(loaded, qd, res) - friction, reference) <= 1e-10
    unloaded = drake_rigid(payload_urdf(robot, tmp_path, parent, 1e-9, com, np.zeros((3, 3)), xyz, rpy), robot, qd)
    assert rel_err(reference, unloaded) > 1e-2  # the payload matters
    qe = random_states(robot, loaded.required_order, 3, seed=6)
    assert max(rotor_plant_errors(loaded, qe, dynamics.inverse_dynamics(loaded, qe))) <= 1e-10


def test_with_payload_returns_a_new_robot(tmp_path):
    robot = models.load("lbr2")
    before = robot.model.inertia.copy()
    loaded = robot.with_payload(2.0)
    assert robot.payloads == () and np.array_equal(robot.model.inertia, before)
    assert loaded.payloads[0].frame == "link7" and loaded.payloads[0].mass == 2.0
    assert loaded.name == robot.name and loaded.joint_names == robot.joint_names
    assert not np.array_equal(loaded.model.inertia[-1], before[-1])
    np.testing.assert_array_equal(loaded.model.inertia[:-1], before[:-1])
    # point mass at the link origin: only the mass block of the last link changes, by exactly m
    np.testing.assert_allclose(loaded.model.inertia[-1] - before[-1], np.diag([0, 0, 0, 2.0, 2.0, 2.0]), atol=1e-14)
    twice = robot.with_payload(1.0, com=(0, 0, 0.1)).with_payload(1.5, com=(0, 0, 0.1))
    once = robot.with_payload(2.5, com=(0, 0, 0.1))
    np.testing.assert_allclose(twice.model.inertia, once.model.inertia, rtol=1e-12, atol=1e-14)


def test_yaml_payload_equals_with_payload(tmp_path):
    source = models.path("lbr2")
    for f in source.parent.iterdir():
        shutil.copy(f, tmp_path / f.name)
    spec = yaml.safe_load(source.read_text())
    spec["payload"] = {"mass": 3.0, "com": [0.0, 0.01, 0.05], "inertia": INERTIA.tolist(), "frame": "flange"}
    (tmp_path / "lbr2.yaml").write_text(yaml.safe_dump(spec))
    from_yaml = dynamics.ElasticRobot.from_file(tmp_path / "lbr2.yaml")
    from_api = models.load("lbr2").with_payload(3.0, com=(0.0, 0.01, 0.05), inertia=INERTIA, frame="flange")
    np.testing.assert_array_equal(from_yaml.model.inertia, from_api.model.inertia)
    assert from_yaml.payloads[0].frame == "flange"
    spec["payload"] = {"mass": 3.0, "weight": 1}
    (tmp_path / "lbr2.yaml").write_text(yaml.safe_dump(spec))
    with pytest.raises(ValueError, match=r"lbr2.yaml: payload: unknown key\(s\) \['weight'\]"):
        dynamics.ElasticRobot.from_file(tmp_path / "lbr2.yaml")
    spec["payload"] = {"com": [0, 0, 0]}
    (tmp_path / "lbr2.yaml").write_text(yaml.safe_dump(spec))
    with pytest.raises(ValueError, match="lbr2.yaml: payload: missing mass"):
        dynamics.ElasticRobot.from_file(tmp_path / "lbr2.yaml")


def test_elastic_solution_with_payload_drives_its_rotor_plant():
    robot = models.load("lbr2").with_payload(4.0, com=(0.0, 0.0, 0.08), inertia=INERTIA)
    error = simulate_tracking_error(robot, lambda qd: dynamics.inverse_dynamics(robot, qd), duration=1.0)
    assert error <= 1e-7, error


def test_heavy_payload_makes_the_plan_slower():
    """lbr2, 1 rad on every joint: measured 1.09 s without, 1.75 s with 4 kg at the flange."""
    robot = models.load("lbr2")
    goal = np.full(7, 1.0)
    free = planner.plan(robot, goal)
    loaded = planner.plan(robot.with_payload(4.0, com=(0.0, 0.0, 0.05)), goal)
    assert free.report.feasible and loaded.report.feasible
    assert loaded.duration > 1.2 * free.duration, (free.duration, loaded.duration)


def test_a_tree_needs_the_payload_frame():
    robot = models.load("torso2arms")
    with pytest.raises(ValueError, match=r"2 tip links \(l_forearm, r_forearm\): name the frame that carries "
                                         r"the payload \(its 'frame' in the YAML, frame= in Python, "
                                         r"--payload-frame on the command line\)"):
        robot.with_payload(1.0)
    left = robot.with_payload(1.0, frame="l_hand")
    assert left.payloads[0].frame == "l_hand"


@pytest.mark.parametrize("kwargs, message", [
    ({"mass": 0.0}, r"payload 'mass' must be a positive number \[kg\], got 0.0"),
    ({"mass": float("nan")}, "payload 'mass' must be a positive number"),
    ({"mass": True}, "payload 'mass' must be a positive number"),
    ({"mass": 1.0, "com": (0, 0)}, r"payload 'com' must be 3 finite numbers \[m\]"),
    ({"mass": 1.0, "com": (0, 0, "x")}, "payload 'com' must be 3 finite numbers"),
    ({"mass": 1.0, "inertia": np.eye(2)}, r"payload 'inertia' must be a 3x3 matrix"),
    ({"mass": 1.0, "inertia": [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]}, "payload 'inertia' must be symmetric"),
    ({"mass": 1.0, "inertia": np.diag([1.0, 1.0, -0.1])}, "must be positive semidefinite"),
    ({"mass": 1.0, "inertia": np.diag([0.1, 0.1, 1.0])}, "violates the triangle inequality"),
    ({"mass": 1.0, "frame": 3}, "payload 'frame' must be a frame name"),
    ({"mass": 1.0, "frame": "hand"},
     r"payload frame 'hand' is not a frame of lbr2.urdf; its frames are .*link7.*flange"),
])
def test_bad_payloads_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        models.load("lbr2").with_payload(**kwargs)
