"""planner.check_limits against independent dense evaluations of the inverse dynamics."""

from __future__ import annotations

import shutil


import numpy as np
import pytest
import yaml
from scipy.interpolate import make_interp_spline

import dynamics
import models
import planner

LIMITS = {"motor_torque": ("tau", "max_motor_torque"),
          "motor_velocity": ("theta_dot", "max_motor_velocity"),
          "spring_torque": ("u", "max_joint_torque"),
          "deflection": ("deflection", "max_deflection")}


class SineMotion:
    """q_j(t) = c_j + a_j sin(w_j t + p_j): analytic derivatives of any order."""

    def __init__(self, centre, amplitude, omega, duration, phase=0.0):
        self.c, self.a, self.w = (np.asarray(x, dtype=float) for x in (centre, amplitude, omega))
        self.p = np.broadcast_to(np.asarray(phase, dtype=float), self.c.shape)
        self.duration, self.num_joints = float(duration), self.c.size

    def derivatives(self, t, order):
        t = np.asarray(t, dtype=float)[:, None, None]
        k = np.arange(order + 1)[None, :, None]
        qd = self.a * self.w**k * np.sin(self.w * t + self.p + k * np.pi / 2)
        qd[:, 0] += self.c
        return qd


def dense(robot, motion, t, rigid=False):
    """Independent evaluation: {quantity: (T, N)} straight from dynamics.inverse_dynamics."""
    qd = motion.derivatives(t, 2 if rigid else robot.required_order)
    res = dynamics.inverse_dynamics(robot, qd, rigid=rigid)
    return {quantity: getattr(res, attribute) for quantity, (attribute, _) in LIMITS.items()}


def robot_with(tmp_path, name, joint, **changes):
    """A copy of bundled robot ``name`` with drivetrain entries of ``joint`` changed."""
    source = models.path(name).parent
    target = tmp_path / name
    shutil.copytree(source, target)
    data = yaml.safe_load((target / f"{name}.yaml").read_text())
    entry = next(j for j in data["joints"] if j["name"] == joint)
    entry.update(changes)
    (target / f"{name}.yaml").write_text(yaml.safe_dump(data))
    return dynamics.ElasticRobot.from_file(target / f"{name}.yaml")


@pytest.fixture(scope="module")
def arm3():
    return models.load("arm3")


def slow_motion(n):
    return SineMotion(np.full(n, 0.3), np.full(n, 0.8), 2.0 * np.linspace(1, 1.3, n), 2.0)


def test_feasible_motion_is_feasible(arm3):
    motion = slow_motion(3)
    report = planner.check_limits(arm3, motion)
    t = np.linspace(0, 1.2 * motion.duration, 12001)
    signals = dense(arm3, motion, t)
    for quantity, (_, attribute) in LIMITS.items():  # independently below every limit
        assert np.all(np.abs(signals[quantity]).max(axis=0) < getattr(arm3, attribute))
    assert report.feasible
    assert not any(c.violations for c in report.checks)
    assert {c.quantity for c in report.checks} == set(planner.limits.QUANTITIES)
    assert report.t[-1] == pytest.approx(1.2 * motion.duration)  # default tail of 20 %


def test_violation_at_the_right_joint_and_time(tmp_path, arm3):
    motion = slow_motion(3)
    t = np.linspace(0, 1.2 * motion.duration, 24001)  # 10 kHz
    tau = dense(arm3, motion, t)["motor_torque"][:, 1]
    limit = 0.8 * np.abs(tau).max()
    tight = robot_with(tmp_path, "arm3", "j2", max_motor_torque=float(limit))
    report = planner.check_limits(tight, motion)
    assert not report.feasible
    assert [(c.joint, c.quantity) for c in report.violated] == [("j2", "motor_torque")]
    check = report.check("j2", "motor_torque")
    k = np.abs(tau).argmax()
    assert check.time == pytest.approx(t[k], abs=2e-4)
    assert abs(check.peak) == pytest.approx(np.abs(tau).max(), rel=1e-3)
    assert check.limit == pytest.approx(limit)
    # intervals where the dense signal is over the limit
    over = np.abs(tau) > limit
    edges = np.flatnonzero(np.diff(over.astype(int)))
    expected = t[edges].reshape(-1, 2) if not over[0] else None
    assert expected is not None and len(check.violations) == len(expected)
    np.testing.assert_allclose(np.array(check.violations), expected, atol=2e-4)


