"""The Drake systems of dynamics.drake_systems, wired into a DiagramBuilder as a user would,
against independent references: the rotor plant's own equations (mass matrix solve), the
elastic inverse dynamics (Algorithm 1), and scipy's integration of the rotor plant."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

import dynamics
import models
from dynamics.drake_systems import ElasticJointPlant, MotorPDController, motor_gains
from dynamics.errors import InputError
from dynamics.rotor_plant import RotorPlant
from dynamics.verification import random_states, rel_err, sinusoids, soft_drives


@pytest.fixture(scope="module")
def arms(tmp_path_factory):
    """arm3 and the tree torso2arms (a torso carrying two rotors) as they are, and lbr2 and
    panda with soft, heavy drives (every term shows)."""
    directory = tmp_path_factory.mktemp("soft")
    return ([models.load("arm3"), models.load("torso2arms")]
            + [soft_drives(models.path(name), directory) for name in ("lbr2", "panda")])


def torque_driven(robot, tau=None):
    """The elastic plant with a fixed motor torque: diagram, its context, the handle."""
    builder = DiagramBuilder()
    arm = ElasticJointPlant.AddToBuilder(builder, robot)
    source = builder.AddSystem(ConstantVectorSource(np.zeros(robot.num_joints) if tau is None else tau))
    builder.Connect(source.get_output_port(), arm.get_motor_torque_input_port())
    diagram = builder.Build()
    return diagram, diagram.CreateDefaultContext(), arm, source


def test_time_derivatives_are_the_rotor_plants_equations(arms):
    """Drake's CalcTimeDerivatives of the diagram (articulated-body forward dynamics, the drive
    forces through the applied generalized force port) = the rotor plant's M^-1 (f - bias)."""
    rng = np.random.default_rng(3)
    for robot in arms:
        diagram, context, arm, source = torque_driven(robot)
        reference = RotorPlant(robot)
        n = robot.num_joints
        for state in random_states(robot, 1, 5, seed=n)[:, :2]:
            theta = robot.reduction * (state[0] + rng.normal(scale=0.05, size=n))
            theta_dot = robot.reduction * (state[1] + rng.normal(scale=0.1, size=n))
            tau = rng.normal(scale=0.5, size=n) * robot.max_motor_torque
            source.get_mutable_source_value(source.GetMyMutableContextFromRoot(context)).SetFromVector(tau)
            arm.initialize(context, state[0], theta, state[1], theta_dot)
            derivatives = diagram.EvalTimeDerivatives(context).CopyToVector()
            expected = reference.accelerations(state[0], theta, state[1], theta_dot, tau)
            assert rel_err(np.concatenate(arm.accelerations(context)), expected) <= 1e-10, robot.name
            nq = arm.plant.num_positions()  # and the positions' derivatives are the velocities
            assert rel_err(derivatives[:nq][reference.q_index], state[1]) <= 1e-14


def test_the_elastic_solution_is_an_exact_motion_of_the_diagram(arms):
    """At each sample of the elastic inverse dynamics of a smooth motion, the diagram driven by
    its motor torque accelerates the links by q_ddot and the rotors by theta_ddot."""
    for robot in arms:
        diagram, context, arm, source = torque_driven(robot)
        qd = sinusoids(robot.num_joints, seed=robot.num_joints)(np.linspace(0.0, 1.0, 7), robot.required_order)
        res = dynamics.inverse_dynamics(robot, qd)
        for k in range(len(qd)):
            source.get_mutable_source_value(source.GetMyMutableContextFromRoot(context)).SetFromVector(res.tau[k])
            arm.initialize(context, qd[k, 0], res.theta[k], qd[k, 1], res.theta_dot[k])
            qddot, theta_ddot = arm.accelerations(context)
            assert rel_err(qddot, qd[k, 2]) <= 1e-8, robot.name
            assert rel_err(theta_ddot, res.theta_ddot[k]) <= 1e-8, robot.name


def test_drakes_simulator_agrees_with_scipys_integration_of_the_rotor_plant():
    """A constant torque from rest, arm3 (no damping) under gravity over 0.4 s: Drake's
    Simulator (runge_kutta5, error-controlled) and RotorPlant.simulate (scipy DOP853) agree."""
    robot = models.load("arm3")
    tau = np.array([0.05, -0.1, 0.02])
    diagram, context, arm, _ = torque_driven(robot, tau)
    q0, theta0 = np.array([0.2, -0.3, 0.4]), robot.reduction * np.array([0.2, -0.3, 0.4])
    simulator = Simulator(diagram, context)
    arm.initialize(simulator.get_mutable_context(), q0, theta0)
    ResetIntegratorFromFlags(simulator, "runge_kutta5", 1e-3).set_target_accuracy(1e-10)
    simulator.AdvanceTo(0.4)
    x = arm.plant.GetPositions(arm.plant.GetMyContextFromRoot(simulator.get_context()))
    reference = RotorPlant(robot)
    sol = reference.simulate(lambda t: tau, np.concatenate([q0, theta0, np.zeros(6)]), 0.4, np.array([0.4]))
    assert sol.success
    assert np.max(np.abs(x[reference.q_index] - sol.y[:3, -1])) <= 1e-8
    assert np.max(np.abs(x[reference.theta_index] - sol.y[3:6, -1])) <= 1e-8 * np.max(robot.reduction)
    assert np.max(np.abs(sol.y[:3, -1] - q0)) > 1e-2  # it moved


