"""Hostile input files (issue 13): bounded memory and time, messages that name the value.

FIFOs and devices are refused without being opened; NPZ/NPY headers are read before any array
is loaded; time stamps and values of extreme size are refused naming the value (the bounds:
planner/samples/input_files.py, planner/samples/sampled.py)."""

from __future__ import annotations

import io as bytes_io
import os
import re
import zipfile

import numpy as np
import pytest

import planner
from planner import io
from planner.samples import input_files

from .shared import write_csv


def npy_header(shape, descr="<f8", body=b"\0" * 64) -> bytes:
    """An NPY member whose header declares ``shape`` but whose data is ``body`` only."""
    stream = bytes_io.BytesIO()
    np.lib.format.write_array_header_1_0(stream, {"descr": descr, "fortran_order": False,
                                                  "shape": shape})
    return stream.getvalue() + body


@pytest.fixture
def samples():
    """2 s of a planar2 motion at 1 kHz: t (T,), q (T, 2)."""
    t = np.linspace(0, 2, 2001)
    return t, 0.3 + 0.8 * np.sin(np.outer(t, [2.0, 2.6]))


def load(robots, path):
    return io.load_trajectory(path, robots["planar2"])


@pytest.mark.parametrize("kind", ["fifo", "device"])
def test_fifo_and_device_are_refused_quickly(robots, tmp_path, deadline, kind):
    path = tmp_path / "pipe.csv"
    if kind == "fifo":
        os.mkfifo(path)  # nobody writes: reading it would block forever
        what = "a FIFO"
    else:
        path = "/dev/zero"  # reading it would never end
        what = "a device"
    with pytest.raises(planner.InputError, match=f"is not a regular file \\({what}\\)"):
        load(robots, path)
    with pytest.raises(planner.InputError, match="not a regular file"):
        io.read_joint_vectors(path, 2)


def test_missing_file_is_still_not_found(robots, tmp_path):
    with pytest.raises(FileNotFoundError, match="not found"):
        load(robots, tmp_path / "none.csv")


def test_npz_header_claiming_745_gib_is_refused_before_loading(robots, tmp_path, deadline):
    path = tmp_path / "huge.npz"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("t.npy", npy_header((2001,), body=np.zeros(2001).tobytes()))
        archive.writestr("q.npy", npy_header((50_000_000_000, 2)))  # 745 GiB declared
    assert path.stat().st_size < 100_000
    with pytest.raises(planner.InputError, match=r"array 'q' declares shape \(50000000000, 2\) of "
                                                 r"float64, 745 GiB.*at most 2 GiB.*not loaded"):
        load(robots, path)


def test_compressed_bomb_is_refused_by_its_declared_size(robots, tmp_path, monkeypatch):
    """A small compressed file whose arrays unpack beyond the budget (here lowered to 3 MiB)."""
    monkeypatch.setattr(input_files, "MAX_INPUT_BYTES", 3 * 2**20)
    path = tmp_path / "bomb.npz"
    np.savez_compressed(path, t=np.arange(200_000) / 1000.0, q=np.zeros((200_000, 2)))
    assert path.stat().st_size < 2**20
    with pytest.raises(planner.InputError, match=r"array 'q' declares shape \(200000, 2\) of float64, "
                                                 r"3.05 MiB.*at most 3 MiB"):
        load(robots, path)
    npy = tmp_path / "w.npy"  # waypoints: a header claiming 14.9 GiB
    npy.write_bytes(npy_header((10**9, 2)))
    with pytest.raises(planner.InputError, match=r"declares shape \(1000000000, 2\) of float64, 14.9 GiB"):
        io.read_joint_vectors(npy, 2)


def test_object_arrays_are_refused_from_the_header(robots, tmp_path):
    path = tmp_path / "objects.npz"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("t.npy", npy_header((3,), descr="|O"))
    with pytest.raises(planner.InputError, match="array 't' holds Python objects"):
        load(robots, path)


def test_a_file_beyond_the_size_budget_is_refused_unread(robots, tmp_path, samples, monkeypatch):
    path = write_csv(tmp_path / "log.csv", samples[0], {"j1": samples[1][:, 0], "j2": samples[1][:, 1]})
    monkeypatch.setattr(input_files, "MAX_INPUT_BYTES", 10_000)
    monkeypatch.setattr(planner.samples.files, "_read_csv", lambda *a: pytest.fail("the file was read"))
    with pytest.raises(planner.InputError, match=r"has \d+ KiB, more than the 9.77 KiB an input file"):
        load(robots, path)


def spike(t, q):
    q = q.copy()
    q[436, 0] = 1e300
    return t, q


def late(t, q):
    return np.r_[t[:-1], 1e300], q


ODD = {  # how a file goes wrong -> (its samples, the message: literal text)
    "a value of 1e300": (spike, "q of joint j1 (column j1) is 1e+300 rad at sample 436 (t = 0.436 s): "
                                "beyond the 1e+05 rad"),
    "a last time stamp of 1e300 s": (late, "t[2000] = 1e+300 s, 1e+300 s after the first stamp: a log "
                                           "may span at most 1e+07 s"),
    "t in milliseconds": (lambda t, q: (1234567.0 + 1000 * t, q),
                          "t advances by 1 per sample (median step, from t = 1234567)"),
}


@pytest.mark.parametrize("case", ODD)
def test_extreme_values_and_times_name_the_value(robots, tmp_path, samples, deadline, case):
    change, words = ODD[case]
    t, q = change(*samples)
    path = write_csv(tmp_path / "odd.csv", t, {"j1": q[:, 0], "j2": q[:, 1]})
    with pytest.raises(planner.InputError, match=re.escape(words)):
        load(robots, path)
    if case == "t in milliseconds":
        with pytest.raises(planner.InputError, match="if t is in milliseconds, divide it by 1000"):
            load(robots, path)


def test_extreme_derivative_column_names_the_value(robots, tmp_path, samples):
    t, q = samples
    q_dot = np.gradient(q, t, axis=0)
    q_dot[7, 1] = -1e200
    path = write_csv(tmp_path / "d.csv", t, {"j1": q[:, 0], "j2": q[:, 1], "q_dot_j1": q_dot[:, 0],
                                             "q_dot_j2": q_dot[:, 1]})
    with pytest.raises(planner.InputError, match=r"q_dot of joint j2 \(column q_dot_j2\) is -1e\+200 "
                                                 r"rad/s at sample 7.*beyond 1e\+100"):
        load(robots, path)


def test_a_50_mb_log_is_within_the_budget(tmp_path):
    """The budget is generous: a 50 MB log passes the file check (it is not read here)."""
    path = tmp_path / "big.csv"
    with open(path, "wb") as f:
        f.truncate(50 * 10**6)
    assert input_files.require_input_file(path, "trajectory") == 50 * 10**6
    assert input_files.MAX_INPUT_BYTES == 2 * 1024**3
