"""PNG plots of limit reports and torque curves (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .limits import LimitReport  # noqa: E402

_PANELS = (("motor_torque", "tau", "motor torque [Nm]"),
           ("motor_velocity", "theta_dot", "motor velocity [rad/s]"))


def plot_report(report: LimitReport, path: str | Path) -> Path:
    """Motor torque and velocity of every joint over time: elastic (solid) beside rigid
    (dashed), nominal limits (red) and the limits reduced by the margin (red, dotted)."""
    n = len(report.joints)
    fig, axes = plt.subplots(n, 2, figsize=(11, 1.7 * n + 1.2), sharex=True, squeeze=False)
    for column, (quantity, attribute, label) in enumerate(_PANELS):
        limits = {c.joint: c.limit for c in report.checks if c.quantity == quantity}
        for j, joint in enumerate(report.joints):
            ax = axes[j, column]
            ax.plot(report.t, getattr(report.elastic, attribute)[:, j], lw=1.2, label="elastic")
            ax.plot(report.t, getattr(report.rigid, attribute)[:, j], "--", lw=1.0, label="rigid")
            if joint in limits:
                for scale, style in ((1.0, "-"), (1.0 - report.margin, ":")):
                    if style == ":" and not report.margin:
                        continue
                    for sign in (-1, 1):
                        ax.axhline(sign * scale * limits[joint], color="tab:red", ls=style, lw=0.8)
            for c in report.checks:
                if c.joint == joint and c.quantity == quantity:
                    for t0, t1 in c.violations:
                        ax.axvspan(t0, t1, color="tab:red", alpha=0.15, lw=0)
            ax.set_ylabel(joint)
            ax.grid(alpha=0.3)
        axes[0, column].set_title(label)
        axes[-1, column].set_xlabel("t [s]")
    axes[0, 0].legend(loc="upper right", fontsize=8)
    verdict = "feasible" if report.feasible else "VIOLATED"
    fig.suptitle(f"{report.robot}: {report.duration:.4g} s, margin {100 * report.margin:.3g} % - {verdict}")
    return _save(fig, path)


def plot_curves(path: str | Path, t: np.ndarray, curves: np.ndarray, labels: Sequence[str],
                ylabel: str, title: str, inset: tuple[np.ndarray, np.ndarray] | None = None,
                inset_label: str = "q [rad]") -> Path:
    """Curves (T, M) over t [s] in one axes, optionally with a small inset (t, y)."""
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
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
    return _save(fig, path)


def _save(fig: plt.Figure, path: str | Path) -> Path:
    path = Path(path)
    if path.suffix.lower() != ".png":
        plt.close(fig)
        raise ValueError(f"plot file '{path}' must end in .png")
    fig.tight_layout()
    try:
        fig.savefig(path, dpi=110)
    finally:
        plt.close(fig)
    return path
