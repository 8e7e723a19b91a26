"""Logger defects (planner.samples.defects): logs written from a known smooth motion (a sinusoid
per joint, 3 ms, 5 decimals, stamps jittered by +-20 us), with defects inserted where the
motion is known: stale samples and held runs are left out with one note (no jump, the check of
the log without those rows), rows written twice too, a stamp repeated with other values is
refused; the same rule for bags; false alarms and recall measured over seeds."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import models
import planner
from planner.cli import main
from planner.samples.defects import STALE_QUANTA, find_defects
from planner.samples.files import load_trajectory

ROBOT = models.load("iiwa14")
JOINTS = ROBOT.num_joints
T, UNIT = 0.003, 1e-5  # the FRI logs' period [s] and print quantum [rad]
RECORDINGS = Path(__file__).parents[1] / "data" / "recordings"


def motion(t: np.ndarray, amplitude: float = 0.4, omega: float = 1.3) -> np.ndarray:
    """q (len(t), 7) [rad]: a sinusoid per joint, phases 0.7 rad apart."""
    return (amplitude * (1 + 0.1 * np.arange(JOINTS)) / 1.6
            * np.sin(omega * t[:, None] + 0.7 * np.arange(JOINTS)[None, :]))


def rows(span: float = 2.0, seed: int = 0, amplitude: float = 0.4, jitter: float = 20e-6) -> list[list[str]]:
    """The rows of a 3 ms log of ``motion``: stamps from 10 s, jittered uniformly by
    +-``jitter`` and printed to 1 us, positions to 5 decimals."""
    n = int(round(span / T)) + 1
    tick = np.arange(n) * T
    stamps = 10.0 + tick + np.random.default_rng(seed).uniform(-jitter, jitter, n)
    return [[f"{s:.6f}"] + [f"{v:.5f}" for v in q] for s, q in zip(stamps, motion(tick, amplitude))]


def write(path: Path, table: list[list[str]]) -> Path:
    path.write_text("t," + ",".join(ROBOT.joint_names) + "\n" + "\n".join(",".join(r) for r in table) + "\n")
    return path


def with_stale(table: list[list[str]], indices) -> list[list[str]]:
    """Row i replaced by the stamp of row i and the values of the row before (the logger
    re-sent the previous measurement)."""
    out = [list(r) for r in table]
    for i in sorted(indices):
        out[i] = [out[i][0]] + out[i - 1][1:]
    return out


def widest(report) -> float:
    return max(b.hi - b.lo for b in report.bands)


STALE = [150, 301, 302, 303, 480]  # a stale sample, a held run of 3, another: the joints move there


def test_stale_samples_are_left_out_with_one_note_and_check_as_the_log_without_them(tmp_path):
    clean = rows()
    defective = write(tmp_path / "stale.csv", with_stale(clean, STALE))
    without = write(tmp_path / "without.csv", [r for i, r in enumerate(clean) if i not in STALE])
    log, reference = load_trajectory(defective, ROBOT), load_trajectory(without, ROBOT)
    assert np.array_equal(log.samples, reference.samples) and np.array_equal(log.times, reference.times)
    note = next(n for n in log.notes if "stale" in n)
    stamps = ", ".join(clean[i][0].rstrip("0") for i in STALE[:4])
    assert note == (f"{defective}: 5 stale sample(s) (each repeats the previous row while the joints "
                    f"move: the logger re-sent a measurement), in 3 held run(s) of up to 3 rows at "
                    f"t = {stamps}, ... s (the file's stamps): left out")
    assert log.noise.clock is not None and log.noise.clock.dropped == len(STALE)
    checked, expected = planner.check_file(ROBOT, defective), planner.check_file(ROBOT, without)
    assert not checked.jumps and checked.verdict == expected.verdict
    assert note in checked.notes
    for a, b in zip(checked.bands, expected.bands):
        assert abs(a.lo - b.lo) <= 0.01 * (b.hi - b.lo) + 1e-12
        assert abs(a.hi - b.hi) <= 0.01 * (b.hi - b.lo) + 1e-12


def test_stale_rows_in_the_real_recordings_are_found_exactly(tmp_path):
    """Into each FRI recording, stale rows at instants where some joint moves >= 5 quanta on
    every step from two before to two after (the raw samples say so): exactly those are left
    out; the recordings' own repeats (at rest: at most half a quantum a step) are kept."""
    for name in ("iiwa14_pour_3ms", "iiwa14_shake_3ms", "iiwa14_singularity_repeatability_15ms"):
        header, *text = (RECORDINGS / f"{name}.csv").read_text().splitlines()
        table = [r.split(",") for r in text]
        q = np.array([[float(x) for x in r[1:]] for r in table])
        steps = np.abs(np.diff(q, axis=0)) >= 5 * UNIT  # (T-1, N): step i is rows i -> i+1
        steady = np.all([steps[k:len(steps) - 3 + k] for k in range(4)], axis=0)  # steps i-2 .. i+1
        moving = np.flatnonzero(steady.any(axis=1)) + 2
        assert len(moving) > 20
        chosen = np.random.default_rng(1).choice(moving, 8, replace=False)
        chosen = sorted(set(chosen) - {i + 1 for i in chosen})  # single stale rows
        own = load_trajectory(RECORDINGS / f"{name}.csv", ROBOT)
        assert not any("stale" in n for n in own.notes)
        path = write(tmp_path / f"{name}.csv", with_stale(table, chosen))
        log = load_trajectory(path, ROBOT)
        assert f"{len(chosen)} stale sample(s)" in next(n for n in log.notes if "stale" in n)
        keep = np.setdiff1d(np.arange(len(q)), chosen)
        assert np.array_equal(log.samples[:, 0], q[keep])