@pytest.mark.parametrize("rate", [1000.0, 50.0])
def test_peak_refinement_matches_brute_force(arm3, rate):
    motion = SineMotion([0.2, 0.5, -0.3], [0.9, 0.7, 0.8], [5.0, 6.5, 7.0], 2.0, [0.0, 0.4, 1.0])
    report = planner.check_limits(arm3, motion, rate=rate)
    t = np.linspace(0, 1.2 * motion.duration, 24001)
    signals = dense(arm3, motion, t)
    errors = []
    for quantity in LIMITS:
        for j, joint in enumerate(arm3.joint_names):
            k = np.abs(signals[quantity][:, j]).argmax()
            fine_t = np.clip(t[k] + np.linspace(-2e-3, 2e-3, 401), 0, t[-1])  # 100 kHz
            brute = np.abs(dense(arm3, motion, fine_t)[quantity][:, j]).max()
            errors.append(abs(abs(report.check(joint, quantity).peak) / brute - 1))
    assert max(errors) < 1e-3
    # a rate below 1 kHz (e.g. an export rate) does not coarsen the check grid
    assert np.diff(report.t).max() <= 1e-3 * (1 + 1e-9)
    assert report.rate == max(rate, 1000.0)
    assert any("1000 Hz" in note for note in report.notes) == (rate < 1000)


class SplineMotion:
    """q through samples by a degree-(K+1) interpolating spline, as planner.io interpolates
    sampled files: q^(K), and so the motor torque, is continuous but has a kink at every
    sample; the trajectory declares no breakpoints, so the kinks fall between grid points."""

    default_tail = 0.0

    def __init__(self, t, q, degree):
        self.spline = make_interp_spline(t, q, k=degree, axis=0)
        self.duration, self.num_joints = float(t[-1]), q.shape[1]

    def derivatives(self, t, order):
        t = np.asarray(t, dtype=float)
        return np.stack([self.spline(t, nu=k) for k in range(order + 1)], axis=1)


def kinked_motion(robot):
    t = np.arange(0.0, 0.5 + 1e-12, 1e-4)  # 10 kHz samples; a 0.4 ms bump between grid points
    bump = 2e-6 * np.exp(-0.5 * ((t - 0.25045) / 4e-4) ** 2)
    q = np.column_stack([0.3 + 0.8 * np.sin(2 * t) + bump, 0.3 + 0.8 * np.sin(2.6 * t)])
    return SplineMotion(t, q, robot.required_order + 1)


@pytest.mark.slow
def test_peak_at_kinks_is_an_evaluated_value(tmp_path):
    planar2 = models.load("planar2")
    motion = kinked_motion(planar2)
    t = np.linspace(0.0, motion.duration, 50001)  # brute force, 100 kHz
    brute = dense(planar2, motion, t)
    report = planner.check_limits(planar2, motion)
    coarse = planner.check_limits(planar2, motion, refine=False)
    for quantity in ("motor_torque", "motor_velocity"):
        for j, joint in enumerate(planar2.joint_names):
            check = report.check(joint, quantity)
            peak = np.abs(brute[quantity][:, j]).max()
            # never above what the dynamics gives at the reported time, and the true peak
            at_time = dense(planar2, motion, np.array([check.time]))[quantity][0, j]
            assert check.peak == pytest.approx(at_time, rel=1e-9)
            assert abs(check.peak) == pytest.approx(peak, rel=1e-3)
            assert abs(check.peak) >= peak * (1 - 1e-6)
    # the bump is narrower than the 1 ms grid: without refinement its peak is missed
    j1 = np.abs(brute["motor_torque"][:, 0]).max()
    assert abs(coarse.check("j1", "motor_torque").peak) < 0.9 * j1
    # a limit 2 % above the true peak is kept, 2 % below it is violated
    loose = robot_with(tmp_path / "loose", "planar2", "j1", max_motor_torque=float(1.02 * j1))
    assert planner.check_limits(loose, motion).check("j1", "motor_torque").feasible
    tight = robot_with(tmp_path / "tight", "planar2", "j1", max_motor_torque=float(0.98 * j1))
    assert not planner.check_limits(tight, motion).check("j1", "motor_torque").feasible


