"""ROS 2 bags in: the ``sensor_msgs/msg/JointState`` messages of one topic as a log.

A bag is a rosbag2 folder (``metadata.yaml`` beside its ``.db3`` or ``.mcap`` storage) or a
single ``.db3`` / ``.mcap`` file; it is read with the ``rosbags`` package (no ROS installation).

* **Topic**: ``/joint_states`` by default (``topic=``, ``--topic``); a missing topic, or one of
  another message type, is refused with the bag's topics and their types.
* **Time**: t = header.stamp (sec + nanosec 1e-9), made relative to the first message (in
  integer nanoseconds, so that stamps since the epoch keep their precision); where every
  header stamp is zero (a driver that does not stamp) the bag's record times are used, and the
  report says so.
* **Joints by name**: each message's ``name`` list maps its ``position`` (and ``velocity``) to
  the robot's joints, in whatever order the driver publishes them, per message. Joints the
  robot does not have (a gripper) are ignored with a note; messages with the same stamp are
  merged (drivers that publish parts of the arm separately); a robot joint that a stamp still
  lacks is an error naming it. Velocities are used when every message gives them for every
  joint.
* **Stamps**: exact duplicates (same stamp, same values) are dropped with a note; the same
  joint with two values at one stamp, or a stamp earlier than the one before, is an error
  naming the messages.

Values are binary floats: taken at full precision (as NPZ arrays).

* **Bounds**: every storage file is a regular file within ``MAX_INPUT_BYTES``; an MCAP chunk is
  decompressed only up to the size it declares, and only when that is at most
  ``MAX_CHUNK_BYTES`` (rosbags inflates a chunk whole, whatever it declares: a 33 KB bag took
  2 GiB); bags compressed per file or per message (``compression_mode`` in ``metadata.yaml``),
  whose decompressed size is not known before they are decompressed, are refused; at most
  ``MAX_MESSAGES`` messages are read.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .. import _validate
from .._validate import InputError
from .input_files import require_input_file
from .sampled import derivative_name

__all__ = ["DEFAULT_TOPIC", "JOINT_STATE", "MAX_CHUNK_BYTES", "MAX_MESSAGES", "is_bag", "read_bag"]

DEFAULT_TOPIC = "/joint_states"
JOINT_STATE = "sensor_msgs/msg/JointState"
SUFFIXES = (".db3", ".mcap")
#: the largest decompressed MCAP chunk [bytes] (rosbag2 writes chunks of 768 KiB)
MAX_CHUNK_BYTES = 64 * 1024**2
#: the most messages read from one topic (twice the samples a log may have: drivers that
#: publish parts of the arm in separate messages)
MAX_MESSAGES = 2 * _validate.MAX_LOG_SAMPLES


def is_bag(path: str | Path) -> bool:
    """A rosbag2 folder (with metadata.yaml) or a .db3 / .mcap file."""
    path = Path(path)
    return (path.is_dir() and (path / "metadata.yaml").is_file()) or path.suffix.lower() in SUFFIXES


def _bounded(make: Any, name: str) -> Any:
    """A chunk decompressor for rosbags (``(data, declared size) -> bytes``) that refuses a
    declared size beyond MAX_CHUNK_BYTES and inflates at most one byte more than declared
    (rosbags then reports the mismatch)."""
    def decompress(data: bytes, size: int) -> bytes:
        if size > MAX_CHUNK_BYTES:
            raise InputError(f"an MCAP chunk ({name}) declares {size:,} bytes decompressed, more than "
                             f"the {MAX_CHUNK_BYTES:,} a chunk may have (MAX_CHUNK_BYTES): not decompressed")
        return make().decompress(data, max_length=size + 1)
    return decompress


def _bound_decompression() -> None:
    """Put bounded decompressors in the place of rosbags' MCAP ones (which ignore the size)."""
    from lz4.frame import LZ4FrameDecompressor
    from rosbags.rosbag2 import storage_mcap

    storage_mcap.DECOMPRESSORS.update(zstd=_bounded(storage_mcap.zstd.ZstdDecompressor, "zstd"),
                                      lz4=_bounded(LZ4FrameDecompressor, "lz4"))


