"""The drive terms beyond the seed paper (``dynamics/drives.py``): motor friction at the motor
shaft, hardening springs u = K d + K3 d^3, smooth link-side Coulomb friction.

Against independent references: closed forms (the force law, a one-joint pendulum with every
term), the Taylor series of tanh from exponentials and of the spring's inverse by substitution,
Drake's inverse dynamics of the rotor plant at random states, the untruncated computation, and
the forward simulation of the rotor plant (whose forces come from ``drives.drive_forces``)
driven by the computed motor torques: on lbr2, iiwa14 and a random arm, with realistic and with
soft heavy drives, every term on at once and each alone, the links follow to <= 1e-9 rad over
2 s, and torques computed without the term miss by far more.  The terms are sized from the
frictionless solution of the same motion, so each is large: the cubic term equals the linear
one at the largest deflection (slope 4 K there), the motor friction is 10 % (Coulomb) + 5 %
(viscous) of the largest motor torque, the link-side friction 5 % of the largest spring torque.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

import dynamics
import models
from dynamics import drives, taylor, verification
from dynamics.verification import rel_err, rotor_plant_errors, simulate_tracking_error, sinusoids

TERMS = ("stiffness_cubic", "motor_friction", "joint_friction")
OUTPUTS = ("tau", "theta", "theta_dot", "theta_ddot", "u", "deflection", "motor_friction")


def robot_with(path: Path, directory: Path, name: str, entries: dict | None = None,
               gravity=None) -> dynamics.ElasticRobot:
    """A copy of the robot YAML ``path`` with ``entries`` {joint: {key: value}} added to its joint
    entries (and ``gravity``), written into ``directory`` as ``name``.yaml."""
    data = yaml.safe_load(path.read_text())
    data["description"] = str((path.parent / data["description"]).resolve())
    entries = dict(entries or {})
    for joint in data["joints"]:
        joint.update(entries.pop(joint["name"], {}))
    assert not entries, f"no such joints: {sorted(entries)}"
    if gravity is not None:
        data["gravity"] = list(gravity)
    out = directory / f"{name}.yaml"
    out.write_text(yaml.safe_dump(data))
    return dynamics.ElasticRobot.from_file(out)


def sized_terms(robot: dynamics.ElasticRobot, qd: np.ndarray, which=TERMS) -> dict:
    """{joint: entries} of the terms ``which``, sized from the frictionless solution of ``qd``."""
    res = dynamics.inverse_dynamics(robot, qd)
    d, u, tau, w = (np.abs(x).max(axis=0) for x in (res.deflection, res.u, res.tau, res.theta_dot))
    out = {}
    for j, name in enumerate(robot.joint_names):
        entry = {}
        if "stiffness_cubic" in which:
            entry["stiffness_cubic"] = float(robot.stiffness[j] / d[j] ** 2)
        if "motor_friction" in which:
            entry["motor_friction"] = {"viscous": float(0.05 * tau[j] / w[j]), "coulomb": float(0.1 * tau[j]),
                                       "stribeck_velocity": 0.5}
        if "joint_friction" in which:
            entry["joint_friction"] = {"coulomb": float(0.05 * u[j]), "stribeck_velocity": 0.2}
        out[name] = entry
    return out


# --- the force law and the Taylor arithmetic -------------------------------------------------


def test_drive_forces_is_the_stated_law(tmp_path):
    robot = robot_with(models.path("planar2"), tmp_path, "p2", {
        "j1": {"stiffness_cubic": 3.0e6, "motor_friction": {"viscous": 2e-4, "coulomb": 0.03,
                                                                  "stribeck_velocity": 0.4},
                     "joint_friction": {"coulomb": 1.5, "stribeck_velocity": 0.1}},
        "j2": {"motor_friction": {"viscous": 1e-4}}})
    rng = np.random.default_rng(1)
    q, qdot, theta_dot, tau = (rng.normal(size=2) for _ in range(4))
    theta = robot.reduction * (q + rng.normal(size=2) * 1e-3)
    on_q, on_theta = drives.drive_forces(robot, q, theta, qdot, theta_dot, tau)
    K, N = robot.stiffness, robot.reduction
    d = theta / N - q
    u = K * d + np.array([3.0e6, 0.0]) * d**3
    np.testing.assert_allclose(on_q, u - np.array([1.5 * math.tanh(qdot[0] / 0.1), 0.0]), rtol=1e-12)
    friction = np.array([2e-4 * theta_dot[0] + 0.03 * math.tanh(theta_dot[0] / 0.4), 1e-4 * theta_dot[1]])
    np.testing.assert_allclose(on_theta, tau - u / N - friction, rtol=1e-12)


def test_taylor_tanh_equals_the_ratio_of_exponentials():
    """tanh x = (e^2x - 1) / (e^2x + 1), the exponential from taylor.expi, the quotient by
    series division: an independent route, saturated arguments included."""
    rng = np.random.default_rng(0)
    x = 0.7 * rng.normal(size=(12, 6))
    x[0] = [-25.0, -4.0, -0.3, 0.0, 0.5, 20.0]
    e = taylor.expi(-2j * x).real
    num, den = e.copy(), e.copy()
    num[0] -= 1.0
    den[0] += 1.0
    ratio = np.zeros_like(num)
    for n in range(len(x)):
        ratio[n] = (num[n] - np.einsum("k...,k...->...", ratio[:n], den[n:0:-1])) / den[0]
    assert np.max(np.abs(taylor.tanh(x) - ratio)) <= 1e-14


@pytest.mark.parametrize("a, b", [(2.0, 5.0), (1.2e4, 3.0e10), (0.2, 1e-3), (1.0, 1e-9)])
def test_cubic_inverse_solves_the_characteristic(a, b):
    """a x + b x^3 = u coefficient by coefficient (Cauchy products), residual at rounding of the
    terms; the root itself within NEWTON_STEPS from the worst start."""
    rng = np.random.default_rng(3)
    u = rng.normal(size=(12, 7)) * np.abs(rng.normal(size=7)) * 50
    u[0, 0] = 0.0
    x = taylor.cubic_inverse(u, a, b)
    cube = taylor.mul(taylor.mul(x, x), x)
    scale = np.abs(a * x) + np.abs(b * cube) + np.abs(u)
    assert np.all(np.abs(a * x + b * cube - u) <= 1e-14 * scale + 1e-300)
    np.testing.assert_array_equal(taylor.cubic_inverse(u, a, 0.0), u / a)


def test_cubic_root_converges_from_every_start():
    """NEWTON_STEPS reach the root to rounding for every ratio of the two terms: 30 steps more
    move it by at most 2 ulp, and the residual is rounding."""
    b = np.logspace(-14, 14, 100_001)
    x = taylor.cubic_root(np.ones_like(b), 1.0, b)
    more = x.copy()
    for _ in range(30):
        more = more - (more + b * more**3 - 1.0) / (1.0 + 3.0 * b * more**2)
    assert np.max(np.abs(x - more) / x) <= 4.5e-16
    assert np.max(np.abs(x + b * x**3 - 1.0)) <= 1e-15


# --- the inverse dynamics with the terms -----------------------------------------------------


def test_one_joint_closed_form_with_every_term(tmp_path):
    """Pendulum about y (test_dynamics.PENDULUM_URDF): u = J q'' - m g l cos q + d q' +
    C' tanh(q'/v'); d from K d + K3 d^3 = u, d' = u' / k, d'' = (u'' - 6 K3 d d'^2) / k with
    k = K + 3 K3 d^2; theta = N (q + d); tau = u/N + I theta'' + b theta' + C tanh(theta'/v)."""
    from tests.dynamics.test_dynamics import PENDULUM_URDF

    m, l, Iyy, g = 1.5, 0.3, 0.02, 9.81
    N, K, I, K3 = 120.0, 4000.0, 5e-5, 2.0e9
    damping, Cj, vj, b, C, v = 0.7, 0.4, 0.05, 3e-4, 0.02, 0.5
    (tmp_path / "p.urdf").write_text(PENDULUM_URDF.format(l=l, m=m, Iyy=Iyy))
    (tmp_path / "p.yaml").write_text(yaml.safe_dump({"description": "p.urdf", "gravity": [0, 0, -g], "joints": [{
        "name": "j", "reduction": N, "stiffness": K, "rotor_inertia": I, "max_motor_torque": 1,
        "max_motor_velocity": 500, "damping": damping, "stiffness_cubic": K3,
        "motor_friction": {"viscous": b, "coulomb": C, "stribeck_velocity": v},
        "joint_friction": {"coulomb": Cj, "stribeck_velocity": vj}}]}))
    robot = dynamics.ElasticRobot.from_file(tmp_path / "p.yaml")
    assert robot.required_order == 4
    qd = sinusoids(1, seed=5)(np.linspace(0, 3, 50), 4)
    q, q1, q2, q3, q4 = (qd[:, k, 0] for k in range(5))
    J = Iyy + m * l**2
    s = 1.0 / np.cosh(q1 / vj) ** 2  # tanh' = 1 - tanh^2
    f = Cj * np.tanh(q1 / vj)
    f1 = Cj * s * q2 / vj
    f2 = Cj * (s * q3 / vj - 2 * np.tanh(q1 / vj) * s * (q2 / vj) ** 2)
    u = J * q2 - m * g * l * np.cos(q) + damping * q1 + f
    u1 = J * q3 + m * g * l * np.sin(q) * q1 + damping * q2 + f1
    u2 = J * q4 + m * g * l * (np.cos(q) * q1**2 + np.sin(q) * q2) + damping * q3 + f2
    d = np.array([np.roots([K3, 0.0, K, -x]).real[np.abs(np.roots([K3, 0.0, K, -x]).imag) < 1e-9][0] for x in u])
    k = K + 3 * K3 * d**2
    d1 = u1 / k
    d2 = (u2 - 6 * K3 * d * d1**2) / k
    theta, theta1, theta2 = N * (q + d), N * (q1 + d1), N * (q2 + d2)
    tau = u / N + I * theta2 + b * theta1 + C * np.tanh(theta1 / v)
    for implementation in ("compiled", "numpy"):
        res = dynamics.inverse_dynamics(robot, qd, implementation=implementation)
        np.testing.assert_allclose(res.u[:, 0], u, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(res.deflection[:, 0], -d, rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(res.theta[:, 0], theta, rtol=1e-12)
        np.testing.assert_allclose(res.theta_dot[:, 0], theta1, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(res.tau[:, 0], tau, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(res.motor_friction[:, 0], b * theta1 + C * np.tanh(theta1 / v), rtol=1e-10)
    assert np.max(np.abs(K3 * d**3)) > 0.3 * np.max(np.abs(u))  # the cubic term is not small


ARMS = ("lbr2", "iiwa14", "random")


def arm_path(name: str, directory: Path) -> Path:
    return models.random_arm(5, 31, directory, axes="general") if name == "random" else models.path(name)


@pytest.fixture(scope="module")
def cases(tmp_path_factory):
    """(arm, drives) -> (robot without the terms, its motion qd(t, K)): realistic drives on the
    default sinusoids with gravity; soft heavy drives (``verification.SOFT_DRIVE``) on slow
    sinusoids (0.3-0.8 rad/s) without gravity -- with K = 0.2 Nm/rad against a gravity
    stiffness m g l of tens of Nm/rad the open-loop links are unstable and amplify any
    integration error exponentially, which no simulation to 1e-9 rad survives."""
    directory = tmp_path_factory.mktemp("drive_terms")
    out = {}
    for arm in ARMS:
        path = arm_path(arm, directory)
        out[(arm, "realistic")] = (dynamics.ElasticRobot.from_file(path),
                                   sinusoids(len(yaml.safe_load(path.read_text())["joints"]), seed=7))
        soft = verification.soft_drives(path, directory)
        out[(arm, "soft")] = (robot_with(soft.source, directory, f"soft_{arm}_g0", gravity=(0, 0, 0)),
                              sinusoids(soft.num_joints, seed=7, frequencies=(0.3, 0.8)))
    return out, directory


def with_terms(cases, arm: str, drive: str, which=TERMS) -> tuple:
    out, directory = cases
    robot, motion = out[(arm, drive)]
    qd = motion(np.linspace(0.0, 2.0, 401), robot.required_order)
    name = f"{arm}_{drive}_{'_'.join(which)}"
    return robot_with(robot.source, directory, name, sized_terms(robot, qd, which)), robot, motion


@pytest.mark.parametrize("arm", ARMS)
@pytest.mark.parametrize("drive", ["realistic", "soft"])
def test_rotor_plant_balance_with_every_term(cases, arm, drive):
    """At random states the solution satisfies the rotor plant's equations of motion with the
    forces of drives.py (1e-10), and u is the spring characteristic of its deflection."""
    robot, _, _ = with_terms(cases, arm, drive)
    qd = verification.random_states(robot, robot.required_order, 5, seed=4)
    for implementation in ("compiled", "numpy"):
        res = dynamics.inverse_dynamics(robot, qd, implementation=implementation)
        assert max(rotor_plant_errors(robot, qd, res)) <= 1e-10
        np.testing.assert_allclose(res.u, drives.spring_torque(robot.model, -res.deflection), rtol=1e-12,
                                   atol=1e-12 * np.abs(res.u).max())
        np.testing.assert_allclose(res.motor_friction, drives.motor_friction(robot.model, res.theta_dot), rtol=1e-13)


@pytest.mark.parametrize("arm", ARMS)
def test_required_order_equals_the_full_order_with_every_term(cases, arm):
    """Soft heavy drives, every term on: the solution from exactly required_order derivatives
    equals the untruncated one (every joint to 2N) to 1e-12 relative, per output column."""
    robot, _, motion = with_terms(cases, arm, "soft")
    n = robot.num_joints
    qd = motion(np.linspace(0.0, 2.0, 133), 2 * n + 2)
    for implementation in ("compiled", "numpy"):
        exact = dynamics.inverse_dynamics(robot, qd[:, : robot.required_order + 1], implementation=implementation)
        full = dynamics.inverse_dynamics(robot, qd, joint_orders=np.full(n, 2 * n), implementation=implementation)
        for name in OUTPUTS:
            a, b = getattr(exact, name), getattr(full, name)
            scale = np.max(np.abs(b), axis=0)
            assert np.all(np.max(np.abs(a - b), axis=0) <= 1e-12 * scale), (arm, name)


@pytest.mark.slow
@pytest.mark.parametrize("which", [TERMS] + [(t,) for t in TERMS], ids=["all"] + list(TERMS))
@pytest.mark.parametrize("drive", ["realistic", "soft"])
@pytest.mark.parametrize("arm", ARMS)
def test_the_terms_make_the_simulated_robot_follow(cases, arm, drive, which):
    """The rotor plant with the terms (drives.drive_forces), driven by the motor torques
    computed with them (at each time the integrator asks for), follows the desired motion to
    1e-9 rad over 2 s; from the same start, the torques computed without the terms miss it by
    > 1e-7 rad within 0.1 s (later they drive it far off, where a hardening spring stops the
    integrator)."""
    robot, plain, motion = with_terms(cases, arm, drive, which)
    error = simulate_tracking_error(robot, lambda qd: dynamics.inverse_dynamics(robot, qd), motion=motion, exact=True)
    assert error <= 1e-9, (arm, drive, which, error)

    def without_terms(qd):  # the right start (theta, theta_dot at t = 0), the torques without the terms
        return dataclasses.replace(dynamics.inverse_dynamics(robot, qd), tau=dynamics.inverse_dynamics(plain, qd).tau)

    ignored = simulate_tracking_error(robot, without_terms, motion=motion, duration=0.1, rtol=1e-8)
    assert ignored > 1e-7, (arm, drive, which, ignored)


@pytest.mark.slow
def test_one_derivative_fewer_is_not_enough_with_every_term(tmp_path):
    """The orders are not lowered by the terms: with every term on, the strongly coupled arm of
    test_dynamics with one derivative fewer for theta_2 leaves the path by > 1e-6 rad."""
    from tests.dynamics.test_dynamics import heavy_rotor_arm

    plain = dynamics.ElasticRobot.from_file(heavy_rotor_arm(tmp_path))
    motion = sinusoids(plain.num_joints, seed=plain.num_joints)
    robot = robot_with(plain.source, tmp_path, "heavy_terms",
                       sized_terms(plain, motion(np.linspace(0, 2, 401), plain.required_order)))
    exact = simulate_tracking_error(robot, lambda qd: dynamics.inverse_dynamics(robot, qd), exact=True)
    lowered = robot.joint_orders.copy()
    lowered[1] -= 1
    model = dataclasses.replace(robot.model, joint_orders=lowered)
    fewer = simulate_tracking_error(robot, lambda qd: dynamics.inverse_dynamics(model, qd), exact=True)
    assert exact <= 1e-9 and fewer > 1e-6, (exact, fewer)


# --- the robot YAML --------------------------------------------------------------------------


def test_the_yaml_keys_reach_the_model(tmp_path):
    robot = robot_with(models.path("planar2"), tmp_path, "p2", {
        "j1": {"stiffness_cubic": 1e6, "motor_friction": {"viscous": 1e-4, "coulomb": 0.02,
                                                                "stribeck_velocity": 0.5}},
        "j2": {"joint_friction": {"coulomb": 0.5, "stribeck_velocity": 0.1}}})
    m = robot.model
    assert m.stiffness_cubic.tolist() == [1e6, 0.0] and m.motor_viscous.tolist() == [1e-4, 0.0]
    assert m.motor_coulomb.tolist() == [0.02, 0.0] and m.motor_stribeck.tolist() == [0.5, 1.0]
    assert m.joint_coulomb.tolist() == [0.0, 0.5] and m.joint_stribeck.tolist() == [1.0, 0.1]
    assert robot.required_order == models.load("planar2").required_order
    notes = " | ".join(robot.notes)
    assert "hardening springs" in notes and "motor friction" in notes and "link-side friction" in notes
    assert robot.with_payload(1.0).model.motor_coulomb.tolist() == [0.02, 0.0]  # rebuilt alike


@pytest.mark.parametrize("entry, message", [
    ({"motor_friction": {"coulomb": 0.02}},
     r"joint 1 'j1': 'motor_friction' gives coulomb 0.02 Nm without 'stribeck_velocity' \[rad/s\]: "
     r"the Coulomb term is coulomb \* tanh\(theta_dot / stribeck_velocity\), smooth"),
    ({"joint_friction": {"coulomb": 1.0}}, r"'joint_friction' gives coulomb 1 Nm without 'stribeck_velocity'.*qdot"),
    ({"motor_friction": {"viscous": -1e-4}}, r"'motor_friction.viscous' must be a number >= 0, got -0.0001"),
    ({"motor_friction": {"coulomb": 0.1, "stribeck_velocity": 0}}, r"'motor_friction.stribeck_velocity' must be "
                                                                   r"a positive number, got 0"),
    ({"motor_friction": {"static": 0.1}}, r"'motor_friction' has unknown key\(s\) \['static'\]; expected viscous, "
                                          r"coulomb, stribeck_velocity"),
    ({"motor_friction": 0.02}, r"'motor_friction' must be a mapping with keys viscous, coulomb, stribeck_velocity"),
    ({"stiffness_cubic": -5.0}, r"'stiffness_cubic' must be a number in \[0, 1e\+18\] \[Nm/rad\^3\].*got -5.0"),
    ({"stiffness_cubic": "stiff"}, r"'stiffness_cubic' must be a number in .*got 'stiff'"),
])
def test_bad_drive_terms_are_refused(tmp_path, entry, message):
    with pytest.raises(dynamics.InputError, match=message):
        robot_with(models.path("planar2"), tmp_path, "bad", {"j1": entry})


def test_catalogue_spring_fits_the_segments():
    """Three equal slopes are a linear spring (in series with the sensor: K1 Ks / (K1 + Ks)),
    fitted exactly; the CSF/CSG size-32 segments (iiwa14.yaml) harden, and the fit's spring gives
    the catalogue's torque at its own wind-up of T1, T2 and the largest torque within max_error."""
    linear = drives.catalogue_spring(10.0, 30.0, 2e4, 2e4, 2e4, 100.0, sensor_stiffness=2e4)
    assert linear.stiffness == pytest.approx(1e4, rel=1e-9) and linear.max_error <= 1e-9
    assert linear.stiffness_cubic * 0.01**2 <= 1e-9 * linear.stiffness
    T1, T2, K1, K2, K3 = 29.0, 108.0, 5.4e4, 8.8e4, 1.1e5
    fit = drives.catalogue_spring(T1, T2, K1, K2, K3, 320.0, sensor_stiffness=K1)
    assert fit.stiffness_cubic > 0 and fit.max_error <= 0.02 * 320  # measured 5.1 Nm
    for T in (T1, T2, 320.0):
        wind_up = min(T, T1) / K1 + min(max(T - T1, 0), T2 - T1) / K2 + max(T - T2, 0) / K3 + T / K1
        assert abs(fit.stiffness * wind_up + fit.stiffness_cubic * wind_up**3 - T) <= fit.max_error + 1e-9
