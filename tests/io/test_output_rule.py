"""One output rule for every command (planner.io.outputs, issue 20): check, plan, batch and size
refuse, before any work, an output that is one of the run's inputs (the same path, a hard link,
a symbolic link) or another output of the run; a read-only output file whoever runs the
command (root included: os.access says yes to root); staging entries of a killed run are never
inputs and are swept by the next run of the same output, while a live run's are kept."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import models
import planner.batch.commands  # noqa: F401 -- imported before a child drops its privileges
import planner.batch.executors
import planner.batch.sizing  # noqa: F401 -- bound run_tasks before the fixture patches it
from planner import cli
from planner.io import outputs

from ..privileges import is_root, main_output, shared_folder, unprivileged

ROOT = Path(__file__).resolve().parents[2]
CATALOGUE = ROOT / "examples" / "lbr2_drives_catalogue.yaml"


@pytest.fixture
def folder(tmp_path, monkeypatch):
    """planar2's files copied, a 2 s log in.csv, a catalogue for planar2; the current folder."""
    source = Path(models.path("planar2"))
    for suffix in (".yaml", ".urdf"):
        shutil.copy(source.with_suffix(suffix), tmp_path / f"robot{suffix}")
    (tmp_path / "robot.yaml").write_text((tmp_path / "robot.yaml").read_text().replace("planar2.urdf", "robot.urdf"))
    t = np.linspace(0, 2, 401)
    q = 0.3 + 0.5 * np.sin(np.outer(t, [2.0, 2.6]))
    np.savetxt(tmp_path / "in.csv", np.column_stack([t, q]), delimiter=",", header="t,j1,j2", comments="",
               fmt="%.17g")
    (tmp_path / "drives.yaml").write_text("joints:\n  j1:\n    - {name: d, reduction: 120, rotor_inertia: 3e-5, "
                                          "max_motor_torque: 0.5, max_motor_velocity: 400, stiffness: 2000}\n")
    (tmp_path / "link.csv").symlink_to("in.csv")
    os.link(tmp_path / "in.csv", tmp_path / "hard.csv")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(planner.batch.executors, "run_tasks", lambda *a: pytest.fail("work started"))
    monkeypatch.setattr(cli, "_library", lambda: pytest.fail("work started"))
    return tmp_path


def snapshot(folder):
    return {p.name: (p.read_bytes() if p.is_file() else None) for p in sorted(folder.iterdir())}


def refused(argv, *words, capsys):
    code = cli.main(argv)
    err = capsys.readouterr().err
    assert code == 2, (argv, err)
    assert err.startswith("limit-check: error: ") and err.count("\n") == 1 and "Traceback" not in err, err
    for word in words:
        assert word in err, err
    return err


BATCH = ["batch", "in.csv", "--robot", "robot.yaml", "--workers", "0", "--quiet"]
SIZE = ["size", "--robot", "robot.yaml", "--motions", "in.csv", "--catalogue", "drives.yaml", "--workers", "0",
        "--quiet"]


@pytest.mark.parametrize("argv, words", [
    (BATCH + ["--csv", "in.csv"], ["--csv 'in.csv' is the trajectory file 'in.csv'"]),
    (BATCH + ["--csv", "link.csv"], ["--csv 'link.csv' is the trajectory file 'in.csv'"]),
    (BATCH + ["--json", "hard.csv"], ["--json 'hard.csv' is the trajectory file 'in.csv'"]),
    (BATCH + ["--json", "robot.yaml"], ["--json 'robot.yaml' is the robot file"]),
    (BATCH + ["--csv", "sub/../robot.urdf"], ["--csv 'sub/../robot.urdf' is the robot description"]),
    (BATCH + ["--csv", "rows.out", "--json", "rows.out"], ["--csv 'rows.out' and --json 'rows.out' are the same file"]),
    (BATCH + ["--csv", "-", "--json", "-"], ["--csv and --json both print to standard output"]),
    (SIZE + ["--json", "in.csv"], ["--json 'in.csv' is the trajectory file 'in.csv'"]),
    (SIZE + ["--output", "robot.yaml"], ["--output 'robot.yaml' is the robot file"]),
    (SIZE + ["--output", "drives.yaml"], ["--output 'drives.yaml' is the catalogue file 'drives.yaml'"]),
    (SIZE + ["--json", "x.yaml", "--output", "x.yaml"], ["--json 'x.yaml' and --output 'x.yaml' are the same file"]),
    (["check", "in.csv", "--robot", "robot.yaml", "--export", "hard.csv"], ["--export 'hard.csv' is the trajectory file"]),
    (["plan", "--robot", "robot.yaml", "--goal", "1,1", "--plot", "robot.urdf"], ["must end in .png"]),
    (["plan", "--robot", "robot.yaml", "--goal", "1,1", "--html", "robot.html", "--export", "robot.yaml"],
     ["must end in .csv or .npz"]),
])
def test_every_command_refuses_an_output_onto_an_input_or_another_output(folder, capsys, argv, words):
    """Before any work (no check runs, no file changes), exit 2 naming both paths."""
    (folder / "sub").mkdir()
    before = snapshot(folder)
    refused(argv, *words, capsys=capsys)
    assert snapshot(folder) == before


