"""Jumps named right (planner.samples.jumps): on logs of other planners' outputs -- TOPP-RA's
constant-acceleration and spline parametrizations, Ruckig's jerk steps, scipy's cubic and
quintic splines -- sampled at 1 kHz, with and without velocity columns, every reported jump is
one their own objects have (the same joint and order, within two samples, its size within
10 %); on C-infinity motions at the stated noise none is reported (false alarms over seeds)."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from planner import samples
from planner.samples.reconstruction import fit_log

from .peers import matches, ruckig_motion, scipy_spline, toppra_motion, write_log
from .test_noise import Arm3

STEP = 1e-3
DEGREE = 11  # iiwa14's K + 1: jumps of orders 0..6 are tested
MAX_ORDER = 6


@functools.lru_cache(maxsize=None)
def peer(name):
    return {"toppra ConstAccel": lambda: toppra_motion("ParametrizeConstAccel"),
            "toppra spline": lambda: toppra_motion("ParametrizeSpline"),
            "ruckig": ruckig_motion, "cubic spline": lambda: scipy_spline(3),
            "quintic spline": lambda: scipy_spline(5)}[name]()


def jumps_of(tmp_path, motion, velocities, digits):
    t = np.arange(int(motion.duration / STEP) + 1) * STEP
    write_log(tmp_path / "peer.csv", t, motion.columns(t, velocities), digits)
    log = samples.load_trajectory(tmp_path / "peer.csv", Arm3)
    return fit_log(log.times, log.samples, log.noise, DEGREE, MAX_ORDER).jumps


CASES = [("toppra ConstAccel", False, 9, 2), ("toppra spline", False, 12, 3), ("ruckig", False, 9, 3),
         ("cubic spline", True, 9, 3), ("quintic spline", True, 9, 5)]


@pytest.mark.parametrize("name, velocities, digits, order", CASES)
def test_peers_jumps_named_right(tmp_path, name, velocities, digits, order):
    motion = peer(name)
    found = jumps_of(tmp_path, motion, velocities, digits)
    assert found, f"{name}: no jump found"
    assert all(matches(j, motion.jumps, STEP) for j in found), [j for j in found if not matches(j, motion.jumps, STEP)]
    assert {j.order for j in found} == {order}


@pytest.mark.slow
@pytest.mark.parametrize("name", ["toppra ConstAccel", "toppra spline", "ruckig", "cubic spline", "quintic spline"])
@pytest.mark.parametrize("velocities", [False, True])
@pytest.mark.parametrize("digits", [9, 12])
def test_peers_jumps_every_column_and_precision(tmp_path, name, velocities, digits):
    """Every combination: what is reported is true; something is found (the quintic spline's
    q^(5) jumps, 30-260 rad/s^5, are below what 9-digit positions alone resolve)."""
    motion = peer(name)
    found = jumps_of(tmp_path, motion, velocities, digits)
    assert all(matches(j, motion.jumps, STEP) for j in found), [j for j in found if not matches(j, motion.jumps, STEP)]
    if not (name == "quintic spline" and digits == 9 and not velocities):
        assert found


def test_velocity_columns_resolve_what_positions_cannot(tmp_path):
    """A quintic rest-to-rest move (its jerk jumps at both ends by 60 x step / L^3), 6 digits:
    the positions' rounding hides the jump, the velocity column shows it."""
    goal, start, length = np.array([0.3, -0.2, 0.25]), 0.5, 1.5

    class Quintic:
        duration = 2.5

        @staticmethod
        def columns(t, velocities):
            s = np.clip((t - start) / length, 0, 1)[:, None]
            inside = ((t >= start) & (t <= start + length))[:, None]
            q = goal * (10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5)
            v = goal * (30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) / length * inside
            return [q, v] if velocities else [q]

    truth = [samples.jumps.Jump(3, when, j, sign * 60 * goal[j] / length ** 3, 0.0)
             for j in range(3) for when, sign in ((start, 1.0), (start + length, -1.0))]
    from .peers import TrueJump
    truth = [TrueJump(x.order, x.time, x.joint, x.size) for x in truth]
    positions = jumps_of(tmp_path, Quintic, False, 6)
    both = jumps_of(tmp_path, Quintic, True, 6)
    assert not positions
    assert both and all(matches(j, truth, STEP) for j in both)


FALSE_ALARM_CONFIGS = {  # (period [s], digits or decimals, fixed point, stamp jitter [s], float32)
    "9 digits, 1 kHz": (1e-3, 9, False, 0.0, False),
    "9 digits, 1 kHz, +-20 us": (1e-3, 9, False, 20e-6, False),
    "6 digits, 1 kHz": (1e-3, 6, False, 0.0, False),
    "5 decimals, 3 ms": (3e-3, 5, True, 0.0, False),
    "5 decimals, 15 ms": (15e-3, 5, True, 0.0, False),
    "float32, 1 kHz": (1e-3, 0, False, 0.0, True),
}


