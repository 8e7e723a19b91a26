"""`limit-check batch` bounded in resources and time, and silent about nothing (issue 20):
workers bounded by the CPUs; --timeout honoured at every step of reaching a scheduler (a
server that accepts and never answers, one that answers HTTP 400, a scheduler without
workers); an empty --scheduler refused; every entry of a folder that looks like an input gets
a row. Servers here are threads of this process; timeouts are 1 s."""

from __future__ import annotations

import contextlib
import json
import os
import socket
import threading
import time

import numpy as np
import pytest

import models
import planner.batch.executors
from planner import batch, cli, filtered_step
from planner.io import export_feedforward


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    path = tmp_path_factory.mktemp("log") / "ok.csv"
    export_feedforward(path, models.load("planar2"), filtered_step([0.0] * 2, [1.0] * 2, duration=2.0))
    return path


def refused(argv, words, capsys):
    code = cli.main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.startswith("limit-check: error: ") and err.count("\n") == 1 and "Traceback" not in err, err
    assert words in err, err
    return err


def test_workers_beyond_the_cpus_are_refused_before_any_process_starts(log, capsys, monkeypatch):
    """--workers 10000 went to Dask as it was (ten thousand processes)."""
    cpus = batch.available_cpus()
    assert 1 <= cpus <= (os.cpu_count() or 1)
    monkeypatch.setattr(planner.batch.executors, "_distributed", lambda: pytest.fail("Dask started"))
    refused(["batch", str(log), "--robot", "planar2", "--workers", "10000"],
            f"10000 workers, but this process may use {cpus} CPU(s)", capsys)
    with pytest.raises(planner.InputError, match=f"use at most {cpus}"):
        with batch.local_cluster(cpus + 1):
            pass


def test_an_empty_scheduler_is_refused(log, capsys, monkeypatch):
    """--scheduler= started a local cluster without a word."""
    monkeypatch.setattr(planner.batch.executors, "_distributed", lambda: pytest.fail("Dask started"))
    refused(["batch", str(log), "--robot", "planar2", "--scheduler="], "the Dask scheduler's address is empty", capsys)
    refused(["batch", str(log), "--robot", "planar2", "--scheduler", "  "], "address is empty", capsys)


@contextlib.contextmanager
def server(answer: bytes | None):
    """A TCP server on 127.0.0.1 that accepts, reads what comes, and answers ``answer`` (None:
    never answers); yields its tcp:// address."""
    listener = socket.create_server(("127.0.0.1", 0))
    stop, held = threading.Event(), []

    def serve():
        listener.settimeout(0.1)
        while not stop.is_set():
            try:
                conn, _ = listener.accept()
            except (TimeoutError, OSError):
                continue
            held.append(conn)
            if answer is not None:
                conn.settimeout(1.0)
                with contextlib.suppress(OSError):
                    conn.recv(65536)
                    conn.sendall(answer)
    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{listener.getsockname()[1]}"
    finally:
        stop.set()
        thread.join(5)
        for conn in held:
            conn.close()
        listener.close()


@pytest.mark.parametrize("answer, words", [
    (None, "did not answer within 1 s (--timeout)"),
    (b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\nConnection: close\r\n\r\n",
     "does not answer as a Dask scheduler"),
])
def test_a_scheduler_that_is_not_one_is_refused_within_the_timeout(log, capsys, deadline, answer, words):
    """A server that accepts and never answers hung past --timeout; one answering HTTP 400
    was an internal error (a MemoryError of 3 EiB, the reply's bytes read as a length)."""
    with server(answer) as address:
        start = time.perf_counter()
        refused(["batch", str(log), "--robot", "planar2", "--scheduler", address, "--timeout", "1"], words, capsys)
        assert time.perf_counter() - start < 10


