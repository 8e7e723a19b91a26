"""ROS 2 bags (planner.samples.bags): written with rosbags' own writer from known trajectories (joint
order shuffled per message, an extra gripper joint), read back by joint name; verdicts and bands
against the generating trajectory's exact check; --topic, missing topics, batch, bad stamps."""

from __future__ import annotations

import json

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

import planner
from planner import io
from planner.cli import main

from .shared import GOALS
from .test_logs import assert_bands_hold, exact_peaks, step

STORE = get_typestore(Stores.ROS2_HUMBLE)
JOINT_STATE = STORE.types["sensor_msgs/msg/JointState"]
HEADER, TIME = STORE.types["std_msgs/msg/Header"], STORE.types["builtin_interfaces/msg/Time"]
EPOCH = 1_700_000_000 * 10**9  # header stamps since the epoch [ns]


def joint_state(stamp_ns, names, position, velocity=()):
    return JOINT_STATE(header=HEADER(stamp=TIME(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9), frame_id=""),
                       name=list(names), position=np.asarray(position, float),
                       velocity=np.asarray(velocity, float), effort=np.array([], float))


def write_bag(path, robot, motion, rate=1000.0, span=2.0, *, topic="/joint_states", velocities=False,
              storage=StoragePlugin.SQLITE3, extra_topic=None, messages=None):
    """A bag of ``motion`` (t -> (T, 2, N)) at ``rate``: per message the joints in another order
    and a gripper joint; or the given ``messages`` [(stamp ns, names, position, velocity)]."""
    if messages is None:
        t = np.arange(int(round(span * rate)) + 1) / rate
        qd = motion(t)
        joints = list(robot.joint_names)
        messages = []
        for i in range(len(t)):
            order = list(np.random.default_rng(i).permutation(len(joints) + 1))
            names = [(joints + ["gripper"])[k] for k in order]
            pos = [(list(qd[i, 0]) + [0.02])[k] for k in order]
            vel = [(list(qd[i, 1]) + [0.0])[k] for k in order] if velocities else []
            messages.append((EPOCH + int(round(t[i] * 1e9)), names, pos, vel))
    with Writer(path, version=8, storage_plugin=storage) as writer:
        connection = writer.add_connection(topic, JOINT_STATE.__msgtype__, typestore=STORE)
        if extra_topic:
            other = writer.add_connection(extra_topic, "std_msgs/msg/String", typestore=STORE)
            text = STORE.types["std_msgs/msg/String"](data="hello")
            writer.write(other, EPOCH, STORE.serialize_cdr(text, "std_msgs/msg/String"))
        for k, (stamp, names, pos, vel) in enumerate(messages):  # recorded in message order
            writer.write(connection, EPOCH + k * 10**5, STORE.serialize_cdr(
                joint_state(stamp, names, pos, vel), JOINT_STATE.__msgtype__))
    return path


@pytest.mark.parametrize("duration, verdict, velocities, storage", [
    (1.5, "feasible", False, StoragePlugin.SQLITE3), (0.35, "violated", True, StoragePlugin.MCAP)])
def test_bag_verdict_and_bands_against_the_exact_check(robots, tmp_path, duration, verdict, velocities, storage):
    robot = robots["planar2"]
    motion = step(robot, duration)
    _, exact = exact_peaks(robot, motion)
    bag = write_bag(tmp_path / "bag", robot, lambda t: motion.derivatives(t, 1), velocities=velocities,
                    storage=storage)
    log = io.load_trajectory(bag, robot)
    assert log.given_order == int(velocities) and len(log.times) == 2001 and log.times[-1] == 2.0
    assert any("gripper" in n and "ignored" in n for n in log.notes)
    assert np.allclose(log.samples[:, 0], motion.derivatives(log.times, 0)[:, 0], atol=1e-15)
    report = planner.check_limits(robot, log)
    assert report.verdict == verdict and not report.jumps
    assert_bands_hold(report, exact)
    storage_file = next(p for p in bag.iterdir() if p.suffix in (".db3", ".mcap"))
    single = planner.check_limits(robot, io.load_trajectory(storage_file, robot))  # the file alone
    assert single.verdict == verdict