def test_an_output_onto_the_robot_of_a_bundled_name_is_refused(folder, capsys, monkeypatch):
    """--robot planar2 (a name): its YAML and URDF are inputs once the robot is known."""
    monkeypatch.setattr(planner.batch.executors, "local_cluster", lambda *a: pytest.fail("work started"))
    urdf = models.path("planar2").with_suffix(".urdf")
    before = urdf.read_bytes()
    refused(["batch", "in.csv", "--robot", "planar2", "--workers", "0", "--csv", str(urdf)],
            "is the robot description", capsys=capsys)
    assert urdf.read_bytes() == before


# ---------------------------------------------------------------------------------------
# read-only outputs: refused whoever runs the command


def read_only_cases(base: Path) -> list[list[str]]:
    robot = str(models.path("planar2"))
    log = str(base / "in.csv")
    return [["check", log, "--robot", robot, "--export", str(base / "ro.csv")],
            ["plan", "--robot", robot, "--goal", "1,1", "--plot", str(base / "ro.png")],
            ["batch", log, "--robot", robot, "--workers", "0", "--csv", str(base / "ro.csv")],
            ["size", "--robot", robot, "--motions", log, "--catalogue", str(CATALOGUE), "--json",
             str(base / "ro.json")],
            ["batch", log, "--robot", robot, "--workers", "0", "--json", str(base / "ro_dir" / "rows.json")]]


def prepare_read_only(base: Path, owner_writable: bool = False) -> None:
    """ro.csv, ro.png, ro.json: mode 0444 (or 0644: writable by their owner, root); ro_dir 0555."""
    np.savetxt(base / "in.csv", np.column_stack([np.arange(3) / 100, np.zeros((3, 2))]), delimiter=",",
               header="t,j1,j2", comments="")
    os.chmod(base / "in.csv", 0o644)
    for name in ("ro.csv", "ro.png", "ro.json"):
        (base / name).write_bytes(b"old")
        os.chmod(base / name, 0o644 if owner_writable else 0o444)
    (base / "ro_dir").mkdir()
    os.chmod(base / "ro_dir", 0o755 if owner_writable else 0o555)


@pytest.mark.skipif(not is_root(), reason="needs root (CI runs as root)")
def test_root_is_refused_a_read_only_output(monkeypatch):
    """As root, where os.access allows everything: every command refuses a file of mode 0444
    and a directory of mode 0555 before any work; nothing changes."""
    monkeypatch.setattr(planner.batch.executors, "run_tasks", lambda *a: pytest.fail("work started"))
    monkeypatch.setattr(cli, "_library", lambda: pytest.fail("work started"))
    with shared_folder() as base:
        prepare_read_only(base)
        for argv in read_only_cases(base):
            code, err = main_output(cli.main, argv)
            assert code == 2 and ("the file is read-only" in err or "is not writable" in err), (argv, err)
        assert all((base / n).read_bytes() == b"old" for n in ("ro.csv", "ro.png", "ro.json"))
        assert sorted(p.name for p in base.iterdir()) == ["in.csv", "ro.csv", "ro.json", "ro.png", "ro_dir"]


