"""Pose goals: the joint positions that put a frame of the robot at a pose in the world.

A :class:`Pose` is a position p (3,) [m] of the frame's origin in Drake's world frame and,
optionally, its orientation R (3, 3) (from a pydrake ``RigidTransform``, or roll, pitch, yaw
[rad] as Drake's ``RollPitchYaw``: R = Rz(yaw) Ry(pitch) Rx(roll)); without one, the
orientation is free. :func:`solve_pose` finds the configuration q within the joint limits
that puts the frame there and lies nearest to a given configuration q_near (the start):

1. Drake's ``InverseKinematics`` on the robot's plant -- the position error [m] and
   1 - cos of the orientation error as costs, the joint limits as bounds -- solved by
   ``pydrake.solvers.Solve`` from q_near, from NEAR_SEEDS points around it and from points
   spread over the joint ranges (SEEDS in all, and up to MAX_SEEDS while none has reached
   the pose: a local solver finds the solution of the basin it starts in);
2. each result within _CONVERGING of the pose refined by damped Gauss-Newton steps on the
   pose error e (Drake's frame Jacobian, least-norm steps within the limits) until e is below
   POSE_TOLERANCE (m and rad);
3. of these solutions the one nearest q_near (Euclidean, rad), then moved along the solutions
   of a redundant arm to the locally nearest one: a second ``InverseKinematics`` with the pose
   as constraints (the orientation within ORIENTATION_BOUND) and the cost |q - q_near|^2,
   started there, refined again.

A pose no configuration reaches is an :class:`InputError` that gives the residual of the
closest configuration found (least squares of the position and orientation error under the
same joint limits) in mm and degrees. :func:`solve_poses` solves a sequence in order, each pose
from the previous solution, so neighbouring waypoints stay on one branch (continuity).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from dynamics.errors import unknown_name

from .._validate import InputError

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["MAX_SEEDS", "NEAR_SEEDS", "ORIENTATION_BOUND", "POSE_TOLERANCE", "SEED_SPREAD", "SEEDS",
           "Pose", "PoseSolution", "pose_error", "rotation_vector", "solve_pose", "solve_poses"]

POSE_TOLERANCE = 1e-10    # [m], [rad]: the largest position and orientation error of a solution
ORIENTATION_BOUND = 1e-4  # [rad]: the orientation constraint of the IK solve, before refinement
NEAR_SEEDS = 8            # starting points of the IK solve around q_near ...
SEED_SPREAD = 1.0         # ... spread by this [rad] (normal, clipped to the limits) ...
SEEDS = 17                # ... the first SEEDS tried always (q_near, those, 8 over the ranges) ...
MAX_SEEDS = 40            # ... and up to this many while none has reached the pose
_CONVERGING = 1e-4        # [m], [rad]: a least-squares solution this close is refined
_NEWTON_STEPS = 30


@dataclass(frozen=True)
class Pose:
    """A frame's pose in the world: ``position`` (3,) [m], ``rotation`` (3, 3) or None (any
    orientation)."""

    position: np.ndarray
    rotation: np.ndarray | None = None

    @classmethod
    def of(cls, value: Any, name: str = "pose") -> "Pose":
        """A pydrake ``RigidTransform``, a :class:`Pose`, or numbers x, y, z [m] (position only)
        or x, y, z, roll, pitch, yaw [m, rad] (Drake's RollPitchYaw)."""
        if isinstance(value, Pose):
            return value
        if type(value).__name__.startswith("RigidTransform"):
            return cls(np.asarray(value.translation(), float).copy(),
                       np.asarray(value.rotation().matrix(), float).copy())
        try:
            numbers = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            numbers = None
        if numbers is None or numbers.ndim != 1 or numbers.size not in (3, 6):
            raise InputError(f"{name} must be a pydrake RigidTransform, x,y,z [m] or "
                             f"x,y,z,roll,pitch,yaw [m, rad], got {value!r}")
        if not np.all(np.isfinite(numbers)):
            raise InputError(f"{name} must be finite numbers, got {value!r}")
        if numbers.size == 3:
            return cls(numbers.copy())
        from pydrake.math import RollPitchYaw

        return cls(numbers[:3].copy(), RollPitchYaw(*numbers[3:]).ToRotationMatrix().matrix())

    def as_pydrake(self) -> Any:
        """The pose as a pydrake ``RigidTransform`` (identity rotation when it has none)."""
        from pydrake.math import RigidTransform, RotationMatrix

        rotation = RotationMatrix() if self.rotation is None else RotationMatrix(self.rotation)
        return RigidTransform(rotation, self.position)

    def __repr__(self) -> str:
        p = ", ".join(f"{x:.4g}" for x in self.position)
        if self.rotation is None:
            return f"Pose([{p}] m, any orientation)"
        from pydrake.math import RollPitchYaw, RotationMatrix

        rpy = RollPitchYaw(RotationMatrix(self.rotation)).vector()
        return f"Pose([{p}] m, rpy [{', '.join(f'{x:.4g}' for x in rpy)}] rad)"


@dataclass(frozen=True)
class PoseSolution:
    """The configuration ``q`` (N,) [rad] that puts ``frame`` at ``pose`` (``name``: which
    pose of a request, e.g. "goal pose"): its ``position_error`` [m] and ``angle_error`` [rad]
    (Drake's kinematics; 0 for a free orientation) and its ``distance`` [rad] from the
    configuration it was solved near."""

    name: str
    pose: Pose
    frame: str
    q: np.ndarray
    position_error: float
    angle_error: float
    distance: float

    def __repr__(self) -> str:
        return (f"PoseSolution({self.name}, {self.frame}, q [{', '.join(f'{x:.4g}' for x in self.q)}] rad, "
                f"error {self.position_error:.2g} m, {self.angle_error:.2g} rad)")

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "frame": self.frame, "position": self.pose.position.tolist(),
                "rotation": None if self.pose.rotation is None else self.pose.rotation.tolist(),
                "q": self.q.tolist(), "position_error": self.position_error,
                "angle_error": self.angle_error}