def test_a_scheduler_without_workers_is_refused_within_the_timeout(log, capsys, deadline):
    import distributed

    with distributed.LocalCluster(n_workers=0, processes=False, protocol="tcp", host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        start = time.perf_counter()
        refused(["batch", str(log), "--robot", "planar2", "--scheduler", cluster.scheduler_address, "--timeout", "1"],
                "has no worker (none joined within 1 s", capsys)
        assert time.perf_counter() - start < 10


def test_checks_wait_for_a_worker_at_most_the_timeout(log, capsys, monkeypatch, deadline):
    """A remote cluster whose workers all went away (no nanny to restart them) was waited on
    forever: the checks still waiting become error rows once the cluster has had no worker for
    --timeout (exit 2), in the library after ``patience``."""
    import distributed

    with distributed.LocalCluster(n_workers=1, processes=False, protocol="tcp", host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        connect = planner.batch.executors.connect

        @contextlib.contextmanager
        def connect_then_lose_the_workers(address, timeout):
            with connect(address, timeout) as client:
                cluster.scale(0)
                while client.scheduler_info(n_workers=0)["n_workers"]:
                    time.sleep(0.05)
                yield client

        monkeypatch.setattr(planner.batch.executors, "connect", connect_then_lose_the_workers)
        start = time.perf_counter()
        code = cli.main(["batch", str(log), str(log), "--robot", "planar2", "--scheduler",
                         cluster.scheduler_address, "--timeout", "1", "--json", "-", "--quiet"])
        assert time.perf_counter() - start < 15
        out = capsys.readouterr()
        assert code == 2, out.err
        rows = json.loads(out.out)
        assert [r["verdict"] for r in rows] == ["error", "error"]
        assert all(f"has had no worker for 1 s" in r["error"] for r in rows), rows
        with distributed.Client(cluster) as client:
            work = planner.batch.executors.tasks("planar2", [str(log)], client, 0.0, 1000.0)
            (i, outcome), = planner.batch.executors.run_tasks(client, work, patience=0.5)
        assert i == 0 and outcome.row.error.startswith("not checked: the Dask cluster at ")


def test_every_entry_of_a_folder_that_looks_like_an_input_gets_a_row(log, tmp_path, capsys, deadline):
    """A /dev/zero link, a dangling link, a FIFO and a folder named .csv were skipped without a
    word (one row, exit 0): each gets its error row (exit 2), none blocks; a ROS 2 bag folder is
    one input; staging files of an unfinished write are no inputs; other names are not."""
    folder = tmp_path / "library"
    folder.mkdir()
    (folder / "ok.csv").write_bytes(log.read_bytes())
    (folder / "zero.csv").symlink_to("/dev/zero")
    (folder / "dangling.npz").symlink_to("nowhere.npz")
    os.mkfifo(folder / "pipe.csv")
    (folder / "dir.csv").mkdir()
    (folder / "bag").mkdir()
    (folder / "bag" / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    (folder / ".ok.csv.0123456789ab.partial.csv").write_bytes(log.read_bytes())
    (folder / "notes.txt").write_text("not an input")
    assert cli.main(["batch", str(folder), "--robot", "planar2", "--workers", "0", "--json", "-", "--quiet"]) == 2
    rows = {os.path.basename(r["file"]): r for r in json.loads(capsys.readouterr().out)}
    assert sorted(rows) == ["bag", "dangling.npz", "dir.csv", "ok.csv", "pipe.csv", "zero.csv"]
    assert rows["ok.csv"]["verdict"] == "feasible"
    expected = {"zero.csv": "is not a regular file (a device)", "pipe.csv": "is not a regular file (a FIFO)",
                "dangling.npz": "is a symbolic link to 'nowhere.npz', which does not exist",
                "dir.csv": "a directory, but not a ROS 2 bag", "bag": "not a readable ROS 2 bag"}
    for name, words in expected.items():
        assert rows[name]["verdict"] == "error" and words in rows[name]["error"], rows[name]
    np.testing.assert_equal(sorted(p.name for p in folder.iterdir())[0], ".ok.csv.0123456789ab.partial.csv")
