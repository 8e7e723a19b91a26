"""The log check on real controller recordings (tests/data/recordings: a KUKA LBR iiwa 14 under
FRI torque control, 3 ms and 15 ms, 5 decimals; README.md there). A real log has no truth, so
these test behaviour and self-consistency against what the files themselves show: the noise
model is the files' own decimals and clock, bands are finite magnitudes within the stated
prior, an undecided verdict names what decides it and that decides it, the same recording
decimated or re-rounded gives bands that overlap the full-rate ones, and every jump reported
lies where the raw samples show the joint starting to move from near rest (stick-slip)."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest

import models
import planner
from planner.samples.files import load_trajectory

ROBOT = models.load("iiwa14")
DATA = Path(__file__).parents[1] / "data" / "recordings"
SHAKE, POUR, SINGULARITY = "iiwa14_shake_3ms", "iiwa14_pour_3ms", "iiwa14_singularity_repeatability_15ms"
PERIODS = {SHAKE: 0.003, POUR: 0.003, SINGULARITY: 0.015}


def read(name: str) -> tuple[list[str], list[list[str]]]:
    header, *rows = (DATA / f"{name}.csv").read_text().splitlines()
    return header.split(","), [row.split(",") for row in rows]


def variant(name: str, tmp: Path, every: int = 1, decimals: int | None = None,
            jitter: float = 0.0, seed: int = 0) -> Path:
    """The recording with every ``every``-th sample, its positions re-rounded to ``decimals``,
    its stamps shifted by uniform +-``jitter`` [s] (printed to 0.1 us)."""
    header, rows = read(name)
    rows = rows[::every]
    shift = np.random.default_rng(seed).uniform(-jitter, jitter, len(rows))
    lines = [",".join(header)]
    for row, dt in zip(rows, shift):
        stamp = f"{float(row[0]) + dt:.7f}" if jitter else row[0]
        values = row[1:] if decimals is None else [f"{float(x):.{decimals}f}" for x in row[1:]]
        lines.append(",".join([stamp, *values]))
    path = tmp / f"{name}_every{every}_d{decimals}_j{jitter:g}.csv"
    path.write_text("\n".join(lines) + "\n")
    return path


@cache
def report(name: str, smooth: bool = False):
    return planner.check_file(ROBOT, DATA / f"{name}.csv", smooth=smooth)


def assert_sane(checked) -> None:
    """Every band finite, a magnitude (0 <= lo <= peak <= hi), not absurd (below 10x its limit:
    bounded by the prior, never 10^5 %)."""
    lo, peak, hi = (np.array([getattr(b, x) for b in checked.bands]) for x in ("lo", "peak", "hi"))
    assert np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))
    assert np.all(lo >= 0.0) and np.all(lo <= peak + 1e-12) and np.all(peak <= hi + 1e-12)
    assert np.all(hi < 10.0)


def breakaways(name: str, joint: int, time: float, samples: int = 2) -> bool:
    """Whether the raw samples of ``joint`` show it starting to move from (near) rest at ``time``
    [s from the first stamp], within ``samples`` samples: its largest speed over the 0.1 s
    before is below a fifth of that over the 0.1 s after, and it moves by more than 1 mrad
    (100 quanta) within those 0.1 s -- a joint breaking away (static friction released)."""
    _, rows = read(name)
    t = np.array([float(r[0]) for r in rows])
    q = np.array([float(r[1 + joint]) for r in rows])
    t, speed = t - t[0], np.abs(np.diff(q) / np.diff(t))
    step = PERIODS[name]
    before = (t[1:] >= time - 0.1 - samples * step) & (t[1:] <= time - samples * step)
    after = (t[1:] >= time) & (t[1:] <= time + 0.1)
    moved = np.max(np.abs(q[1:][after] - q[1:][before][-1]))
    return bool(np.max(speed[before]) < 0.2 * np.max(speed[after]) and moved > 1e-3)


def stamp_scatter(stamps: np.ndarray, period: float) -> float:
    """The std [s] of the stamps about their least-squares line on ticks n = round(s / T)."""
    n = np.round((stamps - stamps[0]) / period)
    line = np.polyval(np.polyfit(n, stamps, 1), n)
    return float(np.sqrt(np.mean((stamps - line) ** 2)))


@pytest.mark.parametrize("name", [SHAKE, POUR, SINGULARITY])
def test_the_noise_model_is_the_files_decimals_and_clock(name, tmp_path):
    _, rows = read(name)
    decimals = {len(cell.split(".")[1]) for row in rows for cell in row[1:]}
    assert decimals == {5}
    stamps = np.array([float(r[0]) for r in rows])
    samples = load_trajectory(DATA / f"{name}.csv", ROBOT)
    noise = samples.noise
    np.testing.assert_allclose(noise.units[0], 1e-5, rtol=1e-9)
    assert noise.clock is not None and noise.time_base == "clock"
    assert noise.clock.period == pytest.approx(np.median(np.diff(stamps)), rel=1e-9)
    assert noise.clock.jitter == pytest.approx(stamp_scatter(stamps, PERIODS[name]), abs=1e-9)
    line = noise.describe()
    assert "5 decimals" in line and "u = 1e-05" in line and f"a {PERIODS[name] * 1e3:g} ms clock" in line
    # the same samples with stamps jittered by +-20 us (uniform, std 11.5 us): the jitter the
    # report estimates is the scatter the stamps show
    jittered = load_trajectory(variant(name, tmp_path, jitter=20e-6, seed=3), ROBOT).noise.clock
    drawn = stamp_scatter(np.array([float(r.split(",")[0]) for r in
                                    variant(name, tmp_path, jitter=20e-6, seed=3).read_text().splitlines()[1:]]),
                          PERIODS[name])
    assert jittered.jitter == pytest.approx(drawn, rel=0.05)
    assert jittered.jitter == pytest.approx(20e-6 / np.sqrt(3), rel=0.1)


def test_the_15ms_recording_jumps_where_a_joint_breaks_away_and_smoothing_decides_it():
    checked = report(SINGULARITY)
    assert_sane(checked)
    assert "5 decimals" in checked.noise and "15 ms clock" in checked.noise
    assert checked.noise in str(checked).splitlines()  # the text report (limit-check check) states it
    omega = (np.asarray(ROBOT.max_motor_torque) / (np.asarray(ROBOT.rotor_inertia) *
                                                    np.asarray(ROBOT.max_motor_velocity)))
    prior = [n for n in checked.notes if "physical prior" in n]
    assert prior and f"{omega.min():.3g}..{omega.max():.3g} rad/s" in prior[0]
    assert checked.verdict == "violated" and checked.jumps
    for jump in checked.uncertainty.fits.jumps:
        assert breakaways(SINGULARITY, jump.joint, jump.time), jump
    smoothed = report(SINGULARITY, smooth=True)
    assert_sane(smoothed)
    assert smoothed.verdict in ("feasible", "violated") and not smoothed.jumps


@pytest.mark.slow
def test_the_undecided_shake_says_what_decides_it_and_smoothing_decides_it():
    checked = report(SHAKE)
    assert_sane(checked)
    assert checked.verdict == "undecided" and not checked.jumps
    straddling = [b for b in checked.bands if b.verdict == "undecided"]
    assert straddling and checked.decide is not None and "\n" not in checked.decide
    widest = max(straddling, key=lambda b: b.hi)
    assert f"{100 * widest.lo:.1f}..{100 * widest.hi:.1f} %" in checked.decide
    assert widest.joint in checked.decide and "--smooth" in checked.decide
    smoothed = report(SHAKE, smooth=True)
    assert_sane(smoothed)
    assert smoothed.verdict == "feasible"


@pytest.mark.slow
def test_the_pour_is_feasible_and_its_summary_states_the_widest_band():
    checked = report(POUR)
    assert_sane(checked)
    assert checked.verdict == "feasible" and not checked.jumps and checked.decide is None
    widest = max(checked.bands, key=lambda b: b.hi / b.allowed)
    assert widest.hi < widest.allowed
    assert f"highest band {100 * widest.lo:.2f}..{100 * widest.hi:.2f} %" in checked.summary()
    assert widest.joint in checked.summary()


@pytest.mark.slow
@pytest.mark.parametrize("name, every, decimals", [
    (POUR, 2, None), (SINGULARITY, 1, 4), (SHAKE, 1, 4)])
def test_decimated_or_rerounded_recordings_overlap_the_full_rate_bands(name, every, decimals, tmp_path):
    full = report(name)
    coarse = planner.check_file(ROBOT, variant(name, tmp_path, every=every, decimals=decimals))
    assert_sane(coarse)
    for a, b in zip(full.bands, coarse.bands):
        assert (a.joint, a.quantity) == (b.joint, b.quantity)
        assert b.lo <= a.hi and a.lo <= b.hi, (a, b)
    for jump in coarse.uncertainty.fits.jumps:
        assert breakaways(name, jump.joint, jump.time), jump
