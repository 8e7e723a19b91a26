"""What a user expects of any toolkit: a version (``--version``, ``__version__``), short reprs
that say what an object is, and errors that list the valid names."""

from __future__ import annotations

import importlib.metadata
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import dynamics
import models
import planner
from dynamics import _version
from dynamics.errors import InputError, UnknownNameError
from planner.cli import main
from planner.limits import admissible_ranges
from planner.limits.check import AtRest
from planner.samples.sampled import SampledTrajectory
from planner.trajectories.scaling import TimeScaled

ROOT = Path(__file__).resolve().parent.parent
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]


def test_one_version_everywhere(capsys):
    assert dynamics.__version__ == planner.__version__ == PYPROJECT == _version.FALLBACK
    assert importlib.metadata.version("elastic-motion") == PYPROJECT  # the installed metadata
    assert "__version__" in dir(planner) and "__version__" in dir(dynamics)
    assert main(["--version"]) == 0
    assert capsys.readouterr().out == f"limit-check {PYPROJECT}\n"


def test_version_without_installed_metadata(monkeypatch):
    def missing(name):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "version", missing)
    assert planner.__version__ == dynamics.__version__ == _version.FALLBACK


@pytest.mark.slow
def test_installed_command_prints_the_version():
    command = Path(sys.executable).parent / "limit-check"
    out = subprocess.run([command, "--version"], capture_output=True, text=True, timeout=60)
    assert (out.returncode, out.stdout, out.stderr) == (0, f"limit-check {PYPROJECT}\n", "")


# ---------------------------------------------------------------------------------------
# reprs


@pytest.fixture(scope="module")
def planar2():
    return models.load("planar2")


@pytest.fixture(scope="module")
def plan(planar2):
    return planner.plan(planar2, goal=[1.0, 1.0], margin=0.1)


def short(obj, *facts):
    text = repr(obj)
    assert "\n" not in text and len(text) < 200 and " at 0x" not in text, text
    for fact in facts:
        assert fact in text, (fact, text)
    return text


def test_reprs_of_robots_and_results(planar2, plan):
    short(planar2, "ElasticRobot('planar2'", "2 joints [j1, j2]", "required_order=6")
    short(planar2.with_payload(1.5), "payload 1.5 kg")
    short(planar2.model, "ChainModel(2 joints, required_order=6)")
    short(plan.report.elastic, "InverseDynamicsResult(elastic", f"{len(plan.report.t)} samples x 2 joints")
    report, worst = plan.report, plan.report.worst
    short(report, "LimitReport('planar2', feasible", f"worst {worst.joint} motor velocity "
          f"{worst.margin_percent:.1f} % headroom", "2 joints x 3 quantities",
          f"{len(report.t)} samples", f"{plan.duration:.4g} s", "elastic + rigid")
    check = report.check("j1", "motor_torque")
    short(check, "LimitCheck(j1 motor_torque", f"peak {check.peak:.4g} Nm", f"{check.margin_percent:.1f} % headroom",
          "feasible")
    short(plan, f"Plan({plan.method!r}", f"{plan.duration:.4g} s", f"{plan.evaluations} evaluations", "feasible",
          f"binding {worst.joint} motor velocity", *(repr(a) for a in plan.alternatives))
    short(plan.request, "PlanRequest('planar2', filtered_step | ruckig | toppra", "[0, 0] -> [1, 1] rad",
          "margin 0.1")
    short(plan.alternatives[0], plan.alternatives[0].method, " s")
    c = plan.history[0]
    short(c, f"{c.duration:.4g} s", "infeasible" if not c.feasible else "feasible", c.worst)
    ranges = admissible_ranges(planar2, 0.1)
    short(ranges[0], "AdmissibleRange(motor_torque, 2 joints (2 limited), limits 0.3..0.5 Nm, allowed 90 %)")
    short(ranges[2], "AdmissibleRange(spring_torque, 2 joints (0 limited), no limits")
    short(ranges[4], "ranges within [-2.8, 2.8] rad, allowed 100 %")


def test_a_violated_report_says_so(planar2):
    step = planner.filtered_step([0, 0], [1, 1], order=16, duration=0.8)
    report = planner.check_limits(planar2, step, rigid=False)
    worst = report.worst
    short(report, f"VIOLATED ({len(report.violated)} of 6 checks)",
          f"at {100 - worst.margin_percent:.1f} % of its limit", "2 joints x 3 quantities", "elastic)")
    c = report.violated[0]
    short(c, f"limit {c.limit:.4g}, {100 - c.margin_percent:.1f} % of it, VIOLATED in {len(c.violations)} interval(s)")


