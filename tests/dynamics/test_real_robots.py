"""Real robot descriptions (Drake's model repository): transmissions, joint damping, package://
URIs, unsupported joints, the YAML name.  References: Drake plants parsed from copies of the
descriptions edited in the test (transmissions removed, damping removed), closed forms, the rotor
plant and its forward simulation."""

from __future__ import annotations

import dataclasses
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
from dynamics.rotor_plant import RotorPlant
from dynamics.verification import (drake_inverse_dynamics, drake_plant, random_states, rel_err, rotor_plant_errors,
                                   simulate_tracking_error)

TRANSMISSIONS = {"iiwa14": ([160.0] * 4 + [100.0, 160.0, 160.0], [1.321e-4] * 5 + [4.54e-5] * 2),
                 "panda": ([100.0] * 7, [6.05721456e-5] * 2 + [4.62474144e-5] * 2 + [2.05544064e-5] * 3)}
SUPPORTED = r"only revolute \(and continuous\) joints are supported; fixed joints are welded"


def copy_model(name: str, directory: Path) -> tuple[Path, dict, Path]:
    """A writable copy of a bundled model (YAML, description, no meshes): (yaml, spec, urdf)."""
    source = models.path(name)
    spec = yaml.safe_load(source.read_text())
    urdf = directory / spec["description"]
    shutil.copy(source.parent / spec["description"], urdf)
    path = directory / source.name
    path.write_text(yaml.safe_dump(spec))
    return path, spec, urdf


def write(path: Path, spec: dict) -> Path:
    path.write_text(yaml.safe_dump(spec))
    return path


def plant_of(urdf_text: str, directory: Path, name: str):
    """Drake's plant of a URDF text (written to ``directory/name``), root welded to the world."""
    (directory / name).write_text(urdf_text)
    return drake_plant(directory / name)


def without_transmissions(text: str) -> str:
    return re.sub(r"<transmission\b.*?</transmission>", "", text, flags=re.S)


@pytest.mark.parametrize("name", sorted(TRANSMISSIONS))
def test_transmissions_are_the_drives(name):
    """reduction and rotor_inertia come from the URDF transmissions (the YAML omits them)."""
    spec = yaml.safe_load(models.path(name).read_text())
    assert all("reduction" not in j and "rotor_inertia" not in j for j in spec["joints"])
    robot = models.load(name)
    N, I = TRANSMISSIONS[name]
    np.testing.assert_array_equal(robot.reduction, N)
    np.testing.assert_array_equal(robot.rotor_inertia, I)
    assert any("transmission" in note for note in robot.notes)


@pytest.mark.parametrize("name", sorted(TRANSMISSIONS))
def test_no_plant_carries_reflected_inertia(name, tmp_path):
    """The rigid variant's u minus the rotor terms and the link-side friction of the YAML (panda's)
    = Drake's inverse dynamics of the description with its <transmission> blocks removed
    (1e-10); Drake's plant of the unchanged description
    differs from it by exactly the reflected inertia N^2 I qddot; the rotor plant's joint block of
    the mass matrix = the mass matrix of the transmission-free description."""
    robot = models.load(name)
    text = robot.description.read_text()
    clean = plant_of(without_transmissions(text), tmp_path, "clean.urdf")
    raw = plant_of(text, tmp_path, "raw.urdf")
    qd = random_states(robot, 2, 8, seed=1)
    res = dynamics.inverse_dynamics(robot, qd, rigid=True)
    S, C = dynamics.couplings(robot.model, qd[:, 0], qd[:, 1])
    rotor_terms = np.einsum("tij,tj->ti", S, res.theta_ddot) + np.einsum("tij,tj->ti", C, res.theta_dot)
    reference = drake_inverse_dynamics(clean, robot.joint_names, qd)
    assert rel_err(res.u - rotor_terms - joint_friction(robot.model, qd[:, 1]), reference) <= 1e-10
    assert rel_err(robot.rigid_joint_torque(qd[:, 0], qd[:, 1], qd[:, 2]), reference) <= 1e-12
    N, I = (np.array(x) for x in TRANSMISSIONS[name])
    reflected = drake_inverse_dynamics(raw, robot.joint_names, qd) - reference
    np.testing.assert_allclose(reflected, N**2 * I * qd[:, 2], rtol=1e-9, atol=1e-12 * np.abs(reference).max())
    plant, n = RotorPlant(robot), robot.num_joints
    context = clean.CreateDefaultContext()
    for q in qd[:3, 0]:
        clean.SetPositions(context, q)
        assert rel_err(plant.mass_matrix(q, np.zeros(n))[:n, :n], clean.CalcMassMatrix(context)) <= 1e-12


