"""Checking a robot model against the reference rotor plant (``rotor_plant.py``).

The test suite uses these on every bundled robot; they serve equally for your own URDF + YAML:

    from dynamics.verification import sinusoids, simulate_tracking_error
    err = simulate_tracking_error(robot, lambda qd: dynamics.inverse_dynamics(robot, qd))  # [rad]

``simulate_tracking_error`` drives the rotor plant (every rotor a body of its own, spring, gear
and joint damping as generalized forces) with the motor torques computed for a smooth motion and
returns how far the simulated links leave that motion; ``rotor_plant_errors`` checks a result
against Drake's inverse dynamics of the rotor plant, sample by sample.  ``drake_plant`` and
``drake_inverse_dynamics`` are plain Drake, independent of the toolkit's loading: the reference
for descriptions edited by hand (a payload link added, transmissions removed).
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np
import yaml
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import MultibodyForces_
from scipy.interpolate import make_interp_spline

from .description_files import without_transmissions
from .drives import joint_friction, motor_friction
from .rotor_plant import RotorPlant

__all__ = ["SOFT_DRIVE", "soft_drives", "sinusoids", "random_states", "rel_err", "rotor_plant_errors", "simulate_tracking_error",
           "drake_plant", "drake_inverse_dynamics"]


#: soft, heavy drives on which every derivative order of the motor angles shows (a wrong
#: coefficient of a high order cannot hide behind a tiny elastic term)
SOFT_DRIVE = {"stiffness": 0.2, "rotor_inertia": 1.0e-4, "reduction": 160.0}


def soft_drives(path: Path, directory: Path, drive: dict = SOFT_DRIVE):
    """The robot of the YAML ``path`` with every joint's drive replaced by ``drive``, written as
    a copy into ``directory`` (the description's <transmission> blocks removed, since the new
    drive replaces their gear ratio and rotor inertia): the whole drivetrain, so the YAML's
    cubic spring and friction terms (``drives.py``) are left out unless ``drive`` gives them."""
    from .robot import ElasticRobot

    data = yaml.safe_load(path.read_text())
    description = (path.parent / data["description"]).resolve()
    text = description.read_text()
    if "<transmission" in text:
        description = directory / f"soft_{description.name}"
        description.write_text(without_transmissions(text))
    data["description"] = str(description)
    for joint in data["joints"]:
        for key in ("stiffness_cubic", "motor_friction", "joint_friction"):
            joint.pop(key, None)
        joint.update(drive)
    soft = directory / f"soft_{path.name}"
    soft.write_text(yaml.safe_dump(data))
    return ElasticRobot.from_file(soft)


def sinusoids(n: int, seed: int, frequencies: tuple[float, float] = (1.5, 4.0)):
    """q_j(t) = b_j + a_j sin(w_j t + p_j) with its exact derivatives, ``qd(t, K)`` (T, K+1, n);
    w_j uniform in ``frequencies`` [rad/s]."""
    rng = np.random.default_rng(seed)
    a, w = rng.uniform(0.2, 0.6, n), rng.uniform(*frequencies, n)
    p, b = rng.uniform(0, 2 * np.pi, n), rng.uniform(-0.5, 0.5, n)

    def qd(t, K: int) -> np.ndarray:
        t = np.atleast_1d(t)[:, None, None]
        k = np.arange(K + 1)[None, :, None]
        out = a * w**k * np.sin(w * t + p + k * np.pi / 2)
        out[:, 0] += b
        return out

    return qd


def random_states(robot, K: int, samples: int, seed: int) -> np.ndarray:
    """Random (T, K+1, N) derivative arrays: q uniform in [-pi, pi], derivatives normal."""
    rng = np.random.default_rng(seed)
    qd = rng.normal(size=(samples, K + 1, robot.num_joints))
    qd[:, 0] = rng.uniform(-np.pi, np.pi, (samples, robot.num_joints))
    return qd


def rel_err(a: np.ndarray, b: np.ndarray) -> float:
    """max |a - b| / max |b|."""
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def rotor_plant_errors(robot, qd: np.ndarray, res, plant: RotorPlant | None = None) -> tuple[float, float]:
    """Largest relative errors over the samples of u (minus the link-side friction of
    ``drives.py``) against the forces Drake's inverse dynamics of the rotor plant puts on the
    joints, and of tau - u/N (minus the motor friction) against those on the rotors."""
    plant = plant or RotorPlant(robot)
    model = robot.model
    err_q = err_theta = 0.0
    for t in range(len(qd)):
        f_q, f_theta = plant.generalized_forces(qd[t, 0], res.theta[t], qd[t, 1], res.theta_dot[t],
                                                qd[t, 2], res.theta_ddot[t])
        err_q = max(err_q, rel_err(res.u[t] - joint_friction(model, qd[t, 1]), f_q))
        err_theta = max(err_theta, rel_err(res.tau[t] - res.u[t] / robot.reduction
                                           - motor_friction(model, res.theta_dot[t]), f_theta))
    return err_q, err_theta


def simulate_tracking_error(robot, torques_from: Callable[[np.ndarray], object], duration: float = 2.0,
                            rtol: float = 1e-11, motion=None, exact: bool = False) -> float:
    """Drive the rotor plant with the motor torques ``torques_from(qd)`` (an elastic or rigid
    result) of ``motion`` (default ``sinusoids(N, seed=N)``), started in the state the result gives
    at t = 0; max |q_sim - q_desired| [rad] over ``duration`` [s].  The torques are interpolated
    from a 0.5 ms grid (degree 7), or, ``exact``, computed at every time the integrator asks for
    (for torques with features shorter than the grid, as the motor friction's tanh near zero
    speed)."""
    qd = motion or sinusoids(robot.num_joints, seed=robot.num_joints)
    grid = np.linspace(0.0, duration, int(2000 * duration) + 1)  # tau on a 0.5 ms grid ...
    res = torques_from(qd(grid, robot.required_order))
    tau = make_interp_spline(grid, res.tau, k=7)  # ... interpolated to O(h^8)
    if exact:
        def tau(t: float) -> np.ndarray:  # noqa: F811 (the torques at t itself)
            return torques_from(qd(np.array([t]), robot.required_order)).tau[0]
    start = qd(0.0, 1)[0]
    x0 = np.concatenate([start[0], res.theta[0], start[1], res.theta_dot[0]])
    t_eval = np.linspace(0.0, duration, 201)
    sol = RotorPlant(robot).simulate(tau, x0, duration, t_eval, rtol=rtol)
    if not sol.success:
        raise RuntimeError(f"the rotor plant simulation of {robot.name} failed: {sol.message}")
    return float(np.max(np.abs(sol.y[: robot.num_joints].T - qd(t_eval, 0)[:, 0])))


def drake_plant(path, gravity=(0.0, 0.0, -9.81)) -> MultibodyPlant:
    """Drake's finalized plant of a URDF/SDF file as Drake reads it (transmissions as reflected
    inertia, joint damping), its one root link welded to the world."""
    plant = MultibodyPlant(0.0)
    (instance,) = Parser(plant).AddModels(str(path))
    children = {plant.get_joint(j).child_body().index() for j in plant.GetJointIndices()}
    (root,) = [plant.get_body(b) for b in plant.GetBodyIndices(instance) if b not in children]
    plant.WeldFrames(plant.world_frame(), root.body_frame())
    plant.mutable_gravity_field().set_gravity_vector(np.asarray(gravity, dtype=float))
    plant.Finalize()
    return plant


def drake_inverse_dynamics(plant: MultibodyPlant, joint_names, qd: np.ndarray) -> np.ndarray:
    """Drake's CalcInverseDynamics with its force elements (gravity, joint damping) at the states
    ``qd`` (T, >=3, N) of the named joints (others at zero): the joint torques (T, N)."""
    context, forces = plant.CreateDefaultContext(), MultibodyForces_[float](plant)
    index = [plant.GetJointByName(n).velocity_start() for n in joint_names]
    out = []
    for sample in qd:
        x = [np.zeros(plant.num_velocities()) for _ in range(3)]
        for k in range(3):
            x[k][index] = sample[k]
        plant.SetPositions(context, x[0])
        plant.SetVelocities(context, x[1])
        plant.CalcForceElementsContribution(context, forces)
        out.append(plant.CalcInverseDynamics(context, x[2], forces)[index])
    return np.array(out)
