"""The elastic inverse dynamics against independent references: Drake's rigid inverse dynamics,
an augmented Drake plant with every rotor a body of its own (its mass matrix and a forward
simulation of it), and a hand-derived one-joint case."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import yaml

import dynamics
import models
from dynamics.drives import joint_friction, spring_torque
from dynamics.rotor_plant import RotorPlant
from dynamics.verification import (random_states, rel_err, rotor_plant_errors, simulate_tracking_error,
                                   sinusoids, soft_drives)

BUNDLED = models.names()


@pytest.fixture(scope="module")
def random_arms(tmp_path_factory):
    """Random arms: general axis directions and offsets, a fixed joint mid-chain, a rotor axis
    not along its joint axis; plus one with consecutive axes orthogonal."""
    d = tmp_path_factory.mktemp("arms")
    paths = [models.random_arm(n, seed, d) for n, seed in ((2, 11), (4, 12), (6, 13))]
    paths.append(models.random_arm(5, 14, d, axes="orthogonal"))
    paths.append(heavy_rotor_arm(d))
    return [dynamics.ElasticRobot.from_file(p) for p in paths]


def heavy_rotor_arm(directory):
    """A random arm whose rotors are 30 times heavier: strong link-rotor coupling, so that even
    the highest derivatives of theta matter at the 1e-7 rad level."""
    path = models.random_arm(4, 12, directory)
    data = yaml.safe_load(path.read_text())
    for joint in data["joints"]:
        joint["rotor_inertia"] = 30 * float(joint["rotor_inertia"])
    heavy = path.with_name("heavy_" + path.name)
    heavy.write_text(yaml.safe_dump(data))
    return heavy


def robots(random_arms):
    return [models.load(name) for name in BUNDLED] + random_arms


def assert_rotor_plant_balance(robot, qd, res) -> None:
    """Drake's inverse dynamics of the rotor plant at (q, theta) and their derivatives gives u on
    the joints and tau - u/N on the rotors (relative error <= 1e-10)."""
    assert max(rotor_plant_errors(robot, qd, res)) <= 1e-10, robot.name


def test_rigid_variant_equals_drake_inverse_dynamics(random_arms):
    """u of the rigid variant = Drake's CalcInverseDynamics (gravity included) of the robot's
    plant plus the rotor terms S theta_ddot + C theta_dot (eq. 26-28) and the link-side friction
    of the YAML (panda's, drives.joint_friction); both u and the motor torques = Drake's inverse
    dynamics of the plant with rotor bodies."""
    for robot in robots(random_arms):
        qd = random_states(robot, 2, 8, seed=robot.num_joints)
        res = dynamics.inverse_dynamics(robot, qd, rigid=True)
        np.testing.assert_allclose(res.theta, robot.reduction * qd[:, 0], rtol=1e-15)
        S, C = dynamics.couplings(robot.model, qd[:, 0], qd[:, 1])
        rotor_terms = np.einsum("tij,tj->ti", S, res.theta_ddot) + np.einsum("tij,tj->ti", C, res.theta_dot)
        drake = robot.rigid_joint_torque(qd[:, 0], qd[:, 1], qd[:, 2])
        assert rel_err(res.u - rotor_terms - joint_friction(robot.model, qd[:, 1]), drake) <= 1e-10, robot.name
        assert_rotor_plant_balance(robot, qd, res)


def test_elastic_solution_satisfies_drake_equations_of_motion(random_arms):
    """At every sample, (q, theta) and their derivatives from the elastic solution satisfy the
    rotor plant's equations of motion with the spring and gear forces (eq. 2-5)."""
    for robot in robots(random_arms):
        qd = random_states(robot, robot.required_order, 6, seed=7)
        res = dynamics.inverse_dynamics(robot, qd)
        np.testing.assert_allclose(res.u, spring_torque(robot.model, res.theta / robot.reduction - qd[:, 0]),
                                   rtol=1e-9, atol=1e-9 * np.abs(res.u).max())
        assert_rotor_plant_balance(robot, qd, res)


def test_coupling_matrix_is_the_link_rotor_block_of_the_mass_matrix(random_arms):
    """S(q) of eq. 29 = the joint-rotor block of the rotor plant's mass matrix; its permanent
    zeros are the detected ones and the others are nonzero somewhere."""
    for robot in robots(random_arms):
        n = robot.num_joints
        plant = RotorPlant(robot)
        q = np.random.default_rng(3).uniform(-np.pi, np.pi, (10, n))
        S, _ = dynamics.couplings(robot.model, q, np.zeros_like(q))
        blocks = np.array([plant.mass_matrix(qt, np.zeros(n))[:n, n:] for qt in q])
        scale = robot.rotor_inertia.max()
        assert np.max(np.abs(S - blocks)) <= 1e-12 * scale, robot.name
        drake_zero = np.all(np.abs(blocks) <= 1e-9 * scale, axis=0)  # zero up to rounding
        np.testing.assert_array_equal(drake_zero, robot.S_zero, err_msg=robot.name)
        assert np.all(robot.S_zero[np.tril_indices(n)]), "S must be strictly upper triangular (eq. 6)"


def test_required_order_from_structure(random_arms):
    """Generic arms need 2N+2; the LBR-like arm (consecutive axes orthogonal) much less."""
    lbr2 = models.load("lbr2")
    n = lbr2.num_joints
    assert all(lbr2.S_zero[i, i + 1] for i in range(n - 1)), "consecutive orthogonal axes: S_i,i+1 = 0"
    assert lbr2.required_order <= lbr2.generic_order - 4
    for robot in random_arms[:3] + random_arms[4:]:  # general axis directions
        assert robot.required_order == robot.generic_order
    orthogonal = random_arms[3]
    assert orthogonal.required_order < orthogonal.generic_order


def test_one_sample_gives_one_sample_shapes(tmp_path):
    """1-D joint states give (N,) results, (T, N) give (T, N), on soft, heavy drives where every
    order shows: Drake's rigid torque of one sample is the rigid variant's u less its rotor
    terms (eq. 26-28); one sample's elastic results are FeedForward's (a peer) and the numpy
    batch's row."""
    robot = soft_drives(models.path("arm3"), tmp_path)
    n = robot.num_joints
    qd = random_states(robot, robot.required_order, 4, seed=3)
    batch = dynamics.inverse_dynamics(robot, qd, implementation="numpy")
    for t in range(len(qd)):
        q, qdot, qddot = qd[t, :3]
        tau = robot.rigid_joint_torque(q, qdot, qddot)
        assert tau.shape == (n,)
        rigid = dynamics.inverse_dynamics(robot, qd[t, :3], rigid=True)
        assert rigid.u.shape == rigid.tau.shape == rigid.theta.shape == (n,)
        S, C = dynamics.couplings(robot.model, q[None], qdot[None])
        assert rel_err(rigid.u - S[0] @ rigid.theta_ddot - C[0] @ rigid.theta_dot, tau) <= 1e-10
        one = dynamics.inverse_dynamics(robot, qd[t])
        peer = dynamics.FeedForward(robot)(qd[t])
        for name in ("tau", "theta", "theta_dot", "theta_ddot", "u", "deflection", "motor_friction"):
            assert getattr(one, name).shape == (n,), name
            assert rel_err(getattr(one, name), getattr(peer, name)) <= 1e-12, name
            assert rel_err(getattr(one, name), getattr(batch, name)[t]) <= 1e-10, name
    assert robot.rigid_joint_torque(qd[:, 0], qd[:, 1], qd[:, 2]).shape == (len(qd), n)
    with pytest.raises(ValueError, match=r"one shape, \(3,\) or \(T, 3\).*got \(3,\), \(1, 3\)"):
        robot.rigid_joint_torque(qd[0, 0], qd[:1, 1], qd[:1, 2])
    with pytest.raises(ValueError, match=r"or \(K\+1, 3\) for one sample.*got shape \(4, 2\)"):
        dynamics.inverse_dynamics(robot, np.zeros((4, 2)))


def test_too_few_derivatives_are_refused():
    robot = models.load("planar2")
    qd = np.zeros((3, robot.required_order, 2))
    with pytest.raises(ValueError, match=f"up to order {robot.required_order}"):
        dynamics.inverse_dynamics(robot, qd)
    with pytest.raises(ValueError, match="up to order 2"):
        dynamics.inverse_dynamics(robot, np.zeros((3, 2, 2)), rigid=True)


#: the robots of ``robots(random_arms)``, one test each (a worker of its own under pytest-xdist)
ROBOTS = BUNDLED + ["random2", "random4", "random6", "orthogonal5", "heavy_rotor4"]


@pytest.mark.slow
@pytest.mark.parametrize("which", range(len(ROBOTS)), ids=ROBOTS)
def test_elastic_torques_make_the_simulated_robot_follow_the_path(random_arms, which):
    """Forward simulation of the rotor plant driven by the computed tau(t), started in the state
    the solution gives at t = 0, with exactly ``required_order`` derivatives: the links follow
    the desired q to 1e-7 rad over 2 s; the rigid variant's torques miss by far more.  Robots with
    friction (iiwa14, panda, ur3e) get their torques at every time the integrator asks for: the
    tanh of the friction turns within the 0.5 ms of the interpolated torques' grid."""
    assert len(ROBOTS) == len(BUNDLED) + len(random_arms), "name the new robot in ROBOTS"
    robot = models.load(BUNDLED[which]) if which < len(BUNDLED) else random_arms[which - len(BUNDLED)]
    friction = bool(np.any(robot.model.motor_coulomb) or np.any(robot.model.joint_coulomb))
    elastic = simulate_tracking_error(robot, lambda qd: dynamics.inverse_dynamics(robot, qd), exact=friction)
    rigid = simulate_tracking_error(robot, lambda qd: dynamics.inverse_dynamics(robot, qd, rigid=True),
                                    rtol=1e-8)
    assert elastic <= 1e-7, (robot.name, elastic)
    assert rigid >= 1e3 * max(elastic, 1e-9), (robot.name, rigid, elastic)


PENDULUM_URDF = """<?xml version="1.0"?>
<robot name="pendulum">
  <link name="base"/>
  <link name="arm">
    <inertial><origin xyz="{l} 0 0"/><mass value="{m}"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="{Iyy}" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="5"/></joint>
</robot>
"""


def test_one_joint_closed_form(tmp_path):
    """Pendulum about y, centre of mass at distance l along x, gravity -z:
    u = J q'' - m g l cos q;  u'' = J q'''' + m g l (cos q q'^2 + sin q q'');
    theta = N (q + u/K);  tau = u/N + I N (q'' + u''/K)."""
    m, l, Iyy, g = 1.5, 0.3, 0.02, 9.81
    N, K, I = 120.0, 4000.0, 5e-5
    (tmp_path / "p.urdf").write_text(PENDULUM_URDF.format(l=l, m=m, Iyy=Iyy))
    (tmp_path / "p.yaml").write_text(
        f"description: p.urdf\ngravity: [0, 0, {-g}]\njoints:\n  - {{name: j, reduction: {N}, stiffness: {K}, "
        f"rotor_inertia: {I}, max_motor_torque: 1, max_motor_velocity: 500}}\n")
    robot = dynamics.ElasticRobot.from_file(tmp_path / "p.yaml")
    assert robot.required_order == 4
    qd = sinusoids(1, seed=5)(np.linspace(0, 3, 50), 4)
    q, q1, q2, q3, q4 = (qd[:, k, 0] for k in range(5))
    J = Iyy + m * l**2
    u = J * q2 - m * g * l * np.cos(q)
    u2 = J * q4 + m * g * l * (np.cos(q) * q1**2 + np.sin(q) * q2)
    u1 = J * q3 + m * g * l * np.sin(q) * q1
    res = dynamics.inverse_dynamics(robot, qd)
    np.testing.assert_allclose(res.u[:, 0], u, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(res.theta[:, 0], N * (q + u / K), rtol=1e-12)
    np.testing.assert_allclose(res.theta_dot[:, 0], N * (q1 + u1 / K), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(res.tau[:, 0], u / N + I * N * (q2 + u2 / K), rtol=1e-12, atol=1e-12)
    rigid = dynamics.inverse_dynamics(robot, qd, rigid=True)
    np.testing.assert_allclose(rigid.tau[:, 0], u / N + I * N * q2, rtol=1e-12, atol=1e-12)
    assert math.isclose(np.max(np.abs(res.tau - rigid.tau)), np.max(np.abs(I * N * u2 / K)), rel_tol=1e-9)


def test_tracking_needs_every_derivative_the_structure_asks_for(tmp_path):
    """The converse: one derivative fewer for theta_2 of the strongly coupled arm (its o_j
    lowered by one) and the simulated links leave the path by far more than 1e-7 rad."""
    robot = dynamics.ElasticRobot.from_file(heavy_rotor_arm(tmp_path))
    lowered = robot.joint_orders.copy()
    lowered[1] -= 1
    model = dataclasses.replace(robot.model, joint_orders=lowered)
    assert simulate_tracking_error(robot, lambda qd: dynamics.inverse_dynamics(model, qd)) > 1e-5