def test_an_unprivileged_user_is_refused_a_file_it_cannot_write():
    """As user nobody (a child process that dropped root's privileges): files of mode 0644
    owned by root, in a folder everybody may write (a rename would replace them), are refused
    as read-only, and so is a directory of mode 0755; root may write the same files."""
    with shared_folder() as base:
        prepare_read_only(base, owner_writable=True)

        def as_nobody():
            return [main_output(cli.main, argv) for argv in read_only_cases(base)]
        for code, err in unprivileged(as_nobody):
            assert code == 2 and ("the file is read-only" in err or "is not writable" in err), err
        assert all((base / n).read_bytes() == b"old" for n in ("ro.csv", "ro.png", "ro.json"))
        if is_root():  # the owner (root) may write them
            for name in ("ro.csv", "ro.png", "ro.json"):
                outputs.check_output(base / name, "--export")
            outputs.check_output(base / "ro_dir" / "rows.json", "--json")


# ---------------------------------------------------------------------------------------
# staging entries of a killed run


KILLED_MIDWAY = """
import os, signal, sys
from planner import cli
def killed(fd):  # the outputs are being written: the process is killed outright
    os.kill(os.getpid(), signal.SIGKILL)
os.fsync = killed
sys.exit(cli.main(sys.argv[1:]))
"""


def test_a_killed_runs_staging_files_are_no_inputs_and_the_next_run_sweeps_them(tmp_path, capsys):
    """A run killed by SIGKILL while it writes --export ff.csv leaves its staging entries
    (.ff.csv.<random>.partial...): `batch DIR` takes none of them for an input; the next run
    that writes ff.csv removes them; a staging entry a live process holds stays."""
    t = np.linspace(0, 2, 401)
    np.savetxt(tmp_path / "in.csv", np.column_stack([t, 0.3 + 0.5 * np.sin(np.outer(t, [2.0, 2.6]))]),
               delimiter=",", header="t,j1,j2", comments="", fmt="%.17g")
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    run = subprocess.run([sys.executable, "-c", KILLED_MIDWAY, "check", "in.csv", "--robot", "planar2",
                          "--export", "ff.csv", "--plot", "ff.png"], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == -signal.SIGKILL, run.stderr
    left = sorted(p.name for p in tmp_path.iterdir() if p.name != "in.csv")
    assert left and all(outputs.is_staging(name) and name.startswith(".ff.csv.") for name in left), left
    # a staged file named as before issue 20, ending like an input: no input either
    (tmp_path / ".ff.csv.fedcba987654.partial.csv").write_bytes((tmp_path / "in.csv").read_bytes())
    # an older run's staged file of another output, held by a live process: kept by everybody
    live = tmp_path / ".rows.csv.0123456789ab.partial.csv"
    live.write_text("t,j1,j2\n")
    import fcntl
    holder = os.open(live, os.O_RDONLY)
    fcntl.flock(holder, fcntl.LOCK_EX)
    try:
        assert cli.main(["batch", str(tmp_path), "--robot", "planar2", "--workers", "0", "--json", "-",
                         "--quiet"]) == 0
        rows = json.loads(capsys.readouterr().out)
        assert [r["file"] for r in rows] == [str(tmp_path / "in.csv")]
        assert cli.main(["check", str(tmp_path / "in.csv"), "--robot", "planar2", "--export",
                         str(tmp_path / "ff.csv")]) == 0
        assert sorted(p.name for p in tmp_path.iterdir()) == [live.name, "ff.csv", "in.csv"]
        assert cli.main(["batch", str(tmp_path / "in.csv"), "--robot", "planar2", "--workers", "0",
                         "--csv", str(tmp_path / "rows.csv"), "--quiet"]) == 0
        assert live.exists()  # its holder lives
    finally:
        os.close(holder)
    assert cli.main(["batch", str(tmp_path / "in.csv"), "--robot", "planar2", "--workers", "0",
                     "--csv", str(tmp_path / "rows.csv"), "--quiet"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ff.csv", "in.csv", "rows.csv"]