def test_reprs_of_trajectories(planar2, tmp_path):
    step = planner.filtered_step([0.0] * 7, [2.0] * 7, order=16, duration=2.5)
    short(step, "FilteredStep(7 joints, 0 -> 2 rad, 2.5 s, C^15, bandwidth")
    short(planner.filtered_step([0, 0.5, 1, 1.5, 2], [1] * 5, duration=1.0),
          "FilteredStep(5 joints, [0, 0.5, 1, 1.5, ...] -> 1 rad, 1 s, C^15")
    fast = planner.ruckig_trajectory(np.zeros(7), np.full(7, 2.0), max_velocity=3.0, max_acceleration=10.0,
                                     max_jerk=50.0, smoothness=10)
    short(fast, "RuckigTrajectory(7 joints, 0 -> 2 rad", f"{fast.duration:.4g} s", "C^9",
          f"Ruckig {fast.profile_duration:.4g} s + {fast.smoothing_time:.3g} s smoothing (7 boxes)")
    short(fast.profile, "PiecewiseTrajectory(7 joints", "C^2", "pieces")
    short(fast.position, f"PolynomialPieces({fast.position.num_pieces} pieces on [0, {fast.duration:.4g}] s",
          "degree 10, 7 columns")
    short(TimeScaled(fast, 1.5), f"TimeScaled(7 joints, 0 -> 2 rad, {1.5 * fast.duration:.4g} s", "C^9",
          f"RuckigTrajectory of {fast.duration:.4g} s x 1.5")
    path = planner.toppra_trajectory([[0] * 3, [1] * 3, [2] * 3], max_velocity=3.0, max_acceleration=10.0,
                                     smoothness=10)
    short(path, "PathTrajectory(3 joints, 0 -> 2 rad", "3 waypoints", f"TOPP-RA {path.toppra_duration:.4g} s")
    short(path.path, "WaypointPath(3 waypoints, 3 joints, C^10")
    short(AtRest(step), "AtRest(7 joints", "C^inf")
    t = np.linspace(0.0, 1.0, 201)
    slow = planner.filtered_step([0, 0], [0.5, 0.5], order=16, duration=1.0)
    sampled = SampledTrajectory(t, slow.derivatives(t, 2), order=planar2.required_order,
                                joint_names=planar2.joint_names, source=str(tmp_path / "motion.csv"))
    short(sampled, "SampledTrajectory(2 joints", "201 samples of motion.csv", "derivatives 0..2 given",
          "natural spline")


# ---------------------------------------------------------------------------------------
# errors that list the valid names


def test_report_check_names_joints_and_quantities(plan):
    report = plan.report
    assert report.check("j2", "motor velocity") is report.check("j2", "motor_velocity")  # the label
    assert report.check("j2", "Joint-Position") is report.check("j2", "position")
    cases = [(("j3", "motor_torque"), "unknown joint 'j3'; robot planar2 has the joints j1, j2"),
             (("j1", "torque"), "unknown quantity 'torque'; the quantities are motor_torque, motor_velocity, "
                                "spring_torque, deflection, position (did you mean 'motor_torque'?)"),
             (("j1", "spring_torque"), "joint j1 has no spring_torque check (no max_joint_torque in the "
                                       "robot's YAML); its checks: motor_torque, motor_velocity, position")]
    for args, message in cases:
        with pytest.raises(UnknownNameError) as caught:
            report.check(*args)
        assert str(caught.value) == message
        assert isinstance(caught.value, KeyError) and isinstance(caught.value, InputError)
    with pytest.raises(ValueError, match="unknown model 'rigd'; the models are elastic, rigid "
                                         r"\(did you mean 'rigid'\?\)"):
        report.signals("rigd")


def test_names_of_robots_and_methods(planar2):
    with pytest.raises(KeyError, match=r"^unknown robot 'lbr'; neither a robot YAML file \(.yaml, .yml\) nor a "
                                       r"bundled robot: arm3, iiwa14, lbr2, panda, planar2, torso2arms, ur3e "
                                       r"\(did you mean 'lbr2'\?\)$"):
        models.load("lbr")
    with pytest.raises(KeyError, match=r"^unknown robot 'lbr'; bundled robots: "):
        models.path("lbr")  # a name only
    with pytest.raises(ValueError, match=r"unknown method 'rukig'; choose one of filtered_step, ruckig, "
                                         r"toppra \(did you mean 'ruckig'\?\)"):
        planner.plan(planar2, goal=[1.0, 1.0], method="rukig")
