"""Batch checks (planner.batch): rows against serial `limit-check check` runs, on a real Dask
LocalCluster (2 worker processes on 127.0.0.1), a process pool, a killed worker, the command
(`limit-check batch`)."""

from __future__ import annotations

import concurrent.futures
import csv
import io
import json
import multiprocessing
import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest

import models
import planner
from planner import batch, cli
from planner.io import export_feedforward

ROBOT = "arm3"
# one pytest-xdist worker runs this module: the library's serial rows and the Dask cluster
# (module fixtures, tens of seconds) are computed once, not on each worker
pytestmark = pytest.mark.xdist_group("batch")


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    """A small motion library of arm3: exported feed-forwards (feasible and violated), files
    that cannot be checked, and trajectory objects."""
    d = tmp_path_factory.mktemp("library")
    robot = models.load(ROBOT)
    files = []
    for name, duration in (("slow", 2.0), ("fast", 1.0), ("faster", 0.6)):
        step = planner.filtered_step([0.0] * 3, [1.0, -0.5, 0.8], order=16, duration=duration)
        export_feedforward(d / f"{name}.csv", robot, step)
        files.append(str(d / f"{name}.csv"))
    # an NPZ: half the step of the CSVs over 1.5 s (a 3 s one took 3.5 times the check time)
    export_feedforward(d / "slow.npz", robot, planner.filtered_step([0.0] * 3, [0.5] * 3, duration=1.5))
    files.insert(1, str(d / "slow.npz"))
    (d / "garbage.csv").write_text("t,j1,j2,j3\n0,0,0,0\n0.001,abc,0,0\n")
    planar = models.load("planar2")  # joints j1, j2: not arm3's
    export_feedforward(d / "planar2.csv", planar, planner.filtered_step([0.0] * 2, [1.0] * 2, duration=2.0))
    files += [str(d / "garbage.csv"), str(d / "missing.csv"), str(d / "planar2.csv")]
    return d, files


@pytest.fixture(scope="module")
def serial_rows(library):
    return planner.check_many(ROBOT, library[1])


@pytest.fixture(scope="module")
def client():
    with batch.local_cluster(min(2, batch.available_cpus())) as c:  # no more workers than CPUs
        yield c


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _cli_check(capsys, path):
    code = cli.main(["check", path, "--robot", ROBOT, "--json"])
    out = capsys.readouterr()
    return code, out.out, out.err


def _assert_same_rows(rows, reference):
    assert [r.file for r in rows] == [r.file for r in reference]
    for r, s in zip(rows, reference):
        assert (r.verdict, r.binding, r.error) == (s.verdict, s.binding, s.error), r.file
        if s.headroom_percent is None:
            assert r.headroom_percent is None and r.duration is None
        else:
            assert r.headroom_percent == pytest.approx(s.headroom_percent, abs=1e-12, rel=0)
            assert r.duration == pytest.approx(s.duration, abs=1e-12, rel=0)


def test_serial_rows_equal_limit_check_check(library, serial_rows, capsys):
    """Every row is what a serial `limit-check check FILE --json` run says: verdict, binding
    (the worst check), its headroom, the duration; an error row carries its message."""
    _, files = library
    assert [r.file for r in serial_rows] == files
    verdicts = [r.verdict for r in serial_rows]
    assert verdicts == ["feasible", "feasible", "violated", "violated", "error", "error", "error"]
    for path, row in zip(files, serial_rows):
        code, out, err = _cli_check(capsys, path)
        if row.verdict == "error":
            assert code == 2 and json.loads(out)["error"] == row.error  # --json: an object on every exit
            assert err.strip() == f"limit-check: error: {row.error}"
            assert row.binding == "" and row.headroom_percent is None and row.duration is None
            continue
        data = json.loads(out)
        assert code == (0 if row.verdict == "feasible" else 1)
        assert data["feasible"] == (row.verdict == "feasible")
        worst = min(data["checks"], key=lambda c: c["margin_percent"])  # margin 0: allowed 100 %
        assert row.binding == f"{worst['joint']} {worst['quantity'].replace('_', ' ').replace('position', 'joint position')}"
        assert row.headroom_percent == pytest.approx(worst["margin_percent"], abs=1e-12, rel=0)
        assert row.duration == pytest.approx(data["duration"], abs=1e-12, rel=0)
        assert row.error == ""
    messages = {Path(r.file).name: r.error for r in serial_rows if r.error}
    assert "not found" in messages["missing.csv"]
    assert "abc" in messages["garbage.csv"]
    assert "j1" in messages["planar2.csv"] or "column" in messages["planar2.csv"]