def test_rows_written_twice_are_left_out_and_a_stamp_with_other_values_is_refused(tmp_path, capsys):
    clean = rows(span=1.0)
    twice = write(tmp_path / "twice.csv", clean[:200] + [clean[199]] + clean[200:])
    log = load_trajectory(twice, ROBOT)
    assert np.array_equal(log.samples, load_trajectory(write(tmp_path / "clean.csv", clean), ROBOT).samples)
    assert f"{twice}: 1 row(s) written twice (the stamp and the values of the row before) at t = " \
           f"{clean[199][0].rstrip('0')} s (the file's stamps): left out" in log.notes
    clash = write(tmp_path / "clash.csv", clean[:200] + [[clean[199][0]] + clean[200][1:]] + clean[201:])
    assert main(["check", str(clash), "--robot", "iiwa14", "--json"]) == 2
    error = json.loads(capsys.readouterr().out)["error"]
    assert str(clash) in error and f"share the stamp t = {clean[199][0].rstrip('0')} s" in error
    assert "rows 200 and 201" in error and "expected one row per stamp" in error


def test_bags_follow_the_same_rule(tmp_path):
    """A ROS 2 bag whose driver re-sent a message (the stamp advances, the positions repeat)."""
    pytest.importorskip("rosbags")
    from tests.io.test_bags import write_bag

    t = np.arange(601) * T
    q = motion(t)
    stale = [100, 250, 251]
    sent = q.copy()
    for i in stale:
        sent[i] = sent[i - 1]
    names = list(ROBOT.joint_names)
    messages = [(1_700_000_000 * 10**9 + int(round(x * 1e9)), names, list(v), []) for x, v in zip(t, sent)]
    bag = write_bag(tmp_path / "bag", ROBOT, None, messages=messages)
    log = load_trajectory(bag, ROBOT)
    assert "3 stale sample(s)" in next(n for n in log.notes if "stale" in n)
    assert np.array_equal(log.samples[:, 0], np.delete(q, stale, axis=0))


def _false_alarms_and_recall(seeds: int) -> dict:
    """Over ``seeds`` clean logs (rest, slow: below a quantum a step, medium: up to 3, fast; 2 s at 3 ms, stamps +-20 us, 5 decimals,
    and again with Gaussian sensor noise of one quantum's std before the rounding): the share
    of logs with any row called stale; into the fast logs, 20 stale rows at random instants:
    the share found where some joint moves >= STALE_QUANTA + 1 quanta a step, and overall."""
    n = int(round(2.0 / T)) + 1
    tick = np.arange(n) * T
    alarms = {}
    found = total = found_moving = moving = 0
    for case, amplitude in (("rest", 0.0), ("slow", 2e-3), ("medium", 8e-3), ("fast", 0.4)):
        for noise in (0.0, UNIT):
            count = 0
            for seed in range(seeds):
                rng = np.random.default_rng(seed)
                stamps = tick + rng.uniform(-20e-6, 20e-6, n)
                exact = motion(tick, amplitude) + 0.3
                q = np.round((exact + rng.normal(0.0, noise, exact.shape) if noise else exact) / UNIT) * UNIT
                count += bool(len(find_defects(stamps, q[:, None, :], np.full(JOINTS, UNIT)).stale))
                if case == "fast" and not noise:
                    injected = np.sort(rng.choice(np.arange(3, n - 3, 3), 20, replace=False))
                    q[injected] = q[injected - 1]
                    hit = np.isin(injected, find_defects(stamps, q[:, None, :], np.full(JOINTS, UNIT)).stale)
                    step = np.max(np.abs(exact[injected + 1] - exact[injected]), axis=1) / UNIT
                    found, total = found + hit.sum(), total + len(hit)
                    fast = step >= STALE_QUANTA + 1
                    found_moving, moving = found_moving + hit[fast].sum(), moving + fast.sum()
            alarms[(case, noise)] = count / seeds
    return {"alarms": alarms, "recall": found / total, "recall_moving": found_moving / moving}


