"""Every decompressed or expanded size bounded before it is allocated (issue 20), through the
public readers and the command line: NPZ members whatever their names, a CSV header of 17 MB,
an MCAP bag whose zstd chunk inflates to 1 GiB (or claims less than it holds), compressed
rosbag2 folders, large waypoint files; and the damaged NPZ members that were internal errors."""

from __future__ import annotations

import io as bytes_io
import struct
import tracemalloc
import zipfile

import numpy as np
import pytest

import planner
from planner import io
from planner.samples import bags
from planner.cli import main
from planner.samples.bags import MAX_CHUNK_BYTES

from .shared import write_csv


def npy(array: np.ndarray) -> bytes:
    stream = bytes_io.BytesIO()
    np.lib.format.write_array(stream, np.asarray(array))
    return stream.getvalue()


def header_only(shape, body=b"\0" * 64) -> bytes:
    stream = bytes_io.BytesIO()
    np.lib.format.write_array_header_1_0(stream, {"descr": "<f8", "fortran_order": False, "shape": shape})
    return stream.getvalue() + body


T = np.arange(200) / 1000.0
Q = np.zeros((200, 2))


def archive(path, members: dict, compression=zipfile.ZIP_STORED):
    with zipfile.ZipFile(path, "w", compression) as z:
        for name, data in members.items():
            z.writestr(name, data)
    return path


