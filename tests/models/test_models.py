"""Bundled robot data and the random-arm generator, checked with Drake as the reference."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from pydrake.math import RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (MultibodyForces_, RevoluteJoint, RotationalInertia, SpatialInertia,
                                    UnitInertia, WeldJoint)

import dynamics
import models

BUNDLED = ["arm3", "iiwa14", "lbr2", "panda", "planar2", "torso2arms", "ur3e"]
REAL = ["iiwa14", "panda", "ur3e"]  # from Drake's model repository; the others are representative
CHAINS = [name for name in BUNDLED if name != "torso2arms"]  # torso2arms is a tree (tests/test_trees.py)
RANDOM = [(1, 0, True), (2, 1, True), (5, 2, True), (4, 3, False), (12, 4, True)]  # N, seed, general axes
REQUIRED = ("name", "stiffness", "max_motor_torque", "max_motor_velocity")
DRIVE = ("reduction", "rotor_inertia")  # required unless the description's transmission gives them
OPTIONAL = DRIVE + ("rotor_axis", "max_joint_torque", "max_deflection", "damping", "stiffness_cubic", "motor_friction",
                    "joint_friction")
STEP = {"lbr2": 2.0, "planar2": 1.0, "arm3": 1.0}  # [rad] filtered step on every joint of the arms
# made for the paper's experiment (the real robots have their own tests, tests/test_real_robots.py)
ROTOR_MASS = 0.05  # [kg] what a rotor model takes out of the carrier body


@pytest.fixture(scope="module")
def arm_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("arms")


def _yaml_path(case, arm_dir: Path) -> Path:
    if isinstance(case, str):
        return models.path(case)
    n, seed, general = case
    return models.random_arm(n, seed, arm_dir, axes="general" if general else "orthogonal")


def _plant(path: Path):
    """Finalized plant (root welded to the world, YAML gravity), the spec and its joints."""
    spec = yaml.safe_load(path.read_text())
    plant = MultibodyPlant(0.0)
    (instance,) = Parser(plant).AddModels(str(path.parent / spec["description"]))
    children = {plant.get_joint(j).child_body().index() for j in plant.GetJointIndices()}
    (root,) = [plant.get_body(b) for b in plant.GetBodyIndices(instance) if b not in children]
    plant.WeldFrames(plant.world_frame(), root.body_frame())
    plant.mutable_gravity_field().set_gravity_vector(spec.get("gravity", [0.0, 0.0, -9.81]))
    plant.Finalize()
    return plant, spec, [plant.GetJointByName(j["name"]) for j in spec["joints"]]


def _drive(case, arm_dir: Path) -> tuple[np.ndarray, np.ndarray]:
    """Reduction and rotor inertia per joint as the robot uses them (YAML or transmission)."""
    robot = dynamics.ElasticRobot.from_file(_yaml_path(case, arm_dir))
    return robot.reduction, robot.rotor_inertia


def _axis_in_parent(joint) -> np.ndarray:
    return joint.frame_on_parent().GetFixedPoseInBodyFrame().rotation() @ joint.revolute_axis()


def _world_axes(plant, context, joints) -> list[np.ndarray]:
    return [plant.CalcRelativeTransform(context, plant.world_frame(), j.frame_on_parent()).rotation()
            @ j.revolute_axis() for j in joints]


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def test_names_and_paths():
    assert models.names() == BUNDLED
    for name in BUNDLED:
        assert models.path(name) == Path(models.__file__).parent / name / f"{name}.yaml"


def test_unknown_robot_names_the_bundled_ones():
    with pytest.raises(ValueError, match=r"^unknown robot 'nope'; bundled robots: "
                                         r"arm3, iiwa14, lbr2, panda, planar2, torso2arms, ur3e$"):
        models.path("nope")


@pytest.mark.parametrize("name", BUNDLED)
def test_yaml_schema(name):
    path = models.path(name)
    spec = yaml.safe_load(path.read_text())
    assert set(spec) <= {"name", "description", "gravity", "joints", "payload"}
    assert isinstance(spec.get("name", name), str)
    text = (path.parent / spec["description"]).read_text()
    assert (path.parent / spec["description"]).is_file()
    assert len(spec.get("gravity", [0, 0, 0])) == 3 and all(map(_is_number, spec.get("gravity", [])))
    for joint in spec["joints"]:
        assert set(REQUIRED) <= set(joint) <= set(REQUIRED + OPTIONAL), joint
        for key, tag in zip(DRIVE, ("drake:gear_ratio", "drake:rotor_inertia")):
            if key not in joint:  # then the description's transmission for this joint gives it
                block = re.search(rf"<transmission\b(?:(?!</transmission>).)*<joint name=\"{joint['name']}\""
                                  rf"(?:(?!</transmission>).)*</transmission>", text, flags=re.S)
                assert block and tag in block.group(0), (joint["name"], key)
        for key in set(joint) - {"name", "rotor_axis"}:
            values = joint[key].values() if key.endswith("_friction") else [joint[key]]
            assert all(_is_number(x) and x > 0 for x in values), (joint["name"], key, joint[key])
        if "rotor_axis" in joint:
            assert len(joint["rotor_axis"]) == 3 and all(map(_is_number, joint["rotor_axis"]))
            assert np.linalg.norm(joint["rotor_axis"]) == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("case", CHAINS + RANDOM)
def test_description_is_a_serial_chain_of_the_yaml_joints(case, arm_dir):
    plant, spec, joints = _plant(_yaml_path(case, arm_dir))
    assert all(isinstance(j, RevoluteJoint) for j in joints)
    revolute = [plant.get_joint(i) for i in plant.GetJointIndices() if isinstance(plant.get_joint(i), RevoluteJoint)]
    assert len(revolute) == len(joints)
    for inner, outer in zip(joints, joints[1:]):  # base to tip, fixed joints in between allowed
        assert outer.parent_body() in plant.GetBodiesWeldedTo(inner.child_body())


@pytest.mark.parametrize("case", [name for name in BUNDLED if name not in REAL] + RANDOM)
def test_inertias_stay_valid_without_the_lumped_rotors(case, arm_dir):
    """Carrier body minus a rotor (ROTOR_MASS at the joint origin, axial I, transverse I/2).
    (The real robots' upstream inertials do not lump rotors at the joint origins; the rotor plant
    takes its rotors out at the carriers' centres of mass, tests/test_real_robots.py.)"""
    plant, spec, joints = _plant(_yaml_path(case, arm_dir))
    for b in plant.GetBodyIndices(joints[0].model_instance()):
        assert plant.get_body(b).default_spatial_inertia().IsPhysicallyValid()
    for joint, entry, I in zip(joints, spec["joints"], _drive(case, arm_dir)[1]):
        axis = np.array(entry.get("rotor_axis", _axis_in_parent(joint)))
        rotor = SpatialInertia.MakeFromCentralInertia(ROTOR_MASS, np.zeros(3), RotationalInertia(I / 2, I / 2, I))
        rotor = rotor.ReExpress(RotationMatrix.MakeFromOneVector(axis, 2)).Shift(
            -joint.frame_on_parent().GetFixedPoseInBodyFrame().translation())
        carrier = joint.parent_body().default_spatial_inertia()
        mass = carrier.get_mass() - ROTOR_MASS
        com = (carrier.get_mass() * carrier.get_com() - ROTOR_MASS * rotor.get_com()) / mass
        G = (carrier.CalcRotationalInertia().CopyToFullMatrix3()
             - rotor.CalcRotationalInertia().CopyToFullMatrix3()) / mass
        rest = SpatialInertia(mass, com, UnitInertia(G[0, 0], G[1, 1], G[2, 2], G[0, 1], G[0, 2], G[1, 2]), True)
        assert rest.IsPhysicallyValid(), entry["name"]


@pytest.mark.parametrize("case", BUNDLED + RANDOM)
def test_elastic_frequencies_are_moderate(case, arm_dir):
    """sqrt(K_j / M_jj(q)) (link side, the links alone: no reflected rotor inertia) and
    sqrt(K_j / (I_j N_j^2)) (motor side); the real robots' wrists (small links on stiff drives,
    up to 3.5e3 rad/s on ur3e) are allowed more."""
    robot = dynamics.ElasticRobot.from_file(_yaml_path(case, arm_dir))
    plant = robot.plant
    limit = (4000.0 if case in REAL else 2000.0) if isinstance(case, str) else 300.0  # [rad/s]
    K = robot.stiffness
    reflected = robot.rotor_inertia * robot.reduction**2
    assert np.all(np.sqrt(K / reflected) < limit)
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(0)
    index = robot.position_index  # nq == nv: revolute joints only
    for q in [np.zeros(plant.num_positions())] + [rng.uniform(-3, 3, plant.num_positions()) for _ in range(3)]:
        plant.SetPositions(context, q)
        M = plant.CalcMassMatrix(context)[np.ix_(index, index)]
        assert np.all(np.sqrt(K / np.diag(M)) < limit), q


def test_lbr2_axes_alternate_z_y_and_consecutive_axes_are_orthogonal():
    plant, _, joints = _plant(models.path("lbr2"))
    axes = _world_axes(plant, plant.CreateDefaultContext(), joints)
    assert len(axes) == 7
    for k, axis in enumerate(axes):
        assert abs(axis @ ([0, 0, 1] if k % 2 == 0 else [0, 1, 0])) == pytest.approx(1.0, abs=1e-12)
    for a, b in zip(axes, axes[1:]):
        assert abs(a @ b) < 1e-12


def test_lbr2_mass_and_reach():
    plant, _, joints = _plant(models.path("lbr2"))
    bodies = [plant.get_body(b) for b in plant.GetBodyIndices(joints[0].model_instance())]
    assert 15.0 <= sum(b.default_mass() for b in bodies) <= 19.0
    base, flange = plant.GetBodyByName("base"), plant.GetBodyByName("flange")
    X = plant.CalcRelativeTransform(plant.CreateDefaultContext(), base.body_frame(), flange.body_frame())
    assert 0.9 <= np.linalg.norm(X.translation()) <= 1.2  # stretched zero pose


def _filtered_step(t: np.ndarray, amplitude: float, w: float, order: int = 16):
    """Step through a critically damped filter of the given order: q, qdot, qddot."""
    x = w * t
    poisson = [np.exp(-x) * x**k / math.factorial(k) for k in range(order)]
    return (amplitude * (1 - sum(poisson)), amplitude * w * poisson[-1],
            amplitude * w * w * (poisson[-2] - poisson[-1]))


def _step_peaks(name: str, duration: float) -> dict[str, np.ndarray]:
    """Peaks per joint along the filtered step of STEP[name] on every joint, settled after
    ``duration`` (w = 17.05 rad/s for 2.5 s), from Drake's rigid inverse dynamics u (incl. gravity):
    motor speed N qdot [rad/s], |u| [Nm] and rigid motor torque |u/N + I N qddot| [Nm]."""
    plant, spec, joints = _plant(models.path(name))
    q, qd, qdd = _filtered_step(np.arange(0.0, 1.2 * duration, 0.01), STEP[name], 17.05 * 2.5 / duration)
    N, I = (np.array([j[key] for j in spec["joints"]]) for key in ("reduction", "rotor_inertia"))
    context, forces = plant.CreateDefaultContext(), MultibodyForces_[float](plant)
    index = [j.velocity_start() for j in joints]
    u_peak, tau_peak = np.zeros(len(joints)), np.zeros(len(joints))
    x, v, vd = (np.zeros(plant.num_velocities()) for _ in range(3))  # nq == nv: revolute joints only
    for x[index], v[index], vd[index] in zip(q, qd, qdd):  # every joint follows the same q(t)
        plant.SetPositions(context, x)
        plant.SetVelocities(context, v)
        plant.CalcForceElementsContribution(context, forces)
        u = plant.CalcInverseDynamics(context, vd, forces)[index]
        u_peak, tau_peak = np.maximum(u_peak, abs(u)), np.maximum(tau_peak, abs(u / N + I * N * vd[index]))
    return {"motor_speed": N * qd.max(), "u": u_peak, "tau": tau_peak}


def _limits(name: str, key: str) -> np.ndarray:
    return np.array([j.get(key, np.inf) for j in yaml.safe_load(models.path(name).read_text())["joints"]])


@pytest.mark.parametrize("name", sorted(STEP))
def test_paper_step_is_inside_the_joint_limits(name):
    q, qd, _ = _filtered_step(np.arange(0.0, 2.51, 0.01), STEP[name], 17.05)
    assert q[-1] == pytest.approx(STEP[name], abs=1e-5)  # settled after 2.5 s
    for joint in _plant(models.path(name))[2]:
        assert joint.position_lower_limits()[0] <= 0.0
        assert joint.position_upper_limits()[0] >= STEP[name] + 0.1
        assert joint.velocity_upper_limits()[0] >= qd.max()


@pytest.mark.parametrize("name", sorted(STEP))
def test_paper_step_keeps_margins_to_the_drivetrain_limits(name):
    """Rigid approximation tau = u/N + I N qddot; the elastic model adds some, hence margins."""
    peaks = _step_peaks(name, 2.5)
    assert np.all(peaks["tau"] <= 0.7 * _limits(name, "max_motor_torque")), peaks["tau"]
    assert np.all(peaks["motor_speed"] <= 0.85 * _limits(name, "max_motor_velocity"))
    assert np.all(peaks["u"] <= 0.8 * _limits(name, "max_joint_torque"))
    assert np.all(peaks["u"] / _limits(name, "stiffness") <= 0.8 * _limits(name, "max_deflection"))


@pytest.mark.parametrize("name", sorted(STEP))
def test_faster_step_violates_a_motor_limit(name):
    """The limits are not absurdly loose: the same step settled in 1.2 s is infeasible."""
    peaks = _step_peaks(name, 1.2)
    assert np.any(peaks["tau"] > _limits(name, "max_motor_torque")) or np.any(
        peaks["motor_speed"] > _limits(name, "max_motor_velocity"))


def test_random_arm_files_and_determinism(tmp_path):
    path = models.random_arm(3, 7, tmp_path / "a")
    assert path == tmp_path / "a" / "arm3_7.yaml"
    assert yaml.safe_load(path.read_text())["description"] == "arm3_7.urdf"
    again = models.random_arm(3, 7, tmp_path / "b")
    other = models.random_arm(3, 8, tmp_path / "b")
    for suffix in (".yaml", ".urdf"):
        assert path.with_suffix(suffix).read_bytes() == again.with_suffix(suffix).read_bytes()
    assert yaml.safe_load(path.read_text())["joints"] != yaml.safe_load(other.read_text())["joints"]


@pytest.mark.parametrize("n", [1, 2, 6])
@pytest.mark.parametrize("fixed", [True, False])
def test_random_arm_fixed_joint(n, fixed, tmp_path):
    plant, _, joints = _plant(models.random_arm(n, 11, tmp_path, fixed_joint=fixed))
    welds = [plant.get_joint(i) for i in plant.GetJointIndices() if isinstance(plant.get_joint(i), WeldJoint)
             and plant.get_joint(i).parent_body() != plant.world_body()]
    assert len(welds) == (1 if fixed else 0)
    if fixed:
        extra = welds[0].child_body()
        assert extra.default_mass() > 0.1
        assert extra in [j.parent_body() for j in joints]


@pytest.mark.parametrize("skewed", [True, False])
def test_random_arm_rotor_axes(skewed, tmp_path):
    for seed in range(3):
        plant, spec, joints = _plant(models.random_arm(4, seed, tmp_path, skewed_rotor=skewed))
        angles = [math.degrees(math.acos(min(1.0, abs(np.dot(e["rotor_axis"], _axis_in_parent(j))))))
                  for j, e in zip(joints, spec["joints"]) if "rotor_axis" in e]
        assert "rotor_axis" not in spec["joints"][0]
        if skewed:
            assert angles and min(angles) > 10.0
        else:
            assert all(a < 1e-6 for a in angles)


def test_random_arm_axes(tmp_path):
    for general in (True, False):
        plant, _, joints = _plant(models.random_arm(8, 5, tmp_path / str(general),
                                                    axes="general" if general else "orthogonal"))
        local = np.array([j.revolute_axis() for j in joints])
        assert np.all(np.abs(local).max(axis=1) < 0.99) if general else np.all(np.abs(local).max(axis=1) == 1.0)
        context = plant.CreateDefaultContext()
        plant.SetPositions(context, np.random.default_rng(1).uniform(-3, 3, plant.num_positions()))
        axes = _world_axes(plant, context, joints)
        dots = [abs(a @ b) for a, b in zip(axes, axes[1:])]
        assert (max(dots) < 1e-9) != general


def test_random_arm_parallel_axes(tmp_path):
    """axes="parallel": every joint axis points the same way in the world, in any configuration."""
    plant, _, joints = _plant(models.random_arm(6, 7, tmp_path, axes="parallel"))
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.random.default_rng(2).uniform(-3, 3, plant.num_positions()))
    axes = _world_axes(plant, context, joints)
    assert min(abs(a @ axes[0]) for a in axes) > 1 - 1e-12