@pytest.mark.parametrize("name", ["iiwa14", "panda", "ur3e"])
def test_elastic_model_balances_the_rotor_plant(name):
    """Rotor-plant balance at random states (1e-10), with the drives' friction and springs."""
    robot = models.load(name)
    qd = random_states(robot, robot.required_order, 4, seed=2)
    assert max(rotor_plant_errors(robot, qd, dynamics.inverse_dynamics(robot, qd))) <= 1e-10


@pytest.mark.slow
@pytest.mark.parametrize("name", ["iiwa14", "panda", "ur3e"])
def test_elastic_model_drives_the_rotor_plant(name):
    """The forward simulation of the rotor plant driven by the elastic torques (computed at each
    time the integrator asks for: the motor friction's tanh turns within a grid step) follows
    to <= 1e-9 rad over 1 s."""
    robot = models.load(name)
    error = simulate_tracking_error(robot, lambda qd: dynamics.inverse_dynamics(robot, qd), duration=1.0, exact=True)
    assert error <= 1e-9, error


def test_iiwa_damping_is_used_by_drake_and_the_elastic_model(tmp_path):
    """iiwa14's <dynamics damping="0.5">: in the model, on the robot's plant and the rotor plant's
    joints; the rigid u = Drake's ID of the description without damping + d qdot (closed form)."""
    robot = models.load("iiwa14")
    np.testing.assert_array_equal(robot.damping, 0.5)
    np.testing.assert_array_equal(robot.model.damping, 0.5)
    rotor = RotorPlant(robot)
    for name in robot.joint_names:
        assert robot.plant.GetJointByName(name).default_damping() == 0.5
        assert rotor.plant.GetJointByName(name).default_damping() == 0.5
    text = without_transmissions(robot.description.read_text())
    undamped = plant_of(re.sub(r"<dynamics damping=\"0.5\"/>", "", text), tmp_path, "undamped.urdf")
    qd = random_states(robot, 2, 6, seed=3)
    res = dynamics.inverse_dynamics(robot, qd, rigid=True)
    S, C = dynamics.couplings(robot.model, qd[:, 0], qd[:, 1])
    rotor_terms = np.einsum("tij,tj->ti", S, res.theta_ddot) + np.einsum("tij,tj->ti", C, res.theta_dot)
    reference = drake_inverse_dynamics(undamped, robot.joint_names, qd) + 0.5 * qd[:, 1]
    assert rel_err(res.u - rotor_terms, reference) <= 1e-10


def test_strong_damping_is_tracked_and_matters(tmp_path):
    """panda with damping 5 Nm s/rad from the YAML: the elastic torques drive the rotor plant
    (which damps through Drake's joint damping) to <= 1e-7 rad; the same torques computed without
    the damping miss by far more."""
    path, spec, _ = copy_model("panda", tmp_path)
    for joint in spec["joints"]:
        joint["damping"] = 5.0
    robot = dynamics.ElasticRobot.from_file(write(path, spec))
    assert all(robot.plant.GetJointByName(n).default_damping() == 5.0 for n in robot.joint_names)
    elastic = simulate_tracking_error(robot, lambda qd: dynamics.inverse_dynamics(robot, qd), duration=0.5)
    undamped = dataclasses.replace(robot.model, damping=np.zeros(robot.num_joints))
    ignored = simulate_tracking_error(robot, lambda qd: dynamics.inverse_dynamics(undamped, qd), duration=0.5,
                                      rtol=1e-8)
    assert elastic <= 1e-7, elastic
    assert ignored >= 1e-2, ignored  # measured 0.47 rad


