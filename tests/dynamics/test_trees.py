"""Tree-structured robots: the bundled torso2arms (a torso joint carrying two 3-joint arms) and
random trees, checked as the chains are (tests/test_dynamics.py): Drake's rigid inverse dynamics,
the rotor plant's equations of motion and mass matrix, a forward simulation of the rotor plant,
and the order rule along every path to the base, against chains made of one path alone."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yaml
import dynamics
import models
from dynamics.rotor_plant import RotorPlant
from dynamics.verification import random_states, rel_err, rotor_plant_errors, simulate_tracking_error


@pytest.fixture(scope="module")
def trees(tmp_path_factory) -> list[Path]:
    """YAML paths: torso2arms, a random torso joint with 2 arms of 3 joints, 3 arms of 2 on the base."""
    d = tmp_path_factory.mktemp("trees")
    return [models.path("torso2arms"), models.random_tree((3, 3), 31, d, torso=1),
            models.random_tree((2, 2, 2), 32, d, torso=0)]


def load(path: Path) -> dynamics.ElasticRobot:
    return dynamics.ElasticRobot.from_file(path)


def paths_to_base(robot) -> list[list[int]]:
    """Joint indices from the base to each tip joint (a joint no other joint hangs on)."""
    parents = set(robot.model.parent.tolist())
    tips = [i for i in range(robot.num_joints) if i not in parents]
    return [robot.model.path_to_base(i)[::-1] for i in tips]


def single_path_chain(path: Path, keep: list[str], directory: Path) -> Path:
    """Write a chain robot made of one path of the tree: the URDF without every revolute joint not
    in ``keep`` and without all it carries, the YAML with the kept joints' entries."""
    spec = yaml.safe_load(path.read_text())
    root = ET.parse(path.parent / spec["description"]).getroot()
    joints = root.findall("joint")
    carried: dict[str, list[ET.Element]] = {}
    for joint in joints:
        carried.setdefault(joint.find("parent").get("link"), []).append(joint)
    links = {link.get("name"): link for link in root.findall("link")}

    def remove(joint: ET.Element) -> None:
        child = joint.find("child").get("link")
        root.remove(joint)
        root.remove(links[child])
        for below in carried.get(child, []):
            remove(below)

    for joint in joints:
        if joint.get("type") == "revolute" and joint.get("name") not in keep and joint in list(root):
            remove(joint)
    stem = f"{path.stem}_{keep[-1]}"
    ET.ElementTree(root).write(directory / f"{stem}.urdf")
    spec["description"] = f"{stem}.urdf"
    spec["joints"] = [j for j in spec["joints"] if j["name"] in keep]
    spec.pop("name", None)
    (directory / f"{stem}.yaml").write_text(yaml.safe_dump(spec))
    return directory / f"{stem}.yaml"


def test_torso2arms_is_a_tree_with_one_root():
    robot = models.load("torso2arms")
    assert robot.joint_names == ["t1", "l1", "l2", "l3", "r1", "r2", "r3"]
    np.testing.assert_array_equal(robot.model.parent, [-1, 0, 1, 2, 0, 4, 5])
    assert [[robot.joint_names[i] for i in p] for p in paths_to_base(robot)] == [
        ["t1", "l1", "l2", "l3"], ["t1", "r1", "r2", "r3"]]


def test_rigid_variant_equals_drake_and_the_rotor_plant(trees):
    """u of the rigid variant minus the rotor terms = Drake's inverse dynamics; u and tau =
    the rotor plant's inverse dynamics (relative error <= 1e-10)."""
    for path in trees:
        robot = load(path)
        qd = random_states(robot, 2, 8, seed=3)
        res = dynamics.inverse_dynamics(robot, qd, rigid=True)
        S, C = dynamics.couplings(robot.model, qd[:, 0], qd[:, 1])
        rotor_terms = np.einsum("tij,tj->ti", S, res.theta_ddot) + np.einsum("tij,tj->ti", C, res.theta_dot)
        drake = robot.rigid_joint_torque(qd[:, 0], qd[:, 1], qd[:, 2])
        assert rel_err(res.u - rotor_terms, drake) <= 1e-10, robot.name
        assert max(rotor_plant_errors(robot, qd, res)) <= 1e-10, robot.name


