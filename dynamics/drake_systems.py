"""The elastic-joint robot as Drake systems, for a ``DiagramBuilder`` of your own.

* :class:`ElasticJointPlant` -- the rotor plant of ``rotor_plant.RotorPlant`` (a
  ``MultibodyPlant`` with a rotor body per drive; Drake computes mass matrix, Coriolis, gravity
  and the joint damping of the description) added to a builder together with
  :class:`DriveForces`, which feeds the drivetrain forces of ``drives.drive_forces`` (spring,
  gear reaction, and whatever that force law holds) into the plant's applied generalized
  force input. Continuous time: simulate it with Drake's ``Simulator`` and an error-controlled
  integrator.
* :class:`MotorPDController` -- a PD loop on each motor angle plus a feed-forward torque,
  saturated at the drive's ``max_motor_torque``:
  ``tau = clip(tau_ff + kp (theta_ref - theta) + kd (theta_dot_ref - theta_dot), +-limit)``.
  Default gains (:func:`motor_gains`) place the poles of each rotor alone (inertia I_j at the
  motor shaft) at ``bandwidth`` [Hz] with ``damping_ratio``: ``kp = I w^2``, ``kd = 2 zeta I w``,
  ``w = 2 pi bandwidth``.

All vectors are in the robot's joint order; angles at the motor shaft are relative to the
carrier link (the rotor plant's coordinates), in rad, rad/s, Nm::

    builder = DiagramBuilder()
    arm = ElasticJointPlant.AddToBuilder(builder, robot)
    pd = builder.AddSystem(MotorPDController(robot))
    builder.Connect(pd.GetOutputPort("motor_torque"), arm.get_motor_torque_input_port())
    builder.Connect(arm.get_motor_angle_output_port(), pd.GetInputPort("motor_angle"))
    ...                                    # references: planner.simulation.FeedForwardSource
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    arm.initialize(context, q, theta)      # the carriers' inertia (parameters) and the state
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from .arguments import non_negative_number, positive_number
from .drives import drive_forces
from .errors import InputError
from .rotor_plant import RotorPlant

if TYPE_CHECKING:
    from pydrake.systems.framework import DiagramBuilder, InputPort, OutputPort

    from .robot import ElasticRobot

__all__ = ["DEFAULT_BANDWIDTH", "DEFAULT_DAMPING_RATIO", "DriveForces", "ElasticJointPlant",
           "MotorPDController", "motor_gains"]

DEFAULT_BANDWIDTH = 50.0  # [Hz] of the motor position loop on the rotor inertia alone
DEFAULT_DAMPING_RATIO = 1.0  # critically damped


class DriveForces(LeafSystem):
    """The drivetrains acting on a rotor plant: from the plant's state and the motor torques
    (N,) [Nm] the generalized forces on all its coordinates, by ``drives.drive_forces``.

    Input ports: ``plant_state`` (the plant's state vector), ``motor_torque`` (N,).
    Output ports: ``generalized_force`` (the plant's num_velocities(): connect it to
    ``get_applied_generalized_force_input_port()``), and the drive-side readings
    ``joint_position`` q, ``joint_velocity`` qdot, ``motor_angle`` theta, ``motor_velocity``
    theta_dot (N,) each, which depend on the state only (no feedthrough from the torque)."""

    def __init__(self, rotor_plant: RotorPlant):
        super().__init__()
        self.rotor_plant = rotor_plant
        plant = rotor_plant.plant
        n = rotor_plant.robot.num_joints
        self._nq, self._nv = plant.num_positions(), plant.num_velocities()
        self._state = self.DeclareVectorInputPort("plant_state", self._nq + self._nv)
        self._torque = self.DeclareVectorInputPort("motor_torque", n)
        state_only = {self.input_port_ticket(self._state.get_index())}
        # 1 once ElasticJointPlant.initialize has set the carriers' inertias in the context
        self._initialized = self.DeclareNumericParameter(BasicVector([0.0]))
        self.DeclareVectorOutputPort("generalized_force", self._nv, self._calc_force)
        for name, offset, index in (("joint_position", 0, rotor_plant.q_index),
                                    ("joint_velocity", self._nq, rotor_plant.q_index),
                                    ("motor_angle", 0, rotor_plant.theta_index),
                                    ("motor_velocity", self._nq, rotor_plant.theta_index)):
            self.DeclareVectorOutputPort(name, n, self._reading(offset + index),
                                         prerequisites_of_calc=state_only)

    def _reading(self, index: np.ndarray):
        def calc(context, output: BasicVector) -> None:
            output.SetFromVector(self._state.Eval(context)[index])
        return calc

    def _calc_force(self, context, output: BasicVector) -> None:
        if context.get_numeric_parameter(self._initialized).GetAtIndex(0) != 1.0:
            raise RuntimeError(
                "this context of the elastic-joint plant was not set up: call "
                "ElasticJointPlant.initialize(root_context, q, theta) on every new context (the "
                "carrier links' inertias, with the rotors taken out, are context parameters; "
                "without them the dynamics would be silently wrong)")
        r = self.rotor_plant
        x = self._state.Eval(context)
        v = x[self._nq:]
        on_joints, on_rotors = drive_forces(r.robot, x[r.q_index], x[r.theta_index], v[r.q_index],
                                            v[r.theta_index], self._torque.Eval(context))
        f = np.zeros(self._nv)
        f[r.q_index], f[r.theta_index] = on_joints, on_rotors
        output.SetFromVector(f)


class ElasticJointPlant:
    """The elastic-joint robot in a diagram: the rotor plant's ``MultibodyPlant`` (``plant``)
    and its :class:`DriveForces` (``drives``), connected. Built by :meth:`AddToBuilder`.

    Its ports: :meth:`get_motor_torque_input_port` (N,) [Nm]; the readings q, qdot, theta,
    theta_dot; the plant's own ports (``plant.get_state_output_port()``, ...). A context of
    the diagram must be set up by :meth:`initialize`: Drake keeps the carrier links' inertias
    (the rotor taken out, see ``rotor_plant``) as context parameters, which a new context
    does not have (the drive forces refuse a context that was not set up)."""

    def __init__(self, rotor_plant: RotorPlant, drives: DriveForces):
        self.rotor_plant, self.drives = rotor_plant, drives
        self.plant = rotor_plant.plant
        self.robot = rotor_plant.robot

    @classmethod
    def AddToBuilder(cls, builder: DiagramBuilder, robot: ElasticRobot, *,
                     rotor_mass: float = 0.05) -> "ElasticJointPlant":
        """Add the rotor plant of ``robot`` (``RotorPlant(robot, rotor_mass)``) and its drive
        forces to ``builder``, connected; returns the handle to their ports."""
        rotor_plant = RotorPlant(robot, rotor_mass)
        plant = builder.AddSystem(rotor_plant.plant)
        plant.set_name(f"{robot.name} rotor plant")
        drives = builder.AddSystem(DriveForces(rotor_plant))
        drives.set_name(f"{robot.name} drives")
        builder.Connect(plant.get_state_output_port(), drives.GetInputPort("plant_state"))
        builder.Connect(drives.GetOutputPort("generalized_force"),
                        plant.get_applied_generalized_force_input_port())
        return cls(rotor_plant, drives)

    def get_motor_torque_input_port(self) -> InputPort:
        return self.drives.GetInputPort("motor_torque")

    def get_joint_position_output_port(self) -> OutputPort:
        return self.drives.GetOutputPort("joint_position")

    def get_joint_velocity_output_port(self) -> OutputPort:
        return self.drives.GetOutputPort("joint_velocity")

    def get_motor_angle_output_port(self) -> OutputPort:
        return self.drives.GetOutputPort("motor_angle")

    def get_motor_velocity_output_port(self) -> OutputPort:
        return self.drives.GetOutputPort("motor_velocity")

    def initialize(self, context, q, theta, qdot=None, theta_dot=None) -> None:
        """Set up ``context`` (the root context of the diagram, or the plant's): the carriers'
        inertia parameters and the state q, theta [rad] and qdot, theta_dot [rad/s] (default
        zero), each (N,)."""
        plant_context = self.plant.GetMyMutableContextFromRoot(context)
        zeros = np.zeros(self.robot.num_joints)
        self.rotor_plant.set_parameters(plant_context)
        if plant_context is not context:  # a diagram's root context: the drives' too
            drives_context = self.drives.GetMyMutableContextFromRoot(context)
            drives_context.get_mutable_numeric_parameter(self.drives._initialized).SetAtIndex(0, 1.0)
        self.rotor_plant.set_state(q, theta, zeros if qdot is None else qdot,
                                   zeros if theta_dot is None else theta_dot, plant_context)

    def accelerations(self, context) -> tuple[np.ndarray, np.ndarray]:
        """qddot [rad/s^2] and theta_ddot (N,) each in ``context`` (the root context, or the
        plant's): the plant's time derivatives, with whatever drives its torque input."""
        plant_context = self.plant.GetMyContextFromRoot(context)
        vdot = self.plant.EvalTimeDerivatives(plant_context).get_vector().CopyToVector()[self.plant.num_positions():]
        return vdot[self.rotor_plant.q_index], vdot[self.rotor_plant.theta_index]

    def __repr__(self) -> str:
        return f"ElasticJointPlant({self.robot.name!r}, {self.robot.num_joints} drives)"


def motor_gains(robot: ElasticRobot, bandwidth: float = DEFAULT_BANDWIDTH,
                damping_ratio: float = DEFAULT_DAMPING_RATIO) -> tuple[np.ndarray, np.ndarray]:
    """PD gains (kp [Nm/rad], kd [Nm s/rad] at the motor shaft, each (N,)) that put the poles
    of each rotor alone at ``bandwidth`` [Hz] with ``damping_ratio``: ``kp = I w^2``,
    ``kd = 2 zeta I w``, ``w = 2 pi bandwidth``, I the rotor inertia [kg m^2]."""
    bandwidth = positive_number("bandwidth", bandwidth, "Hz")
    damping_ratio = non_negative_number("damping_ratio", damping_ratio)
    w = 2.0 * np.pi * bandwidth
    return robot.rotor_inertia * w**2, 2.0 * damping_ratio * robot.rotor_inertia * w


class MotorPDController(LeafSystem):
    """Motor-side PD control with feed-forward, saturated at the drive's torque limit.

    Input ports (N,) each: ``motor_angle``, ``motor_velocity`` (measured), ``motor_angle_reference``,
    ``motor_velocity_reference``, ``feedforward_torque``. Output ports (N,): ``motor_torque``
    (as applied, clipped to +-``torque_limit``) and ``motor_torque_command`` (before clipping).
    ``kp``, ``kd`` (N,) or scalars override :func:`motor_gains` (``bandwidth`` [Hz],
    ``damping_ratio``); ``torque_limit`` (N,) [Nm] defaults to ``robot.max_motor_torque``
    (``np.inf``: no saturation)."""

    def __init__(self, robot: ElasticRobot, *, kp: Any = None, kd: Any = None,
                 bandwidth: float = DEFAULT_BANDWIDTH, damping_ratio: float = DEFAULT_DAMPING_RATIO,
                 torque_limit: Any = None):
        super().__init__()
        n = robot.num_joints
        kp0, kd0 = motor_gains(robot, bandwidth, damping_ratio)
        self.kp = kp0 if kp is None else _gains("kp", kp, n, finite=True)
        self.kd = kd0 if kd is None else _gains("kd", kd, n, finite=True)
        limit = robot.max_motor_torque if torque_limit is None else _gains("torque_limit", torque_limit, n)
        if np.any(limit <= 0):
            raise InputError(f"torque_limit must be positive [Nm], got {limit}")
        self.torque_limit = limit
        self._inputs = [self.DeclareVectorInputPort(name, n) for name in (
            "motor_angle", "motor_velocity", "motor_angle_reference", "motor_velocity_reference",
            "feedforward_torque")]
        self.DeclareVectorOutputPort("motor_torque", n, self._calc_torque)
        self.DeclareVectorOutputPort("motor_torque_command", n, self._calc_command)

    def command(self, context) -> np.ndarray:
        """The unsaturated torque tau_ff + kp (theta_ref - theta) + kd (theta_dot_ref - theta_dot)."""
        theta, theta_dot, theta_ref, theta_dot_ref, tau_ff = (port.Eval(context) for port in self._inputs)
        return tau_ff + self.kp * (theta_ref - theta) + self.kd * (theta_dot_ref - theta_dot)

    def _calc_command(self, context, output: BasicVector) -> None:
        output.SetFromVector(self.command(context))

    def _calc_torque(self, context, output: BasicVector) -> None:
        output.SetFromVector(np.clip(self.command(context), -self.torque_limit, self.torque_limit))


def _gains(name: str, value: Any, n: int, finite: bool = False) -> np.ndarray:
    """A non-negative (N,) vector from a scalar or (N,) array (``finite``: inf refused too)."""
    try:
        x = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number or {n} numbers, got {value!r}") from None
    if np.any(np.isnan(x)) or np.any(x < 0) or (finite and not np.all(np.isfinite(x))):
        raise InputError(f"{name} must be {'finite ' if finite else ''}numbers >= 0 (one or {n}), got {value!r}")
    return x
