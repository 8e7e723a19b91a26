"""The noise model of logs (planner.samples.noise, clock, precision): the quantum of every
column (printed digits, decimal and encoder grids in binary values, float32), the clock behind
jittered stamps, which time base the values follow, and one rule for stamps since the epoch.
Every expectation is the model the log was written with."""

from __future__ import annotations

import numpy as np
import pytest

import models
from planner import samples
from planner.samples.clock import fit_clock
from planner.samples.noise import noise_model, quantization
from planner.samples.precision import float32_quantum, grid_quantum

from .peers import write_log

RNG = np.random.default_rng(7)


class Arm3:
    """Joint names and order of a 3-joint robot (the readers need no more)."""

    joint_names = ["j1", "j2", "j3"]
    required_order = 6
    name = "three joints"


def smooth(t):
    return np.column_stack([0.4 * np.sin(1.3 * t) + 0.2, 0.3 * np.cos(0.7 * t), 0.5 * np.sin(0.4 * t + 1)])


def test_grids_in_binary_values():
    """Values rounded to 5 decimals, or to a 20-bit encoder's step with an offset, show that
    grid; float64 values of a smooth motion show none; float32 values their spacing."""
    t = np.arange(3001) / 1000.0
    q = smooth(t)[:, 0]
    assert grid_quantum(np.round(q, 5)) == (1e-5, "decimal grid 1e-05")
    step = 2 * np.pi / 2 ** 20
    assert grid_quantum(np.round(q / step) * step + 0.123)[0] == pytest.approx(step)
    assert grid_quantum(q) is None
    assert float32_quantum(q.astype(np.float32).astype(float)) == pytest.approx(np.spacing(np.float32(0.6)))
    assert float32_quantum(q) is None


@pytest.mark.parametrize("kind", ["9 digits", "5 decimals", "float32 printed"])
def test_printed_columns_get_their_quantum(tmp_path, kind):
    """CSV logs: the quantum is the rounding unit the values were written with, whatever their
    text shows (trailing zeros dropped at rest, exact decimals at round times)."""
    t = np.arange(2001) / 1000.0
    q = smooth(t)
    if kind == "5 decimals":
        q, unit = np.round(q, 5), 1e-5
        digits = 12  # printed with more digits than the data have: the grid tells
    elif kind == "float32 printed":
        q, unit, digits = q.astype(np.float32).astype(float), float(np.spacing(np.float32(0.6))), 9
    else:
        unit, digits = 1e-9, 9
    write_log(tmp_path / "log.csv", t, [q], digits)
    log = samples.load_trajectory(tmp_path / "log.csv", Arm3)
    assert log.noise.units[0].max() == pytest.approx(unit, rel=1e-6)
    assert log.noise.time_base == "clock" and log.noise.clock.exact


def test_bag_and_csv_of_the_same_five_decimals_agree(tmp_path):
    """The same 5-decimal samples as binary doubles (NPZ, as a bag carries them) and as text: one
    quantum, 1e-5 (a bag's doubles are not taken as exact)."""
    t = np.arange(2001) / 1000.0
    q = np.round(smooth(t), 5)
    np.savez(tmp_path / "log.npz", t=t, q=q)
    write_log(tmp_path / "log.csv", t, [q], 5)
    binary = samples.load_trajectory(tmp_path / "log.npz", Arm3).noise
    text = samples.load_trajectory(tmp_path / "log.csv", Arm3).noise
    np.testing.assert_allclose(binary.units, 1e-5)
    np.testing.assert_allclose(text.units, 1e-5)
    assert "5 decimals" in binary.describe() and "5 decimals" in text.describe()


