"""Safe outputs (planner/io/outputs.py, issue 13): all or nothing, never over an input.

Write failures are staged with a file-size limit (RLIMIT_FSIZE) in a child process, with
SIGXFSZ ignored there so that a write beyond it fails with EFBIG: the target keeps its old
content, no temporary file is left in the directory, and the command exits 2 with a message.
"""

from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import sys
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import models  # noqa: E402
import planner  # noqa: E402
from planner import cli  # noqa: E402
from planner.io import outputs  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
OLD = b"old contents, kept"


def motion(t):
    """planar2 test motion q (T, 2) [rad]."""
    return 0.3 + 0.8 * np.sin(np.outer(t, [2.0, 2.6]))


@pytest.fixture
def folder(tmp_path):
    """A folder with a 2 s, 200 Hz planar2 trajectory file in.csv."""
    t = np.linspace(0, 2, 401)
    np.savetxt(tmp_path / "in.csv", np.column_stack([t, motion(t)]), delimiter=",",
               header="t,j1,j2", comments="", fmt="%.17g")
    return tmp_path


def limit_check(*args, cwd, fsize=None):
    """limit-check in a child process; ``fsize`` [bytes] limits every file it writes."""
    def limits():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails (EFBIG)
        if fsize is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "planner.cli", *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120, preexec_fn=limits)


def listing(folder):
    return sorted(p.name for p in Path(folder).iterdir())


def refused(result, *words):
    assert result.returncode == 2, (result.returncode, result.stderr)
    line = result.stderr.strip()
    assert line.startswith("limit-check: error: ") and "\n" not in line and "Traceback" not in line
    for word in words:
        assert word in line, line


# ---------------------------------------------------------------------------------------
# write failures midway: nothing written, nothing left behind


@pytest.mark.parametrize("name", ["ff.npz", "ff.csv"])
def test_export_failing_midway_keeps_the_old_file(folder, name):
    (folder / name).write_bytes(OLD)
    before = listing(folder)
    result = limit_check("check", "in.csv", "--robot", "planar2", "--export", name, cwd=folder,
                         fsize=20_000)  # the export is ~100 kB
    refused(result, f"cannot write --export '{name}'", "File too large")
    assert (folder / name).read_bytes() == OLD
    assert listing(folder) == before  # no temporary file


def test_all_outputs_or_none(folder):
    """The export succeeds, the plot then fails on the size limit: neither appears."""
    (folder / "p.png").write_bytes(OLD)
    result = limit_check("check", "in.csv", "--robot", "planar2", "--export", "ok.csv",
                         "--plot", "p.png", "--rate", "100", cwd=folder, fsize=60_000)
    refused(result, "--plot 'p.png'", "File too large")
    assert listing(folder) == ["in.csv", "p.png"] and (folder / "p.png").read_bytes() == OLD