def random_smooth_motion(rng, period):
    """C-infinity, resolved by the sampling: two 16th-order filtered steps (at least 100
    samples long) from random times and a sine per joint."""
    import planner

    steps = [planner.filtered_step(np.zeros(3), rng.uniform(-1, 1, 3), order=16,
                                   duration=rng.uniform(0.5, 2.0) + 100 * period) for _ in range(2)]
    starts = [rng.uniform(0.0, 0.5), rng.uniform(1.5, 2.5)]
    f, a, phase = rng.uniform(0.2, 2.0, 3), rng.uniform(0, 0.3, 3), rng.uniform(0, 6.3, 3)

    def q(t):
        out = a * np.sin(2 * np.pi * f * t[:, None] + phase)
        for start, step in zip(starts, steps):
            out = out + step.derivatives(np.maximum(t - start, 0.0), 0)[:, 0]
        return out
    return q


def false_alarms(config, seeds):
    period, digits, fixed, jitter, single = config
    rng = np.random.default_rng(11)
    alarms = 0
    for _ in range(seeds):
        q = random_smooth_motion(rng, period)
        t = np.arange(int(4.0 / period) + 1) * period
        x = q(t)
        if single:
            x, printed = x.astype(np.float32).astype(float), None
        elif fixed:
            x, printed = np.round(x, digits), np.full((1, 3), 10.0 ** -digits)
        else:
            x = np.array([[float(f"{v:.{digits}g}") for v in row] for row in x])
            printed = np.array([[10.0 ** (np.floor(np.log10(np.abs(x[:, j]).max())) - digits + 1) for j in range(3)]])
        stamps = t + rng.uniform(-jitter, jitter, t.shape)
        noise = samples.noise.noise_model(stamps, x[:, None, :], printed=printed, single=single, stamp_unit=1e-9)
        log = samples.SampledTrajectory(stamps, x[:, None, :], order=DEGREE - 1, noise=noise)
        alarms += bool(fit_log(log.times, log.samples, log.noise, DEGREE, MAX_ORDER).jumps)
    return alarms


def test_no_jump_on_smooth_motions(tmp_path):
    for name, config in FALSE_ALARM_CONFIGS.items():
        assert false_alarms(config, 2) == 0, name


@pytest.mark.slow
def test_false_alarms_at_most_one_percent_over_seeds():
    """300 logs of random C-infinity motions (50 seeds x 6 noise models): at most 1 % show a
    jump (measured: 0 of 300)."""
    total = sum(false_alarms(config, 50) for config in FALSE_ALARM_CONFIGS.values())
    assert total <= 3, total


DETECTABLE = 1e4  # the detectability of a true jump (below): reported when above this


def detectability(jump, sigma) -> float:
    """What a jump J of q^(k) does to the given column q^(g) (g <= k) that shows it most over
    10 samples, in units of that column's noise std (the log's stated noise model):
    max_g |J| (10 h)^(k-g) / (k-g)! / sigma_g."""
    from math import factorial
    return max(abs(jump.size) * (10 * STEP) ** (jump.order - g) / factorial(jump.order - g) / sigma[g, jump.joint]
               for g in range(sigma.shape[0]) if g <= jump.order)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["toppra ConstAccel", "toppra spline", "ruckig", "cubic spline", "quintic spline"])
@pytest.mark.parametrize("velocities", [False, True])
@pytest.mark.parametrize("digits", [9, 12])
def test_peers_every_detectable_jump_reported(tmp_path, name, velocities, digits):
    """Recall: every true jump of the peer's own object (its knots, the size of the step in its
    own derivative, at least 10 samples from either end) whose detectability exceeds DETECTABLE
    is reported with its order, time within two samples and size within 10 % -- up to
    _CANDIDATES per joint (what find_jumps reports at most): a joint with more detectable jumps
    has that many reported, every one true."""
    motion = peer(name)
    t = np.arange(int(motion.duration / STEP) + 1) * STEP
    write_log(tmp_path / "peer.csv", t, motion.columns(t, velocities), digits)
    log = samples.load_trajectory(tmp_path / "peer.csv", Arm3)
    found = fit_log(log.times, log.samples, log.noise, DEGREE, MAX_ORDER).jumps
    assert all(matches(j, motion.jumps, STEP) for j in found)
    cap = samples.jumps._CANDIDATES
    for joint in range(3):
        detectable = [x for x in motion.jumps if x.joint == joint and 10 * STEP < x.time < motion.duration - 10 * STEP
                      and detectability(x, log.noise.sigma) > DETECTABLE]
        reported = [j for j in found if j.joint == joint]
        if len(detectable) <= cap:
            missed = [x for x in detectable if not any(matches(j, [x], STEP) for j in reported)]
            assert not missed, f"{name}, joint {joint}: {missed} not reported"
        else:
            assert len(reported) >= cap, f"{name}, joint {joint}: {len(reported)} of {len(detectable)} detectable reported"