def test_drive_data_in_both_places_must_agree(tmp_path):
    path, spec, _ = copy_model("iiwa14", tmp_path)
    spec["joints"][0]["reduction"] = 160
    spec["joints"][1]["rotor_inertia"] = 1.321e-4
    spec["joints"][2]["damping"] = 0.5
    robot = dynamics.ElasticRobot.from_file(write(path, spec))  # the same values: fine
    np.testing.assert_array_equal(robot.reduction, TRANSMISSIONS["iiwa14"][0])
    spec["joints"][0]["reduction"] = 150
    with pytest.raises(ValueError, match=r"joint 1 'iiwa_joint_1': reduction 150 in iiwa14.yaml differs from "
                                         r"drake:gear_ratio 160 in iiwa14.urdf"):
        dynamics.ElasticRobot.from_file(write(path, spec))
    spec["joints"][0]["reduction"] = 160
    spec["joints"][1]["rotor_inertia"] = 2e-4
    with pytest.raises(ValueError, match=r"rotor_inertia 0.0002 in iiwa14.yaml differs from "
                                         r"drake:rotor_inertia 0.0001321 in iiwa14.urdf"):
        dynamics.ElasticRobot.from_file(write(path, spec))
    spec["joints"][1]["rotor_inertia"] = 1.321e-4
    spec["joints"][2]["damping"] = 1.0
    with pytest.raises(ValueError, match=r"damping 1 in iiwa14.yaml differs from <dynamics damping> 0.5"):
        dynamics.ElasticRobot.from_file(write(path, spec))
    spec["joints"][2]["damping"] = -1.0
    with pytest.raises(ValueError, match="'damping' must be a number >= 0"):
        dynamics.ElasticRobot.from_file(write(path, spec))


def test_drive_data_missing_everywhere(tmp_path):
    path, spec, urdf = copy_model("panda", tmp_path)
    urdf.write_text(without_transmissions(urdf.read_text()))
    with pytest.raises(ValueError, match=r"joint 1 'panda_joint1': missing reduction \(the YAML does not give it "
                                         r"and panda.urdf has no transmission drake:gear_ratio"):
        dynamics.ElasticRobot.from_file(path)
    for joint, N, I in zip(spec["joints"], *TRANSMISSIONS["panda"]):
        joint.update(reduction=N, rotor_inertia=I)
    robot = dynamics.ElasticRobot.from_file(write(path, spec))
    reference = models.load("panda")
    np.testing.assert_array_equal(robot.model.inertia, reference.model.inertia)
    np.testing.assert_array_equal(robot.rotor_inertia, reference.rotor_inertia)


