"""Pose goals (planner/planning/poses.py): the plan ends where the frame reaches the pose, by
Drake's own kinematics of a plant the test parses itself from the robot's URDF; the solution is
the nearest one; poses out of reach are refused with their residual; waypoint poses keep one
branch."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

import models
import planner
from planner.planning import poses

TIPS = {"iiwa14": "iiwa_link_7", "panda": "panda_link7", "ur3e": "ur_wrist_3_link"}


class DrakeKinematics:
    """The robot's URDF parsed by Drake here (root welded to the world): frame poses at q."""

    def __init__(self, robot):
        self.plant = MultibodyPlant(0.0)
        (instance,) = Parser(self.plant).AddModels(str(robot.description))
        children = {self.plant.get_joint(j).child_body().index() for j in self.plant.GetJointIndices()}
        for b in self.plant.GetBodyIndices(instance):
            if b not in children:
                self.plant.WeldFrames(self.plant.world_frame(), self.plant.get_body(b).body_frame())
        self.plant.Finalize()
        self.context = self.plant.CreateDefaultContext()
        self.joints = [self.plant.GetJointByName(n) for n in robot.joint_names]

    def pose(self, q, frame):
        for joint, value in zip(self.joints, q):
            joint.set_angle(self.context, float(value))
        return self.plant.CalcRelativeTransform(self.context, self.plant.world_frame(),
                                                self.plant.GetFrameByName(frame))


def pose_errors(X_reached, X_goal):
    """Position error [m] and rotation angle [rad] between two RigidTransforms (Drake's)."""
    turn = AngleAxis(X_reached.rotation().inverse().multiply(X_goal.rotation()).ToQuaternion())
    return np.linalg.norm(X_reached.translation() - X_goal.translation()), abs(turn.angle())


def end_configuration(plan):
    """q at the plan's end, evaluated from its trajectory."""
    return plan.trajectory.derivatives(np.array([plan.duration]), 0)[0, 0]


@pytest.fixture(scope="module", params=["iiwa14", "panda", "ur3e"])
def arm(request):
    robot = models.load(request.param)
    return robot, DrakeKinematics(robot)


