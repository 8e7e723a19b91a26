"""Drake's own paths on the iiwa14: a tool pose as the goal, a path from Drake's trajectory
optimisation, retimed to the fastest motion the elastic drives can follow, handed back to Drake.

1. The goal is a pose of the tool flange (``iiwa_link_7``): Drake's ``InverseKinematics`` finds
   the joint positions nearest the start (``planner.planning.solve_pose``).
2. ``KinematicTrajectoryOptimization`` plans a path from the start to there (cubic B-spline,
   ten control points, at rest at both ends, within the joint ranges and the link-side speed
   limits, shortest duration and path length), and ``GcsTrajectoryOptimization`` another one
   (a Bezier curve of degree 5 through the joint-range box between two point regions, shortest
   time within the speed limits: it arrives with the speed it has, so its velocity jumps there).
3. Drake's paths are only C^1 or C^2, where the iiwa's elastic motor torques need derivatives up to
   order 10: the limit check says why. ``planner.retime`` smooths each exactly to C^10 and finds
   its fastest feasible uniform time scaling; ``as_pydrake()`` returns the motion as a pydrake
   ``PiecewisePolynomial`` for Drake's systems (``TrajectorySource``, ...).

    .venv/bin/python examples/drake_paths.py
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry.optimization import HPolyhedron, Point
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.planning import GcsTrajectoryOptimization, KinematicTrajectoryOptimization
from pydrake.solvers import Solve

import models
import planner
from planner.planning import solve_pose

GOAL_POSE = RigidTransform(RollPitchYaw(0.0, np.pi, 0.0), [0.5, 0.2, 0.45])  # flange down


def kinematic_trajectory(robot, start: np.ndarray, goal: np.ndarray):
    """Drake's KinematicTrajectoryOptimization from start to goal at rest (a BsplineTrajectory)."""
    n = robot.num_joints
    speed = robot.max_motor_velocity / robot.reduction  # link-side speed limits [rad/s]
    trajopt = KinematicTrajectoryOptimization(n, 10, 4)
    trajopt.AddDurationCost(1.0)
    trajopt.AddPathLengthCost(1.0)
    trajopt.AddPositionBounds(robot.joint_lower, robot.joint_upper)
    trajopt.AddVelocityBounds(-speed, speed)
    trajopt.AddDurationConstraint(0.1, 10.0)
    for s, q in ((0.0, start), (1.0, goal)):
        trajopt.AddPathPositionConstraint(q, q, s)
        trajopt.AddPathVelocityConstraint(np.zeros(n), np.zeros(n), s)
    result = Solve(trajopt.prog())
    if not result.is_success():
        raise RuntimeError(f"KinematicTrajectoryOptimization failed: {result.get_solution_result()}")
    return trajopt.ReconstructTrajectory(result)


def gcs_trajectory(robot, start: np.ndarray, goal: np.ndarray):
    """Drake's GcsTrajectoryOptimization through the joint-range box (a CompositeTrajectory)."""
    gcs = GcsTrajectoryOptimization(robot.num_joints)
    box = gcs.AddRegions([HPolyhedron.MakeBox(robot.joint_lower, robot.joint_upper)], order=5)
    source, target = gcs.AddRegions([Point(start)], order=0), gcs.AddRegions([Point(goal)], order=0)
    gcs.AddEdges(source, box)
    gcs.AddEdges(box, target)
    gcs.AddTimeCost()
    speed = robot.max_motor_velocity / robot.reduction
    gcs.AddVelocityBounds(-speed, speed)
    path, result = gcs.SolvePath(source, target)
    if not result.is_success():
        raise RuntimeError(f"GcsTrajectoryOptimization failed: {result.get_solution_result()}")
    return path


def main() -> None:
    robot = models.load("iiwa14")
    start = np.zeros(robot.num_joints)
    solved = solve_pose(robot, GOAL_POSE, near=start)
    print(f"goal: {solved!r}")
    for label, path in (("KinematicTrajectoryOptimization", kinematic_trajectory(robot, start, solved.q)),
                        ("GcsTrajectoryOptimization", gcs_trajectory(robot, start, solved.q))):
        print(f"\n{label}: a pydrake {type(path).__name__} of {path.end_time() - path.start_time():.3f} s")
        try:
            planner.check_limits(robot, path)
        except planner.InputError as err:
            print(f"  as it is: {err}")
        plan = planner.retime(robot, path)
        x = plan.parameters["time_stretch"]
        print(f"  retimed: {plan!r}")
        print(f"  {plan.duration:.3f} s: Drake's path played {x:.3f} times slower, smoothed exactly over "
              f"{plan.parameters['smoothing_time']:.3f} s; {plan.report.summary()}")
        motion = plan.trajectory.as_pydrake()
        end = np.asarray(motion.value(motion.end_time())).ravel()
        print(f"  back to Drake: a {type(motion).__name__} on [{motion.start_time():g}, "
              f"{motion.end_time():.3f}] s, ending {np.abs(end - solved.q).max():.1e} rad from the goal")


if __name__ == "__main__":
    main()