def test_coulomb_friction_needs_a_stribeck_velocity(tmp_path):
    """<dynamics friction> is refused with the hint to give joint_friction's stribeck_velocity;
    with it, it is the robot's link-side friction (and a YAML coulomb must agree)."""
    path, spec, urdf = copy_model("ur3e", tmp_path)
    dynamics.ElasticRobot.from_file(path)  # friction="0.0" upstream: nothing to model
    text = urdf.read_text()
    urdf.write_text(text.replace('friction="0.0"', 'friction="0.3"', 1))
    with pytest.raises(ValueError, match=r"joint 'ur_shoulder_pan_joint' has Coulomb friction 0.3 Nm.*"
                                         r"joint_friction: \{stribeck_velocity: v\}.*or set the friction to 0"):
        dynamics.ElasticRobot.from_file(path)
    spec["joints"][0]["joint_friction"] = {"stribeck_velocity": 0.1}
    robot = dynamics.ElasticRobot.from_file(write(path, spec))
    assert robot.model.joint_coulomb.tolist() == [0.3] + [0.0] * 5
    assert robot.model.joint_stribeck[0] == 0.1
    assert any("link-side friction" in note and "ur_shoulder_pan_joint 0.3" in note for note in robot.notes)
    spec["joints"][0]["joint_friction"] = {"stribeck_velocity": 0.1, "coulomb": 0.5}
    with pytest.raises(ValueError, match=r"joint_friction coulomb 0.5 in ur3e.yaml differs from <dynamics friction> 0.3"):
        dynamics.ElasticRobot.from_file(write(path, spec))
    urdf.write_text(text.replace('friction="0.0"', 'friction="-1"', 1))
    with pytest.raises(ValueError, match=r"<dynamics friction> must be a number >= 0"):
        dynamics.ElasticRobot.from_file(path)


def test_unresolvable_package_uris_do_not_stop_loading(tmp_path):
    """The upstream mesh URIs (package://drake_models/..., not available offline) and a package
    nobody has: the robot loads, with the same dynamics, and says so in its notes."""
    path, _, urdf = copy_model("iiwa14", tmp_path)
    text = urdf.read_text()
    upstream = text.replace('filename="meshes/',
                            'filename="package://drake_models/iiwa_description/meshes/iiwa14/visual/')
    assert upstream.count("package://drake_models/") == 15
    upstream = upstream.replace("package://drake_models/iiwa_description/meshes/iiwa14/visual/link_0.gltf",
                                "package://no_such_package/link_0.obj")
    urdf.write_text(upstream)
    robot = dynamics.ElasticRobot.from_file(path)
    reference = models.load("iiwa14")
    np.testing.assert_array_equal(robot.model.inertia, reference.model.inertia)
    assert any("package://" in note for note in robot.notes)
    qd = random_states(robot, robot.required_order, 3, seed=4)
    np.testing.assert_array_equal(dynamics.inverse_dynamics(robot, qd).tau,
                                  dynamics.inverse_dynamics(reference, qd).tau)
    RotorPlant(robot)  # the rotor plant loads the same description


LINK = ('<link name="{0}"><inertial><origin xyz="0 0 0.1"/><mass value="1"/>'
        '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>')
REVOLUTE = ('<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/>'
            '<limit lower="-3" upper="3" effort="10" velocity="5"/></joint>')


@pytest.mark.parametrize("kind, joint, message", [
    ("prismatic", '<joint name="x" type="prismatic"><parent link="l1"/><child link="l2"/><axis xyz="0 0 1"/>'
                  '<limit lower="0" upper="1" effort="1" velocity="1"/></joint>', "joint 'x' is prismatic"),
    ("planar", '<joint name="x" type="planar"><parent link="l1"/><child link="l2"/><axis xyz="0 0 1"/></joint>',
     "joint 'x' is planar"),
    ("ball", '<drake:joint name="x" type="ball"><parent link="l1"/><child link="l2"/></drake:joint>',
     "joint 'x' is ball_rpy"),
    ("universal", '<drake:joint name="x" type="universal"><parent link="l1"/><child link="l2"/></drake:joint>',
     "joint 'x' is universal"),
    ("floating", '<joint name="x" type="floating"><parent link="world"/><child link="base"/></joint>'
                 '<joint name="f" type="fixed"><parent link="l1"/><child link="l2"/></joint>',
     "joint 'x' attaches 'base' as a floating joint"),
])
def test_unsupported_joints_are_refused_by_kind(tmp_path, kind, joint, message):
    """Not 'has no drivetrain entry': the message says what is supported."""
    world = '<link name="world"/>' if kind == "floating" else ""
    (tmp_path / "r.urdf").write_text(f'<?xml version="1.0"?><robot name="r" xmlns:drake="http://drake.mit.edu">'
                                     f'{world}{LINK.format("base")}{LINK.format("l1")}{LINK.format("l2")}'
                                     f'{REVOLUTE}{joint}</robot>')
    path = write(tmp_path / "r.yaml", {"description": "r.urdf", "joints": [
        {"name": "j1", "reduction": 100, "stiffness": 1000, "rotor_inertia": 1e-5, "max_motor_torque": 1,
         "max_motor_velocity": 500}]})
    with pytest.raises(ValueError, match=f"r.urdf: {message}.*{SUPPORTED}") as refused:
        dynamics.ElasticRobot.from_file(path)
    assert "drivetrain entry" not in str(refused.value)