def test_local_cluster_gives_the_serial_rows(library, serial_rows, client):
    assert len(client.scheduler_info()["workers"]) == 2
    for address in client.scheduler_info()["workers"]:
        assert address.startswith("tcp://127.0.0.1:")
    rows = planner.check_many(ROBOT, library[1], executor=client)
    _assert_same_rows(rows, serial_rows)
    # as they arrive: every index once
    seen = sorted(i for i, _ in planner.iter_check_many(ROBOT, library[1], client))
    assert seen == list(range(len(library[1])))


def test_process_pool_gives_the_serial_rows(library, serial_rows):
    pick = [0, 2, 5]  # feasible, violated, missing
    with concurrent.futures.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        rows = planner.check_many(models.load(ROBOT), [library[1][i] for i in pick], executor=pool)
    _assert_same_rows(rows, [serial_rows[i] for i in pick])


def test_a_robot_with_payloads_travels_with_them(client):
    """A robot made with with_payload() reaches the workers with its payloads: the rows equal
    the serial ones, and differ from those of the bare robot (the payload matters)."""
    robot = models.load(ROBOT).with_payload(2.5, com=(0.02, 0.0, 0.05), inertia=np.diag([2e-3, 2e-3, 1e-3]))
    motions = [planner.filtered_step([0.0] * 3, [1.0, -0.5, 0.8], duration=1.2)]
    serial = planner.check_many(robot, motions)
    _assert_same_rows(planner.check_many(robot, motions, executor=client), serial)
    spec = planner.RobotSpec.of(robot)
    assert hash(spec) == hash(planner.RobotSpec.of(robot)) and len(spec.payloads) == 1
    bare = planner.check_many(models.load(ROBOT), motions)
    assert bare[0].headroom_percent != pytest.approx(serial[0].headroom_percent, abs=1e-6)


def test_trajectory_objects_travel(client):
    """Trajectories go to the workers as objects (a Ruckig trajectory without its unpicklable
    ruckig.Trajectory); a robot object travels as its YAML spec."""
    robot = models.load(ROBOT)
    motions = [planner.filtered_step([0.0] * 3, [1.0] * 3, duration=1.5),
               planner.ruckig_trajectory([0.0] * 3, [0.5] * 3, max_velocity=1.0, max_acceleration=3.0,
                                         max_jerk=20.0, smoothness=robot.required_order + 1)]
    serial = planner.check_many(robot, motions)
    assert [r.file for r in serial] == ["motion[0]", "motion[1]"]
    assert all(r.verdict in ("feasible", "violated") for r in serial)
    direct = [planner.check_limits(robot, m) for m in motions]
    for row, report in zip(serial, direct):
        assert row.headroom_percent == report.worst.margin_percent
    _assert_same_rows(planner.check_many(robot, motions, executor=client), serial)
    assert hasattr(motions[1], "ruckig")  # the caller's object is left as it was


def test_killed_worker_loses_no_result(client):
    """A worker process killed (SIGKILL) while it runs a check: Dask runs its tasks again on
    the other worker and the restarted one; every row arrives, equal to the serial rows."""
    motions = [planner.filtered_step([0.0] * 3, [1.0, -0.5, 0.5 + 0.05 * k], duration=3.0)
               for k in range(4)]  # ~0.4 s per check at 3 kHz
    serial = planner.check_many(ROBOT, motions, rate=3000.0)
    pids_before = client.run(os.getpid)
    results = planner.iter_check_many(ROBOT, motions, client, rate=3000.0)
    rows = {}
    i, row = next(results)
    rows[i] = row
    victim = None
    deadline = time.time() + 20
    while victim is None and time.time() < deadline:
        busy = {w: keys for w, keys in client.processing().items() if keys}
        victim = next(iter(busy), None)
        if victim is None:
            time.sleep(0.01)
    assert victim is not None, "no worker was running a check"
    os.kill(pids_before[victim], signal.SIGKILL)
    for i, row in results:
        rows[i] = row
    assert sorted(rows) == list(range(len(motions)))
    _assert_same_rows([rows[i] for i in range(len(motions))], serial)
    assert pids_before[victim] not in client.run(os.getpid).values()


