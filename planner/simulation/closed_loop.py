"""``simulate``: a motion played on the simulated elastic-joint robot, in closed loop.

The diagram (Drake's systems framework, continuous time)::

    FeedForwardSource --theta_ref, theta_dot_ref, tau_ff--> MotorPDController --tau--> ElasticJointPlant
            (trajectory, elastic or rigid model)                   ^                      |
                                                                   +--- theta, theta_dot -+

``feedforward``: "elastic" -- references and torque from the elastic inverse dynamics (the
seed paper's Algorithm 1); "rigid" -- from the rigid model (theta = N q, rotor terms kept:
what a planner that ignores the springs commands); "none" -- the rigid references with no
feed-forward torque (PD alone). A motion from rest starts in the equilibrium of the closed
loop at t = 0, as if the controller had held the start for long: with the elastic
feed-forward exactly at q_start (the springs holding gravity, motor angles as the elastic
model says), with the rigid one sagged by the springs' static deflection that its motor
references leave out. (A motion that does not start at rest starts in the elastic state at
t = 0.) The simulation runs ``settle`` [s] past the end of the motion.

Drake's ``Simulator`` integrates with a fifth-order Runge-Kutta method (``runge_kutta5``, the
cheapest for the accuracy: ``examples/benchmark_simulation.py``) under error control
(``accuracy``, Drake's target accuracy), in steps of at most ``max_step``; the outputs are
logged at t = k / ``rate`` and at the end.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput
from scipy import optimize

from dynamics.drake_systems import (DEFAULT_BANDWIDTH, DEFAULT_DAMPING_RATIO, ElasticJointPlant,
                                    MotorPDController)

from .. import _validate
from .._validate import InputError
from ..limits.check import require_trajectory
from ..trajectories.adapters import as_trajectory
from .result import Simulation, figures
from .systems import FeedForwardSource, reference_derivatives

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["ACCURACY", "FEEDFORWARDS", "INTEGRATOR", "INTEGRATORS", "MAX_STEP", "simulate"]

FEEDFORWARDS = ("elastic", "rigid", "none")
INTEGRATOR = "runge_kutta5"  # explicit, error-controlled (Drake's name)
#: Drake's error-controlled integrators (``pydrake.systems.analysis.GetIntegrationSchemes``)
INTEGRATORS = ("runge_kutta5", "runge_kutta3", "bogacki_shampine3", "radau3", "radau1",
               "implicit_euler", "velocity_implicit_euler")
ACCURACY = 1e-5  # Drake's target accuracy (a weighted norm of the local error)
MAX_STEP = 1e-3  # [s]
REST_ACCELERATION = 1e-9  # [rad/s^2]: at rest, below this (link and rotor accelerations)


def simulate(robot: ElasticRobot, motion: Any, *, feedforward: str = "elastic", settle: float = 1.0,
             rate: float = 1000.0, frame: str | None = None, tolerance: float = 1e-4,
             bandwidth: float = DEFAULT_BANDWIDTH, damping_ratio: float = DEFAULT_DAMPING_RATIO,
             kp: Any = None, kd: Any = None, accuracy: float = ACCURACY,
             max_step: float = MAX_STEP, integrator: str = INTEGRATOR) -> Simulation:
    """Simulate ``robot`` following ``motion`` (anything :func:`planner.as_trajectory`
    accepts, smooth enough for the elastic model) under motor PD control with ``feedforward``
    ("elastic", "rigid" or "none"; module docstring), over the motion and ``settle`` [s] after.

    The PD gains: ``kp``, ``kd`` [Nm/rad, Nm s/rad at the motor shaft], or from ``bandwidth``
    [Hz] and ``damping_ratio`` (``dynamics.drake_systems.motor_gains``); the motor torque is
    saturated at ``robot.max_motor_torque``. The tool is the origin of ``frame`` (a link or
    frame of the description; default the child link of the last joint). Samples at t = k /
    ``rate`` [Hz]; ``tolerance`` [rad] defines settling. ``integrator`` is one of Drake's
    error-controlled schemes (INTEGRATORS) at target ``accuracy``, in steps of at most
    ``max_step`` [s]. Returns a :class:`Simulation` (figures and time series)."""
    _validate.require_robot(robot)
    if not isinstance(feedforward, str) or feedforward not in FEEDFORWARDS:
        raise _validate.unknown_name("feedforward", feedforward, FEEDFORWARDS, "choose one of")
    trajectory = as_trajectory(motion, robot.num_joints, robot_name=f"robot {robot.name}")
    duration = require_trajectory(robot, trajectory)
    settle = _validate.non_negative_number("settle", settle, "s")
    rate = _validate.positive_number("rate", rate, "Hz")
    end = duration + settle
    if end <= 0:
        raise InputError("nothing to simulate: the motion has duration 0 and settle is 0; give settle > 0 [s]")
    _validate.require_sample_budget(end * rate, f"rate={rate:g} Hz over {end:g} s", "use a lower rate")
    tolerance = _validate.positive_number("tolerance", tolerance, "rad")
    accuracy = _validate.positive_number("accuracy", accuracy)
    max_step = _validate.positive_number("max_step", max_step, "s")
    if not isinstance(integrator, str) or integrator not in INTEGRATORS:
        raise _validate.unknown_name("integrator", integrator, INTEGRATORS, "Drake's error-controlled ones are")
    tool = _tool_frame(robot, frame)

    loop = _ClosedLoop(robot, trajectory, feedforward, rate, MotorPDController(
        robot, kp=kp, kd=kd, bandwidth=bandwidth, damping_ratio=damping_ratio))
    series, notes, stepper = loop.run(end, integrator, accuracy, max_step)
    t, q, theta = series["q"][0], series["q"][1], series["theta"][1]
    q_desired = reference_derivatives(trajectory, t, 0)[:, 0]
    q_rest = loop.rest(end, q[-1], theta[-1], notes)
    positions = _positions(robot, tool)
    found = figures(t, q, q_desired, trajectory.q_goal, q_rest, duration, positions(q), positions(q_desired),
                    positions(np.array([trajectory.q_goal, q_rest])), series["command"][1],
                    loop.controller.torque_limit, robot.joint_names, tolerance)
    return Simulation(robot=robot.name, joints=list(robot.joint_names), feedforward=feedforward,
                      duration=duration, settle=settle, frame=tool.name(), tolerance=tolerance,
                      q_goal=trajectory.q_goal, q_rest=q_rest, t=t, q=q, q_desired=q_desired, theta=theta,
                      tau=series["tau"][1], kp=loop.controller.kp, kd=loop.controller.kd, accuracy=accuracy,
                      steps=stepper.get_num_steps_taken(),
                      evaluations=stepper.get_num_derivative_evaluations(), notes=notes, **found)


class _ClosedLoop:
    """The diagram of the module docstring for one run, with loggers at ``rate`` [Hz] of q,
    theta, the applied torque and the torque command."""

    def __init__(self, robot: ElasticRobot, trajectory: Any, feedforward: str, rate: float,
                 controller: MotorPDController):
        builder = DiagramBuilder()
        self.trajectory = trajectory
        self.arm = ElasticJointPlant.AddToBuilder(builder, robot)
        self.source = builder.AddSystem(FeedForwardSource(robot, trajectory, rigid=feedforward != "elastic"))
        self.controller = builder.AddSystem(controller)
        _connect(builder, self.arm, self.source, self.controller, feedforward)
        self.logs = {name: LogVectorOutput(port, builder, 1.0 / rate) for name, port in (
            ("q", self.arm.get_joint_position_output_port()), ("theta", self.arm.get_motor_angle_output_port()),
            ("tau", controller.GetOutputPort("motor_torque")),
            ("command", controller.GetOutputPort("motor_torque_command")))}
        self.diagram = builder.Build()

    def run(self, end: float, integrator: str, accuracy: float, max_step: float) -> tuple[dict, list[str], Any]:
        """Simulate from the start (:func:`_start`) to ``end`` [s]: the logged series {name: (t,
        values)}, the notes, the integrator."""
        simulator = Simulator(self.diagram)
        context = simulator.get_mutable_context()
        elastic = FeedForwardSource(self.arm.robot, self.trajectory).sample(0.0)
        notes = _start(self.arm, context, elastic, self.source.sample(0.0))
        stepper = ResetIntegratorFromFlags(simulator, integrator, max_step)
        stepper.set_target_accuracy(accuracy)
        simulator.Initialize()
        simulator.AdvanceTo(end)
        return {name: _logged(log, context, end) for name, log in self.logs.items()}, notes, stepper

    def rest(self, end: float, q: np.ndarray, theta: np.ndarray, notes: list[str]) -> np.ndarray:
        """Where the loop comes to rest: its equilibrium with the references of ``end`` held,
        searched from (q, theta); q itself (and a note) where none is found."""
        context = self.diagram.CreateDefaultContext()
        context.SetTime(end)
        found = _equilibrium(self.arm, context, q, theta)
        if found is None:
            notes.append(f"no equilibrium of the closed loop at the goal was found: the rest position "
                         f"is taken as the last sample's (t = {end:g} s)")
            return q
        return found[0]


def _start(arm: ElasticJointPlant, context: Any, elastic: dict[str, np.ndarray],
           reference: dict[str, np.ndarray]) -> list[str]:
    """Put the robot into its initial state in ``context`` (at t = 0): for a motion from rest,
    the equilibrium of the closed loop (:func:`_equilibrium`), searched from the motor angles
    of the ``reference`` (the source's sample at t = 0) with the spring deflections of the
    ``elastic`` state (the elastic feed-forward's equilibrium itself); else the elastic
    state. Returns notes (an equilibrium not found)."""
    q, theta = elastic["joint_position"], elastic["motor_angle"]
    arm.initialize(context, q, theta, elastic["joint_velocity"], elastic["motor_velocity"])
    if np.any(elastic["joint_velocity"] != 0) or np.any(elastic["motor_velocity"] != 0):
        return []
    guess = reference["motor_angle"]
    found = _equilibrium(arm, context, q + (guess - theta) / arm.robot.reduction, guess)
    if found is not None:
        return []
    arm.initialize(context, q, theta)
    return ["no equilibrium of the closed loop at rest at the start was found: started in the "
            "elastic state at t = 0"]


def _equilibrium(arm: ElasticJointPlant, context: Any, q: np.ndarray,
                 theta: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The state at rest (q, theta) [rad] in which the closed loop in ``context`` (at its time,
    with the references of that time) has no acceleration, searched from (q, theta); left in
    ``context``. None where none is found (e.g. a torque saturated at rest)."""
    n, N = len(q), arm.robot.reduction  # unknowns q and theta / N [rad], of one scale

    def accelerations(x: np.ndarray) -> np.ndarray:
        arm.initialize(context, x[:n], N * x[n:])
        return np.concatenate(arm.accelerations(context))

    x = np.concatenate([q, theta / N])
    if np.max(np.abs(accelerations(x))) > REST_ACCELERATION:
        x = optimize.root(accelerations, x, method="hybr", options={"xtol": 1e-14}).x
        if not np.max(np.abs(accelerations(x))) <= REST_ACCELERATION:
            return None
    return x[:n], N * x[n:]


def _connect(builder: DiagramBuilder, arm: ElasticJointPlant, source: FeedForwardSource,
             controller: MotorPDController, feedforward: str) -> None:
    """Measurements and references into the controller, its torque into the plant."""
    connect = builder.Connect
    connect(arm.get_motor_angle_output_port(), controller.GetInputPort("motor_angle"))
    connect(arm.get_motor_velocity_output_port(), controller.GetInputPort("motor_velocity"))
    connect(source.GetOutputPort("motor_angle"), controller.GetInputPort("motor_angle_reference"))
    connect(source.GetOutputPort("motor_velocity"), controller.GetInputPort("motor_velocity_reference"))
    if feedforward == "none":
        zero = builder.AddSystem(ConstantVectorSource(np.zeros(source.num_joints)))
        connect(zero.get_output_port(), controller.GetInputPort("feedforward_torque"))
    else:
        connect(source.GetOutputPort("motor_torque"), controller.GetInputPort("feedforward_torque"))
    connect(controller.GetOutputPort("motor_torque"), arm.get_motor_torque_input_port())


def _logged(log: Any, context: Any, end: float) -> tuple[np.ndarray, np.ndarray]:
    """A logger's samples (t (T,), values (T, n)), with the value at ``end`` appended where
    the periodic samples stop short of it."""
    found = log.FindLog(context)
    t, values = found.sample_times(), found.data().T
    if t[-1] < end - 1e-9:
        last = log.GetInputPort("data").Eval(log.GetMyContextFromRoot(context))
        t, values = np.append(t, end), np.vstack([values, last])
    return t, values


def _tool_frame(robot: ElasticRobot, frame: str | None) -> Any:
    """The frame whose origin is the tool: ``frame`` by name, default the child link of the
    last joint."""
    plant = robot.plant
    if frame is None:
        return plant.GetJointByName(robot.joint_names[-1]).child_body().body_frame()
    from dynamics.description import frame_names

    names = frame_names(plant)
    if not isinstance(frame, str) or frame not in names:
        raise _validate.unknown_name("frame", frame, tuple(names), f"the frames of robot {robot.name} are")
    return plant.GetFrameByName(frame)


def _positions(robot: ElasticRobot, frame: Any):
    """p(q) (T, 3) [m]: the world position of ``frame``'s origin at joint positions q (T, N)."""
    plant = robot.plant
    context = plant.CreateDefaultContext()
    x = plant.GetPositions(context)

    def positions(q: np.ndarray) -> np.ndarray:
        out = np.empty((len(q), 3))
        for k, q_k in enumerate(q):
            x[robot.position_index] = q_k
            plant.SetPositions(context, x)
            out[k] = frame.CalcPoseInWorld(context).translation()
        return out
    return positions
