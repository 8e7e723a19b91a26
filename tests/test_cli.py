"""The limit-check command: in-process calls of planner.cli.main (fast), and a few true
subprocesses for the console script, --help and the exit statuses."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")

import matplotlib.image  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import dynamics  # noqa: E402
import models  # noqa: E402
import planner  # noqa: E402
from planner import cli  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
FEEDFORWARD = ["q", "q_dot", "q_ddot", "theta", "theta_dot", "tau", "u"]
CHECK_KEYS = {"joint", "quantity", "unit", "peak", "time", "limit", "margin_percent",
              "violations", "rigid_peak"}


class Result:
    def __init__(self, returncode, stdout, stderr):
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


@pytest.fixture
def run(capsys):
    """limit-check in this process: run(*args) -> Result(returncode, stdout, stderr)."""
    def call(*args):
        code = cli.main([str(a) for a in args])
        out = capsys.readouterr()
        return Result(code, out.out, out.err)
    return call


def subprocess_run(*args, script=None):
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


def assert_bad_input(result, words, status=2, kind="error"):
    assert result.returncode == status, (result.returncode, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"limit-check: {kind}: "), result.stderr
    assert "Traceback" not in result.stderr and "usage:" not in result.stderr
    for word in words:
        assert word in lines[0], lines[0]


# ---------------------------------------------------------------------------------------
# help and argument errors (items 4, 5)


def test_help_explains_every_option_with_an_example(run):
    parser = cli.build_parser()
    for args in ([], ["check"], ["plan"]):
        result = run(*args, "--help")
        assert result.returncode == 0 and result.stderr == ""
        assert "margin_percent" in result.stdout and "3 an internal error" in result.stdout
    plan = run("plan", "--help").stdout
    assert "example" in plan and "--goal 2,2,2,2,2,2,2" in plan and "--waypoints" in plan
    assert "example" in run("check", "--help").stdout
    subparsers = next(a for a in parser._actions if a.dest == "command").choices
    for name, sub in subparsers.items():
        for action in sub._actions:
            if action.option_strings and action.dest not in ("help", "json", "quiet"):
                assert action.help and "e.g." in action.help, (name, action.option_strings)


@pytest.mark.parametrize("args, words", [
    (["plan", "--robot", "planar2", "--goal", "1,1", "--method", "fast"], ["--method", "invalid choice"]),
    (["check", "x.csv", "--robot", "planar2", "--rate", "abc"], ["--rate", "must be a number", "'abc'"]),
    (["check", "x.csv"], ["required", "--robot"]),
    ([], ["required"]),
    (["plan", "--robot", "planar2", "--goal", "1,1", "--tolerance", "0"], ["--tolerance", "(0, 1)"]),
    (["plan", "--robot", "planar2", "--goal", "1,1", "--tolerance", "1"], ["--tolerance"]),
    (["plan", "--robot", "planar2", "--goal", "1,1", "--max-duration", "0"], ["--max-duration", "positive"]),
    (["plan", "--robot", "planar2", "--goal", "1,1", "--max-duration", "inf"], ["--max-duration", "finite"]),
    (["plan", "--robot", "planar2", "--goal", "1,1", "--max-duration", "nan"], ["--max-duration"]),
    (["check", "x.csv", "--robot", "planar2", "--rate", "5"], ["--rate", "[10, 100000] Hz"]),
    (["check", "x.csv", "--robot", "planar2", "--rate", "1e6"], ["--rate", "[10, 100000] Hz"]),
    (["check", "x.csv", "--robot", "planar2", "--margin", "1"], ["--margin", "[0, 1)"]),
    (["check", "x.csv", "--robot", "planar2", "--margin", "-0.1"], ["--margin"]),
    (["plan", "--robot", "planar2", "--goal", "1,1", "--order", "x"], ["--order", "integer"]),
])
def test_argument_errors_are_one_line(run, args, words):
    assert_bad_input(run(*args), words)


def test_rate_limited_by_memory(run, files, tmp_path):
    t = np.linspace(0, 200, 401)
    path = write_csv(tmp_path / "long.csv", t, np.column_stack([0.1 * np.sin(t / 50), 0 * t]))
    assert_bad_input(run("check", path, "--robot", "planar2", "--rate", "30000"),
                     ["rate=30000 Hz over 200 s", "4,000,000", "rate <= 2e+04"])
    assert_bad_input(run("plan", "--robot", "planar2", "--goal", "1,1", "--rate", "50000"),
                     ["rate=50000 Hz over 144 s", "max_duration", "2,000,000"])  # plan()'s own rule
    with pytest.raises(planner.InputError, match=r"rate=50000 Hz over 144 s .* 2,000,000 allowed"):
        planner.planning.PlanRequest.create(models.load("planar2"), [1.0, 1.0], rate=50000.0)


# ---------------------------------------------------------------------------------------
# exit statuses (item 6)


def test_internal_errors_exit_3_not_bad_input(run, files, monkeypatch):
    def broken(*args, **kwargs):
        raise ValueError("a bug deep inside")
    monkeypatch.setattr(planner.limits.files, "check_limits", broken)
    assert_bad_input(run("check", files / "slow.csv", "--robot", "planar2"),
                     ["ValueError: a bug deep inside"], status=3, kind="internal error")
    monkeypatch.setattr(planner.limits.files, "check_limits", lambda *a, **k: 1 / 0)
    assert_bad_input(run("check", files / "slow.csv", "--robot", "planar2"),
                     ["ZeroDivisionError"], status=3, kind="internal error")


def test_requests_the_library_refuses_are_bad_input(run):
    """The planner's own validation (planner.InputError) is exit 2, not an internal error."""
    assert_bad_input(run("plan", "--robot", "planar2", "--goal", "1,1", "--order", "201"),
                     ["order must be at most 200"])
    assert_bad_input(run("plan", "--robot", "planar2", "--goal", "2e5,1"), ["goal[0] = 200000 rad is beyond"])


