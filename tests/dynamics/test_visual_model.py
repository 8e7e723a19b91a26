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

import models


def body_poses(plant, context, instances) -> dict:
    """{(model name without prefix, body name): X_WB} of the bodies of ``instances``."""
    return {(plant.GetModelInstanceName(plant.get_body(b).model_instance()).split("::")[-1], plant.get_body(b).name()):
            plant.EvalBodyPoseInWorld(context, plant.get_body(b))
            for instance in instances for b in plant.GetBodyIndices(instance)}


@pytest.mark.parametrize("name, payload", [("ur3e", None), ("torso2arms", "l_hand")])
def test_each_copy_is_at_the_dynamics_poses(name, payload):
    """ur3e has Coulomb friction in its URDF (zeroed for the strict parser), torso2arms is a tree
    with welded hands, here with a payload (which has no geometry); the ghost copy is the same
    robot under the prefix "ghost". Every body of each copy is where the dynamics' plant puts it."""
    robot = models.load(name)
    if payload:
        robot = robot.with_payload(2.0, frame=payload)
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