def _require_uncompressed(path: Path) -> None:
    """A bag folder's storage files within the input budget, and no per-file or per-message
    compression (whose size is only known once it is decompressed)."""
    from dynamics.values import read_yaml

    for storage in path.iterdir():
        if storage.suffix.lower() in SUFFIXES:
            require_input_file(storage, "bag storage")
    info = read_yaml(path / "metadata.yaml", "bag metadata file")
    info = info.get("rosbag2_bagfile_information", {}) if isinstance(info, dict) else {}
    mode = str(info.get("compression_mode", "") or "").lower() if isinstance(info, dict) else ""
    if mode not in ("", "none"):
        raise InputError(f"{path}: a bag compressed per {mode} ({info.get('compression_format')}) is not "
                         f"read, since its decompressed size is only known once it is decompressed; "
                         f"convert it to an uncompressed bag or an MCAP file (ros2 bag convert) first")


def _open(path: Path) -> Any:
    from rosbags.rosbag2 import Reader

    if path.is_dir():
        if not (path / "metadata.yaml").is_file():
            raise InputError(f"{path}: a folder without metadata.yaml is not a ROS 2 bag")
        _require_uncompressed(path)
    else:
        require_input_file(path, "bag")
    _bound_decompression()
    try:
        reader = Reader(path)
        reader.open()
    except InputError as err:
        raise InputError(f"{path}: {err}") from None
    except Exception as err:  # noqa: BLE001 -- rosbags raises its own and sqlite/mcap errors
        raise InputError(f"{path}: not a readable ROS 2 bag ({type(err).__name__}: {err})") from None
    return reader


def _connections(path: Path, reader: Any, topic: str) -> list[Any]:
    topics = reader.topics
    listing = ", ".join(f"{name} ({info.msgtype})" for name, info in sorted(topics.items())) or "none"
    if topic not in topics:
        raise InputError(f"{path}: no topic {topic} in the bag; its topics: {listing} (choose one with --topic)")
    if topics[topic].msgtype != JOINT_STATE:
        raise InputError(f"{path}: topic {topic} carries {topics[topic].msgtype}, not {JOINT_STATE}; "
                         f"its topics: {listing}")
    return [c for c in reader.connections if c.topic == topic]