@pytest.mark.slow
def test_exit_statuses_in_a_subprocess(files):
    ok = subprocess_run("check", files / "slow.csv", "--robot", "planar2")
    assert ok.returncode == 0 and "FEASIBLE" in ok.stdout, ok.stderr
    assert subprocess_run("check", files / "fast.csv", "--robot", "planar2").returncode == 1
    assert_bad_input(subprocess_run("check", files / "slow.csv", "--robot", "planar2", "--rate", "abc"),
                     ["--rate"])
    assert "limit-check" in subprocess_run("--help").stdout


def test_a_check_loads_neither_the_planner_nor_the_plots(files):
    """A check imports what it uses: not toppra, Ruckig or matplotlib (the planner and the plots,
    seconds of import on a slow machine), and gives its verdict."""
    code = ("import sys; from planner import cli\n"
            f"status = cli.main(['check', {str(files / 'slow.csv')!r}, '--robot', 'planar2'])\n"
            "print(status, sorted(m for m in ('toppra', 'ruckig', 'matplotlib') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                         timeout=300, check=True).stdout
    assert "FEASIBLE" in out and out.strip().splitlines()[-1] == "0 []", out


@pytest.mark.slow
def test_installed_script(files):
    script = shutil.which("limit-check", path=str(Path(sys.executable).parent))
    if script is None:
        pytest.skip("limit-check is not installed next to this interpreter")
    assert subprocess_run("check", files / "slow.csv", "--robot", "planar2", script=script).returncode == 0
    assert_bad_input(subprocess_run("check", files / "missing.csv", "--robot", "planar2", script=script),
                     ["not found"])


# ---------------------------------------------------------------------------------------
# checks, plans, exports


def test_check_feasible_file(run, files):
    result = run("check", files / "slow.csv", "--robot", "planar2")
    assert result.returncode == 0, result.stderr
    assert "FEASIBLE" in result.stdout and "spline" in result.stdout and "uncertainty" in result.stdout


def test_check_violation_json_schema_and_values(run, files, planar2):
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


def test_check_npz_with_derivatives(run, files, planar2):
    result = run("check", files / "fast_qd.npz", "--robot", "planar2", "--json")
    assert result.returncode == 1
    data = json.loads(result.stdout)
    assert "Hermite" in data["trajectory"]["interpolation"]
    t = np.linspace(0, 2, 20001)
    theta_dot = dynamics.inverse_dynamics(planar2, motion(t, 6.0)).theta_dot
    peak = {c["joint"]: abs(c["peak"]) for c in data["checks"] if c["quantity"] == "motor_velocity"}
    assert peak["j2"] == pytest.approx(np.abs(theta_dot[:, 1]).max(), rel=1e-6)


def test_npz_joint_names_reordered_says_so(run, files, tmp_path):
    t = np.linspace(0, 2, 401)
    qd = motion(t, 6.0)
    np.savez(tmp_path / "rev.npz", t=t, q=qd[:, 0, ::-1], qd=qd[:, :, ::-1], joint_names=np.array(["j2", "j1"]))
    a = json.loads(run("check", files / "fast_qd.npz", "--robot", "planar2", "--json").stdout)
    b = json.loads(run("check", tmp_path / "rev.npz", "--robot", "planar2", "--json").stdout)
    assert a["checks"] == b["checks"] and any("reordered" in n for n in b["notes"])


def test_export_plot_and_reload(run, files, tmp_path, planar2):
    npz, csv, png = tmp_path / "ff.npz", tmp_path / "ff.csv", tmp_path / "ff.png"
    result = run("check", files / "slow.csv", "--robot", "planar2", "--export", npz,
                 "--plot", png, "--rate", "500", "--json")
    assert result.returncode == 0, result.stderr
    uncertainty = json.loads(result.stdout)["trajectory"]["interpolation"]
    with np.load(npz) as z:
        assert set(z.files) == {"t", *FEEDFORWARD, "joint_names"}
        t = z["t"]
        assert np.array_equal(t, np.arange(1001) / 500)  # t = k / rate exactly
        assert all(z[k].shape == (1001, 2) for k in FEEDFORWARD)
        assert list(z["joint_names"]) == ["j1", "j2"]
        reference = dynamics.inverse_dynamics(planar2, motion(t, 2.0))
        # a log (positions only): its reconstruction is checked and exported; the motion is
        # cut mid-way at t = 2 s, the error stays far below the limit
        assert "reconstructed" in uncertainty
        limit = np.asarray(planar2.max_motor_torque)
        assert np.max(np.abs(z["tau"] - reference.tau) / limit) < 1e-4
        np.testing.assert_allclose(z["q"], motion(t, 2.0)[:, 0], atol=1e-9)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = matplotlib.image.imread(png)
    assert image.ndim == 3 and image.shape[0] > 200 and image.shape[1] > 200

    assert run("check", files / "slow.csv", "--robot", "planar2", "--export", csv).returncode == 0
    header = csv.read_text().splitlines()[0].split(",")
    assert header == ["t"] + [f"{k}_{j}" for k in FEEDFORWARD for j in ("j1", "j2")]
    assert run("check", csv, "--robot", "planar2").returncode == 0  # the export checks as it is
    assert run("check", npz, "--robot", "planar2").returncode == 0
    upper = tmp_path / "FF.NPZ"
    assert run("check", files / "slow.csv", "--robot", "planar2", "--export", upper).returncode == 0
    assert upper.is_file() and not (tmp_path / "FF.NPZ.npz").exists()


def test_plan_json_and_export(run, tmp_path):
    out = tmp_path / "plan.npz"
    result = run("plan", "--robot", "planar2", "--goal", "1,1", "--json", "--export", out)
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    assert data["feasible"] is True and data["plan"]["method"] in ("filtered_step", "ruckig", "toppra")
    assert data["plan"]["evaluations"] >= 2 and data["duration"] == pytest.approx(data["plan"]["duration"])
    others = data["plan"]["alternatives"]  # without --method: the other two families, compared
    assert {a["method"] for a in others} | {data["plan"]["method"]} == {"filtered_step", "ruckig", "toppra"}
    assert all(a["duration"] >= data["duration"] and a["evaluations"] >= 1 for a in others)
    assert "feasible" in result.stderr  # progress lines
    with np.load(out) as z:
        assert np.array_equal(z["t"], np.arange(len(z["t"])) / 1000.0)
        assert 0 <= 1.2 * data["duration"] - z["t"][-1] < 1e-3


def test_plan_with_waypoints_by_name(run, tmp_path):
    waypoints = tmp_path / "w.csv"
    waypoints.write_text("j2,j1\n0.2,0.5\n0.6,1.0\n")
    result = run("plan", "--robot", "planar2", "--method", "toppra", "--waypoints", waypoints, "--quiet", "--json")
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    data = json.loads(result.stdout)
    assert data["feasible"] and data["plan"]["method"] == "toppra"
    waypoints.write_text("x,y\n0.2,0.5\n")
    assert_bad_input(run("plan", "--robot", "planar2", "--method", "toppra", "--waypoints", waypoints),
                     ["header column 'x' names no joint", "j1, j2"])
    waypoints.write_text("0.2,0.5\n")
    assert_bad_input(run("plan", "--robot", "planar2", "--goal", "1,1", "--method", "ruckig", "--waypoints",
                         waypoints), ["waypoints need method 'toppra'"])
    result = run("plan", "--robot", "planar2", "--goal", "1,1", "--waypoints", waypoints, "--quiet", "--json")
    assert result.returncode == 0 and json.loads(result.stdout)["plan"]["method"] == "toppra"  # the one family


def test_plan_infeasible_goal(run):
    """A goal outside the joint range is bad input (exit 2, issue 10), with JSON on that exit too."""
    result = run("plan", "--robot", "planar2", "--goal", "3,0", "--json", "--quiet")
    assert result.returncode == 2
    assert "outside its range" in result.stderr and "Traceback" not in result.stderr
    data = json.loads(result.stdout)
    assert data["feasible"] is False and data["error"] and data["exit_status"] == 2


# ---------------------------------------------------------------------------------------
# bad files and arguments: one line, exit 2, naming the file, column, joint or option


@pytest.mark.parametrize("content, words", [
    ("t,j1\n0,0\n1,1\n", ["j2", "bad.csv"]),                                  # missing column
    ("t,j1,j2\n" + "".join(f"{k / 100},0,{'nan' if k == 5 else 0}\n" for k in range(20)), ["joint j2", "nan"]),
    ("t,j1,j2\n" + "".join(f"{(k * 7) % 20 / 100},0,0\n" for k in range(20)), ["increase"]),
    ("t,j1,j2\n0,0,0\n0.1,1,1\n0.2,2,2\n", ["samples"]),           # too few for the spline
    ("t,j1,j2\n0,0,x\n", ["column 'j2'", "not a number"]),
    ("t,j1,j2\n" + "".join(f"{k / 10},{float(k > 6)},0\n" for k in range(14)), ["too coarse"]),  # rings
    ("t,j1,j2,j3\n0,0,0,0\n", ["column 'j3'", "j1, j2"]),
    ("t,j1,j1\n0,0,0\n", ["column 'j1' appears twice"]),
    ("\ufefft,j1,j2,q_dot_j1\n0,0,0,0\n", ["q_dot columns for joint(s) j1 only"]),  # BOM is fine
])
def test_malformed_csv(run, tmp_path, content, words):
    path = tmp_path / "bad.csv"
    path.write_text(content, encoding="utf-8")
    assert_bad_input(run("check", path, "--robot", "planar2"), words)


def test_malformed_npz(run, tmp_path):
    t = np.linspace(0, 1, 50)
    np.savez(tmp_path / "three.npz", t=t, q=np.zeros((50, 3)))
    assert_bad_input(run("check", tmp_path / "three.npz", "--robot", "planar2"), ["(50, 2)"])
    np.savez(tmp_path / "s.npz", t=t, q=np.full((50, 2), "a"))
    assert_bad_input(run("check", tmp_path / "s.npz", "--robot", "planar2"), ["array 'q'", "strings"])
    np.savez(tmp_path / "n.npz", t=t, q=np.zeros((50, 2)), joint_names=np.array(["j1", "elbow"]))
    assert_bad_input(run("check", tmp_path / "n.npz", "--robot", "planar2"), ["unknown elbow"])
    (tmp_path / "x.npz").write_bytes(b"PK\x03\x04 broken")
    assert_bad_input(run("check", tmp_path / "x.npz", "--robot", "planar2"), ["x.npz"])


@pytest.mark.parametrize("args, words", [
    (["check", "slow.csv", "--robot", "nosuchbot"], ["unknown robot", "planar2"]),
    (["check", "missing.csv", "--robot", "planar2"], ["not found"]),
    (["check", ".", "--robot", "planar2"], ["directory"]),
    (["check", "slow.csv", "--robot", "nothere.yaml"], ["not found"]),
    (["check", "slow.csv", "--robot", "planar2", "--export", "x.txt"], ["--export"]),
    (["check", "slow.csv", "--robot", "planar2", "--export", "nodir/x.csv"], ["--export", "nodir", "does not exist"]),
    (["plan", "--robot", "planar2", "--goal", "1,2,3"], ["--goal", "2 joints"]),
    (["plan", "--robot", "planar2", "--goal", "1,a"], ["--goal"]),
    (["plan", "--robot", "planar2", "--goal", "1,1", "--order", "3"], ["order", ">= 7"]),
    (["plan", "--robot", "planar2"], ["goal is required"]),
])
def test_bad_arguments(run, files, args, words):
    args = [str(files / a) if a in ("slow.csv", "missing.csv", ".", "nodir/x.csv") else a for a in args]
    assert_bad_input(run(*args), words)


def test_binary_waypoint_file(run, tmp_path):
    (tmp_path / "w.csv").write_bytes(bytes(range(256)))
    assert_bad_input(run("plan", "--robot", "planar2", "--method", "toppra", "--waypoints", tmp_path / "w.csv"),
                     ["w.csv: not a text CSV file"])


def test_payload_slows_the_plan_and_is_the_robots_payload(run, tmp_path):
    """--payload MASS[,CX,CY,CZ] plans for the robot carrying that mass at its tip link: the same
    duration as the Python API's robot.with_payload, and slower than without (6 kg makes the
    motor torque bind; lighter payloads leave planar2 bound by its motor velocity)."""
    args = ("plan", "--robot", "planar2", "--goal", "1,1", "--json", "--quiet")
    bare = json.loads(run(*args).stdout)
    loaded = run(*args, "--payload", "6,0.05,0,0")
    assert loaded.returncode == 0, loaded.stderr
    heavy = json.loads(loaded.stdout)
    robot = models.load("planar2").with_payload(6.0, com=(0.05, 0.0, 0.0))
    assert heavy["duration"] == pytest.approx(planner.plan(robot, goal=[1.0, 1.0]).duration, rel=1e-12)
    assert heavy["duration"] > 1.05 * bare["duration"]
    for bad in ("0", "-1", "2,0,0", "x"):
        assert_bad_input(run(*args, f"--payload={bad}"), ["--payload"])


def test_html_page_is_written_and_refused_elsewhere(run, tmp_path):
    page = tmp_path / "motion.html"
    result = run("plan", "--robot", "planar2", "--goal", "1,1", "--quiet", "--html", page)
    assert result.returncode == 0, result.stderr
    text = page.read_text()
    assert text.startswith("<") and "planar2" in text and "motion page written to" in result.stdout
    assert_bad_input(run("plan", "--robot", "planar2", "--goal", "1,1", "--html", tmp_path / "m.txt"),
                     ["--html", ".html"])
    assert_bad_input(run("plan", "--robot", "planar2", "--goal", "1,1", "--quiet", "--html", tmp_path / "no" / "m.html"),
                     ["m.html"])


# ---------------------------------------------------------------------------------------
# a Drake user's goals (issue 23): the best family by default, poses, negative values


def test_plan_without_a_method_names_every_family(run):
    result = run("plan", "--robot", "planar2", "--goal", "1,1", "--quiet")
    assert result.returncode == 0, result.stderr
    chosen = planner.plan(models.load("planar2"), [1.0, 1.0])  # the library's own comparison
    assert f"plan: {chosen.method} (the shortest of 3 families)" in result.stdout
    for other in chosen.alternatives:
        assert f"compared: {other!r}" in result.stdout


def test_negative_values_as_written(run):
    """--goal -1,0.5 is a value, not an option (argparse alone reads it as one)."""
    result = run("plan", "--robot", "planar2", "--goal", "-1,0.5", "--start", "-0.2,0", "--method", "ruckig",
                 "--json", "--quiet")
    assert result.returncode == 0, result.stderr
    expected = planner.plan(models.load("planar2"), [-1.0, 0.5], [-0.2, 0.0], method="ruckig")
    assert json.loads(result.stdout)["duration"] == pytest.approx(expected.duration, rel=1e-12)
    assert_bad_input(run("plan", "--robot", "planar2", "--goal", "-1,x"), ["--goal"])


def test_plan_a_pose(run, tmp_path):
    out = tmp_path / "pose.npz"
    result = run("plan", "--robot", "iiwa14", "--pose", "0.45,-0.2,0.55,0.3,2.8,-0.4", "--json", "--quiet",
                 "--export", out)
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    (solved,) = data["plan"]["poses"]
    assert solved["frame"] == "iiwa_link_7" and solved["name"] == "goal pose"
    assert solved["position"] == [0.45, -0.2, 0.55] and solved["position_error"] <= 1e-10
    with np.load(out) as z:  # the export ends at rest at the solved configuration
        np.testing.assert_allclose(z["q"][-1], solved["q"], atol=1e-9)
    robot = models.load("iiwa14")
    same = planner.plan(robot, pose=(0.45, -0.2, 0.55, 0.3, 2.8, -0.4))
    assert data["duration"] == pytest.approx(same.duration, rel=1e-12)
    other = run("plan", "--robot", "iiwa14", "--pose", "-0.45,0.2,0.55", "--frame", "iiwa_link_ee", "--quiet")
    assert other.returncode == 0 and "goal pose: frame iiwa_link_ee at Pose([-0.45, 0.2, 0.55] m" in other.stdout


@pytest.mark.parametrize("args, words", [
    (["--pose", "2,0,0.5"], ["out of reach", "mm"]),
    (["--pose", "2,0,0.5,0,0,0"], ["out of reach", "mm", "deg"]),
    (["--pose", "0.5,0,0.5,0"], ["pose must be", "x,y,z,roll,pitch,yaw"]),
    (["--pose", "0.5,0,x"], ["--pose", "must be a number"]),
    (["--pose", "0.5,0,0.5", "--frame", "hand"], ["unknown frame 'hand'", "iiwa_link_ee"]),
    (["--pose", "0.5,0,0.5", "--goal", "0,0,0,0,0,0,0"], ["a goal or a pose, not both"]),
    (["--goal", "0,0,0,0,0,0,1", "--frame", "iiwa_link_7"], ["a frame applies to a pose"]),
    (["--from", "log.csv", "--pose", "0.5,0,0.5"], ["--from", "--pose"]),
])
def test_bad_pose_options(run, args, words):
    assert_bad_input(run("plan", "--robot", "iiwa14", "--quiet", *args), words)


def test_waypoint_poses_file(run, tmp_path):
    poses = tmp_path / "poses.csv"
    poses.write_text("x,y,z,roll,pitch,yaw\n0.5,0.0,0.6,0,3.1416,0\n0.5,0.1,0.6,0,3.1416,0\n")
    result = run("plan", "--robot", "iiwa14", "--waypoint-poses", poses, "--json", "--quiet")
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    assert data["plan"]["method"] == "toppra" and data["plan"]["alternatives"] == []
    assert [p["name"] for p in data["plan"]["poses"]] == ["waypoint pose 1", "waypoint pose 2"]
    for content, words in [("x,y\n0.5,0\n", ["poses.csv", "x,y,z"]), ("0.5,0,0.6,0\n", ["shape (1, 4)"]),
                           ("0.5,0,nan\n", ["pose 1, z = nan is not finite"]), ("", ["no poses"])]:
        poses.write_text(content)
        assert_bad_input(run("plan", "--robot", "iiwa14", "--waypoint-poses", poses), words)
    assert_bad_input(run("plan", "--robot", "iiwa14", "--waypoint-poses", tmp_path / "none.csv"),
                     ["none.csv"])


def test_the_plan_request_is_validated_once_by_the_library(run, monkeypatch):
    """The command parses and calls planner.plan: the request is validated by PlanRequest.create
    (once), not by the command line again; its refusals are bad input (exit 2)."""
    from planner.planning.request import PlanRequest

    created = []
    original = PlanRequest.create.__func__
    monkeypatch.setattr(PlanRequest, "create", classmethod(lambda cls, *a, **k: created.append(1) or original(cls, *a, **k)))
    assert_bad_input(run("plan", "--robot", "planar2", "--goal", "3,0", "--quiet"), ["goal", "outside its range"])
    assert created == [1]
    created.clear()
    assert run("plan", "--robot", "planar2", "--goal", "1,1", "--method", "ruckig", "--quiet").returncode == 0
    assert created == [1]
    request = planner.plan(models.load("planar2"), [1.0, 1.0], method="ruckig").request
    with pytest.raises(AttributeError):
        request.margin = 0.5  # frozen


def test_an_unknown_robot_gets_the_closest_bundled_name(run):
    """As models.load does: "did you mean 'iiwa14'?" (issue 24), for every command."""
    for command in (("plan", "--goal", "1"), ("check", "x.csv"), ("batch", "x.csv")):
        assert_bad_input(run(*command, "--robot", "iiwa"), ["unknown robot 'iiwa'", "did you mean 'iiwa14'?"])


def test_a_payload_on_a_robot_with_two_tips_names_its_frame(run):
    """torso2arms has two tip links: --payload asks for --payload-frame, which the command has
    (issue 24: the message asked for a frame the command line could not name); the loaded plan
    equals the Python API's with_payload(frame=...)."""
    goal = ("--goal", "0.2,0.2,0.2,-0.2,0.2,-0.2,-0.2")
    args = ("plan", "--robot", "torso2arms", *goal, "--json", "--quiet")
    assert_bad_input(run(*args, "--payload", "2"), ["2 tip links (l_forearm, r_forearm)", "--payload-frame"])
    result = run(*args, "--payload", "2", "--payload-frame", "l_hand")
    assert result.returncode == 0, result.stderr
    robot = models.load("torso2arms").with_payload(2.0, frame="l_hand")
    assert json.loads(result.stdout)["duration"] == pytest.approx(
        planner.plan(robot, goal=[0.2, 0.2, 0.2, -0.2, 0.2, -0.2, -0.2]).duration, rel=1e-12)
    assert_bad_input(run(*args, "--payload-frame", "l_hand"), ["--payload-frame needs --payload"])
    assert_bad_input(run(*args, "--payload", "2", "--payload-frame", "hand"),
                     ["payload frame 'hand' is not a frame of torso2arms.urdf"])