# ---------------------------------------------------------------------------------------
# the command: `limit-check batch` (planner.batch.commands)


def test_command_table_csv_json_and_exit_status(library, serial_rows, tmp_path, capsys):
    d, files = library
    out_csv, out_json = tmp_path / "rows.csv", tmp_path / "rows.json"
    code = cli.main(["batch", *files, "--robot", ROBOT, "--workers", "0", "--csv", str(out_csv),
                     "--json", str(out_json)])
    out = capsys.readouterr()
    assert code == 2  # some error rows
    lines = out.out.splitlines()
    assert lines[0].split()[:3] == ["file", "verdict", "binding"]
    assert [line.split()[1] for line in lines[2:]] == [r.verdict for r in serial_rows]
    assert "limit-check batch: 7/7 checked (2 feasible, 2 violated, 3 error)" in out.err
    assert "Traceback" not in out.err
    with out_csv.open(newline="") as f:
        table = list(csv.DictReader(f))
    assert list(table[0]) == list(batch.FIELDS)
    for cells, row in zip(table, serial_rows):
        assert cells["file"] == row.file and cells["verdict"] == row.verdict and cells["error"] == row.error
        assert cells["headroom_percent"] == ("" if row.headroom_percent is None else repr(row.headroom_percent))
        if row.headroom_percent is not None:
            assert float(cells["headroom_percent"]) == row.headroom_percent
    assert json.loads(out_json.read_text()) == [r.to_dict() for r in serial_rows]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rows.csv", "rows.json"]  # no temp files
    assert out_csv.stat().st_mode & 0o777 == 0o666 & ~_umask()

    assert cli.main(["batch", files[0], files[1], "--robot", ROBOT, "--workers", "0", "--quiet"]) == 0
    capsys.readouterr()
    # some violated, none in error: 1; --json -: the rows as JSON on stdout
    assert cli.main(["batch", files[0], files[2], "--robot", ROBOT, "--workers", "0", "--json", "-"]) == 1
    assert json.loads(capsys.readouterr().out) == [serial_rows[0].to_dict(), serial_rows[2].to_dict()]
    # a directory stands for its .csv and .npz files, sorted
    folder = tmp_path / "folder"
    folder.mkdir()
    for name in ("b.csv", "a.npz", "notes.txt"):
        (folder / name).write_text("t\n")
    assert cli.main(["batch", str(folder), "--robot", ROBOT, "--workers", "0", "--csv", "-", "--quiet"]) == 2
    listed = [r["file"] for r in csv.DictReader(io.StringIO(capsys.readouterr().out))]
    assert listed == [str(folder / "a.npz"), str(folder / "b.csv")]


def test_command_bad_input_is_one_line_and_writes_nothing(library, tmp_path, capsys):
    files = library[1]
    target = tmp_path / "rows.csv"
    for argv, message in (
            (["--robot", "nope"], "unknown robot 'nope'"),
            (["--robot", str(tmp_path / "none.yaml")], "not found"),
            (["--robot", ROBOT, "--workers", "-1"], "--workers"),
            (["--robot", ROBOT, "--workers", "2", "--scheduler", "tcp://127.0.0.1:9"], "not allowed with"),
            (["--robot", ROBOT, "--margin", "1.5"], "--margin"),
            (["--robot", ROBOT, "--workers", "0", "--csv", str(tmp_path / "no" / "rows.csv")], "cannot write --csv")):
        code = cli.main(["batch", files[0], *argv, "--csv", str(target)] if "--csv" not in argv
                        else ["batch", files[0], *argv])
        err = capsys.readouterr().err
        assert code == 2, argv
        assert err.startswith("limit-check: error: ") and message in err and err.count("\n") == 1, err
        assert not target.exists()
    assert list(tmp_path.iterdir()) == []