def a_reachable_pose(robot, kin, seed, scale=0.7):
    """The tip frame's pose at a random configuration within the joint limits."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(scale * robot.joint_lower, scale * robot.joint_upper)
    return q, kin.pose(q, TIPS[robot.source.stem])


@pytest.mark.slow
def test_the_plan_ends_at_the_pose(arm):
    robot, kin = arm
    _, X = a_reachable_pose(robot, kin, 1)
    start = np.clip(0.0, robot.joint_lower + 0.1, robot.joint_upper - 0.1)  # (panda: q4 < 0)
    plan = planner.plan(robot, start=start, pose=X)
    assert plan.feasible and plan.duration > 0
    position, angle = pose_errors(kin.pose(end_configuration(plan), TIPS[robot.source.stem]), X)
    assert position <= 1e-6 and angle <= 1e-6
    q = end_configuration(plan)
    assert np.all(q >= robot.joint_lower) and np.all(q <= robot.joint_upper)
    (solved,) = plan.request.poses
    assert solved.frame == TIPS[robot.source.stem] and solved.name == "goal pose"
    assert solved.position_error <= poses.POSE_TOLERANCE and solved.angle_error <= poses.POSE_TOLERANCE


def test_position_and_roll_pitch_yaw(deadline):
    robot = models.load("iiwa14")
    kin = DrakeKinematics(robot)
    rpy = (0.3, 2.8, -0.4)
    plan = planner.plan(robot, pose=(0.45, -0.2, 0.55, *rpy), method="ruckig")
    reached = kin.pose(end_configuration(plan), "iiwa_link_7")
    goal = RigidTransform(RollPitchYaw(*rpy), [0.45, -0.2, 0.55])
    position, angle = pose_errors(reached, goal)
    assert position <= 1e-6 and angle <= 1e-6
    # a position alone leaves the orientation free: the nearest solution to the start
    free = planner.plan(robot, pose=(0.45, -0.2, 0.55), method="ruckig")
    assert np.linalg.norm(kin.pose(end_configuration(free), "iiwa_link_7").translation()
                          - [0.45, -0.2, 0.55]) <= 1e-6
    assert np.linalg.norm(free.trajectory.q_goal) <= np.linalg.norm(plan.trajectory.q_goal)


def test_another_frame_and_start(deadline):
    robot = models.load("iiwa14")
    kin = DrakeKinematics(robot)
    start = np.array([0.2, 0.4, -0.1, -1.2, 0.3, 0.8, 0.0])
    target = start + np.array([0.3, -0.2, 0.1, 0.25, -0.2, 0.1, 0.3])
    X = kin.pose(target, "iiwa_link_ee")  # a frame welded to link 7
    solved = planner.planning.solve_pose(robot, X, frame="iiwa_link_ee", near=start)
    assert max(pose_errors(kin.pose(solved.q, "iiwa_link_ee"), X)) <= 1e-9
    # the nearest solution: no farther from the start than the configuration that made the pose
    assert solved.distance <= np.linalg.norm(target - start) + 1e-9


@pytest.mark.slow
def test_the_solution_is_the_nearest_found(arm):
    """The configuration that made a pose is one solution: the nearest is no farther from the
    start (poses made near the start, where a local solver must not miss it)."""
    robot, kin = arm
    rng = np.random.default_rng(5)
    for k in range(4):
        start = rng.uniform(0.5 * robot.joint_lower, 0.5 * robot.joint_upper)
        target = np.clip(start + rng.normal(scale=0.3, size=robot.num_joints), robot.joint_lower, robot.joint_upper)
        solved = poses.solve_pose(robot, kin.pose(target, TIPS[robot.source.stem]), near=start)
        assert solved.distance <= np.linalg.norm(target - start) + 1e-9, (k, solved)


def test_a_pose_out_of_reach_gives_its_residual(deadline):
    robot = models.load("ur3e")
    kin = DrakeKinematics(robot)
    target = np.array([1.2, 0.0, 0.3])
    # independently: the closest of many random configurations to the target
    rng = np.random.default_rng(0)
    sampled = min(np.linalg.norm(kin.pose(q, "ur_wrist_3_link").translation() - target)
                  for q in rng.uniform(robot.joint_lower, robot.joint_upper, size=(3000, 6)))
    with pytest.raises(planner.InputError, match=r"out of reach.* by ([0-9.]+) mm") as err:
        planner.plan(robot, pose=target)
    residual = float(err.value.args[0].split(" by ")[1].split(" mm")[0]) / 1e3
    assert 0.9 * sampled <= residual <= sampled + 1e-3
    with pytest.raises(planner.InputError, match=r"goal pose .* by [0-9.]+ mm and [0-9.]+ deg"):
        planner.plan(robot, pose=(*target, 0.0, 0.0, 0.0))


@pytest.mark.parametrize("kwargs, message", [
    ({"pose": (0.5, 0.0)}, r"pose must be a pydrake RigidTransform, x,y,z \[m\] or x,y,z,roll,pitch,yaw"),
    ({"pose": (0.5, 0.0, np.nan)}, "pose must be finite numbers"),
    ({"pose": (0.5, 0.0, 0.5), "goal": [0.0] * 7}, "a goal or a pose, not both"),
    ({"pose": (0.5, 0.0, 0.5), "frame": "iiwa_link_8"}, r"unknown frame 'iiwa_link_8'.*did you mean .iiwa_link_7."),
    ({"goal": [0.1] * 7, "frame": "iiwa_link_7"}, "a frame applies to a pose or waypoint_poses only"),
    ({"waypoint_poses": [], "goal": [0.1] * 7}, "waypoint_poses is empty"),
    ({"waypoint_poses": [(0.5, 0.0, 0.5)], "waypoints": [[0.1] * 7]}, "waypoints or waypoint_poses, not both"),
    ({"waypoint_poses": [(0.5, 0.0, 0.5)], "goal": [0.1] * 7, "method": "ruckig"}, "waypoints need method 'toppra'"),
])
def test_bad_pose_requests(deadline, kwargs, message):
    with pytest.raises(planner.InputError, match=message):
        planner.plan(models.load("iiwa14"), **kwargs)


def test_a_tree_needs_the_frame_named(deadline):
    with pytest.raises(planner.InputError, match="2 tip links .* name the frame"):
        planner.plan(models.load("torso2arms"), pose=(0.3, 0.2, 0.8))


def test_rotation_vector_is_drakes_angle_axis():
    rng = np.random.default_rng(0)
    for k in range(2000):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = np.pi - 10 ** rng.uniform(-12, -1) if k % 3 == 0 else rng.uniform(0, np.pi)
        R = RotationMatrix(AngleAxis(angle, axis)).matrix()
        v = poses.rotation_vector(R)
        reference = AngleAxis(RotationMatrix(R).ToQuaternion())
        expected = reference.angle() * reference.axis()
        if np.pi - angle < 1e-6:  # a half turn: +-axis are the same rotation
            assert min(np.linalg.norm(v - expected), np.linalg.norm(v + expected)) <= 1e-7
        else:
            np.testing.assert_allclose(v, expected, atol=1e-12)


def branch(q):
    """The ur3e's elbow (sign of q3) and wrist (sign of sin q5) branch of its inverse kinematics."""
    return (np.sign(q[2]), np.sign(np.sin(q[4])))