def _messages(path: Path, topic: str) -> tuple[list[tuple[int, int, list[str], Any, Any]], int]:
    """(header stamp [ns], record time [ns], names, positions, velocities) per message."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)  # JointState is the same in every ROS 2 distribution
    reader = _open(path)
    out = []
    try:
        connections = _connections(path, reader, topic)
        for connection, record, raw in reader.messages(connections):
            if len(out) == MAX_MESSAGES:
                raise InputError(f"{path}: more than {MAX_MESSAGES:,} messages on {topic} (MAX_MESSAGES); "
                                 f"check the bag in parts")
            try:
                m = store.deserialize_cdr(raw, connection.msgtype)
            except Exception as err:  # noqa: BLE001
                raise InputError(f"{path}: message {len(out)} on {topic} cannot be decoded as "
                                 f"{JOINT_STATE} ({type(err).__name__}: {err})") from None
            stamp = int(m.header.stamp.sec) * 1_000_000_000 + int(m.header.stamp.nanosec)
            out.append((stamp, int(record), list(m.name), np.asarray(m.position, float),
                        np.asarray(m.velocity, float)))
    except InputError as err:
        raise InputError(err if str(err).startswith(str(path)) else f"{path}: {err}") from None
    except Exception as err:  # noqa: BLE001 -- rosbags' ReaderError (a damaged chunk), sqlite's
        raise InputError(f"{path}: not a readable ROS 2 bag ({type(err).__name__}: {err})") from None
    finally:
        reader.close()
    if not out:
        raise InputError(f"{path}: topic {topic} has no messages")
    return out, len(out)


def read_bag(path: str | Path, robot_name: str, joints: list[str], topic: str | None = None):
    """(t [s] from the first message, qd (T, G+1, N), labels, notes, precision {}) of the
    JointState messages on ``topic`` (module docstring)."""
    path, topic = Path(path), topic or DEFAULT_TOPIC
    messages, count = _messages(path, topic)
    notes = []
    use_record = all(m[0] == 0 for m in messages)
    if use_record:
        notes.append(f"{path}: every header stamp on {topic} is zero: the bag's record times are used as t")
    extra = sorted({n for m in messages for n in m[2]} - set(joints))
    if extra:
        notes.append(f"{path}: joint(s) {', '.join(extra)} on {topic} are not joints of robot "
                     f"{robot_name}: ignored")
    index = {name: j for j, name in enumerate(joints)}
    stamps: list[int] = []
    rows_q: list[np.ndarray] = []
    rows_v: list[np.ndarray] = []
    seen: list[np.ndarray] = []
    duplicates = 0
    with_velocity = True
    for k, (stamp, record, names, position, velocity) in enumerate(messages):
        stamp = record if use_record else stamp
        if len(position) != len(names):
            raise InputError(f"{path}: message {k} on {topic} has {len(names)} names but "
                             f"{len(position)} positions")
        has_v = len(velocity) == len(names)
        with_velocity &= has_v
        mine = [(index[n], i) for i, n in enumerate(names) if n in index]
        if stamps and stamp < stamps[-1]:
            raise InputError(f"{path}: message {k} on {topic} has stamp {stamp * 1e-9:.9f} s, before "
                             f"the message before it ({stamps[-1] * 1e-9:.9f} s): stamps must not decrease")
        if not stamps or stamp > stamps[-1]:
            stamps.append(stamp)
            rows_q.append(np.full(len(joints), np.nan))
            rows_v.append(np.full(len(joints), np.nan))
            seen.append(np.zeros(len(joints), bool))
        q, v, got = rows_q[-1], rows_v[-1], seen[-1]
        repeated = False
        for j, i in mine:
            value = (position[i], velocity[i] if has_v else np.nan)
            if got[j]:
                if q[j] != value[0] or (has_v and not np.isnan(v[j]) and v[j] != value[1]):
                    raise InputError(f"{path}: two messages on {topic} at stamp {stamp * 1e-9:.9f} s "
                                     f"(message {k}) give joint {joints[j]} different positions "
                                     f"({q[j]!r} and {value[0]!r})")
                repeated = True
            q[j], v[j], got[j] = value[0], value[1], True
        duplicates += repeated
    got = np.array(seen)
    if not got.all():
        first = int(np.flatnonzero(~got.all(axis=1))[0])
        missing = [joints[j] for j in np.flatnonzero(~got[first])]
        raise InputError(f"{path}: the message(s) on {topic} at stamp {stamps[first] * 1e-9:.9f} s "
                         f"(the {first + 1}. stamp) give no position for joint(s) {', '.join(missing)} "
                         f"of robot {robot_name} (their names: {', '.join(messages[min(first, count - 1)][2])})")
    if duplicates:
        notes.append(f"{path}: {duplicates} message(s) on {topic} repeat a stamp with the same values: dropped")
    t = (np.asarray(stamps, np.int64) - stamps[0]) * 1e-9
    q = np.array(rows_q)
    series = [q]
    velocities = np.array(rows_v)
    if with_velocity and not np.isnan(velocities).any():
        series.append(velocities)
    qd = np.stack(series, axis=1)
    labels = [[f"{derivative_name(k)} of joint {j} (topic {topic})" for j in joints] for k in range(len(series))]
    notes.append(f"{path}: {count} {JOINT_STATE} messages on {topic}, {len(t)} stamps; t from the "
                 f"first {'record time' if use_record else 'header stamp'}; "
                 + ("positions and velocities" if len(series) > 1 else "positions"))
    return t, qd, labels, notes, {"stamp_unit": 1e-9}  # integer nanoseconds