def brute_force_peaks(robot, motion, quantity):
    """max |x| over a 100 kHz grid and both one-sided limits at every breakpoint."""
    t = np.linspace(0, 1.2 * motion.duration, int(1.2 * motion.duration * 1e5) + 1)
    peaks = np.abs(dense(robot, motion, t)[quantity]).max(axis=0)
    for side in ("left", "right"):
        qd = motion.derivatives(motion.breakpoints, robot.required_order, side=side)
        res = dynamics.inverse_dynamics(robot, qd)
        peaks = np.maximum(peaks, np.abs(getattr(res, LIMITS[quantity][0])).max(axis=0))
    return peaks


@pytest.mark.slow
@pytest.mark.parametrize("extra_smoothness", [1, 0])
def test_features_shorter_than_the_grid_step_are_found(extra_smoothness):
    planar2 = models.load("planar2")
    # smoothing boxes of 0.67 ms: the motor torque has features narrower than 1 ms; with
    # smoothness = required_order its K-th derivative, and so the motor torque, jumps
    motion = planner.ruckig_trajectory([0.0, 0.0], [0.5, 1.0], 2.0, 20.0, 400.0, smoothing_time=0.002,
                                       smoothness=planar2.required_order + extra_smoothness)
    report = planner.check_limits(planar2, motion)
    peaks = [abs(report.check(j, "motor_torque").peak) for j in planar2.joint_names]
    np.testing.assert_allclose(peaks, brute_force_peaks(planar2, motion, "motor_torque"), rtol=1e-3)
    assert bool(report.notes) == (extra_smoothness == 0)  # the jumps are pointed out


def test_rigid_peaks_beside_elastic(arm3):
    motion = SineMotion([0.2, 0.5, -0.3], [0.9, 0.7, 0.8], [5.0, 6.5, 7.0], 2.0)
    report = planner.check_limits(arm3, motion)
    t = np.linspace(0, 1.2 * motion.duration, 24001)
    rigid, elastic = dense(arm3, motion, t, rigid=True), dense(arm3, motion, t)
    for j, joint in enumerate(arm3.joint_names):
        check = report.check(joint, "motor_torque")
        assert abs(check.rigid_peak) == pytest.approx(np.abs(rigid["motor_torque"][:, j]).max(), rel=1e-3)
        assert abs(check.peak) == pytest.approx(np.abs(elastic["motor_torque"][:, j]).max(), rel=1e-3)
        # rigid: theta = N q, so the motor velocity peaks at N a w (a full period is checked)
        velocity = report.check(joint, "motor_velocity").rigid_peak
        assert abs(velocity) == pytest.approx(arm3.reduction[j] * motion.a[j] * motion.w[j], rel=1e-6)
        deflection = report.check(joint, "deflection")
        assert abs(deflection.peak) == pytest.approx(np.abs(elastic["deflection"][:, j]).max(), rel=1e-3)


def test_margin_scales_the_limits(arm3):
    motion = slow_motion(3)
    t = np.linspace(0, 1.2 * motion.duration, 12001)
    signals = dense(arm3, motion, t)
    worst = max(float((np.abs(signals[q]).max(axis=0) / getattr(arm3, a)).max())
                for q, (_, a) in LIMITS.items())
    assert planner.check_limits(arm3, motion, margin=1 - worst - 0.02).feasible
    tight = planner.check_limits(arm3, motion, margin=1 - worst + 0.02)
    assert not tight.feasible
    assert all(c.quantity != "position" for c in tight.violated)
    assert tight.worst.margin_percent == pytest.approx(100 * (1 - worst), abs=0.05)


