"""PNG plots of limit reports and torque curves.

Figures are made with ``matplotlib.figure.Figure`` directly, not with pyplot: nothing here
selects or needs a GUI backend (importing this module does not call ``matplotlib.use``), and
saving a PNG always uses matplotlib's Agg canvas.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.figure import Figure

from ._validate import InputError
from .io import outputs
from .limits.peaks import violation_intervals
from .limits.report import LimitReport

__all__ = ["DPI", "plot_curves", "plot_report", "report_figure"]

# (quantity, result attribute, label); each gets an elastic and a rigid column
_PANELS = (("motor_torque", "tau", "motor torque [Nm]"),
           ("motor_velocity", "theta_dot", "motor velocity [rad/s]"))
_MODELS = (("elastic", "tab:blue"), ("rigid", "tab:orange"))
DPI = 110


def report_figure(report: LimitReport) -> Figure:
    """The figure of :func:`plot_report`: one row per joint, four columns

        motor torque elastic | motor torque rigid | motor velocity elastic | motor velocity rigid

    each quantity's two columns sharing the y axis per joint; nominal limits (red),
    limits reduced by the margin (red, dotted), spans above the allowed value shaded
    (elastic: the report's violation intervals; rigid: where the rigid model exceeds it).
    A report without the rigid model (``check_limits(..., rigid=False)``) gets the two
    elastic columns only. Time t [s]; torques [Nm], velocities [rad/s] at the motor.
    """
    n = len(report.joints)
    models = [m for m in _MODELS if getattr(report, m[0]) is not None]
    columns = [(q, a, label, model, colour) for q, a, label in _PANELS for model, colour in models]
    fig = Figure(figsize=(4.0 * len(columns), 1.7 * n + 1.3))
    axes = fig.subplots(n, len(columns), sharex=True, squeeze=False)
    checks = {(c.joint, c.quantity): c for c in report.checks}
    allowed = 1.0 - report.margin
    for k, (quantity, attribute, label, model, colour) in enumerate(columns):
        values = getattr(getattr(report, model), attribute)
        for j, joint in enumerate(report.joints):
            ax = axes[j, k]
            if model == "rigid":  # the rigid column shares the y axis of the elastic one
                ax.sharey(axes[j, k - 1])
            ax.plot(report.t, values[:, j], lw=1.1, color=colour)
            check = checks.get((joint, quantity))
            if check is not None:
                for scale, style in ((1.0, "-"), (allowed, ":")):
                    if style == ":" and not report.margin:
                        continue
                    for sign in (-1, 1):
                        ax.axhline(sign * scale * check.limit, color="tab:red", ls=style, lw=0.8)
                spans = (check.violations if model == "elastic" else
                         violation_intervals(report.t, np.abs(values[:, j]) / check.limit, allowed))
                for t0, t1 in spans:
                    ax.axvspan(t0, t1 if t1 > t0 else t0 + 1e-3 * report.t[-1],
                               color="tab:red", alpha=0.2, lw=0)
            ax.grid(alpha=0.3)
            if k == 0:
                ax.set_ylabel(joint)
        axes[0, k].set_title(f"{label}, {model}", fontsize=10)
        axes[-1, k].set_xlabel("t [s]")
    verdict = "feasible" if report.feasible else "VIOLATED"
    fig.suptitle(f"{report.robot}: {report.duration:.4g} s, margin {100 * report.margin:.3g} % - "
                 f"{verdict} by the elastic model (red: limits; shaded: above the allowed value)")
    fig.tight_layout()
    return fig


def plot_report(report: LimitReport, path: str | Path) -> Path:
    """Motor torque and velocity of every joint over time, elastic and rigid side by side
    (see :func:`report_figure`), saved as PNG at ``path``."""
    _require_png(path)
    return _save(report_figure(report), path)


def plot_curves(path: str | Path, t: np.ndarray, curves: np.ndarray, labels: Sequence[str],
                ylabel: str, title: str, inset: tuple[np.ndarray, np.ndarray] | None = None,
                inset_label: str = "q [rad]") -> Path:
    """Curves (T, M) over t [s] in one axes, optionally with a small inset (t, y)."""
    _require_png(path)
    fig = Figure(figsize=(7.5, 4.5))
    ax = fig.subplots()
    for k, label in enumerate(labels):
        ax.plot(t, curves[:, k], lw=1.3, label=label)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=9)
    if inset is not None:
        sub = ax.inset_axes([0.62, 0.62, 0.35, 0.33])
        sub.plot(*inset, color="k", lw=1.0)
        sub.set_xlabel("t [s]", fontsize=7)
        sub.set_ylabel(inset_label, fontsize=7)
        sub.tick_params(labelsize=7)
    fig.tight_layout()
    return _save(fig, path)


def _require_png(path: str | Path) -> None:
    if Path(path).suffix.lower() != ".png":
        raise InputError(f"plot file '{path}' must end in .png")


def _save(fig: Figure, path: str | Path) -> Path:
    """Save as PNG; the file appears only when complete (``planner.io.outputs``)."""
    path = Path(path)
    outputs.check_output(path, "plot file")
    with outputs.atomic_file(path, "wb", what="plot file") as stream:
        fig.savefig(stream, dpi=DPI, format="png")
    return path
