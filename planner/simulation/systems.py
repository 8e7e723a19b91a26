"""The feed-forward of a trajectory as a Drake system (:class:`FeedForwardSource`).

Its output ports give, at the context's time t [s], what the inverse dynamics of the
trajectory says the drives must do: the reference motor angle theta [rad] and velocity
theta_dot [rad/s] at the motor shaft (relative to the carrier link) and the motor torque tau
[Nm], from the elastic model (``dynamics.FeedForward``: Algorithm 1, one sample at a time) or,
with ``rigid=True``, from the rigid one (theta = N q, rotor terms kept) -- plus the desired
joint position q(t) and velocity. One evaluation per time serves all ports (a cache entry
that depends on time only). Before t = 0 and after the end the trajectory rests (a motion
known on its own span only, a file's, is held at its last position: :func:`reference_derivatives`),
so the source gives the static torques that hold the robot there.

Wire it to ``dynamics.drake_systems.MotorPDController`` (references and feed-forward torque)
and that to an ``ElasticJointPlant``; ``planner.simulate`` builds exactly this diagram.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from dynamics.compiled import FeedForward

from .._validate import require_robot
from ..limits.check import require_trajectory
from ..trajectories.adapters import as_trajectory

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["FeedForwardSource", "OUTPUTS", "reference_derivatives"]

#: the output ports, in the order of the cached vector
OUTPUTS = ("joint_position", "joint_velocity", "motor_angle", "motor_velocity", "motor_torque")


def reference_derivatives(trajectory: Any, t: np.ndarray, order: int) -> np.ndarray:
    """The reference's derivatives (T, order+1, N) at times ``t`` (T,) [s]: the trajectory's,
    which rests before 0 and after its end; a motion known on its own span only (a
    ``default_tail`` of 0: a file's samples, another library's object) is held at its last
    position after its end (every derivative 0 there)."""
    t = np.asarray(t, dtype=float)
    end = float(trajectory.duration)
    if getattr(trajectory, "default_tail", None) != 0.0 or not np.any(t > end):
        return trajectory.derivatives(t, order)
    out = trajectory.derivatives(np.minimum(t, end), order)
    out[t > end, 1:] = 0.0
    return out


class FeedForwardSource(LeafSystem):
    """Reference motor angle, motor velocity and motor torque of ``trajectory`` (anything
    :func:`planner.as_trajectory` accepts) for ``robot``, from the elastic inverse dynamics
    or (``rigid=True``) the rigid model. Output ports (N,) each: ``joint_position`` q [rad],
    ``joint_velocity`` [rad/s] (the trajectory's), ``motor_angle`` theta [rad],
    ``motor_velocity`` theta_dot [rad/s], ``motor_torque`` tau [Nm]."""

    def __init__(self, robot: ElasticRobot, trajectory: Any, *, rigid: bool = False):
        super().__init__()
        require_robot(robot)
        self.trajectory = as_trajectory(trajectory, robot.num_joints, robot_name=f"robot {robot.name}")
        if not rigid:  # smooth enough for the elastic model (the rigid one: checked by derivatives())
            require_trajectory(robot, self.trajectory)
        self.feedforward = FeedForward(robot, rigid=rigid)
        n = self.num_joints = robot.num_joints
        self._cache = self.DeclareCacheEntry(
            "the inverse dynamics at the context's time",
            ValueProducer(allocate=lambda: AbstractValue.Make(BasicVector(len(OUTPUTS) * n)),
                          calc=self._evaluate),
            {self.time_ticket()})
        for k, name in enumerate(OUTPUTS):
            self.DeclareVectorOutputPort(name, n, self._output(k), prerequisites_of_calc={self._cache.ticket()})

    def sample(self, t: float) -> dict[str, np.ndarray]:
        """The outputs at time ``t`` [s], by name (what the ports give in a context at t)."""
        qd = reference_derivatives(self.trajectory, np.array([float(t)]), self.feedforward.order)[0]
        s = self.feedforward(qd)
        return dict(zip(OUTPUTS, (qd[0], qd[1], s.theta, s.theta_dot, s.tau)))

    def _evaluate(self, context, value: AbstractValue) -> None:
        value.get_mutable_value().SetFromVector(np.concatenate(list(self.sample(context.get_time()).values())))

    def _output(self, k: int):
        n = self.num_joints

        def calc(context, output: BasicVector) -> None:
            output.SetFromVector(self._cache.Eval(context).get_value()[k * n:(k + 1) * n])
        return calc

    def __repr__(self) -> str:
        return f"FeedForwardSource({'rigid' if self.feedforward.rigid else 'elastic'}, {self.trajectory!r})"