def test_topic_option_missing_topic_and_batch(robots, tmp_path, capsys):
    robot = robots["planar2"]
    motion = step(robot, 1.5)
    bag = write_bag(tmp_path / "bag", robot, lambda t: motion.derivatives(t, 1), topic="/arm/joint_states",
                    extra_topic="/chatter")
    assert main(["check", str(bag), "--robot", "planar2", "--json"]) == 2
    data = json.loads(capsys.readouterr().out)
    assert "no topic /joint_states" in data["error"] and "/arm/joint_states (sensor_msgs/msg/JointState)" in data["error"]
    assert "/chatter (std_msgs/msg/String)" in data["error"]
    assert main(["check", str(bag), "--robot", "planar2", "--topic", "/chatter"]) == 2
    assert "carries std_msgs/msg/String" in capsys.readouterr().err
    assert main(["check", str(bag), "--robot", "planar2", "--topic", "/arm/joint_states", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["verdict"] == "feasible"
    assert main(["batch", str(bag), "--robot", "planar2", "--topic", "/arm/joint_states", "--workers", "0",
                 "--quiet", "--json", "-"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == 1 and rows[0]["verdict"] == "feasible" and rows[0]["file"] == str(bag)
    np.savez(tmp_path / "q.npz", t=np.arange(3) / 1000.0, q=np.zeros((3, 2)))
    with pytest.raises(planner.InputError, match="applies to ROS 2 bags only"):
        io.load_trajectory(tmp_path / "q.npz", robot, topic="/x")


def test_bad_stamps_and_joints(robots, tmp_path):
    robot = robots["planar2"]
    ok = [(EPOCH + k * 10**6, ["j2", "j1"], [0.0, 0.0], []) for k in range(300)]
    duplicated = ok[:100] + [ok[99]] + ok[100:]
    log = io.load_trajectory(write_bag(tmp_path / "dup", robot, None, messages=duplicated), robot)
    assert len(log.times) == 300 and any("repeat a stamp with the same values: dropped" in n for n in log.notes)
    split = [(s, [n], [p], []) for s, names, pos, _ in ok for n, p in zip(names, pos)]  # one joint per message
    assert len(io.load_trajectory(write_bag(tmp_path / "split", robot, None, messages=split), robot).times) == 300
    backwards = ok[:50] + [ok[10]] + ok[50:]
    with pytest.raises(planner.InputError, match="message 50 on /joint_states has stamp .* before"):
        io.load_trajectory(write_bag(tmp_path / "back", robot, None, messages=backwards), robot)
    clash = ok[:50] + [(ok[49][0], ["j1"], [0.5], [])] + ok[50:]
    with pytest.raises(planner.InputError, match="give joint j1 different positions"):
        io.load_trajectory(write_bag(tmp_path / "clash", robot, None, messages=clash), robot)
    missing = [(s, ["j1", "gripper"], [0.0, 0.0], []) for s, *_ in ok]
    with pytest.raises(planner.InputError, match="no position for joint\\(s\\) j2 of robot planar2"):
        io.load_trajectory(write_bag(tmp_path / "missing", robot, None, messages=missing), robot)
    (tmp_path / "empty").mkdir()
    with pytest.raises(planner.InputError, match="a directory, but not a ROS 2 bag"):
        io.load_trajectory(tmp_path / "empty", robot)
    (tmp_path / "broken.db3").write_bytes(b"not sqlite")
    with pytest.raises(planner.InputError, match="not a readable ROS 2 bag"):
        io.load_trajectory(tmp_path / "broken.db3", robot)


def test_a_lbr2_bag_in_any_joint_order(robots, tmp_path):
    """lbr2's seven joints shuffled per message: the same samples as the motion, by name."""
    robot = robots["lbr2"]
    motion = planner.filtered_step(np.zeros(7), GOALS["lbr2"], duration=2.0)
    bag = write_bag(tmp_path / "lbr2", robot, lambda t: motion.derivatives(t, 1), span=0.5)
    log = io.load_trajectory(bag, robot)
    assert np.array_equal(log.samples[:, 0], motion.derivatives(np.arange(501) / 1000.0, 0)[:, 0])