def test_window_models_are_the_direct_least_squares():
    """The window's residuals from its prefix and suffix factors (smooth of every degree, the
    free break at every split, breaks of order k >= 1 at taus between and at samples, the
    bounded search's minimum) equal numpy.linalg.lstsq on the window's whole design: Legendre
    polynomials plus the one-sided terms (u - tau)_+^m / m!, their derivatives in the velocity
    rows, weighted by the noise."""
    from planner.samples.jumps import _Window

    rng = np.random.default_rng(3)
    x = np.arange(41) * 1e-3
    t = x - 0.0203
    y = np.stack([np.sin(3 * x) + np.where(t > 0, t ** 3, 0.0), 3 * np.cos(3 * x) + np.where(t > 0, 3 * t ** 2, 0.0)], axis=1)
    sigma = np.array([1e-7, 1e-4])
    window = _Window(x, y + rng.normal(size=y.shape) * sigma, sigma)

    def direct(degree, breaks=(), tau=0.0):
        a = window.smooth_design(degree)
        if breaks:
            a = np.column_stack([a, window.break_design(breaks, tau)])
        a = a / np.abs(a).max(axis=0)
        r = window.y - a @ np.linalg.lstsq(a, window.y, rcond=None)[0]
        return r @ r

    def close(a, b):  # to 1e-4: the degree-11 design's own conditioning (they differ by ~1e-5);
        return abs(a - b) <= 1e-4 * max(abs(b), 1.0)  # the tests' thresholds are 15-40 units of chi^2

    for d in (1, 4, window.top):
        assert close(window.chi2(d), direct(d))
        taus = np.array([-0.41, -0.1, window.u[20], 0.013, 0.37])
        for k in range(d + 1):
            for tau, found in zip(taus, window.chi2(d, k, taus)):
                assert close(found, direct(d, tuple(range(k, d + 1)), tau)), (d, k, tau)
    chi, tau = window.least_break(window.top, 3, (-0.1, 0.1))
    assert close(chi, direct(window.top, tuple(range(3, window.top + 1)), tau))
    assert all(direct(window.top, tuple(range(3, window.top + 1)), tau + h) >= chi - 1e-6 * chi for h in (-1e-4, 1e-4))  # a minimum


def breakaway(period: float, decimals: int, ramp: float, accel: float = 2.8):
    """A joint moving at -6.7 mrad/s whose q'' rises by ``accel`` [rad/s^2] at 0.9 s, at once
    (``ramp`` 0: q'' jumps) or linearly over ``ramp`` [s] (q''' jumps by +-accel / ramp at both
    ends) -- the breakaway the pour recording shows at 0.394 s -- and two smooth joints, sampled
    every ``period`` and rounded to ``decimals``: (the jumps found, the true ones)."""
    from .peers import TrueJump

    t = np.arange(int(2.0 / period) + 1) * period
    start = 0.9
    if ramp:
        rise = (np.maximum(t - start, 0) ** 3 - np.maximum(t - start - ramp, 0) ** 3) / (6 * ramp)
        truth = [TrueJump(3, start, 0, accel / ramp), TrueJump(3, start + ramp, 0, -accel / ramp)]
    else:
        rise, truth = np.maximum(t - start, 0) ** 2 / 2, [TrueJump(2, start, 0, accel)]
    x = np.round(np.stack([0.1 - 6.7e-3 * t + accel * rise, 0.2 + 0.1 * np.sin(t), 0.3 + 0.05 * np.cos(2 * t)],
                          axis=1), decimals)
    noise = samples.noise.noise_model(t, x[:, None, :], printed=np.full((1, 3), 10.0 ** -decimals), single=False,
                                      stamp_unit=1e-9)
    log = samples.SampledTrajectory(t, x[:, None, :], order=DEGREE - 1, noise=noise)
    return fit_log(log.times, log.samples, log.noise, DEGREE, MAX_ORDER).jumps, truth


@pytest.mark.parametrize("decimals", [4, 5])
def test_a_breakaway_named_the_same_at_either_rounding(decimals):
    """A q'' step from constant velocity at 3 ms (the recordings' breakaway) is reported as the
    q'' jump it is, with its time and size, at 4 and at 5 decimals: a finer rounding does not
    lose it."""
    found, truth = breakaway(3e-3, decimals, 0.0)
    assert found and all(matches(j, truth, 3e-3) for j in found), found


@pytest.mark.parametrize("decimals", [pytest.param(4, marks=pytest.mark.xfail(strict=True, reason=(
    "reported as one q'' jump of the full size at the ramp's middle: the order one too low"))), 5])
def test_a_breakaway_ramp_of_five_samples(decimals):
    """The same rise of q'' spread over 15 ms (5 samples): its two q''' steps (187 rad/s^3, 5
    samples apart; detectability 29 at 4 decimals, 290 at 5: below DETECTABLE) -- what is
    reported is true. Not at 4 decimals: the coarse samples cannot tell a rise over 5 samples
    from a step, and the test names it a q'' jump (at 5 decimals the finer samples show it is no
    step, and nothing is reported). The pour recording's breakaway at 0.394 s is such a rise
    (its second differences grow over 2-3 samples): q'' at 4 decimals, nothing at 5."""
    found, truth = breakaway(3e-3, decimals, 15e-3)
    assert all(matches(j, truth, 3e-3) for j in found), found