def test_sdf_prismatic_joint_is_refused(tmp_path):
    inertial = "<inertial><mass>1</mass><inertia><ixx>1</ixx><iyy>1</iyy><izz>1</izz></inertia></inertial>"
    (tmp_path / "r.sdf").write_text(
        f'<?xml version="1.0"?><sdf version="1.7"><model name="r"><link name="a">{inertial}</link>'
        f'<link name="b">{inertial}</link><link name="c">{inertial}</link>'
        f'<joint name="j1" type="revolute"><parent>a</parent><child>b</child><axis><xyz>0 0 1</xyz></axis></joint>'
        f'<joint name="s" type="prismatic"><parent>b</parent><child>c</child><axis><xyz>1 0 0</xyz></axis></joint>'
        f'</model></sdf>')
    path = write(tmp_path / "r.yaml", {"description": "r.sdf", "joints": [
        {"name": "j1", "reduction": 100, "stiffness": 1000, "rotor_inertia": 1e-5, "max_motor_torque": 1,
         "max_motor_velocity": 500}]})
    with pytest.raises(ValueError, match=f"joint 's' is prismatic.*{SUPPORTED}"):
        dynamics.ElasticRobot.from_file(path)


def test_yaml_name_names_the_robot_in_reports(tmp_path):
    robot = models.load("iiwa14")
    assert robot.name == "KUKA LBR iiwa 14 R820"
    assert models.load("lbr2").name == "lbr2"  # no name: the file name
    step = planner.filtered_step(np.zeros(7), np.full(7, 0.2), order=16, duration=3.0)
    assert planner.check_limits(robot, step).robot == "KUKA LBR iiwa 14 R820"
    path, spec, _ = copy_model("panda", tmp_path)
    for bad in ("", 7, ["x"]):
        spec["name"] = bad
        with pytest.raises(ValueError, match=r"panda.yaml: 'name' must be a non-empty string"):
            dynamics.ElasticRobot.from_file(write(path, spec))
    spec["name"] = "my panda"
    spec["colour"] = "white"
    with pytest.raises(ValueError, match=r"panda.yaml: unknown key\(s\) \['colour'\]"):
        dynamics.ElasticRobot.from_file(write(path, spec))


@pytest.mark.parametrize("name", ["iiwa14", "panda", "ur3e"])
def test_real_robots_plan_and_hold_gravity(name):
    """A fastest feasible plan exists for a 0.5 rad move of every joint inside its range, and
    holding still (gravity) uses less than the motor torque limits."""
    robot = models.load(name)
    start = np.clip(np.zeros(robot.num_joints), robot.joint_lower + 0.2, robot.joint_upper - 0.2)
    goal = np.clip(start + 0.5, robot.joint_lower + 0.2, robot.joint_upper - 0.2)
    plan = planner.plan(robot, goal, start)
    assert plan.report.feasible and 0.2 < plan.duration < 10.0
    hold = robot.rigid_joint_torque(start[None], np.zeros((1, robot.num_joints)), np.zeros((1, robot.num_joints)))
    assert np.all(np.abs(hold[0]) / robot.reduction < robot.max_motor_torque)