def test_elastic_solution_satisfies_the_rotor_plant(trees):
    for path in trees:
        robot = load(path)
        qd = random_states(robot, robot.required_order, 6, seed=4)
        assert max(rotor_plant_errors(robot, qd, dynamics.inverse_dynamics(robot, qd))) <= 1e-10, robot.name


def test_coupling_is_the_rotor_plant_mass_matrix_block(trees):
    """S(q) = the joint-rotor block of the rotor plant's mass matrix; a rotor couples only to the
    joints on the path from its carrier to the base, never to another branch."""
    for path in trees:
        robot = load(path)
        n = robot.num_joints
        plant = RotorPlant(robot)
        q = np.random.default_rng(5).uniform(-np.pi, np.pi, (6, n))
        S, _ = dynamics.couplings(robot.model, q, np.zeros_like(q))
        blocks = np.array([plant.mass_matrix(qt, np.zeros(n))[:n, n:] for qt in q])
        assert np.max(np.abs(S - blocks)) <= 1e-12 * robot.rotor_inertia.max(), robot.name
        for j in range(n):
            above = set(robot.model.path_to_base(int(robot.model.parent[j]))) if robot.model.parent[j] >= 0 else set()
            for i in set(range(n)) - above:
                assert robot.S_zero[i, j] and robot.C_zero[i, j], (robot.name, i, j)
                assert np.max(np.abs(blocks[:, i, j])) <= 1e-12 * robot.rotor_inertia.max()


def test_elastic_torques_make_the_simulated_tree_follow_the_path(trees):
    """The rotor plant driven by the elastic motor torques follows the desired q to 1e-7 rad;
    the rigid variant's torques miss by far more."""
    for path in trees:
        robot = load(path)
        elastic = simulate_tracking_error(robot, lambda qd: dynamics.inverse_dynamics(robot, qd), duration=1.0)
        rigid = simulate_tracking_error(robot, lambda qd: dynamics.inverse_dynamics(robot, qd, rigid=True),
                                        duration=1.0, rtol=1e-8)
        assert elastic <= 1e-7, (robot.name, elastic)
        assert rigid >= 1e3 * max(elastic, 1e-9), (robot.name, rigid, elastic)


def test_order_rule_holds_along_every_path_to_the_base(trees, tmp_path):
    """Each path of the tree, written as a chain robot of its own: the same joint orders o_j and
    the same permanent zeros on that path; the tree needs the largest order of its paths."""
    for path in trees:
        tree = load(path)
        needed = []
        for joints in paths_to_base(tree):
            names = [tree.joint_names[i] for i in joints]
            chain = load(single_path_chain(path, names, tmp_path))
            assert chain.joint_names == names
            np.testing.assert_array_equal(tree.joint_orders[joints], chain.joint_orders, err_msg=str(names))
            np.testing.assert_array_equal(tree.S_zero[np.ix_(joints, joints)], chain.S_zero)
            np.testing.assert_array_equal(tree.C_zero[np.ix_(joints, joints)], chain.C_zero)
            needed.append(chain.required_order)
        assert tree.required_order == max(needed), tree.name


def test_random_tree_files_and_determinism(tmp_path):
    a = models.random_tree((2, 3), 7, tmp_path / "a")
    b = models.random_tree((2, 3), 7, tmp_path / "b")
    assert a.name == "tree1_2x3_7.yaml"
    for suffix in (".yaml", ".urdf"):
        assert a.with_suffix(suffix).read_bytes() == b.with_suffix(suffix).read_bytes()
    robot = load(a)
    assert robot.joint_names == ["t1", "a1_1", "a1_2", "a2_1", "a2_2", "a2_3"]
    np.testing.assert_array_equal(robot.model.parent, [-1, 0, 1, 0, 3, 4])
    with pytest.raises(ValueError, match="at least two arms"):
        models.random_tree((3,), 1, tmp_path)


def test_tree_joints_listed_out_of_order_are_refused(tmp_path):
    """A child joint listed before its parent's joint: the base-to-tip message."""
    source = models.path("torso2arms")
    spec = yaml.safe_load(source.read_text())
    spec["description"] = str(source.parent / spec["description"])
    spec["joints"] = [spec["joints"][1]] + [spec["joints"][0]] + spec["joints"][2:]
    (tmp_path / "t.yaml").write_text(yaml.safe_dump(spec))
    with pytest.raises(ValueError, match="base to tip"):
        load(tmp_path / "t.yaml")