@pytest.mark.parametrize("jitter", [2e-6, 20e-6])
def test_jittered_stamps_follow_the_clock(tmp_path, jitter):
    """Values latched on a 1 ms clock, stamps jittered by +-jitter: the clock is found (period
    to 1e-9 s, jitter about jitter / sqrt(3)), the values follow it, and the times are the
    clock's to a fraction of the jitter's standard error."""
    t = np.arange(10001) / 1000.0
    stamps = t + RNG.uniform(-jitter, jitter, t.shape)
    write_log(tmp_path / "log.csv", stamps, [smooth(t)], 9)
    log = samples.load_trajectory(tmp_path / "log.csv", Arm3)
    noise = log.noise
    assert noise.time_base == "clock" and abs(noise.clock.period - 1e-3) < 1e-9
    assert noise.clock.jitter == pytest.approx(jitter / np.sqrt(3), rel=0.1)
    assert np.max(np.abs(log.times - (t - t[0]))) < 0.05 * jitter
    assert "clock" in noise.describe() and noise.time_scale > 0


def test_values_taken_at_their_stamps_keep_them(tmp_path):
    """A driver that reads the joints when it stamps them (no clock behind the values): the
    stamps fit the values better than the clock, and stay the times."""
    t = np.arange(4001) / 1000.0 + RNG.uniform(-100e-6, 100e-6, 4001)
    t.sort()
    write_log(tmp_path / "log.csv", t, [smooth(t)], 9)
    log = samples.load_trajectory(tmp_path / "log.csv", Arm3)
    assert log.noise.time_base == "stamps"
    np.testing.assert_allclose(log.times, t - t[0], atol=2e-9)


def test_stated_time_jitter_adds_errors_in_variables(tmp_path):
    t = np.arange(2001) / 1000.0
    write_log(tmp_path / "log.csv", t, [smooth(t)], 9)
    plain = samples.load_trajectory(tmp_path / "log.csv", Arm3).noise
    stated = samples.load_trajectory(tmp_path / "log.csv", Arm3, time_jitter=5e-6).noise
    speed = np.abs(np.gradient(smooth(t), t, axis=0)).max(axis=0)
    np.testing.assert_allclose(stated.sigma[0], np.hypot(plain.sigma[0], speed * 5e-6), rtol=0.02)


def test_epoch_stamps_count_from_the_first_in_csv_as_in_bags(tmp_path):
    """One rule for text logs and bags: stamps since the epoch are made relative to the first
    (their float64 rounding is stamp jitter, which the clock absorbs)."""
    t = np.arange(2001) / 1000.0
    write_log(tmp_path / "log.csv", 1_703_412_345.0 + t, [smooth(t)], 9, time_format="{:.6f}")
    log = samples.load_trajectory(tmp_path / "log.csv", Arm3)
    assert log.noise.epoch == pytest.approx(1_703_412_345.0)
    assert np.max(np.abs(log.times - t)) < 1e-7 and "since the epoch" in log.noise.describe()


def test_clock_of_dropped_samples():
    t = np.delete(np.arange(1000) / 500.0, [10, 11, 500])
    clock = fit_clock(t + RNG.uniform(-1e-5, 1e-5, t.shape))
    assert clock.dropped == 3 and abs(clock.period - 2e-3) < 1e-8
    assert fit_clock(np.cumsum(RNG.uniform(0.5e-3, 1.5e-3, 500))) is None  # no clock


def test_quantization_of_columns_with_velocities():
    t = np.arange(2001) / 1000.0
    q = np.round(smooth(t), 5)
    v = np.round(np.gradient(smooth(t), t, axis=0), 4)
    units, kinds = quantization(np.stack([q, v], axis=1))
    np.testing.assert_allclose(units, [[1e-5] * 3, [1e-4] * 3])
    assert kinds == ("5 decimals", "4 decimals")
    model = noise_model(t, np.stack([q, v], axis=1))
    np.testing.assert_allclose(model.sigma, units / np.sqrt(12.0))


def test_sampled_trajectory_needs_no_robot():
    """SampledTrajectory is data: times, columns, noise; its interpolation order defaults to
    what any robot of N joints can need (2 N + 3)."""
    t = np.arange(501) / 1000.0
    log = samples.SampledTrajectory(t, smooth(t)[:, None, :])
    assert log.required_order == 9 and log.joint_names == ["j1", "j2", "j3"] and log.is_log
    robot = models.load("planar2")
    sized = samples.SampledTrajectory(t, smooth(t)[:, None, :2], order=robot.required_order,
                                      joint_names=robot.joint_names)
    assert sized.required_order == robot.required_order and sized.noise.time_base == "clock"