def test_waypoint_poses_keep_one_branch(deadline):
    """A straight line of tool poses, 1.1 cm apart: solved in sequence, neighbouring
    configurations are close and the elbow and wrist branches never flip."""
    robot = models.load("ur3e")
    kin = DrakeKinematics(robot)
    start = np.array([0.3, -1.4, 1.6, -1.7, -1.5, 0.2])
    X0 = kin.pose(start, "ur_wrist_3_link")
    line = [RigidTransform(X0.rotation(), X0.translation() + [0.0, 0.01 * (m + 1), -0.005 * (m + 1)])
            for m in range(12)]
    solved = poses.solve_poses(robot, line, start=start)
    path = np.vstack([start] + [s.q for s in solved])
    for s, X in zip(solved, line):
        assert max(pose_errors(kin.pose(s.q, "ur_wrist_3_link"), X)) <= 1e-9
    assert np.abs(np.diff(path, axis=0)).max() <= 0.1  # rad per 1.1 cm: continuous
    assert len({branch(q) for q in path}) == 1
    # the same plan through the poses (TOPP-RA): the path is the solved sequence
    plan = planner.plan(robot, start=start, waypoint_poses=line)
    assert plan.method == "toppra" and plan.feasible
    np.testing.assert_allclose(plan.request.path, path, atol=1e-12)
    assert max(pose_errors(kin.pose(end_configuration(plan), "ur_wrist_3_link"), line[-1])) <= 1e-6


def test_waypoint_poses_then_a_goal_pose(deadline):
    robot = models.load("iiwa14")
    kin = DrakeKinematics(robot)
    start = np.array([0.0, 0.5, 0.0, -1.2, 0.0, 1.0, 0.0])
    X0 = kin.pose(start, "iiwa_link_7")
    shifted = [X0.translation() + [0.0, 0.05 * (m + 1), 0.0] for m in range(3)]
    plan = planner.plan(robot, start=start, waypoint_poses=[np.r_[p, RollPitchYaw(X0.rotation()).vector()]
                                                             for p in shifted[:2]],
                        pose=RigidTransform(X0.rotation(), shifted[2]))
    assert [s.name for s in plan.request.poses] == ["waypoint pose 1", "waypoint pose 2", "goal pose"]
    assert len(plan.request.path) == 4 and np.abs(np.diff(plan.request.path, axis=0)).max() <= 0.3
    reached = kin.pose(end_configuration(plan), "iiwa_link_7")
    assert max(pose_errors(reached, RigidTransform(X0.rotation(), shifted[2]))) <= 1e-6
