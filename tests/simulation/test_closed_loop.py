"""planner.simulate and the feed-forward source, against independent references: the batch
elastic inverse dynamics, the limit check (where the motor torque exceeds its limit), closed
forms for the figures, and the plan itself (the exactness of the elastic feed-forward)."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder

import dynamics
import models
import planner
from dynamics.drake_systems import ElasticJointPlant, MotorPDController
from dynamics.errors import InputError, UnknownNameError
from planner.simulation import FeedForwardSource, figures
from planner.trajectories.base import Hold


def start_and_goal(robot):
    """A 1 rad move of every joint inside its range (panda's joint 4 excludes 0)."""
    start = np.clip(0.0, robot.joint_lower + 0.3, robot.joint_upper - 0.3)
    return start, np.where(start + 1.0 < robot.joint_upper - 0.1, start + 1.0, start - 1.0)


@pytest.fixture(scope="module")
def planar2():
    return models.load("planar2")


@pytest.fixture(scope="module")
def step(planar2):
    return planner.filtered_step([0.0, 0.0], [0.8, -0.6], order=16, duration=1.2)  # feasible


def test_feedforward_source_gives_the_inverse_dynamics(planar2, step):
    """The source's ports at time t are the batch elastic (rigid) inverse dynamics of the
    trajectory at t, and the trajectory itself; past the end the static torques at the goal."""
    times = np.array([0.0, 0.13, 0.3, 0.59, 1.3])
    qd = step.derivatives(times, planar2.required_order)
    for rigid in (False, True):
        source = FeedForwardSource(planar2, step, rigid=rigid)
        context = source.CreateDefaultContext()
        res = dynamics.inverse_dynamics(planar2, qd, rigid=rigid)
        for k, t in enumerate(times):
            context.SetTime(t)
            value = {name: source.GetOutputPort(name).Eval(context) for name in
                     ("joint_position", "joint_velocity", "motor_angle", "motor_velocity", "motor_torque")}
            np.testing.assert_allclose(value["joint_position"], qd[k, 0], rtol=0, atol=1e-15)
            np.testing.assert_allclose(value["joint_velocity"], qd[k, 1], rtol=0, atol=1e-15)
            for name, expected in (("motor_angle", res.theta), ("motor_velocity", res.theta_dot),
                                   ("motor_torque", res.tau)):
                np.testing.assert_allclose(value[name], expected[k], rtol=1e-12, atol=1e-14)
    assert "rigid" in repr(source)


@pytest.mark.slow
def test_a_diagram_wired_by_hand_tracks_the_plan(planar2, step):
    """The parts wired into a DiagramBuilder as a user would, simulated by Drake's Simulator:
    the links follow the planned motion; planner.simulate builds the same diagram."""
    builder = DiagramBuilder()
    arm = ElasticJointPlant.AddToBuilder(builder, planar2)
    source = builder.AddSystem(FeedForwardSource(planar2, step))
    pd = builder.AddSystem(MotorPDController(planar2))
    for output, name in ((arm.get_motor_angle_output_port(), "motor_angle"),
                         (arm.get_motor_velocity_output_port(), "motor_velocity"),
                         (source.GetOutputPort("motor_angle"), "motor_angle_reference"),
                         (source.GetOutputPort("motor_velocity"), "motor_velocity_reference"),
                         (source.GetOutputPort("motor_torque"), "feedforward_torque")):
        builder.Connect(output, pd.GetInputPort(name))
    builder.Connect(pd.GetOutputPort("motor_torque"), arm.get_motor_torque_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    s = source.sample(0.0)
    arm.initialize(simulator.get_mutable_context(), s["joint_position"], s["motor_angle"])
    ResetIntegratorFromFlags(simulator, "runge_kutta5", 1e-3).set_target_accuracy(1e-6)
    errors = []
    for t in np.linspace(0.05, 1.4, 10):
        simulator.AdvanceTo(t)
        q = arm.get_joint_position_output_port().Eval(arm.drives.GetMyContextFromRoot(simulator.get_context()))
        errors.append(np.max(np.abs(q - step.derivatives(np.array([t]), 0)[0, 0])))
    assert max(errors) <= 1e-6, max(errors)
    simulated = planner.simulate(planar2, step, settle=0.2, accuracy=1e-6)
    at = np.searchsorted(simulated.t, 1.4)
    np.testing.assert_allclose(simulated.q[at], q, rtol=0, atol=1e-8)


def test_a_context_not_set_up_is_refused_not_simulated_wrong(planar2):
    """A new context lacks the carriers' inertia parameters (the rotors taken out): its
    dynamics would be silently wrong, so the drive forces refuse to be evaluated until
    ElasticJointPlant.initialize has set it up; a clone of a set-up context is set up."""
    from pydrake.systems.primitives import ConstantVectorSource

    builder = DiagramBuilder()
    arm = ElasticJointPlant.AddToBuilder(builder, planar2)
    torque = builder.AddSystem(ConstantVectorSource(np.zeros(planar2.num_joints)))
    builder.Connect(torque.get_output_port(), arm.get_motor_torque_input_port())
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    with pytest.raises(RuntimeError, match="initialize"):
        diagram.EvalTimeDerivatives(context)
    q = np.array([0.3, -0.2])
    arm.initialize(context, q, q * planar2.reduction)
    derivatives = diagram.EvalTimeDerivatives(context).CopyToVector()
    np.testing.assert_array_equal(diagram.EvalTimeDerivatives(context.Clone()).CopyToVector(), derivatives)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["lbr2", "iiwa14", "panda"])
def test_elastic_feedforward_tracks_the_fastest_plan_exactly(name):
    """The fastest Ruckig plan on the simulated robot (perfect model): with the elastic
    feed-forward the links follow it to <= 1e-6 rad (the integrator's error), with the rigid
    one they miss by orders of magnitude more (reported)."""
    robot = models.load(name)
    fastest = planner.plan(robot, *reversed(start_and_goal(robot)), method="ruckig")
    assert fastest.report.feasible
    elastic = planner.simulate(robot, fastest.trajectory, settle=0.2)
    rigid = planner.simulate(robot, fastest.trajectory, feedforward="rigid", settle=0.2)
    assert np.max(elastic.tracking_error) <= 1e-6, elastic
    assert np.max(rigid.tracking_error) >= 1e3 * np.max(elastic.tracking_error), (rigid, elastic)
    assert not elastic.saturated
    assert elastic.tool_error <= 1e-6 and rigid.tool_error >= 1e-4  # [m]


@pytest.mark.slow
def test_the_elastic_tracking_error_is_the_integrators(planar2, step):
    """Exact up to the integrator: asked for a 10^4 times smaller local error, Drake's
    integrator follows the plan at least 100 times closer."""
    default = planner.simulate(planar2, step, settle=0.1)
    tight = planner.simulate(planar2, step, settle=0.1, accuracy=1e-9)
    assert np.max(tight.tracking_error) <= 1e-2 * np.max(default.tracking_error), (tight, default)
    assert tight.steps > default.steps


@pytest.mark.slow
def test_a_motion_too_fast_saturates_where_the_check_finds_the_violation(planar2):
    """The fastest feasible filtered step played 1.6 times faster: the check finds motor
    torques over their limits, and the simulation with the elastic feed-forward saturates --
    first at the joint and the time where the check's first motor-torque violation begins
    (until then the simulation follows the plan exactly, so its torque is the check's). The
    feasible plan itself never saturates."""
    start, goal = np.zeros(2), np.array([1.0, 1.0])
    fastest = planner.plan(planar2, goal, start, method="filtered_step")
    assert not planner.simulate(planar2, fastest.trajectory, settle=0.1).saturated
    fast = planner.filtered_step(start, goal, order=16, duration=fastest.duration / 1.6)
    report = planner.check_limits(planar2, fast)
    violations = [(c.violations[0][0], c.joint) for c in report.checks
                  if c.quantity == "motor_torque" and c.violations]
    assert violations, report.summary()
    simulated = planner.simulate(planar2, fast, settle=0.1)
    assert simulated.saturated
    first = min((spans[0][0], joint) for joint, spans in simulated.saturation.items())
    assert first[1] == min(violations)[1]
    assert first[0] == pytest.approx(min(violations)[0], abs=2e-4)  # the samples are 1 ms apart
    assert set(simulated.saturation) >= {joint for _, joint in violations}


def test_the_robot_starts_at_rest_in_the_equilibrium_of_its_controller(planar2):
    """Holding the start: with the elastic feed-forward the links stay exactly there; with the
    rigid one they rest sagged by the springs' static deflection (the motor references
    N q leave it out), and stay there too."""
    q = np.array([0.4, -0.7])
    at_rest = Hold(q).derivatives(np.zeros(1), planar2.required_order)
    deflection = dynamics.inverse_dynamics(planar2, at_rest).deflection[0]
    elastic = planner.simulate(planar2, Hold(q), settle=0.2)
    rigid = planner.simulate(planar2, Hold(q), feedforward="rigid", settle=0.2)
    assert np.max(np.abs(elastic.q - q)) <= 1e-10
    assert np.max(np.abs(rigid.q - rigid.q[0])) <= 1e-9  # at rest
    np.testing.assert_allclose(rigid.q[0] - q, deflection, rtol=2e-2)  # sagged (deflection = q - theta/N)
    assert np.all(np.abs(deflection) > 1e-3)
    np.testing.assert_allclose(rigid.q_rest, rigid.q[0], atol=1e-9)
    np.testing.assert_allclose(rigid.static_error, np.abs(deflection), rtol=2e-2)
    assert rigid.settling_time == 0.0 and not rigid.saturated


def test_figures_against_closed_forms():
    """On synthetic samples: a joint off its rest until t = 1.3 s settles 0.3 s after a 1 s
    motion; a command 2 limit sin(2 pi t) saturates where |sin| > 1/2."""
    t = np.linspace(0.0, 2.0, 2001)
    q_goal, q_rest = np.array([1.0, 2.0]), np.array([1.0, 2.001])
    q = np.tile(q_rest, (len(t), 1))
    q[t < 1.3, 0] += 0.01
    desired = np.tile(q_goal, (len(t), 1))
    tool, tool_desired = np.column_stack([q, 0 * t]), np.column_stack([desired, 0 * t])
    limit = np.array([1.0, 3.0])
    command = np.column_stack([2.0 * np.sin(2 * np.pi * t), 0 * t])
    found = figures(t, q, desired, q_goal, q_rest, 1.0, tool, tool_desired,
                    np.array([[*q_goal, 0.0], [*q_rest, 0.0]]), command, limit, ["a", "b"], 1e-4)
    assert found["settling_time"] == pytest.approx(0.3)
    np.testing.assert_allclose(found["residual_vibration"], [0.01, 0.001])
    np.testing.assert_allclose(found["static_error"], [0.0, 0.001])
    np.testing.assert_allclose(found["tracking_error"], [0.01, 0.001])
    assert found["tool_static_error"] == pytest.approx(0.001)
    assert found["tool_error"] == pytest.approx(math.hypot(0.01, 0.001))
    assert found["saturated"] and list(found["saturation"]) == ["a"]
    expected = [(1 / 12, 5 / 12), (7 / 12, 11 / 12), (13 / 12, 17 / 12), (19 / 12, 23 / 12)]
    np.testing.assert_allclose(found["saturation"]["a"], expected, atol=1e-6)
    never = figures(t, q, desired, q_goal, q_rest + [0.02, 0], 1.0, tool, tool_desired,
                    np.zeros((2, 3)), 0 * command, limit, ["a", "b"], 1e-4)
    assert never["settling_time"] == math.inf and not never["saturated"]


def test_result_is_frozen_with_a_short_repr_and_json_of_the_same_names(planar2, step):
    s = planner.simulate(planar2, step, feedforward="none", settle=0.1, frame="link1")
    assert s.frame == "link1" and s.feedforward == "none"
    text = repr(s)
    assert len(text) < 200 and text.startswith("Simulation('none', planar2")
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.saturated = True
    data = json.loads(json.dumps(s.to_dict()))
    for name in ("tracking_error", "residual_vibration", "static_error", "tool_error", "tool_vibration",
                 "tool_static_error", "settling_time", "saturated", "saturation", "t", "q", "theta", "tau"):
        assert name in data, name
        value = getattr(s, name)
        assert data[name] == (value.tolist() if isinstance(value, np.ndarray) else
                              None if value == math.inf else value), name
    assert "t" not in s.to_dict(series=False) and "tracking_error" in s.to_dict(series=False)
    assert s.t[0] == 0.0 and s.t[-1] == pytest.approx(1.3) and s.q.shape == (len(s.t), 2) == s.tau.shape
    assert "j1 tracking error" in s.table()


@pytest.mark.parametrize("arguments, error, words", [
    ({"feedforward": "stiff"}, UnknownNameError, ["feedforward", "elastic", "rigid", "none"]),
    ({"frame": "hand"}, UnknownNameError, ["frame", "link2"]),
    ({"settle": -1.0}, InputError, ["settle"]),
    ({"rate": 0.0}, InputError, ["rate"]),
    ({"tolerance": 0.0}, InputError, ["tolerance"]),
    ({"kp": -1.0}, InputError, ["kp"]),
    ({"integrator": "euler"}, UnknownNameError, ["integrator", "runge_kutta5"]),
])
def test_bad_arguments_are_named(planar2, step, arguments, error, words):
    with pytest.raises(error) as raised:
        planner.simulate(planar2, step, **arguments)
    for word in words:
        assert word in str(raised.value)


def test_motions_that_do_not_fit_are_refused(planar2):
    with pytest.raises(InputError, match="3 rows"):
        planner.simulate(planar2, planner.filtered_step([0] * 3, [1] * 3, duration=1.0))
    rough = planner.filtered_step([0, 0], [1, 1], order=3, duration=1.0)  # C^2: planar2 needs 6 derivatives
    with pytest.raises(InputError, match="planner.smooth"):
        planner.simulate(planar2, rough)
    with pytest.raises(InputError, match="nothing to simulate"):
        planner.simulate(planar2, Hold([0.0, 0.0]), settle=0.0)
