"""Trajectory files: interpolation against the exact trajectory, joint mapping and the
messages of refused files (planner.samples.files, planner.samples.sampled), and the
interpolation uncertainty the check measures (planner.limits.uncertainty)."""

from __future__ import annotations

import numpy as np
import pytest

import planner
from planner import io, limits

from .shared import GOALS, from_file, grid, peaks, signal_error, write_csv


# ---------------------------------------------------------------------------------------
# interpolation of files that carry every derivative (item 1)


@pytest.mark.parametrize("name", [pytest.param("lbr2", marks=pytest.mark.slow), "planar2", "arm3"])
@pytest.mark.parametrize("rate", [1000.0, 10000.0])
def test_hermite_reproduces_a_smooth_trajectory(robots, name, rate, tmp_path):
    """All derivatives to K at 1 and 10 kHz: the dynamics between the samples equals the
    exact trajectory's to 1e-9 (the full Hermite in t lost everything above order 3)."""
    robot = robots[name]
    K = robot.required_order
    exact = planner.filtered_step(np.zeros(robot.num_joints), GOALS[name], order=K + 6,
                                  duration=0.6 if rate > 5000 else 1.0)
    t = grid(exact.duration, rate)
    sampled = from_file(tmp_path, t, exact.derivatives(t, K), robot)
    dense = np.linspace(0, t[-1], 7919)  # between the samples
    assert signal_error(robot, sampled, exact, dense) < 1e-9
    assert limits.Interpolation(robot, sampled).value < 1e-9 and "Hermite" in sampled.method
    reference = planner.check_limits(robot, exact, tail=0.0)
    np.testing.assert_allclose(peaks(planner.check_limits(robot, sampled)), peaks(reference), rtol=1e-6)


def test_hermite_ruckig_at_1khz_matches_the_exact_check(robots, tmp_path):
    """The reviewer's case: a Ruckig motion (q^(11) jumps every ~1.5 ms) with exact
    derivatives to order 10 at 1 kHz: 101.3 % of the a2 limit, as the exact check says."""
    robot = robots["lbr2"]
    goal = np.array(GOALS["lbr2"])
    base = planner.planning.link_side_limits(robot, np.vstack([np.zeros(7), goal]))
    exact = planner.ruckig_trajectory(np.zeros(7), goal, smoothness=11,
                                      **{k: v / 1.27**p for (k, v), p in zip(base.items(), (1, 2, 3))})
    t = grid(exact.duration, 1000.0)
    sampled = from_file(tmp_path, t, exact.derivatives(t, 10), robot)
    truth = planner.check_limits(robot, exact, tail=0.0)
    report = planner.check_limits(robot, sampled)
    assert [c.joint for c in report.violated] == [c.joint for c in truth.violated] == ["a2"]
    np.testing.assert_allclose(peaks(report), peaks(truth), rtol=2e-3)
    # the reported uncertainty bounds the actual error between the samples
    error = signal_error(robot, sampled, exact, np.linspace(0, t[-1], 5003))
    uncertainty = report.uncertainty.value
    assert error < 4 * uncertainty + 1e-9 and uncertainty < 0.02


def test_hermite_too_coarse_for_unresolved_features_is_refused(robots, tmp_path):
    """arm3's Ruckig motion with ruckig_trajectory's default smoothing (boxes of a few ms) is
    not resolved at 1 kHz (error 2 % of the peak): refused."""
    robot = robots["arm3"]
    goal = np.array(GOALS["arm3"])
    base = planner.planning.link_side_limits(robot, np.vstack([np.zeros(3), goal]))
    exact = planner.ruckig_trajectory(np.zeros(3), goal, smoothness=robot.required_order + 1, **base)
    assert exact.box_widths.max() < 4e-3
    t = grid(exact.duration, 1000.0)
    with pytest.raises(ValueError, match="too coarse .*every other sample"):
        limits.Interpolation(robot, from_file(tmp_path, t, exact.derivatives(t, robot.required_order), robot))


# ---------------------------------------------------------------------------------------
# derivative columns (item 10)


@pytest.fixture
def sine(tmp_path):
    t = np.linspace(0, 2, 401)
    q = np.column_stack([0.3 + 0.8 * np.sin(2 * t), 0.3 + 0.8 * np.sin(2.6 * t)])
    q_dot = np.column_stack([1.6 * np.cos(2 * t), 2.08 * np.cos(2.6 * t)])
    return t, q, q_dot


def test_consistent_derivative_columns_are_used(robots, sine, tmp_path):
    t, q, q_dot = sine
    path = write_csv(tmp_path / "ok.csv", t, {"j1": q[:, 0], "j2": q[:, 1], "q_dot_j1": q_dot[:, 0],
                                              "q_dot_j2": q_dot[:, 1]})
    sampled = io.load_trajectory(path, robots["planar2"])
    assert "interpolated q_dot" in sampled.method
    np.testing.assert_allclose(sampled.derivatives(t[:-1] + 0.0025, 1)[:, 1],
                               np.column_stack([1.6 * np.cos(2 * (t[:-1] + 0.0025)),
                                                2.08 * np.cos(2.6 * (t[:-1] + 0.0025))]), atol=1e-8)