def test_joint_position_limits(arm3):
    # j2 range is [-2, 2] rad: q2 = 1.5 + 0.8 sin(2t) leaves it while sin(2t) > 0.625
    motion = SineMotion([0.0, 1.5, 0.0], [0.3, 0.8, 0.3], [2.0, 2.0, 2.0], 2.0)
    report = planner.check_limits(arm3, motion, tail=0.0)
    assert arm3.joint_upper[1] == pytest.approx(2.0)
    check = report.check("j2", "position")
    assert [(c.joint, c.quantity) for c in report.violated if c.quantity == "position"] == [("j2", "position")]
    a = np.arcsin(0.625)
    np.testing.assert_allclose(check.violations, [[a / 2, (np.pi - a) / 2]], atol=1e-5)
    assert check.peak == pytest.approx(2.3, abs=1e-6)
    assert check.time == pytest.approx(np.pi / 4, abs=1e-4)
    assert check.limit == 2.0
    assert check.margin_percent == pytest.approx(-15.0, abs=1e-3)


def test_only_limits_the_yaml_gives_are_checked():
    planar2 = models.load("planar2")  # no max_joint_torque / max_deflection
    report = planner.check_limits(planar2, slow_motion(2))
    assert {c.quantity for c in report.checks} == {"motor_torque", "motor_velocity", "position"}
    assert len(report.checks) == 3 * planar2.num_joints


@pytest.mark.parametrize("kwargs, message", [
    ({"margin": 1.5}, r"margin must be a fraction in \[0, 1\).*1\.5"),
    ({"margin": -0.1}, "margin must be a fraction"),
    ({"margin": float("nan")}, "margin must be a fraction"),
    ({"margin": "0.1"}, "margin must be a number, got '0.1'"),
    ({"rate": 0}, r"rate must be a positive finite number \[Hz\], got 0"),
    ({"rate": -5.0}, "rate must be a positive"),
    ({"rate": float("nan")}, "rate must be a positive"),
    ({"rate": float("inf")}, "rate must be a positive"),
    ({"rate": "1000"}, "rate must be a number"),
    ({"rate": 1e9}, r"rate=1e\+09 Hz .* more than the 2,000,000 allowed: use a lower rate"),
    ({"tail": float("nan")}, r"tail must be a finite number >= 0 \[s\], got nan"),
    ({"tail": -1.0}, r"tail must be a finite number >= 0 \[s\], got -1.0"),
    ({"tail": "1"}, "tail must be a number"),
])
def test_bad_options(arm3, deadline, kwargs, message):
    with pytest.raises(ValueError, match=message):
        planner.check_limits(arm3, slow_motion(3), **kwargs)


def test_bad_robot_or_trajectory(arm3, deadline):
    with pytest.raises(ValueError, match="joints"):
        planner.check_limits(arm3, slow_motion(2))
    with pytest.raises(ValueError, match="robot must be an ElasticRobot"):
        planner.check_limits(None, slow_motion(3))
    with pytest.raises(ValueError, match="trajectory must have duration"):
        planner.check_limits(arm3, "motion.csv")
    with pytest.raises(ValueError, match=r"derivatives up to order 3 only.*order 6"):
        planner.check_limits(arm3, planner.filtered_step([0, 0, 0], [1, 1, 1], order=3, duration=2.0))
    long = slow_motion(3)
    long.duration = 2500.0  # 3000 s with the tail: 3e6 samples even at 1 kHz
    with pytest.raises(ValueError, match="more than the 2,000,000 allowed"):
        planner.check_limits(arm3, long)


def test_chunked_evaluation_joins_exactly(arm3, monkeypatch):
    motion = SineMotion([0.2, 0.5, -0.3], [0.9, 0.7, 0.8], [5.0, 6.5, 7.0], 0.5)
    monkeypatch.setattr(planner.limits.evaluation, "CHUNK", 97)  # the 601-sample grid in 7 chunks
    report = planner.check_limits(arm3, motion)
    expected = dense(arm3, motion, report.t)
    for quantity, (attribute, _) in LIMITS.items():
        np.testing.assert_allclose(getattr(report.elastic, attribute), expected[quantity],
                                   rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(report.rigid.tau, dense(arm3, motion, report.t, rigid=True)["motor_torque"],
                               rtol=1e-12, atol=1e-12)