@pytest.mark.slow
def test_false_alarms_at_most_one_percent_and_recall_over_seeds():
    rates = _false_alarms_and_recall(200)
    assert all(rate <= 0.01 for rate in rates["alarms"].values()), rates
    assert rates["recall_moving"] == 1.0 and rates["recall"] >= 0.95, rates


@pytest.mark.parametrize("offset, jitter, latched_late", [
    (0.7, 20e-6, False), (-0.6, 20e-6, False), (0.4, 20e-6, False), (0.7, 20e-6, True),
    (0.7, 0.0, False), (0.7, 0.0, True)])
def test_a_stamp_displaced_by_most_of_a_period_keeps_the_clock(tmp_path, offset, jitter, latched_late):
    """One stamp late (or early) by ``offset`` periods (a logger thread that woke late), its
    values latched on time or at the late stamp (``latched_late``), the other stamps jittered by
    +-``jitter`` or exactly on the clock: the clock keeps the true ticks (no dropped sample,
    none repeated), the displaced values are placed where they were latched, and the check is
    that of the clean log -- not a jump."""
    from planner.samples.clock import fit_clock

    clean = rows(jitter=jitter)
    shifted = [list(r) for r in clean]
    late = float(clean[400][0]) + offset * T
    shifted[400][0] = f"{late:.6f}"
    if latched_late:
        shifted[400][1:] = [f"{v:.5f}" for v in motion(np.array([late - 10.0]))[0]]
    clock = fit_clock(np.array([float(r[0]) for r in shifted]))
    assert clock is not None and np.array_equal(clock.ticks, np.arange(len(clean)))
    assert list(clock.displaced) == [400] and clock.dropped == 0
    path = write(tmp_path / "late.csv", shifted)
    checked, expected = planner.check_file(ROBOT, path), planner.check_file(ROBOT, write(tmp_path / "clean.csv", clean))
    assert not checked.jumps and checked.verdict == expected.verdict
    assert "1 stamp(s) more than 0.25 of a period off it (sample 400" in checked.noise
    assert ("the values of 1 follow their stamps" in checked.noise) == latched_late
    share = 1.0 if latched_late else 0.02  # latched late: another sample of the same motion
    for a, b in zip(checked.bands, expected.bands):
        assert abs(a.hi - b.hi) <= share * (b.hi - b.lo) + 1e-9 * b.hi


def test_stamps_that_follow_no_clock_still_have_none():
    """Steps drawn uniformly in 0.5..1.5 ms (no clock), and a clock with 2 % of its stamps
    displaced (more than MAX_DISPLACED): no clock."""
    from planner.samples.clock import fit_clock

    rng = np.random.default_rng(3)
    assert fit_clock(np.cumsum(rng.uniform(0.5e-3, 1.5e-3, 2000))) is None
    stamps = np.arange(2000) * T
    stamps[rng.choice(np.arange(1, 1999, 2), 40, replace=False)] += 0.6 * T
    assert fit_clock(stamps) is None


def test_a_held_run_longer_than_max_held_is_refused(tmp_path, capsys):
    from planner.samples.defects import MAX_HELD

    clean = rows(span=1.0)
    held = write(tmp_path / "held.csv", with_stale(clean, range(200, 201 + MAX_HELD)))
    assert main(["check", str(held), "--robot", "iiwa14"]) == 2
    error = capsys.readouterr().err
    assert str(held) in error and f"rows 201..{201 + MAX_HELD}" in error and "repeat row 200" in error
    assert f"expected at most {MAX_HELD} stale rows in a row" in error and "Traceback" not in error
    assert re.search(r"while q of joint iiwa_joint_\d .*moves", error), error  # the joint by its column's name
    kept = load_trajectory(write(tmp_path / "ok.csv", with_stale(clean, range(200, 200 + MAX_HELD))), ROBOT)
    assert f"{MAX_HELD} stale sample(s)" in next(n for n in kept.notes if "stale" in n)
