"""The limit-check command end to end, in subprocesses."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest

import dynamics
import models

ROOT = Path(__file__).resolve().parent.parent
FEEDFORWARD = ["q", "q_dot", "q_ddot", "theta", "theta_dot", "tau", "u"]
CHECK_KEYS = {"joint", "quantity", "unit", "peak", "time", "limit", "margin_percent",
              "violations", "rigid_peak"}


def run(*args, script=None):
    command = [script] if script else [sys.executable, "-m", "planner.cli"]
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    return subprocess.run(command + [str(a) for a in args], capture_output=True, text=True,
                          cwd=ROOT, env=env, timeout=300)


def motion(t, omega):
    """planar2 test motion and its derivatives (T, K+1, 2), analytic."""
    k = np.arange(7)[None, :, None]
    w = np.array([omega, 1.3 * omega])
    qd = 0.8 * w**k * np.sin(w * t[:, None, None] + k * np.pi / 2)
    qd[:, 0] += 0.3
    return qd


def write_csv(path, t, q, header=("t", "j1", "j2")):
    np.savetxt(path, np.column_stack([t, q]), delimiter=",", header=",".join(header),
               comments="", fmt="%.17g")
    return path


@pytest.fixture(scope="module")
def planar2():
    return models.load("planar2")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("traj")
    t = np.linspace(0, 2, 401)  # 200 Hz samples of q only: the CLI interpolates
    slow, fast = motion(t, 2.0), motion(t, 6.0)
    write_csv(d / "slow.csv", t, slow[:, 0])
    write_csv(d / "fast.csv", t, fast[:, 0], header=("t", "q_j1", "q_j2"))
    np.savez(d / "fast_qd.npz", t=t, q=fast[:, 0], qd=fast)  # all derivatives: Hermite
    return d


def assert_bad_input(result, words):
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("limit-check: error: "), result.stderr
    assert "Traceback" not in result.stderr
    for word in words:
        assert word in lines[0]


def test_help_explains_options_with_examples():
    for args in ([], ["check"], ["plan"]):
        result = run(*args, "--help")
        assert result.returncode == 0
        assert "margin_percent" in result.stdout and "--export" in result.stdout
    plan = run("plan", "--help").stdout
    assert "example" in plan and "--goal 2,2,2,2,2,2,2" in plan and "--waypoints" in plan
    assert "example" in run("check", "--help").stdout


def test_check_feasible_file(files):
    result = run("check", files / "slow.csv", "--robot", "planar2")
    assert result.returncode == 0, result.stderr
    assert "FEASIBLE" in result.stdout and "spline" in result.stdout


def test_check_violation_json_schema_and_values(files, planar2):
    result = run("check", files / "fast.csv", "--robot", "planar2", "--json")
    assert result.returncode == 1, result.stderr
    data = json.loads(result.stdout)
    assert {"feasible", "robot", "duration", "joints", "checks", "margin", "plan",
            "trajectory", "error"} <= set(data)
    assert data["feasible"] is False and data["robot"] == "planar2"
    assert data["joints"] == ["j1", "j2"] and data["duration"] == pytest.approx(2.0)
    assert all(set(c) == CHECK_KEYS for c in data["checks"])
    assert any(c["violations"] for c in data["checks"])
    # peaks agree with an independent evaluation of the analytic motion
    t = np.linspace(0, 2, 20001)
    tau = dynamics.inverse_dynamics(planar2, motion(t, 6.0)).tau
    for c in data["checks"]:
        if c["quantity"] == "motor_torque":
            j = data["joints"].index(c["joint"])
            assert abs(c["peak"]) == pytest.approx(np.abs(tau[:, j]).max(), rel=2e-3)
            over = np.abs(tau[:, j]) > c["limit"]
            assert bool(c["violations"]) == bool(over.any())


def test_check_npz_with_derivatives(files, planar2):
    result = run("check", files / "fast_qd.npz", "--robot", "planar2", "--json")
    assert result.returncode == 1
    data = json.loads(result.stdout)
    assert "Hermite" in data["trajectory"]["interpolation"]
    t = np.linspace(0, 2, 20001)
    theta_dot = dynamics.inverse_dynamics(planar2, motion(t, 6.0)).theta_dot
    peak = {c["joint"]: abs(c["peak"]) for c in data["checks"] if c["quantity"] == "motor_velocity"}
    assert peak["j2"] == pytest.approx(np.abs(theta_dot[:, 1]).max(), rel=1e-3)


def test_export_plot_and_reload(files, tmp_path, planar2):
    npz, csv, png = tmp_path / "ff.npz", tmp_path / "ff.csv", tmp_path / "ff.png"
    result = run("check", files / "slow.csv", "--robot", "planar2", "--export", npz,
                 "--plot", png, "--rate", "500")
    assert result.returncode == 0, result.stderr
    with np.load(npz) as z:
        assert set(z.files) == {"t", *FEEDFORWARD, "joint_names"}
        t = z["t"]
        assert t.shape == (1001,) and np.allclose(np.diff(t), 1 / 500)
        assert all(z[k].shape == (1001, 2) for k in FEEDFORWARD)
        assert list(z["joint_names"]) == ["j1", "j2"]
        reference = dynamics.inverse_dynamics(planar2, motion(t, 2.0))
        np.testing.assert_allclose(z["tau"], reference.tau, atol=1e-4 * np.abs(reference.tau).max())
        np.testing.assert_allclose(z["q"], motion(t, 2.0)[:, 0], atol=1e-9)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = matplotlib.image.imread(png)
    assert image.ndim == 3 and image.shape[0] > 200 and image.shape[1] > 200

    assert run("check", files / "slow.csv", "--robot", "planar2", "--export", csv).returncode == 0
    header = csv.read_text().splitlines()[0].split(",")
    assert header == ["t"] + [f"{k}_{j}" for k in FEEDFORWARD for j in ("j1", "j2")]
    assert run("check", csv, "--robot", "planar2").returncode == 0  # the export checks as it is
    assert run("check", npz, "--robot", "planar2").returncode == 0


def test_plan_json_and_export(tmp_path):
    out = tmp_path / "plan.npz"
    result = run("plan", "--robot", "planar2", "--goal", "1,1", "--json", "--export", out)
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    assert data["feasible"] is True and data["plan"]["method"] == "filtered_step"
    assert data["plan"]["evaluations"] >= 2 and data["duration"] == pytest.approx(data["plan"]["duration"])
    assert "feasible" in result.stderr  # progress lines
    with np.load(out) as z:
        assert z["t"][-1] == pytest.approx(1.2 * data["duration"], rel=1e-6)


def test_plan_with_waypoints_table(tmp_path):
    waypoints = tmp_path / "w.csv"
    waypoints.write_text("j1,j2\n0.5,0.2\n1.0,0.6\n")
    result = run("plan", "--robot", "planar2", "--method", "toppra", "--waypoints", waypoints, "--quiet")
    assert result.returncode == 0, result.stderr
    assert "toppra" in result.stdout and "FEASIBLE" in result.stdout and result.stderr == ""


def test_plan_infeasible_goal():
    result = run("plan", "--robot", "planar2", "--goal", "3,0", "--json", "--quiet")
    assert result.returncode == 1
    assert "outside its range" in result.stderr and "Traceback" not in result.stderr
    data = json.loads(result.stdout)
    assert data["feasible"] is False and data["error"]


@pytest.mark.parametrize("content, words", [
    ("t,j1\n0,0\n1,1\n", ["j2"]),                                 # missing column
    ("t,j1,j2\n" + "".join(f"{k / 100},0,{'nan' if k == 5 else 0}\n" for k in range(20)), ["NaN"]),
    ("t,j1,j2\n" + "".join(f"{(k * 7) % 20 / 100},0,0\n" for k in range(20)), ["increase"]),
    ("t,j1,j2\n0,0,0\n0.1,1,1\n0.2,2,2\n", ["samples"]),           # too few for the spline
    ("t,j1,j2\n0,0,x\n", ["number"]),
    ("t,j1,j2\n" + "".join(f"{k / 10},{float(k > 6)},0\n" for k in range(14)), ["too coarse"]),  # rings
])
def test_malformed_csv(tmp_path, content, words):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    assert_bad_input(run("check", path, "--robot", "planar2"), words)


def test_wrong_joint_count_npz(tmp_path):
    t = np.linspace(0, 1, 50)
    np.savez(tmp_path / "three.npz", t=t, q=np.zeros((50, 3)))
    assert_bad_input(run("check", tmp_path / "three.npz", "--robot", "planar2"), ["(T, 2)"])


@pytest.mark.parametrize("args, words", [
    (["check", "slow.csv", "--robot", "nosuchbot"], ["unknown robot", "planar2"]),
    (["check", "missing.csv", "--robot", "planar2"], ["not found"]),
    (["check", ".", "--robot", "planar2"], ["directory"]),
    (["check", "slow.csv", "--robot", "nothere.yaml"], ["not found"]),
    (["check", "slow.csv", "--robot", "planar2", "--margin", "2"], ["--margin"]),
    (["check", "slow.csv", "--robot", "planar2", "--export", "x.txt"], ["--export"]),
    (["plan", "--robot", "planar2", "--goal", "1,2,3"], ["--goal", "2 joints"]),
    (["plan", "--robot", "planar2", "--goal", "1,a"], ["--goal"]),
])
def test_bad_arguments(files, args, words):
    args = [str(files / a) if a in ("slow.csv", "missing.csv", ".") else a for a in args]
    assert_bad_input(run(*args), words)


def test_installed_script(files):
    script = shutil.which("limit-check", path=str(Path(sys.executable).parent))
    if script is None:
        pytest.skip("limit-check is not installed next to this interpreter")
    assert run("--help", script=script).returncode == 0
    assert run("check", files / "slow.csv", "--robot", "planar2", script=script).returncode == 0
    assert_bad_input(run("check", files / "missing.csv", "--robot", "planar2", script=script), [])