def test_api_writers_are_atomic_under_a_size_limit(folder):
    """export_feedforward (CSV, NPZ) and plot_report, each failing on the limit, leave the old
    file and no temporary one; written without the limit they complete."""
    for name in ("ff.csv", "ff.npz", "plot.png"):
        (folder / name).write_bytes(OLD)
    script = """
import json, resource, sys
import models, planner
from planner import io, plotting
robot = models.load("planar2")
step = planner.filtered_step([0, 0], [0.5, 0.3], order=12, duration=0.5)
report = planner.check_limits(robot, step)
resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, resource.getrlimit(resource.RLIMIT_FSIZE)[1]))
errors = []
for write in (lambda: io.export_feedforward("ff.csv", robot, step),
              lambda: io.export_feedforward("ff.npz", robot, step),
              lambda: plotting.plot_report(report, "plot.png")):
    try:
        write()
        errors.append(None)
    except OSError as err:
        errors.append([err.errno, str(err)])
print(json.dumps(errors))
"""
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    run = subprocess.run([sys.executable, "-c", script], cwd=folder, env=env, capture_output=True,
                         text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    errors = json.loads(run.stdout)
    for (code, message), name in zip(errors, ("ff.csv", "ff.npz", "plot.png")):
        assert code == 27 and f"'{name}'" in message and "File too large" in message, message
        assert (folder / name).read_bytes() == OLD
    assert listing(folder) == ["ff.csv", "ff.npz", "in.csv", "plot.png"]


def test_a_bad_output_path_is_refused_before_any_work(folder, monkeypatch, capsys):
    """--export ok.npz --plot /bad/x.png: exit 2, no ok.npz; the check never runs."""
    monkeypatch.chdir(folder)
    monkeypatch.setattr(cli, "_library", lambda: pytest.fail("work started"))
    assert cli.main(["check", "in.csv", "--robot", "planar2", "--export", "ok.npz", "--plot",
                     "/no/such/dir/x.png"]) == 2
    assert "cannot write --plot '/no/such/dir/x.png': directory '/no/such/dir' does not exist" in \
        capsys.readouterr().err
    assert listing(folder) == ["in.csv"]


def test_interrupt_or_error_midway_leaves_no_temporary_file(tmp_path):
    """A writer interrupted (KeyboardInterrupt) or failing inside a transaction: no target is
    touched, no staged or partial file stays."""
    (tmp_path / "a.csv").write_bytes(OLD)
    for error in (KeyboardInterrupt, RuntimeError):
        with pytest.raises(error):
            with outputs.Outputs() as staged:
                staged.write(tmp_path / "b.csv", "b", lambda p: p.write_text("complete"))

                def interrupted(path):
                    with outputs.atomic_file(path, "w") as f:
                        f.write("half")
                        raise error()
                staged.write(tmp_path / "a.csv", "a", interrupted)
                staged.commit()
        assert listing(tmp_path) == ["a.csv"] and (tmp_path / "a.csv").read_bytes() == OLD


TERMINATED_MIDWAY = """
import os, signal, sys
from planner import cli
signal.signal(getattr(signal, sys.argv[1]), signal.SIG_DFL)  # as a shell starts it (under nohup: ignored)
fsync = os.fsync
def signalled(fd):  # the export is written but not yet renamed: the signal arrives now
    os.kill(os.getpid(), getattr(signal, sys.argv[1]))
    fsync(fd)
os.fsync = signalled
sys.exit(cli.main(sys.argv[2:]))
"""


@pytest.mark.parametrize("name, status", [("SIGTERM", 143), ("SIGHUP", 129)])
def test_a_terminated_run_writes_nothing_and_leaves_no_temporary_file(folder, name, status):
    """A real SIGTERM (SIGHUP) delivered while the export is being written: exit 128 + signum,
    one line on stderr, the JSON object on stdout, the old file kept, nothing else left."""
    (folder / "ff.csv").write_bytes(OLD)
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    run = subprocess.run([sys.executable, "-c", TERMINATED_MIDWAY, name, "check", "in.csv", "--robot",
                          "planar2", "--export", "ff.csv", "--plot", "p.png", "--json"],
                         cwd=folder, env=env, capture_output=True, text=True, timeout=120)
    assert run.returncode == status, run.stderr
    assert run.stderr.strip() == f"limit-check: terminated by {name}"
    answer = json.loads(run.stdout)
    assert answer["exit_status"] == status and answer["error"] == f"terminated by {name}"
    assert listing(folder) == ["ff.csv", "in.csv"] and (folder / "ff.csv").read_bytes() == OLD


def test_termination_handlers_are_put_back_and_an_embedders_are_kept():
    """Inside a run SIGTERM raises Terminated; after it the default handler is back; a
    handler the embedding program installed is never replaced."""
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
    with pytest.raises(cli.options.Terminated) as stop:
        with cli.options.termination_raises():
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(1000):  # the handler runs at the next bytecode boundary
                pass
    assert stop.value.signum == signal.SIGTERM
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL

    def own(*_):
        pass
    previous = signal.signal(signal.SIGTERM, own)
    try:
        with cli.options.termination_raises():
            assert signal.getsignal(signal.SIGTERM) is own
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_commit_renames_all_and_keeps_permissions(tmp_path):
    (tmp_path / "a.csv").write_bytes(OLD)
    os.chmod(tmp_path / "a.csv", 0o640)
    with outputs.Outputs() as staged:
        for name in ("a.csv", "b.csv"):
            staged.write(tmp_path / name, name, lambda p, name=name: p.write_text(name))
        assert len(listing(tmp_path)) == 3  # a.csv and the two staged files
        staged.commit()
    assert listing(tmp_path) == ["a.csv", "b.csv"]
    assert (tmp_path / "a.csv").read_text() == "a.csv" and (tmp_path / "b.csv").read_text() == "b.csv"
    assert os.stat(tmp_path / "a.csv").st_mode & 0o777 == 0o640


def test_a_failed_commit_puts_the_earlier_files_back(tmp_path, monkeypatch):
    (tmp_path / "a.csv").write_bytes(OLD)
    replace = os.replace

    def second_fails(src, dst):
        if str(dst).endswith("b.csv"):
            raise OSError(28, "No space left on device")
        replace(src, dst)

    with outputs.Outputs() as staged:
        for name in ("a.csv", "b.csv"):
            staged.write(tmp_path / name, name, lambda p: p.write_text("new"))
        monkeypatch.setattr(outputs.os, "replace", second_fails)
        with pytest.raises(OSError, match="No space"):
            staged.commit()
    assert listing(tmp_path) == ["a.csv"] and (tmp_path / "a.csv").read_bytes() == OLD


def test_symlinked_output_is_written_through_the_link(tmp_path):
    (tmp_path / "real.csv").write_bytes(OLD)
    (tmp_path / "link.csv").symlink_to("real.csv")
    with outputs.atomic_file(tmp_path / "link.csv", "w") as f:
        f.write("new")
    assert (tmp_path / "link.csv").is_symlink() and (tmp_path / "real.csv").read_text() == "new"


# ---------------------------------------------------------------------------------------
# an output that is an input, or another output: refused (exit 2), nothing written


@pytest.fixture
def run(capsys):
    def call(*args):
        code = cli.main([str(a) for a in args])
        return code, capsys.readouterr().err
    return call


def test_output_onto_the_trajectory_file_is_refused(folder, run, monkeypatch):
    monkeypatch.chdir(folder)
    (folder / "sub").mkdir()
    (folder / "link.csv").symlink_to("in.csv")
    os.link(folder / "in.csv", folder / "hard.csv")
    original = (folder / "in.csv").read_bytes()
    for out in ("in.csv", "sub/../in.csv", str(folder / "in.csv"), "link.csv", "hard.csv"):
        code, err = run("check", "in.csv", "--robot", "planar2", "--export", out)
        assert code == 2 and f"--export '{out}' is the trajectory file 'in.csv' (the same file)" in err
    assert (folder / "in.csv").read_bytes() == original
    assert listing(folder) == ["hard.csv", "in.csv", "link.csv", "sub"]


def test_plan_export_onto_its_waypoints_or_robot_file_is_refused(tmp_path, run, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "w.csv").write_text("j1,j2\n0.5,0.5\n")
    code, err = run("plan", "--robot", "planar2", "--goal", "1,1", "--method", "toppra",
                    "--waypoints", "w.csv", "--export", "w.csv")
    assert code == 2 and "--export 'w.csv' is the waypoint file 'w.csv'" in err
    assert (tmp_path / "w.csv").read_text() == "j1,j2\n0.5,0.5\n"
    # a robot YAML named .csv (any existing file is read as a robot YAML), copied with its URDF
    source = Path(models.path("planar2"))
    (tmp_path / "planar2.urdf").write_bytes(source.with_suffix(".urdf").read_bytes())
    (tmp_path / "robot.csv").write_bytes(source.read_bytes())
    code, err = run("plan", "--robot", "robot.csv", "--goal", "1,1", "--export", "robot.csv")
    assert code == 2 and "--export 'robot.csv' is the robot file 'robot.csv'" in err
    assert (tmp_path / "robot.csv").read_bytes() == source.read_bytes()


def test_two_outputs_on_one_file_are_refused(folder, run, monkeypatch):
    """--plot x.png and --html page.html where page.html links to x.png: one file, refused."""
    monkeypatch.chdir(folder)
    (folder / "x.png").write_bytes(OLD)
    (folder / "page.html").symlink_to("x.png")
    code, err = run("check", "in.csv", "--robot", "planar2", "--plot", "x.png", "--html", "page.html")
    assert code == 2 and "--plot 'x.png' and --html 'page.html' are the same file" in err, err
    assert (folder / "x.png").read_bytes() == OLD
    (folder / "sub").mkdir()
    with pytest.raises(planner.InputError, match="'a.png' and --plot 'sub/../a.png' are the same file"):
        outputs.check_outputs([("--export", None, (".csv",)), ("--html", "a.png", (".png",)),
                               ("--plot", "sub/../a.png", (".png",))], {})


def test_outputs_that_are_not_regular_files_are_refused(tmp_path, run, monkeypatch):
    monkeypatch.chdir(tmp_path)
    os.mkfifo(tmp_path / "pipe.csv")
    (tmp_path / "dir.csv").mkdir()
    for out, words in (("pipe.csv", "exists and is not a regular file (a FIFO)"),
                       ("dir.csv", "it is a directory")):
        code, err = run("plan", "--robot", "planar2", "--goal", "1,1", "--export", out)
        assert code == 2 and f"'{out}'" in err and words in err, err


def test_api_writers_refuse_their_inputs(folder):
    robot = models.load("planar2")
    trajectory = planner.io.load_trajectory(folder / "in.csv", robot)
    original = (folder / "in.csv").read_bytes()
    with pytest.raises(planner.InputError, match="is the trajectory file"):
        planner.io.export_feedforward(folder / "in.csv", robot, trajectory)
    assert (folder / "in.csv").read_bytes() == original
    assert outputs.file_inputs(robot) == {"robot file": robot.source,
                                          "robot description": robot.description}


def test_read_only_output_is_refused(tmp_path, monkeypatch):
    """A read-only target is refused (a rename would replace it); os.access is what tells, so
    it answers as for a user without write permission (root may write any file)."""
    (tmp_path / "ro.csv").write_bytes(OLD)
    os.chmod(tmp_path / "ro.csv", 0o444)
    access = os.access
    monkeypatch.setattr(outputs.os, "access", lambda path, mode: (
        False if Path(path).name == "ro.csv" and mode & os.W_OK else access(path, mode)))
    with pytest.raises(PermissionError, match="cannot write --export '.*ro.csv': the file is read-only"):
        outputs.check_output(tmp_path / "ro.csv", "--export")
    assert (tmp_path / "ro.csv").read_bytes() == OLD
