"""The bands of a log's check (planner.limits.logs) against the exact peaks of the motion the log
was made from, with noise drawn from the stated model: calibrated over seeds (the exact peak in
its band, bands not much wider than the spread of the estimates), never absurd, jitter no
verdict; and what a check of a log says (what would decide it, units, exports, rest)."""

from __future__ import annotations

import numpy as np
import pytest

import models
import planner
from planner.limits.ranges import admissible_ranges
from planner.samples import SampledTrajectory
from planner.samples.noise import noise_model
from tests.io.test_logs_more import steps_motion
from tests.samples.peers import write_log

ROBOT = models.load("iiwa14")


def moves(amplitude=0.6, duration=2.0, count=2):
    """Rest-to-rest moves of every joint (16th-order filtered steps), at rest first and last."""
    return steps_motion([amplitude] * ROBOT.num_joints, count, every=3.0, duration=duration)


def exact_utilizations(motion):
    report = planner.check_limits(ROBOT, motion, tail=0.0)
    return report, np.array([(100.0 - c.margin_percent) / 100.0 for c in report.checks])


def noisy_log(motion, rng, period, digits, fixed, jitter):
    """The log of ``motion`` on a clock of ``period`` with a random phase, shifted by a random
    sub-quantum offset per joint (so that the rounding of its rests is drawn too), rounded to
    ``digits`` significant digits (or decimals: ``fixed``), stamps jittered uniformly by
    +-``jitter``; returns (log, offset (N,))."""
    n = ROBOT.num_joints
    unit = 10.0 ** -digits if fixed else 1e-9
    phase, offset = rng.uniform(0, period), rng.uniform(-0.5, 0.5, n) * unit
    t = phase + np.arange(int((motion.duration - phase) / period) + 1) * period
    q = motion.derivatives(t, 0)[:, 0] + offset
    if fixed:
        q, printed = np.round(q, digits), np.full((1, n), unit)
    else:
        q = np.array([[float(f"{x:.{digits}g}") for x in row] for row in q])
        printed = np.array([[10.0 ** (np.floor(np.log10(np.abs(q[:, j]).max())) - digits + 1) for j in range(n)]])
    stamps = np.round(t - phase + rng.uniform(-jitter, jitter, t.shape), 9)
    noise = noise_model(stamps, q[:, None, :], printed=printed, stamp_unit=1e-9)
    return SampledTrajectory(stamps, q[:, None, :], order=ROBOT.required_order,
                             joint_names=ROBOT.joint_names, noise=noise), offset


def truth_with_offset(report, truth, offset):
    """The exact utilizations of the motion shifted by ``offset`` (positions move; the dynamics
    of a shift below a quantum, within 1e-12 of a limit, does not)."""
    shifted = truth.copy()
    position = next(r for r in admissible_ranges(ROBOT) if r.quantity == "position")
    for i, c in enumerate(report.checks):
        if c.quantity == "position":
            j = ROBOT.joint_names.index(c.joint)
            shifted[i] = abs(c.peak + offset[j] - position.centre[j]) / position.half[j]
    return shifted


def calibration(seeds, period, digits, fixed, jitter):
    motion = moves()
    report, truth = exact_utilizations(motion)
    rng = np.random.default_rng(5)
    lo, hi, peak, exact = [], [], [], []
    for _ in range(seeds):
        log, offset = noisy_log(motion, rng, period, digits, fixed, jitter)
        checked = planner.check_limits(ROBOT, log)
        assert checked.verdict == "feasible" and not checked.jumps
        lo.append([b.lo for b in checked.bands])
        hi.append([b.hi for b in checked.bands])
        peak.append([b.peak for b in checked.bands])
        exact.append(truth_with_offset(report, truth, offset))
    lo, hi, peak, exact = (np.array(x) for x in (lo, hi, peak, exact))
    coverage = np.mean((lo - 1e-12 <= exact) & (exact <= hi + 1e-12), axis=0)
    error = peak - exact
    spread = np.percentile(error, 97.5, axis=0) - np.percentile(error, 2.5, axis=0)
    width = np.mean(hi - lo, axis=0)
    return coverage, width, spread


def test_bands_hold_the_exact_peaks_of_noisy_logs():
    coverage, _, _ = calibration(3, 3e-3, 5, True, 0.0)
    assert np.all(coverage == 1.0)


@pytest.mark.slow
@pytest.mark.parametrize("period, digits, fixed, jitter, seeds", [
    (3e-3, 5, True, 0.0, 100),     # the public KUKA recordings' format: 3 ms, 5 decimals
    (1e-3, 9, False, 20e-6, 12),   # a 1 kHz 9-digit log, stamps jittered by +-20 us
])
def test_bands_are_calibrated_over_seeds(period, digits, fixed, jitter, seeds):
    """Over seeds (random phase, sub-quantum offset, jitter): the exact peak lies in its band
    for >= 95 % of the seeds, for every check; the bands wider than 0.01 points are at most
    ~3 times the spread (central 95 %) of the estimates (measured at 3 ms over 100 seeds:
    at least 98 % (7 misses in 3,500, by at most 12 % of a half width: +-3 sigma) and at most
    1.78, median 1.60 (+-3 sigma of Gaussian estimates: 1.53); narrower bands are the rounding
    itself).

    The ratio is taken over seeds enough for the spread: the central 95 % of 40 draws are
    their extreme order statistics, and the largest of ~35 checks' ratios then picks a low
    draw (a band of exactly +-3 sigma of Gaussian estimates: 2.3 at 40 seeds, 1.9 at 100)."""
    coverage, width, spread = calibration(seeds, period, digits, fixed, jitter)
    assert coverage.min() >= 0.95, coverage
    wide = width > 1e-4
    if wide.any() and seeds >= 100:
        assert np.max(width[wide] / spread[wide]) <= 3.0, np.max(width[wide] / spread[wide])