@pytest.mark.parametrize("factor, column", [(0.0, "j1"), (2.0, "j1"), (1.05, "j2")])
def test_contradicting_derivative_columns_are_refused(robots, sine, tmp_path, factor, column):
    t, q, q_dot = sine
    q_dot = q_dot.copy()
    q_dot[:, ["j1", "j2"].index(column)] *= factor
    path = write_csv(tmp_path / "bad.csv", t, {"j1": q[:, 0], "j2": q[:, 1], "q_dot_j1": q_dot[:, 0],
                                               "q_dot_j2": q_dot[:, 1]})
    with pytest.raises(ValueError, match=rf"q of joint {column} \(column {column}\) is not consistent "
                                         rf"with its derivatives \(q_dot of joint {column}"):
        io.load_trajectory(path, robots["planar2"])


def test_partial_and_gapped_derivative_columns_are_refused(robots, sine, tmp_path):
    t, q, q_dot = sine
    path = write_csv(tmp_path / "partial.csv", t, {"j1": q[:, 0], "j2": q[:, 1], "q_dot_j1": q_dot[:, 0]})
    with pytest.raises(ValueError, match=r"q_dot columns for joint\(s\) j1 only: give q_dot_<joint> for every joint"):
        io.load_trajectory(path, robots["planar2"])
    path = write_csv(tmp_path / "gap.csv", t, {"j1": q[:, 0], "j2": q[:, 1], "q_ddot_j1": q[:, 0],
                                               "q_ddot_j2": q[:, 1]})
    with pytest.raises(ValueError, match="q_ddot columns without q_dot columns"):
        io.load_trajectory(path, robots["planar2"])


# ---------------------------------------------------------------------------------------
# joint mapping (item 3) and messages (item 9)


def test_npz_joint_names_permutation_is_reordered(robots, tmp_path):
    robot = robots["arm3"]
    motion = planner.filtered_step([0, 0, 0], [0.4, -0.3, 0.2], order=12, duration=1.0)
    t = grid(1.0, 500.0)
    qd = motion.derivatives(t, 6)
    np.savez(tmp_path / "ok.npz", t=t, q=qd[:, 0], qd=qd, joint_names=np.array(["j1", "j2", "j3"]))
    perm = [2, 0, 1]
    np.savez(tmp_path / "perm.npz", t=t, q=qd[:, 0][:, perm], qd=qd[:, :, perm],
             joint_names=np.array(["j3", "j1", "j2"]))
    a, b = io.load_trajectory(tmp_path / "ok.npz", robot), io.load_trajectory(tmp_path / "perm.npz", robot)
    assert not a.notes and "reordered" in b.notes[0] and "j3, j1, j2" in b.notes[0]
    assert np.array_equal(a.derivatives(t, 6), b.derivatives(t, 6))
    np.savez(tmp_path / "other.npz", t=t, q=qd[:, 0], joint_names=np.array(["j1", "j2", "elbow"]))
    with pytest.raises(ValueError, match="unknown elbow; missing j3"):
        io.load_trajectory(tmp_path / "other.npz", robot)
    np.savez(tmp_path / "twice.npz", t=t, q=qd[:, 0], joint_names=np.array(["j1", "j1", "j2"]))
    with pytest.raises(ValueError, match="repeated j1"):
        io.load_trajectory(tmp_path / "twice.npz", robot)


@pytest.mark.parametrize("header, words", [
    ("t,j1,j2,j3", ["column 'j3' is not 't'", "robot planar2 (j1, j2"]),
    ("t,j1,j2,q_j3", ["column 'q_j3' names joint 'j3'", "its joints: j1, j2"]),
    ("t,j1,j2,tau_j3", ["column 'tau_j3' names joint 'j3'"]),
    ("t,j1,j2,j2", ["column 'j2' appears twice (columns 3 and 4)"]),
    ("t,j1,j2,q_j1", ["columns 'j1' and 'q_j1' both give joint j1's position but differ"]),
    ("t;j1;j2", ["separated by semicolons"]),
])
def test_csv_columns_are_checked(robots, tmp_path, header, words):
    names = header.replace(";", ",").split(",")
    t = np.linspace(0, 1, 60)
    body = np.column_stack([t] + [np.sin(t + k) for k in range(len(names) - 1)])
    sep = ";" if ";" in header else ","
    (tmp_path / "f.csv").write_text(header + "\n" + "\n".join(sep.join(f"{x:.17g}" for x in row) for row in body))
    with pytest.raises(ValueError) as err:
        io.load_trajectory(tmp_path / "f.csv", robots["planar2"])
    for word in words:
        assert word in str(err.value)