def rotation_vector(R: np.ndarray) -> np.ndarray:
    """The rotation vector (3,) of rotation matrix R: its axis times its angle in [0, pi] [rad]."""
    sine_axis = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    sine, cosine = np.linalg.norm(sine_axis), 0.5 * (np.trace(R) - 1.0)
    angle = np.arctan2(sine, cosine)
    if angle < 3.0:  # sine / angle is well conditioned (and -> 1 as angle -> 0)
        return sine_axis * (angle / sine if sine > 1e-300 else 1.0)
    # near a half turn: the axis from the symmetric part, R + R^T = 2 (cos I + (1 - cos) a a^T)
    outer = 0.5 * (R + R.T) - cosine * np.eye(3)
    k = int(np.argmax(np.diag(outer)))
    axis = outer[k] / np.linalg.norm(outer[k])
    return angle * (axis if axis @ sine_axis >= 0 else -axis)


class _Kinematics:
    """The robot's plant, a context, the frame: its pose and Jacobian at q (N,) [rad]."""

    def __init__(self, robot: ElasticRobot, frame: str | None) -> None:
        from dynamics.description import frame_names
        from dynamics.robot import tip_links

        self.robot, self.plant = robot, robot.plant
        if frame is None:
            tips = tip_links(self.plant, robot.joint_names)
            if len(tips) != 1:
                raise InputError(f"robot {robot.name} has {len(tips)} tip links ({', '.join(tips)}): "
                                 f"name the frame of the pose")
            frame = tips[0]
        names = frame_names(self.plant)
        if not isinstance(frame, str) or frame not in names:
            raise unknown_name("frame", frame, names, f"robot {robot.name} has the frames")
        self.name, self.frame = frame, self.plant.GetFrameByName(frame)
        self.context, self.world = self.plant.CreateDefaultContext(), self.plant.world_frame()
        self.index = np.asarray(robot.position_index)
        self.lower, self.upper = np.asarray(robot.joint_lower), np.asarray(robot.joint_upper)

    def to_plant(self, q: np.ndarray) -> np.ndarray:
        out = np.zeros(self.plant.num_positions())
        out[self.index] = q
        return out

    def error(self, q: np.ndarray, pose: Pose) -> np.ndarray:
        """The pose error (6,) at q: [the rotation vector (axis times angle [rad], world axes)
        that turns the frame's orientation into the pose's, the position error [m]]."""
        self.plant.SetPositions(self.context, self.to_plant(q))
        X = self.plant.CalcRelativeTransform(self.context, self.world, self.frame)
        position = pose.position - X.translation()
        if pose.rotation is None:
            return np.r_[0.0, 0.0, 0.0, position]
        return np.r_[rotation_vector(pose.rotation @ X.rotation().matrix().T), position]

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """d[orientation, position]/dq (6, N) of the frame's origin, world frame, at q."""
        from pydrake.multibody.tree import JacobianWrtVariable

        self.plant.SetPositions(self.context, self.to_plant(q))
        J = self.plant.CalcJacobianSpatialVelocity(self.context, JacobianWrtVariable.kQDot, self.frame,
                                                   np.zeros(3), self.world, self.world)
        return J[:, self.index]


