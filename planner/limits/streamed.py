"""The check grid of a long motion (hours of log at 1 kHz) in one streamed pass, bounded memory.

A grid of more than ``check.STREAMED`` samples (a long log's reconstruction) is evaluated
CHUNK samples at a time: the elastic model there, the running maximum of every check (its peak
value and time), its violation intervals, and every REPORT_EVERY-th sample kept for the
report's arrays (plots, the bands' candidate peaks; at most REPORT_SAMPLES). The peaks are then
refined around their best samples, as every check refines them; a progress line goes to stderr
every PROGRESS_SECONDS when asked. The rigid peak beside each check is that of the kept samples.
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from .evaluation import Evaluation, _join, evaluate, rigid_model
from .peaks import refined_peaks, violation_intervals
from .ranges import QUANTITIES
from .report import LimitCheck, LimitReport

if TYPE_CHECKING:
    from dynamics.robot import ElasticRobot

__all__ = ["CHUNK", "REPORT_SAMPLES", "streamed_check"]

CHUNK = 20_000          # samples per step of the pass
REPORT_SAMPLES = 100_000
PROGRESS_SECONDS = 2.0
_FIELDS = ("tau", "theta", "theta_dot", "theta_ddot", "u", "deflection")


class _Peak:
    """Running maximum and violation intervals of one check over the pass."""

    def __init__(self) -> None:
        self.rho, self.time, self.value = -np.inf, 0.0, 0.0
        self.violations: list[tuple[float, float]] = []


def streamed_check(robot: ElasticRobot, trajectory: Any, ranges, margin: float, end: float, rate: float,
                   refine: bool, rigid: bool, notes: Sequence[str], progress: bool) -> LimitReport:
    """The check of ``trajectory`` on the uniform grid of ``rate`` [Hz] over [0, ``end``] [s]
    in one streamed pass (module docstring)."""
    clock = time.monotonic()
    count = int(np.ceil(end * rate - 1e-9)) + 1
    step = end / (count - 1)
    labels = [(r, int(j)) for r in ranges for j in np.flatnonzero(np.isfinite(r.half))]
    keep = max(1, int(np.ceil(count / REPORT_SAMPLES)))
    peaks = [_Peak() for _ in labels]
    kept: list[Evaluation] = []
    said = clock
    for a in range(0, count, CHUNK):
        t = np.arange(a, min(a + CHUNK, count)) * step
        grid = evaluate(robot, trajectory.derivatives, t)
        sig = grid.signals()
        utilizations = {r.quantity: r.utilization(sig[r.quantity]) for r in ranges}  # once per chunk
        for peak, (r, j) in zip(peaks, labels):
            rho = utilizations[r.quantity][:, j]
            k = int(np.argmax(rho))
            if rho[k] > peak.rho:
                peak.rho, peak.time, peak.value = float(rho[k]), float(t[k]), float(sig[r.quantity][k, j])
            for start, stop in violation_intervals(t, rho, r.allowed):
                if peak.violations and start <= peak.violations[-1][1] + 1.5 * step:
                    peak.violations[-1] = (peak.violations[-1][0], stop)
                else:
                    peak.violations.append((start, stop))
        index = np.arange((-a) % keep, len(t), keep)
        kept.append(Evaluation(t[index], grid.motion[index],
                               replace(grid.elastic, **{f: getattr(grid.elastic, f)[index] for f in _FIELDS}),
                               None))
        done = a + len(t)
        if progress and (time.monotonic() - said >= PROGRESS_SECONDS or done == count):
            said = time.monotonic()
            print(f"limit-check check: {done:,} / {count:,} samples ({100 * done / count:.0f} %), "
                  f"{said - clock:.0f} s", file=sys.stderr, flush=True)
    report_t = np.concatenate([k.t for k in kept])
    motion = np.concatenate([k.motion for k in kept])
    elastic = _join([k.elastic for k in kept])
    rigid_result = rigid_model(robot, motion) if rigid else None
    refined, extra = {}, 0
    if refine:
        around = np.unique(np.clip(np.concatenate([p.time + step * np.arange(-2, 3) for p in peaks]), 0.0, end))
        at = lambda x: evaluate(robot, trajectory.derivatives, x).signals()  # noqa: E731
        refined, extra = refined_peaks(at, around, at(around), ranges)
    rigid_signals = Evaluation(report_t, motion, elastic, rigid_result).signals("rigid") if rigid else None
    checks = []
    for peak, (r, j) in zip(peaks, labels):
        best = max(refined.get((r.quantity, j), (peak.rho, peak.time, peak.value)), (peak.rho, peak.time, peak.value))
        rigid_peak = None
        if rigid_signals is not None:
            x = rigid_signals[r.quantity]
            rigid_peak = float(x[int(np.argmax(r.utilization(x)[:, j])), j])
        violations = peak.violations or ([(best[1], best[1])] if best[0] > r.allowed else [])
        checks.append(LimitCheck(robot.joint_names[j], r.quantity, QUANTITIES[r.quantity][0], best[2],
                                 best[1], r.limit(j, best[2]), 100.0 * (1.0 - best[0]),
                                 100.0 * r.allowed, violations, rigid_peak))
    note = (f"long motion: {count:,} grid samples checked in one pass; the report's arrays hold every "
            f"{keep}-th (for plots), peaks come from every sample; {time.monotonic() - clock:.0f} s")
    return LimitReport(
        robot=robot.name, joints=list(robot.joint_names), duration=float(trajectory.duration),
        tail=float(end - trajectory.duration), rate=float(rate), margin=float(margin),
        checks=checks, t=report_t, motion=motion, elastic=elastic, rigid=rigid_result,
        samples=count + extra, notes=[*notes, note])
