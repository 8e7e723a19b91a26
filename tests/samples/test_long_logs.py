"""Long logs (planner.samples.reconstruction): a log longer than PROBE_SAMPLES chooses its knot
spacing on probe windows, but its jumps are scanned on fits of all its samples -- a jump far
from the probes is found as it is in a short log (the closed form: a cubic's acceleration step
added to a smooth motion), the fits of blocks of samples are the fit of all of them, and the
compiled CSV reader gives the doubles Python's float gives, and the print precision read for all
plain cells at once is each cell's own."""

from __future__ import annotations

import numpy as np

from planner.samples import lsq_spline
from planner.samples.csv_kernel import parse_decimals
from planner.samples.lsq_spline import FIT_BLOCK, fit_spline
from planner.samples.noise import noise_model
from planner.samples.reconstruction import PROBE_SAMPLES, _probes, fit_log

STEP = 1e-3
DEGREE = 5  # iiwa14's K + 1
MAX_ORDER = 3


def test_a_jump_far_from_the_probes_is_found():
    # 66 s at 1 kHz: fastest at t = 10 s (the probe), q'' of joint 0 steps by 0.4 rad/s^2 at 51.3 s
    t = np.arange(66_001) * STEP
    smooth = np.stack([0.5 * np.exp(-((t - 10.0) / 3.0) ** 2), 0.3 * np.sin(0.05 * t)], axis=1)
    q = smooth.copy()
    q[:, 0] += 0.5 * 0.4 * np.maximum(t - 51.3, 0.0) ** 2
    q = np.round(q, 9)[:, None, :]
    assert len(t) > PROBE_SAMPLES
    probes = _probes(t, q[:, 0])
    assert all(not (t[a] <= 51.3 <= t[b - 1]) for a, b in probes)  # no probe holds the jump
    noise = noise_model(t, q)
    jumps = fit_log(t, q, noise, DEGREE, MAX_ORDER).jumps
    assert [(j.order, j.joint) for j in jumps] == [(2, 0)]
    assert abs(jumps[0].time - 51.3) <= 2 * STEP and abs(jumps[0].size - 0.4) <= 0.04


def test_the_fit_in_blocks_is_the_fit_of_all_samples(monkeypatch):
    # the block fit against the untruncated computation: all samples rotated in one block
    rng = np.random.default_rng(0)
    t = np.arange(int(2.5 * FIT_BLOCK) + 7) * STEP
    y = np.stack([np.sin(0.3 * t), np.cos(0.2 * t)], axis=1)[:, None, :] + 1e-9 * rng.normal(size=(len(t), 1, 2))
    sigma = np.full((1, 2), 3e-9)
    blocks = fit_spline(t, y, sigma, 0.016, DEGREE, (True, False))
    monkeypatch.setattr(lsq_spline, "FIT_BLOCK", len(t))
    whole = fit_spline(t, y, sigma, 0.016, DEGREE, (True, False))
    assert np.array_equal(blocks.coeffs, whole.coeffs)
    assert np.array_equal(blocks.covariance, whole.covariance)
    assert np.array_equal(blocks.residual, whole.residual) and np.array_equal(blocks.trimmed, whole.trimmed)


def test_plain_decimals_parse_to_the_doubles_python_gives():
    # the compiled reader against Python's float (correctly rounded) on the formats logs print;
    # what its fast path cannot round exactly, or cannot read, it leaves to numpy (None)
    rng = np.random.default_rng(1)
    values = np.concatenate([rng.random(3000), -1e4 * rng.random(3000), 1e-3 * (0.5 + rng.random(3000)),
                             rng.integers(-10**6, 10**6, 3000).astype(float), [0.0, -0.0]])
    for form in ("{:.9g}", "{:.15g}", "{:.6e}", "{:+.6f}", "{:.3E}", "{:g}"):
        cells = [form.format(x) for x in values]
        parsed = parse_decimals("\r\n".join(",".join(cells[i:i + 2]) for i in range(0, len(cells), 2)),
                                len(cells) // 2, 2)
        assert parsed is not None and parsed.ravel().tobytes() == np.array([float(c) for c in cells]).tobytes()
    for text in ("1,2\n\n3,4", "1,2\n#x", "1, 2", "1,2,3", "nan,1", "1e400,1", "1\r2,3", "1.2.3,4",
                 "12345678901234567,1", '"1",2', "1e-30,2"):
        assert parse_decimals(text, text.count("\n") + 1, 2) is None, text



def test_the_columns_precision_read_at_once_is_each_cells():
    """precision.column_precision reads plain decimal cells all at once (numpy): for each such
    cell its digits and finest place are those the per-cell reading (_cell_precision, the text's
    own digits) gives, on cells of every plain form (signs, leading and trailing zeros, '.5',
    '5.', '-0.0'); cells it does not take as plain (exponents, spaces, '00-1.5') are left to the
    per-cell code, and every plain-looking one is taken."""
    from planner.samples.precision import _cell_precision, _plain_precision
    rng = np.random.default_rng(7)
    forms = ["{:.{p}f}", "+{:.{p}f}", "{:.{p}f}0", "00{:.{p}f}", "{:.{p}e}", " {:.{p}f}"]
    for _ in range(20):
        values = rng.normal(scale=10.0 ** rng.integers(-4, 4), size=40)
        cells = [forms[rng.integers(len(forms))].format(v, p=int(rng.integers(0, 9))) for v in values]
        cells += [".5", "5.", "-0.0", "-000", "7", "00-1.5", "1e-3", "."]
        significant, finest, plain = _plain_precision(cells)
        for cell, d, f, is_plain in zip(cells, significant, finest, plain):
            looks_plain = all(ch in "0123456789.+-" for ch in cell) and cell.count(".") <= 1 \
                and not any(ch in "+-" for ch in cell[1:]) and any(ch.isdigit() for ch in cell)
            assert bool(is_plain) == looks_plain, cell
            if is_plain:
                assert (int(d), int(f)) == _cell_precision(cell), cell