@pytest.mark.parametrize("members, message", [
    # numpy reads a member without the .npy suffix as an array when it starts like one: its
    # header counts like the others' (it was a 1.46 TiB MemoryError, exit 3)
    ({"t.npy": npy(T), "q": header_only((100_000_000_000, 2))},
     r"array 'q' declares shape \(100000000000, 2\) of float64, 1.49e\+03 GiB.*not loaded"),
    # raw bytes: numpy hands them out as bytes (an AttributeError, exit 3)
    ({"t.npy": npy(T), "q.npy": npy(Q), "notes": b"recorded on Tuesday"},
     r"member 'notes' is not an NPY array \(raw bytes\)"),
    ({"t.npy": npy(T), "q.npy": b"\x93NUMPY garbage"}, r"array 'q': not a readable NPY array"),
    # a truncated member was reported as "holds Python objects"
    ({"t.npy": npy(T), "q.npy": npy(Q)[:-100]},
     r"array 'q' cannot be read, truncated or damaged \(EOF: reading array data"),
])
def test_every_npz_member_is_an_array_within_the_budget(robots, tmp_path, capsys, deadline, members, message):
    path = archive(tmp_path / "m.npz", members, zipfile.ZIP_DEFLATED)
    with pytest.raises(planner.InputError, match=message):
        io.load_trajectory(path, robots["planar2"])
    assert main(["check", str(path), "--robot", "planar2"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("limit-check: error: ") and "internal error" not in err and err.count("\n") == 1


def test_a_17_mb_csv_header_costs_no_more_than_a_megabyte(robots, tmp_path):
    """The header row's cells were Python strings, ~19 times the file's size in memory (320 MB
    for 17 MB); now a line is read at most 1 Mi characters far and refused beyond."""
    path = tmp_path / "wide.csv"
    path.write_text("t," + ",".join(f"c{k}" for k in range(2_000_000)) + "\n0,0,0\n")
    size = path.stat().st_size
    assert size > 16_000_000
    with pytest.raises(planner.InputError):  # warm: the imports of a first load are not counted
        io.load_trajectory(path, robots["planar2"])
    tracemalloc.start()
    try:
        with pytest.raises(planner.InputError, match=r"line 1 is longer than 1,048,576 characters"):
            io.load_trajectory(path, robots["planar2"])
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 0.25 * size, peak


def test_a_long_data_line_is_refused_too(robots, tmp_path):
    t = np.arange(100) / 1000.0
    path = write_csv(tmp_path / "log.csv", t, {"j1": np.sin(t), "j2": np.cos(t)})
    with path.open("a") as f:
        f.write("0.2," + "1" * 2_000_000 + ",0\n")
    with pytest.raises(planner.InputError, match=r"line 102 is longer than 1,048,576 characters"):
        io.load_trajectory(path, robots["planar2"])


def test_a_waypoint_csv_beyond_its_budget_is_refused_unparsed(tmp_path):
    path = tmp_path / "w.csv"
    path.write_text("0.1,0.2\n" * 600_000)  # 4.8 MB: some 90 MB as Python cells
    with pytest.raises(planner.InputError, match=r"a waypoint file of 4,800,000 bytes, more than the "
                                                 r"4,194,304 accepted"):
        io.read_joint_vectors(path, 2)


# ---------------------------------------------------------------------------------------
# ROS 2 bags


def mcap_bag(path, blob: int, compressed: bool = True):
    """An MCAP bag of 100 planar2 JointState messages; the first one carries a frame_id of
    ``blob`` bytes (zstd-compressed chunks: a few KB on disk)."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.enums import CompressionFormat, CompressionMode
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    state = store.types["sensor_msgs/msg/JointState"]
    header, time = store.types["std_msgs/msg/Header"], store.types["builtin_interfaces/msg/Time"]
    writer = Writer(path, version=8, storage_plugin=StoragePlugin.MCAP)
    if compressed:
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    with writer:
        connection = writer.add_connection("/joint_states", state.__msgtype__, typestore=store)
        for k in range(100):
            message = state(header=header(stamp=time(sec=0, nanosec=k * 1_000_000), frame_id="a" * (blob if k == 0 else 0)),
                            name=["j1", "j2"], position=np.array([0.0, 0.01 * k]), velocity=np.array([], float),
                            effort=np.array([], float))
            writer.write(connection, 1 + k, store.serialize_cdr(message, state.__msgtype__))
    return path


def test_an_mcap_chunk_beyond_the_budget_is_refused_by_its_declared_size(robots, tmp_path, capsys,
                                                                         monkeypatch):
    """A bag whose zstd chunk inflates beyond MAX_CHUNK_BYTES (rosbags decompresses a chunk
    whole: a 37 KB bag of a 1 GiB chunk took 6.5 GB of memory, then gave a verdict) is refused
    before the chunk is decompressed. Here at a budget of 1 MiB and a 4 MiB chunk (the budget
    of 64 MiB against 1 GiB behaves the same, at a cost no test should pay)."""
    assert MAX_CHUNK_BYTES == 64 * 2**20
    monkeypatch.setattr(bags, "MAX_CHUNK_BYTES", 2**20)
    bag = mcap_bag(tmp_path / "bag", 4 * 2**20)
    assert sum(p.stat().st_size for p in bag.iterdir()) < 20_000
    with pytest.raises(planner.InputError, match=r"an MCAP chunk \(zstd\) declares 4,19\d,\d\d\d bytes "
                                                 r"decompressed, more than the 1,048,576 a chunk may have"):
        io.load_trajectory(bag, robots["planar2"])
    assert main(["check", str(bag), "--robot", "planar2"]) == 2
    assert "more than the 1,048,576 a chunk may have" in capsys.readouterr().err


def test_an_mcap_chunk_that_claims_less_than_it_holds_is_inflated_no_further(robots, tmp_path, capsys):
    """The chunk's declared size patched to 1000 bytes over 8 MiB of data: inflated to 1001
    bytes, and refused as damaged (it was inflated whole, then an internal error)."""
    bag = mcap_bag(tmp_path / "bag", 8 * 2**20)
    storage = next(bag.glob("*.mcap"))
    data = storage.read_bytes()
    io.load_trajectory(bag, robots["planar2"])  # intact, within the bound: read
    # the chunk's size (its record and its index): the largest of the sizes a little over 8 MiB
    size = struct.pack("<Q", max(n for n in range(8 * 2**20, 8 * 2**20 + 2000) if struct.pack("<Q", n) in data))
    assert data.count(size) == 2
    storage.write_bytes(data.replace(size, struct.pack("<Q", 1000)))
    tracemalloc.start()
    try:
        with pytest.raises(planner.InputError, match=r"not a readable ROS 2 bag \(ReaderError: Chunk size "
                                                     r"mismatch: expected 1000 bytes, got 1001"):
            io.load_trajectory(bag, robots["planar2"])
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 2 * 2**20, peak


def test_a_bag_compressed_per_file_or_message_is_refused(robots, tmp_path):
    bag = mcap_bag(tmp_path / "bag", 0)
    metadata = bag / "metadata.yaml"
    text = metadata.read_text()
    assert "compression_mode: ''" in text
    metadata.write_text(text.replace("compression_mode: ''", "compression_mode: message")
                        .replace("compression_format: ''", "compression_format: zstd"))
    with pytest.raises(planner.InputError, match="a bag compressed per message \\(zstd\\) is not read"):
        io.load_trajectory(bag, robots["planar2"])