def pose_error(robot: ElasticRobot, q: Any, pose: Any, frame: str | None = None) -> tuple[float, float]:
    """Position error [m] and orientation error [rad] of ``frame`` (default: the tip link) at
    configuration ``q`` (N,) [rad] against ``pose``, by Drake's kinematics."""
    kin = _Kinematics(robot, frame)
    e = kin.error(np.asarray(q, float), Pose.of(pose))
    return float(np.linalg.norm(e[3:])), float(np.linalg.norm(e[:3]))


def _rows(pose: Pose) -> slice:
    return slice(0, 6) if pose.rotation is not None else slice(3, 6)


def _refine(kin: _Kinematics, q: np.ndarray, pose: Pose) -> np.ndarray:
    """Damped Gauss-Newton (Levenberg-Marquardt) on the pose error within the joint limits:
    steps dq = argmin |J dq - e|^2 + lambda^2 |dq|^2, accepted where |e| decreases."""
    rows, damping = _rows(pose), 1e-3
    e = kin.error(q, pose)[rows]
    for _ in range(_NEWTON_STEPS):
        if np.max(np.abs(e)) <= 0.01 * POSE_TOLERANCE:
            break
        J = kin.jacobian(q)[rows]
        while damping < 1e3:
            step = np.linalg.lstsq(np.vstack([J, damping * np.eye(J.shape[1])]),
                                   np.r_[e, np.zeros(J.shape[1])], rcond=None)[0]
            trial = np.clip(q + step, kin.lower, kin.upper)
            e_trial = kin.error(trial, pose)[rows]
            if np.linalg.norm(e_trial) < np.linalg.norm(e):
                q, e, damping = trial, e_trial, damping / 10
                break
            damping *= 10
        else:
            break
    return q


def _reaches(kin: _Kinematics, q: np.ndarray, pose: Pose) -> bool:
    return bool(np.max(np.abs(kin.error(q, pose)[_rows(pose)])) <= POSE_TOLERANCE)


class _Programs:
    """Drake's InverseKinematics of one pose, built once: ``closest`` the pose as costs (least
    squares of the position error [m] and 1 - cos of the orientation error), ``nearest`` the
    pose as constraints with the cost |q - near|^2; both with the joint limits as bounds."""

    def __init__(self, kin: _Kinematics, pose: Pose, near: np.ndarray) -> None:
        from pydrake.math import RotationMatrix
        from pydrake.multibody.inverse_kinematics import InverseKinematics

        self.kin, self.pose = kin, pose
        world, rotation = kin.plant.world_frame(), RotationMatrix(pose.rotation if pose.rotation is not None
                                                                   else np.eye(3))
        closest = InverseKinematics(kin.plant, with_joint_limits=True)
        closest.AddPositionCost(world, pose.position, kin.frame, np.zeros(3), np.eye(3))
        if pose.rotation is not None:
            closest.AddOrientationCost(world, rotation, kin.frame, RotationMatrix(), 1.0)
        nearest = InverseKinematics(kin.plant, with_joint_limits=True)
        nearest.AddPositionConstraint(kin.frame, np.zeros(3), world, pose.position, pose.position)
        if pose.rotation is not None:
            nearest.AddOrientationConstraint(world, rotation, kin.frame, RotationMatrix(), ORIENTATION_BOUND)
        nearest.get_mutable_prog().AddQuadraticErrorCost(np.eye(len(nearest.q())), kin.to_plant(near),
                                                         nearest.q())
        self.closest, self.nearest = closest, nearest

    def solve(self, ik: Any, seed: np.ndarray) -> np.ndarray:
        """``ik``'s solution from ``seed`` (N,) by pydrake.solvers.Solve, within the limits."""
        from pydrake.solvers import Solve

        result = Solve(ik.prog(), self.kin.to_plant(seed))
        return np.clip(np.asarray(result.GetSolution(ik.q()))[self.kin.index], self.kin.lower, self.kin.upper)


def _seeds(kin: _Kinematics, near: np.ndarray) -> np.ndarray:
    """near, NEAR_SEEDS points around it (normal, SEED_SPREAD rad, clipped to the limits), then
    MAX_SEEDS - 1 - NEAR_SEEDS points uniform over the joint ranges (at most +-pi); fixed: the
    result is repeatable."""
    lower, upper = np.maximum(kin.lower, -np.pi), np.minimum(kin.upper, np.pi)
    rng = np.random.default_rng(0)
    around = np.clip(near + rng.normal(scale=SEED_SPREAD, size=(NEAR_SEEDS, len(near))), kin.lower, kin.upper)
    spread = rng.uniform(lower, upper, size=(MAX_SEEDS - 1 - NEAR_SEEDS, len(near)))
    return np.vstack([near, around, spread])