def test_readings_depend_on_the_state_only():
    """q, qdot, theta, theta_dot come from the plant state (no feedthrough from the torque, so a
    motor controller closes no algebraic loop); the generalized force depends on both."""
    robot = models.load("planar2")
    diagram, context, arm, _ = torque_driven(robot)
    drives = arm.drives
    torque = drives.GetInputPort("motor_torque").get_index()
    for name in ("joint_position", "joint_velocity", "motor_angle", "motor_velocity"):
        assert not drives.HasDirectFeedthrough(torque, drives.GetOutputPort(name).get_index())
    assert drives.HasDirectFeedthrough(torque, drives.GetOutputPort("generalized_force").get_index())
    q, theta, qdot, theta_dot = [0.3, -0.2], [40.0, -15.0], [0.1, 0.2], [12.0, 25.0]
    arm.initialize(context, q, theta, qdot, theta_dot)
    for port, value in ((arm.get_joint_position_output_port(), q), (arm.get_motor_angle_output_port(), theta),
                        (arm.get_joint_velocity_output_port(), qdot),
                        (arm.get_motor_velocity_output_port(), theta_dot)):
        np.testing.assert_array_equal(port.Eval(port.get_system().GetMyContextFromRoot(context)), value)


def test_motor_pd_controller():
    """tau = clip(tau_ff + kp (theta_ref - theta) + kd (theta_dot_ref - theta_dot), +-limit);
    the default gains put both poles of the rotor alone, I s^2 + kd s + kp, at -2 pi bandwidth."""
    robot = models.load("planar2")
    kp, kd = motor_gains(robot, bandwidth=40.0, damping_ratio=1.0)
    for I, p, d in zip(robot.rotor_inertia, kp, kd):
        np.testing.assert_allclose(np.roots([I, d, p]), [-2 * np.pi * 40.0] * 2, rtol=1e-6)
    controller = MotorPDController(robot, bandwidth=40.0)
    context = controller.CreateDefaultContext()
    values = {"motor_angle": [1.0, 2.0], "motor_velocity": [0.5, -0.5], "motor_angle_reference": [1.5, 1.99],
              "motor_velocity_reference": [0.4, 0.0], "feedforward_torque": [0.1, -0.05]}
    for name, value in values.items():
        controller.GetInputPort(name).FixValue(context, value)
    command = (np.array(values["feedforward_torque"]) + kp * (np.subtract(values["motor_angle_reference"],
               values["motor_angle"])) + kd * np.subtract(values["motor_velocity_reference"], values["motor_velocity"]))
    np.testing.assert_allclose(controller.GetOutputPort("motor_torque_command").Eval(context), command, rtol=1e-14)
    applied = controller.GetOutputPort("motor_torque").Eval(context)
    np.testing.assert_allclose(applied, np.clip(command, -robot.max_motor_torque, robot.max_motor_torque))
    assert np.any(np.abs(command) > robot.max_motor_torque)  # the case saturates
    override = MotorPDController(robot, kp=2.0, kd=[0.0, 0.1], torque_limit=np.inf)
    np.testing.assert_array_equal(override.kp, [2.0, 2.0])
    np.testing.assert_array_equal(override.torque_limit, [np.inf, np.inf])


@pytest.mark.parametrize("arguments, message", [
    ({"bandwidth": 0.0}, r"bandwidth must be a positive finite number \[Hz\], got 0.0"),
    ({"bandwidth": np.inf}, r"bandwidth must be a positive finite number \[Hz\], got inf"),
    ({"bandwidth": "fast"}, "bandwidth must be a number, got 'fast'"),
    ({"damping_ratio": -1.0}, "damping_ratio must be a finite number >= 0, got -1.0"),
    ({"damping_ratio": np.inf}, "damping_ratio must be a finite number >= 0, got inf"),
    ({"damping_ratio": np.nan}, "damping_ratio must be a finite number >= 0, got nan"),
    ({"kp": [1.0, -1.0]}, r"kp must be finite numbers >= 0 \(one or 2\), got \[1.0, -1.0\]"),
    ({"kd": np.inf}, "kd must be finite numbers >= 0"),
    ({"kd": [1.0, 2.0, 3.0]}, "kd must be a number or 2 numbers"),
    ({"torque_limit": 0.0}, "torque_limit must be positive"),
])
def test_bad_controller_arguments_are_named(arguments, message):
    with pytest.raises(InputError, match=message):
        MotorPDController(models.load("planar2"), **arguments)


def test_motor_gains_refuse_an_infinite_damping_ratio():
    """damping_ratio=inf gave kd = inf (a controller that cannot be simulated): refused, naming
    the value and what is expected."""
    with pytest.raises(InputError, match=r"^damping_ratio must be a finite number >= 0, got inf$"):
        motor_gains(models.load("planar2"), damping_ratio=float("inf"))