@pytest.mark.parametrize("jitter", [2e-6, 20e-6])
def test_jitter_is_not_a_verdict(tmp_path, jitter):
    """The issue's log: 10 s of moves on iiwa14 at 1 kHz, 9 digits, peaks >= 30 % below the
    limits, stamps jittered by +-2 us and +-20 us: feasible, every band holds the exact peak,
    the widest within 5 points."""
    motion = steps_motion([0.6] * 7, 3, every=3.0, duration=2.7)
    report, truth = exact_utilizations(motion)
    assert np.max(truth) <= 0.7
    t = np.arange(10001) / 1000.0
    stamps = t + np.random.default_rng(1).uniform(-jitter, jitter, t.shape)
    names = ROBOT.joint_names
    write_log(tmp_path / "jitter.csv", stamps, [motion.derivatives(t, 0)[:, 0]], 9, names=names)
    checked = planner.check_file(ROBOT, tmp_path / "jitter.csv")
    assert checked.verdict == "feasible" and not checked.jumps, checked.summary()
    lo, hi = np.array([b.lo for b in checked.bands]), np.array([b.hi for b in checked.bands])
    assert np.all((lo <= truth + 1e-12) & (truth <= hi + 1e-12))
    assert np.max(hi - lo) <= 0.05 and "clock" in checked.noise


def test_coarse_logs_get_bounded_bands_and_say_what_decides():
    """5 decimals every 15 ms of fast moves: every band finite, none below 0, each within the
    stated prior; an undecided verdict says in one line what would decide it."""
    motion = moves(amplitude=0.8, duration=1.2)
    log, _ = noisy_log(motion, np.random.default_rng(2), 15e-3, 5, True, 0.0)
    checked = planner.check_limits(ROBOT, log, margin=0.5)
    assert all(np.isfinite(b.hi) and b.lo >= 0.0 and b.hi < 20.0 for b in checked.bands)
    if checked.verdict == "undecided":
        assert checked.decide and checked.decide.count("\n") == 0
        assert any(word in checked.decide for word in ("digit", "sample period", "velocity", "--smooth"))
        assert checked.decide in checked.notes and checked.to_dict()["decide"] == checked.decide


def test_undecided_near_the_limit_names_what_decides_it():
    """A 5-decimal, 3 ms log whose motor velocity peak lies within its band of the allowed
    value: undecided (exit 4), and the line names more digits, a shorter period or --smooth."""
    motion = moves()
    report, truth = exact_utilizations(motion)
    log, _ = noisy_log(motion, np.random.default_rng(3), 3e-3, 5, True, 0.0)
    worst = int(np.argmax([t if c.quantity == "motor_velocity" else 0 for t, c in zip(truth, report.checks)]))
    margin = 1.0 - truth[worst]  # the allowed value at the exact peak
    checked = planner.check_limits(ROBOT, log, margin=margin)
    assert checked.verdict == "undecided" and checked.exit_status == 4
    assert "undecided" in checked.decide and ("digit" in checked.decide or "--smooth" in checked.decide)


def test_the_toolkits_export_checks_as_it_is(tmp_path):
    """A plan's --export (q, q_dot, q_ddot at 17 digits) checked as a file: its verdict and
    peaks are the plan's (within the bands), no scatter is reported (detail finer than the
    knots, at most)."""
    plan = planner.plan(ROBOT, goal=[0.5] * 7, margin=0.2)
    planner.io.export_feedforward(tmp_path / "plan.csv", ROBOT, plan.trajectory, rate=1000.0)
    checked = planner.check_file(ROBOT, tmp_path / "plan.csv")
    exact = planner.check_limits(ROBOT, plan.trajectory)
    assert checked.verdict == "feasible" and not checked.jumps
    assert not any("scatter" in n for n in checked.notes)
    for band, c in zip(checked.bands, exact.checks):
        assert band.lo - 1e-6 <= (100 - c.margin_percent) / 100 <= band.hi + 1e-6, (band, c)


def test_rest_padding_is_not_required(tmp_path):
    """A rest-to-rest move logged from its first instant to its last (no rest around it): both
    ends are tied to rest, nothing is said about not resting."""
    motion = planner.filtered_step(np.zeros(7), [0.5] * 7, order=16, duration=2.0)
    t = np.arange(2001) / 1000.0
    write_log(tmp_path / "tight.csv", t, [motion.derivatives(t, 0)[:, 0]], 9, names=ROBOT.joint_names)
    checked = planner.check_file(ROBOT, tmp_path / "tight.csv")
    assert checked.reconstruction.fits.rest[0] and not any("does not rest at its start" in n for n in checked.notes)


def test_degrees_get_a_units_hint_for_the_whole_log(tmp_path):
    motion = moves(amplitude=0.3)
    t = np.arange(int(motion.duration * 1000) + 1) / 1000.0
    write_log(tmp_path / "deg.csv", t, [np.degrees(motion.derivatives(t, 0)[:, 0])], 9, names=ROBOT.joint_names)
    checked = planner.check_file(ROBOT, tmp_path / "deg.csv")
    assert "looks like degrees" in checked.notes[0] and checked.verdict == "violated"