def test_command_on_a_scheduler(library, serial_rows, client, tmp_path, capsys):
    """--scheduler ADDRESS: the same rows from the cluster of that scheduler."""
    out = tmp_path / "rows.json"
    pick = [0, 3, 4]  # feasible, violated, unparsable
    code = cli.main(["batch", *[library[1][i] for i in pick], "--robot", ROBOT, "--scheduler",
                     client.scheduler.address, "--json", str(out), "--quiet"])
    capsys.readouterr()
    assert code == 2
    assert json.loads(out.read_text()) == [serial_rows[i].to_dict() for i in pick]
    assert cli.main(["batch", library[1][0], "--robot", ROBOT, "--scheduler", "tcp://127.0.0.1:9",
                     "--timeout", "1"]) == 2
    assert "cannot connect to the Dask scheduler at tcp://127.0.0.1:9" in capsys.readouterr().err


def test_subcommands_plug_into_limit_check(library, capsys):
    """limit-check has `batch` and `size` (add_batch_parser / add_size_parser on the
    subparsers of cli.build_parser()), and run() calls args.handler."""
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    assert {"batch", "size"} <= set(sub.choices)
    for name in ("batch", "size"):  # limit-check's rule: every option's help has an example
        for action in sub.choices[name]._actions:
            if action.option_strings and action.dest not in ("help", "quiet"):
                assert action.help and "e.g." in action.help, (name, action.option_strings)
    args = parser.parse_args(["batch", library[1][1], "--robot", ROBOT, "--workers", "0", "--quiet"])
    assert cli.run(args) == 0
    assert args.handler(args) == 0
    assert "feasible" in capsys.readouterr().out
    with pytest.raises(planner.InputError, match="--workers"):
        parser.parse_args(["batch", library[1][0], "--robot", ROBOT, "--workers", "x"])


def test_sizing_on_the_cluster_equals_serial(client):
    """Drive sizing runs its checks on the same executor, with the same answer."""
    drive = dict(reduction=100, rotor_inertia=2.0e-5, stiffness=1.0e3, max_motor_torque=0.4)
    catalogue = {"joints": {"j2": [{"name": "as is", **drive, "max_motor_velocity": 400, "cost": 1},
                                   {"name": "faster", **drive, "max_motor_velocity": 500, "cost": 2}]}}
    motions = [planner.filtered_step([0.0, 0.0], [0.5, 1.0], duration=1.0)]  # j2 too fast as it is
    serial = planner.size_drives("planar2", motions, catalogue)
    parallel = planner.size_drives("planar2", motions, catalogue, executor=client)
    assert parallel.to_dict() == serial.to_dict()
    assert [t.passed for t in parallel.choices["j2"].trials] == [False, True]
    assert parallel.choices["j2"].candidate.name == "faster"


def test_api_refuses_bad_arguments(library):
    with pytest.raises(planner.InputError, match="executor"):
        planner.check_many(ROBOT, library[1][:1], executor=object())
    with pytest.raises(planner.InputError, match="margin"):
        planner.check_many(ROBOT, library[1][:1], margin=1.0)
    with pytest.raises(planner.InputError, match="motion 0"):
        planner.check_many(ROBOT, [42])
    with pytest.raises(planner.InputError, match="unknown robot"):
        planner.check_many("nope", library[1][:1])


def test_robot_spec_with_changed_drives(tmp_path):
    spec = planner.RobotSpec.of("arm3").with_drives({"j2": {"max_motor_velocity": 600}})
    assert spec == planner.RobotSpec.of("arm3").with_drives({"j2": {"max_motor_velocity": 600.0}})
    robot = batch.load_robot(spec)
    assert robot.name == "arm3" and robot.max_motor_velocity[1] == 600.0
    assert batch.load_robot(spec) is robot  # cached per process
    import dynamics

    copy = dynamics.ElasticRobot.from_file(spec.write_yaml(tmp_path / "arm3.yaml"))
    assert np.array_equal(copy.max_motor_velocity, robot.max_motor_velocity)
    with pytest.raises(ValueError, match="joint 'j9'"):
        batch.load_robot(planner.RobotSpec.of("arm3").with_drives({"j9": {"stiffness": 1.0}}))