def _nearest(kin: _Kinematics, pose: Pose, near: np.ndarray, seeds: np.ndarray,
             closest: list[np.ndarray]) -> np.ndarray | None:
    """The solution nearest ``near`` of those found from ``seeds`` (module docstring: from the
    first SEEDS, or on until one is found), or None; ``closest`` gets each seed's
    least-squares configuration (for the residual of a pose out of reach)."""
    programs = _Programs(kin, pose, near)
    found = []
    for k, seed in enumerate(seeds):
        if found and k >= SEEDS:
            break
        q = programs.solve(programs.closest, seed)
        closest.append(q)
        if np.max(np.abs(kin.error(q, pose))) < _CONVERGING:  # a local minimum elsewhere is left
            q = _refine(kin, q, pose)
            if _reaches(kin, q, pose):
                found.append(q)
    if not found:
        return None
    best = min(found, key=lambda q: float(np.linalg.norm(q - near)))
    # along the solutions of a redundant arm, to the locally nearest one
    q = _refine(kin, programs.solve(programs.nearest, best), pose)
    if _reaches(kin, q, pose) and np.linalg.norm(q - near) < np.linalg.norm(best - near):
        best = q
    return best


def _unreachable(kin: _Kinematics, pose: Pose, name: str, closest: list[np.ndarray]) -> InputError:
    """The error for a pose no configuration reaches: the residual of the closest one found."""
    errors = [kin.error(q, pose) for q in closest]
    k = int(np.argmin([e @ e for e in errors]))
    e, q = errors[k], closest[k]
    turn = f" and {np.degrees(np.linalg.norm(e[:3])):.3g} deg" if pose.rotation is not None else ""
    return InputError(
        f"{name} {pose!r} of frame {kin.name} is out of reach of robot {kin.robot.name} within its "
        f"joint limits: the closest configuration found misses it by "
        f"{1e3 * np.linalg.norm(e[3:]):.4g} mm{turn} (q = [{', '.join(f'{x:.4g}' for x in q)}] rad)")


def _solution(kin: _Kinematics, name: str, pose: Pose, q: np.ndarray, near: np.ndarray) -> PoseSolution:
    e = kin.error(q, pose)
    return PoseSolution(name, pose, kin.name, q, float(np.linalg.norm(e[3:])),
                        float(np.linalg.norm(e[:3])), float(np.linalg.norm(q - near)))


def solve_pose(robot: ElasticRobot, pose: Any, frame: str | None = None, near: Any = None, *,
               name: str = "pose") -> PoseSolution:
    """The configuration within the joint limits nearest ``near`` (N,) [rad] (default zeros)
    that puts ``frame`` (default: the tip link) at ``pose`` (a ``RigidTransform``, x,y,z or
    x,y,z,roll,pitch,yaw [m, rad]; module docstring). :class:`InputError` when out of reach
    (with the residual; ``name`` names the pose), or for an unknown frame."""
    return solve_poses(robot, [pose], frame, near, names=[name])[0]


def solve_poses(robot: ElasticRobot, poses: Sequence[Any], frame: str | None = None,
                start: Any = None, *, names: Sequence[str] | None = None) -> list[PoseSolution]:
    """Configurations for ``poses`` in order (``names`` name them in messages; default
    "waypoint pose 1", ...): the first nearest ``start`` (default zeros; as
    :func:`solve_pose`), each next one by continuation -- Drake's IK started at the previous
    solution, nearest to it; the seeds only where that fails -- so that neighbouring
    waypoints stay on one branch."""
    kin = _Kinematics(robot, frame)
    previous = np.zeros(robot.num_joints) if start is None else np.asarray(start, float)
    names = list(names) if names is not None else [f"waypoint pose {m + 1}" for m in range(len(poses))]
    solutions = []
    for m, (name, value) in enumerate(zip(names, poses)):
        pose, closest = Pose.of(value, name), []
        q = _nearest(kin, pose, previous, previous[None], closest) if m else None
        if q is None:
            q = _nearest(kin, pose, previous, _seeds(kin, previous), closest)
        if q is None:
            raise _unreachable(kin, pose, name, closest)
        solutions.append(_solution(kin, name, pose, q, previous))
        previous = q
    return solutions
