"""The visual model (``robot.visual``): the robot's geometry in a scene of its own, parsed as the
dynamics' plant is. Reference: the robot's own plant (Drake's forward kinematics of the dynamics'
plant) at random joint positions, and the description's own geometry elements."""

from __future__ import annotations

import re

import numpy as np
import pytest
from pydrake.geometry import Role
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import DiagramBuilder

import dynamics
import models
from dynamics.description import VisualScene


def body_poses(plant, context, instances) -> dict:
    """{(model name without the ghost's prefix, body name): X_WB} of the bodies of ``instances``."""
    return {(plant.GetModelInstanceName(plant.get_body(b).model_instance()).removeprefix("ghost::"), plant.get_body(b).name()):
            plant.EvalBodyPoseInWorld(context, plant.get_body(b))
            for instance in instances for b in plant.GetBodyIndices(instance)}


def assert_copies_at_the_dynamics_poses(robot) -> VisualScene:
    """Every body of the robot and of its ghost copy (prefix "ghost") in ``robot.visual``'s scene
    is where the dynamics' plant puts it, at random joint positions of each."""
    scene = robot.visual.add_to(DiagramBuilder(), ("", "ghost"))
    plant = scene.plant
    rng = np.random.default_rng(7)
    q, ghost = (rng.uniform(robot.joint_lower, robot.joint_upper) for _ in range(2))
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, scene.positions(q, ghost))
    reference = robot.plant.CreateDefaultContext()
    robot_instances = range(2, robot.plant.num_model_instances())  # not the world, not Drake's default
    for ghosted, q_k in ((False, q), (True, ghost)):
        x = np.zeros(robot.plant.num_positions())
        x[robot.position_index] = q_k
        robot.plant.SetPositions(reference, x)
        copy = [ModelInstanceIndex(i) for i in range(2, plant.num_model_instances())
                if plant.GetModelInstanceName(ModelInstanceIndex(i)).startswith("ghost::") == ghosted]
        shown = body_poses(plant, context, copy)
        expected = {key: X for key, X in body_poses(robot.plant, reference, map(ModelInstanceIndex, robot_instances)).items()
                    if not key[1].startswith("payload")}
        assert shown.keys() == expected.keys()
        for key, X in expected.items():
            np.testing.assert_allclose(shown[key].GetAsMatrix4(), X.GetAsMatrix4(), atol=1e-12, err_msg=str(key))
    return scene


@pytest.mark.parametrize("name, payload", [("ur3e", None), ("torso2arms", "l_hand")])
def test_each_copy_is_at_the_dynamics_poses(name, payload):
    """ur3e has Coulomb friction in its URDF (zeroed for the strict parser), torso2arms is a tree
    with welded hands, here with a payload (which has no geometry); the ghost copy is the same
    robot under the prefix "ghost"."""
    robot = models.load(name)
    if payload:
        robot = robot.with_payload(2.0, frame=payload)
    scene = assert_copies_at_the_dynamics_poses(robot)
    # the scene draws the description's visuals and no collision geometry
    inspector = scene.scene_graph.model_inspector()
    text = robot.description.read_text()
    assert inspector.NumGeometriesWithRole(Role.kIllustration) == 2 * len(re.findall(r"<visual\b", text))
    assert inspector.NumGeometriesWithRole(Role.kProximity) == 0
    assert scene.notes == ()
    if name == "torso2arms":  # the welded hands move with the elbows
        links = dict(scene.links)
        assert links["torso2arms::l_hand"] == robot.joint_names.index("l3")
        assert links["torso2arms::r_hand"] == robot.joint_names.index("r3")
        assert "torso2arms::base" not in links  # fixed to the world


LINK = """<link name="{name}"><pose>{x} 0 0 0 0 0</pose><inertial><mass>1</mass><inertia><ixx>0.001</ixx>
<iyy>0.02</iyy><izz>0.02</izz><ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia></inertial>
<visual name="v"><geometry><box><size>0.5 0.05 0.05</size></box></geometry></visual></link>"""
JOINT = """<joint name="{name}" type="revolute"><parent>{parent}</parent><child>{child}</child>
<pose relative_to="base">{x} 0 0 0 0 0</pose><axis><xyz>0 1 0</xyz><limit><lower>-2.8</lower>
<upper>2.8</upper><effort>40</effort><velocity>3</velocity></limit></axis></joint>"""


def test_an_sdf_that_includes_a_model(tmp_path):
    """An SDF whose second link is an included model ("arm::upper"): two model instances per
    copy, the ghost's "ghost::arm" and "ghost::arm::upper"; each body where the dynamics put it."""
    (tmp_path / "upper.sdf").write_text(f'<sdf version="1.9"><model name="upper">{LINK.format(name="link2", x=0.25)}'
                                        f'</model></sdf>')
    (tmp_path / "arm.sdf").write_text(
        f'<sdf version="1.9"><model name="arm">{LINK.format(name="base", x=0)}{LINK.format(name="link1", x=0.25)}'
        f'{JOINT.format(name="j1", parent="base", child="link1", x=0)}'
        f'<include><uri>file://{tmp_path}/upper.sdf</uri><name>upper</name><pose relative_to="base">0.5 0 0 0 0 0</pose>'
        f'</include>{JOINT.format(name="j2", parent="link1", child="upper::link2", x=0.5)}</model></sdf>')
    spec = models.path("planar2").read_text().replace("description: planar2.urdf", "description: arm.sdf")
    (tmp_path / "arm.yaml").write_text(spec)
    scene = assert_copies_at_the_dynamics_poses(dynamics.ElasticRobot.from_file(tmp_path / "arm.yaml"))
    assert dict(scene.links) == {"arm::link1": 0, "arm::upper::link2": 1}