def test_csv_accepted_variants(robots, tmp_path):
    """BOM, comments, '<joint>' and 'q_<joint>' identical, export-only columns, any order."""
    t = np.linspace(0, 2, 401)
    q = np.column_stack([0.3 + 0.8 * np.sin(2 * t), 0.3 + 0.8 * np.sin(2.6 * t)])
    reference = io.load_trajectory(write_csv(tmp_path / "ref.csv", t, {"j1": q[:, 0], "j2": q[:, 1]}),
                                   robots["planar2"])
    body = "\n".join(f"{a:.17g},{b:.17g},{c:.17g},{c:.17g},7" for a, b, c in zip(q[:, 1], t, q[:, 0]))
    (tmp_path / "v.csv").write_bytes(("\ufeff# exported by hand\nj2,t,j1,q_j1,tau_j1\n" + body + "\n\n").encode())
    sampled = io.load_trajectory(tmp_path / "v.csv", robots["planar2"])
    assert np.array_equal(sampled.derivatives(t, 6), reference.derivatives(t, 6))


def test_messages_name_the_array_column_and_joint(robots, tmp_path):
    robot = robots["planar2"]
    t = np.linspace(0, 1, 50)
    np.savez(tmp_path / "s.npz", t=t, q=np.full((50, 2), "x"))
    with pytest.raises(ValueError, match=r"s.npz: array 'q' has dtype <U1 \(strings\)"):
        io.load_trajectory(tmp_path / "s.npz", robot)
    q = np.zeros((50, 2))
    q[7, 1] = np.nan
    np.savez(tmp_path / "n.npz", t=t, q=q)
    with pytest.raises(ValueError, match=r"q of joint j2 \(array q\[:, 1\]\) is nan at sample 7"):
        io.load_trajectory(tmp_path / "n.npz", robot)
    (tmp_path / "c.csv").write_text("t,j1,j2\n0,0,0\n0.1,0,x\n")
    with pytest.raises(ValueError, match=r"line 3, column 'j2': 'x' is not a number"):
        io.load_trajectory(tmp_path / "c.csv", robot)
    (tmp_path / "b.csv").write_bytes(bytes(range(256)) * 4)
    with pytest.raises(ValueError, match="b.csv: not a text CSV file"):
        io.load_trajectory(tmp_path / "b.csv", robot)
    coarse = "t,j1,j2\n" + "".join(f"{k / 10},{float(k > 6)},0\n" for k in range(14))
    (tmp_path / "coarse.csv").write_text(coarse)
    with pytest.raises(ValueError, match="too coarse .*of joint j[12] that differ by"):
        limits.Interpolation(robot, io.load_trajectory(tmp_path / "coarse.csv", robot))


# ---------------------------------------------------------------------------------------
# waypoints (item 3)


@pytest.mark.parametrize("text, expected", [
    ("0.5,0.2\n1.0,0.6\n", [[0.5, 0.2], [1.0, 0.6]]),          # by position
    ("j2,j1\n0.2,0.5\n0.6,1.0\n", [[0.5, 0.2], [1.0, 0.6]]),    # by name
    ("\ufeffq_j1,q_j2\n# a comment\n0.5,0.2\n", [[0.5, 0.2]]),   # BOM, q_ names, comment
])
def test_waypoints_mapped_by_header_or_position(tmp_path, text, expected):
    (tmp_path / "w.csv").write_bytes(text.encode())
    np.testing.assert_array_equal(io.read_joint_vectors(tmp_path / "w.csv", ["j1", "j2"]), expected)


@pytest.mark.parametrize("content, words", [
    (b"x,y\n0.2,0.5\n", ["header column 'x' names no joint", "j1, j2"]),
    (b"j1,j1\n0.2,0.5\n", ["joint j1 has two columns"]),
    (b"j1\n0.2\n", ["no column for joint(s) j2"]),
    (b"0.5,nan\n", ["waypoint 1, joint j2 is nan"]),
    (b"0.5,0.2\n0.1\n", ["line 2 has 1 fields"]),
    (bytes(range(256)), ["w.csv: not a text CSV file"]),
])
def test_bad_waypoint_files(tmp_path, content, words):
    (tmp_path / "w.csv").write_bytes(content)
    with pytest.raises(ValueError) as err:
        io.read_joint_vectors(tmp_path / "w.csv", ["j1", "j2"])
    for word in words:
        assert word in str(err.value)


# ---------------------------------------------------------------------------------------
# reading runs no dynamics: the interpolation uncertainty is the check's


def test_reading_a_file_runs_no_dynamics(robots, tmp_path, monkeypatch):
    robot = robots["planar2"]
    motion = planner.filtered_step([0, 0], [0.5, 0.3], order=12, duration=0.5)
    t = grid(0.6, 1000.0)
    path = write_csv(tmp_path / "m.csv", t, {"j1": motion.derivatives(t, 0)[:, 0, 0],
                                             "j2": motion.derivatives(t, 0)[:, 0, 1]})

    def forbidden(*args, **kwargs):
        raise AssertionError("the inverse dynamics ran while reading a file")

    with monkeypatch.context() as patch:
        patch.setattr(limits.evaluation, "inverse_dynamics", forbidden)
        sampled = io.load_trajectory(path, robot)
    report = planner.check_limits(robot, sampled)  # the check reconstructs it, with bands
    exact = planner.check_limits(robot, motion, tail=0.1)
    assert report.uncertainty.kind == "reconstruction" and report.verdict == exact.verdict == "violated"
    assert any("least-squares spline" in note for note in report.notes)
