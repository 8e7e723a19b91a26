"""PNG plots of limit reports and torque curves.

Figures are made with ``matplotlib.figure.Figure`` directly, not with pyplot: nothing here
selects or needs a GUI backend (importing this module does not call ``matplotlib.use``), and
saving a PNG always uses matplotlib's Agg canvas.

:func:`report_figure` / :func:`plot_report` draw a limit report: one row per joint, one column
per checked quantity (motor torque, motor velocity, spring torque, deflection, joint position
q(t)). In each panel the elastic model (solid) and the rigid one (dashed) are overlaid, and a
small panel beneath shows their difference elastic - rigid on its own scale, so that a
difference of a few per cent of the signal is visible. Nominal limits (solid red) and the
allowed values (limit reduced by the margin, dotted red) are named in the legend; spans where
the elastic model exceeds the allowed value are shaded red, the panel's frame and title turn
red, and the peak is marked, its value and % of the limit in the panel title.
"""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import EngFormatter, MaxNLocator

from ._validate import InputError
from .io import outputs
from .limits.peaks import violation_intervals
from .limits.ranges import QUANTITIES, quantity_key
from .limits.report import LimitCheck, LimitReport

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from dynamics.robot import ElasticRobot

    from .simulation.result import Simulation

__all__ = ["DPI", "curve_figure", "draw_curves", "inset_overlaps", "plot_curve_panels", "plot_curves", "plot_report",
           "plot_simulations", "report_figure", "simulation_figure"]

DPI = 110
ELASTIC, RIGID, DIFFERENCE, POSITION = "tab:blue", "tab:orange", "tab:green", "black"
LIMIT, VIOLATION = "tab:red", "red"
MIN_SPAN = 0.01  # a violation span is drawn at least this fraction of the time axis wide
# quantities whose rigid model is the elastic one's baseline (elastic - rigid panel beneath)
_DIFFERENCE = ("motor_torque", "motor_velocity", "spring_torque")


def _quantities(quantities: Iterable[str] | None) -> list[str]:
    """The columns: keys of QUANTITIES (or their labels, "motor torque"), in the order given."""
    if quantities is None:
        return list(QUANTITIES)
    chosen = [quantity_key(q) for q in ([quantities] if isinstance(quantities, str) else quantities)]
    if not chosen:
        raise InputError(f"quantities is empty; choose from {', '.join(QUANTITIES)}")
    return list(dict.fromkeys(chosen))


def report_figure(report: LimitReport, *, quantities: Iterable[str] | None = None,
                  robot: ElasticRobot | None = None) -> Figure:
    """The figure of :func:`plot_report` (see the module docstring for what it shows).

    ``quantities``: the columns, keys of ``planner.limits.QUANTITIES`` or their labels, in any
    order (default all five; e.g. ``["motor_torque"]`` for one page per quantity). ``robot``:
    the robot of the report; with it the joint-position panels show both ends of each joint range, without it
    the end the check measured against. A quantity a joint has no limit for (e.g. no
    ``max_joint_torque`` in the YAML) is drawn without limit lines, its title says "no limit".
    A report without the rigid model (``check_limits(..., rigid=False)``) shows the elastic
    model only. Time t [s]; torques [Nm], motor velocities [rad/s], deflections and q [rad].

    Every artist is labelled for inspection: axes ``"<joint> <quantity>"`` and
    ``"<joint> <quantity> difference"``; lines ``"elastic"``, ``"rigid"``, ``"elastic - rigid"``,
    ``"limit"``, ``"allowed"``, ``"peak"``; violation spans have gid ``"violation"`` (elastic) or
    ``"rigid violation"`` (rigid model above the allowed value).
    """
    columns = _quantities(quantities)
    n = len(report.joints)
    rigid = report.rigid is not None
    elastic = report.signals("elastic")
    baseline = report.signals("rigid") if rigid else None
    checks = {(c.joint, c.quantity): c for c in report.checks}
    heading, handles, ncol, top = _heading(report, rigid, _width(len(columns)))
    fig, cells = _grid(n, len(columns), rigid, top)
    cells[0][0][0].set_xlim(report.t[0], report.t[-1])  # shared by all: no autoscaling in x
    span = float(report.t[-1] - report.t[0]) or 1.0
    for k, quantity in enumerate(columns):
        unit, label = QUANTITIES[quantity]
        for j, joint in enumerate(report.joints):
            ax, below = cells[j][k]
            ax.set_label(f"{joint} {quantity}")
            check = checks.get((joint, quantity))
            _draw_signals(ax, report.t, elastic[quantity][:, j],
                          None if baseline is None or quantity == "position" else baseline[quantity][:, j],
                          quantity)
            _draw_limits(ax, report, check, robot, j, quantity)
            _draw_violations(ax, report, check, baseline, j, quantity, span)
            title = _panel_title(check, quantity, unit)
            if j == 0:
                title = f"{label} [{unit}]\n{title}"
            ax.set_title(title, fontsize=8, y=1.0, pad=3,
                         color=VIOLATION if check and not check.feasible else "black")
            if k == 0:
                ax.set_ylabel(joint, fontsize=10, fontweight="bold")
            if below is not None:
                below.set_label(f"{joint} {quantity} difference")
                _draw_beneath(below, report.t, elastic[quantity][:, j] - baseline[quantity][:, j],
                              quantity, unit, last=j == n - 1)
            ax.margins(y=0.08)
            for a in (ax, below):
                if a is not None:
                    a.grid(alpha=0.3)
                    a.tick_params(labelsize=7)
        (cells[-1][k][1] or cells[-1][k][0]).set_xlabel("t [s]", fontsize=8)
    legend = fig.legend(handles=handles, loc="upper center", ncol=ncol, fontsize=8, frameon=False,
                        title=heading, title_fontsize=11)
    legend.get_title().set_color(VIOLATION if not report.feasible else "black")
    return fig


def _heading(report: LimitReport, rigid: bool, width: float) -> tuple[str, list, int, float]:
    """The legend's title (the verdict, wrapped to the figure's width), its handles, its
    number of columns and the height [in] it needs above the panels."""
    verdict = report.verdict if report.feasible else report.verdict.upper()
    worst = report.worst if report.checks else None
    binding = (f"; tightest: {worst.joint} {QUANTITIES[worst.quantity][1]} at "
               f"{100 - worst.margin_percent:.1f} % of its limit" if worst else "")
    title = textwrap.fill(f"{report.robot}: {report.duration:.4g} s motion (+{report.tail:.3g} s tail), "
                          f"margin {100 * report.margin:.3g} % - {verdict} by the elastic model{binding}",
                          max(int(width * 10), 30))
    handles = _legend_handles(report, rigid)
    ncol = max(1, min(len(handles), 5, int((width - 0.3) / 2.6)))
    rows = -(-len(handles) // ncol)
    return title, handles, ncol, 0.35 + 0.22 * (title.count("\n") + 1) + 0.17 * rows + 0.45


# layout, in inches: every panel the same size whatever the number of joints and quantities
_AX_W, _GAP_W, _LEFT, _RIGHT = 2.85, 0.6, 0.75, 0.2
_MAIN_H, _DIFF_H, _INNER, _TITLE_H, _BOTTOM = 1.45, 0.5, 0.07, 0.48, 0.5


def _width(m: int) -> float:
    return _LEFT + m * _AX_W + (m - 1) * _GAP_W + _RIGHT


def _grid(n: int, m: int, rigid: bool, top: float) -> tuple[Figure, list[list[tuple[Axes, Axes | None]]]]:
    """The figure and, per joint and quantity, its (main, difference) axes (difference None
    without the rigid model); all share the time axis. ``top`` [in] is left for the legend."""
    cell = _MAIN_H + (_INNER + _DIFF_H if rigid else 0.0)
    width = _width(m)
    height = top + n * cell + (n - 1) * _TITLE_H + _BOTTOM
    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    outer = fig.add_gridspec(n, m, left=_LEFT / width, right=1 - _RIGHT / width,
                             bottom=_BOTTOM / height, top=1 - top / height,
                             wspace=_GAP_W / _AX_W, hspace=_TITLE_H / cell)
    cells, first = [], None
    for j in range(n):
        row = []
        for k in range(m):
            if rigid:
                inner = outer[j, k].subgridspec(2, 1, height_ratios=[_MAIN_H, _DIFF_H],
                                                hspace=_INNER / (cell / 2))
                spec, spec_below = inner[0], inner[1]
            else:
                spec, spec_below = outer[j, k], None
            ax = fig.add_subplot(spec, sharex=first)
            first = first or ax
            below = fig.add_subplot(spec_below, sharex=first) if rigid else None
            ax.tick_params(labelbottom=False)
            if below is not None and j < n - 1:
                below.tick_params(labelbottom=False)
            row.append((ax, below))
        cells.append(row)
    if not rigid:
        for ax, _ in cells[-1]:
            ax.tick_params(labelbottom=True)
    return fig, cells


def _draw_signals(ax: Axes, t: np.ndarray, value: np.ndarray, rigid: np.ndarray | None,
                  quantity: str) -> None:
    if quantity == "position":
        ax.plot(t, value, color=POSITION, lw=1.1, label="elastic")
        return
    ax.plot(t, value, color=ELASTIC, lw=1.3, label="elastic")
    if rigid is not None:
        ax.plot(t, rigid, color=RIGID, lw=1.1, ls=(0, (4, 2)), label="rigid")


def _draw_limits(ax: Axes, report: LimitReport, check: LimitCheck | None, robot: Any, j: int,
                 quantity: str) -> None:
    """Nominal limits (solid) and allowed values (dotted, where a margin applies)."""
    if quantity == "position":
        if robot is not None:
            bounds = [float(robot.joint_lower[j]), float(robot.joint_upper[j])]
            bounds = [b for b in bounds if np.isfinite(b)]
        else:
            bounds = [] if check is None else [check.limit]
        for b in bounds:
            ax.axhline(b, color=LIMIT, lw=0.9, label="limit")
        return
    if check is None:
        return
    allowed = check.allowed_percent / 100.0
    for sign in (-1.0, 1.0):
        ax.axhline(sign * check.limit, color=LIMIT, lw=0.9, label="limit")
        if allowed < 1.0:
            ax.axhline(sign * allowed * check.limit, color=LIMIT, lw=0.9, ls=":", label="allowed")


def _span(ax: Axes, t0: float, t1: float, span: float, **style: Any) -> None:
    half = max(t1 - t0, MIN_SPAN * span) / 2  # a short violation stays visible
    middle = (t0 + t1) / 2
    ax.axvspan(middle - half, middle + half, lw=0, **style)


def _draw_violations(ax: Axes, report: LimitReport, check: LimitCheck | None,
                     baseline: dict | None, j: int, quantity: str, span: float) -> None:
    """Red spans where the elastic model exceeds the allowed value (the report's intervals),
    hatched ones where the rigid model does; the peak marked."""
    if check is None:
        return
    for t0, t1 in check.violations:
        _span(ax, t0, t1, span, color=VIOLATION, alpha=0.3, gid="violation")
    if baseline is not None and quantity != "position":
        rho = np.abs(baseline[quantity][:, j]) / check.limit
        for t0, t1 in violation_intervals(report.t, rho, check.allowed_percent / 100.0):
            _span(ax, t0, t1, span, facecolor="none", edgecolor=RIGID, hatch="////",
                  gid="rigid violation")
    bad = not check.feasible
    ax.plot([check.time], [check.peak], ls="none", marker="o", ms=6 if bad else 4,
            mfc=VIOLATION if bad else "white", mec=VIOLATION if bad else "black", label="peak")
    if bad:
        for side in ax.spines.values():
            side.set_color(VIOLATION)
            side.set_linewidth(2.0)


def _draw_beneath(ax: Axes, t: np.ndarray, difference: np.ndarray, quantity: str, unit: str,
                  last: bool) -> None:
    """The panel beneath: elastic - rigid on its own scale, or why there is none."""
    if quantity not in _DIFFERENCE:
        ax.text(0.5, 0.5, "rigid model: 0 (theta = N q)" if quantity == "deflection" else
                "same q in both models", transform=ax.transAxes, ha="center", va="center",
                fontsize=7, color="0.4")
        ax.set_yticks([])
        for side in ax.spines.values():
            side.set_visible(False)
        if not last:
            ax.tick_params(bottom=False)
        return
    ax.plot(t, difference, color=DIFFERENCE, lw=1.0, label="elastic - rigid")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.yaxis.set_major_formatter(EngFormatter(sep=""))  # no offset text over the panel above
    ax.yaxis.set_major_locator(MaxNLocator(3))
    ax.text(0.99, 0.95, f"elastic - rigid: max {_g(np.max(np.abs(difference)))} {unit}",
            transform=ax.transAxes, fontsize=6.5, ha="right", va="top", color=DIFFERENCE, zorder=1,
            bbox=dict(facecolor="white", edgecolor="none", alpha=0.7, pad=1))  # under the curve


def _g(x: float) -> str:
    return f"{x:.3g}"


def _panel_title(check: LimitCheck | None, quantity: str, unit: str) -> str:
    if check is None:
        return "no limit" if quantity != "position" else "no joint range"
    used = 100.0 - check.margin_percent
    text = (f"peak {_g(check.peak)} {unit} at {check.time:.3g} s\n{used:.1f} % of "
            f"{'bound' if quantity == 'position' else 'limit'} {_g(check.limit)}")
    return text + (" VIOLATED" if not check.feasible else "")


def _legend_handles(report: LimitReport, rigid: bool) -> list:
    handles = [Line2D([], [], color=ELASTIC, lw=1.3, label="elastic model"),
               Line2D([], [], color=POSITION, lw=1.1, label="joint position q")]
    if rigid:
        handles += [Line2D([], [], color=RIGID, lw=1.1, ls=(0, (4, 2)), label="rigid model (theta = N q)"),
                    Line2D([], [], color=DIFFERENCE, lw=1.0, label="elastic - rigid (panels beneath)")]
    handles.append(Line2D([], [], color=LIMIT, lw=0.9, label="limit (nominal; q: joint range)"))
    if report.margin:
        handles.append(Line2D([], [], color=LIMIT, lw=0.9, ls=":",
                              label=f"allowed: limit x {1 - report.margin:.3g} (margin {100 * report.margin:.3g} %)"))
    handles.append(Patch(color=VIOLATION, alpha=0.3, label="elastic model above allowed"))
    if rigid:
        handles.append(Patch(facecolor="none", edgecolor=RIGID, hatch="////", label="rigid model above allowed"))
    handles.append(Line2D([], [], ls="none", marker="o", mfc="white", mec="black", label="peak (% in title)"))
    return handles


def plot_report(report: LimitReport, path: str | Path, *, quantities: Iterable[str] | None = None,
                robot: ElasticRobot | None = None) -> Path:
    """The limit report as a PNG at ``path`` (:func:`report_figure`: one row per joint, one
    column per quantity, elastic and rigid overlaid, their difference beneath, limits, margins,
    violations); returns the path."""
    _require_png(path)
    return _save(report_figure(report, quantities=quantities, robot=robot), path)


# ---------------------------------------------------------------------------------------
# curves (the paper's figures)


def draw_curves(ax: Axes, t: np.ndarray, curves: np.ndarray, labels: Sequence[str], ylabel: str,
                title: str, inset: tuple[np.ndarray, np.ndarray] | None = None,
                inset_label: str = "q [rad]") -> Axes | None:
    """Curves (T, M) over t [s] in ``ax``, optionally with a small inset (t, y); returns the
    inset axes (:func:`curve_figure` places it where it covers no curve, its labels included)."""
    for k, label in enumerate(labels):
        ax.plot(t, curves[:, k], lw=1.3, label=label)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=9)
    if inset is None:
        return None
    sub = ax.inset_axes([0.6, 0.6, 0.36, 0.33])
    sub.plot(*inset, color="k", lw=1.0)
    sub.set_xlabel("t [s]", fontsize=7)
    sub.set_ylabel(inset_label, fontsize=7)
    sub.tick_params(labelsize=7)
    return sub


# inset positions tried in turn (axes fraction: x0, y0, width, height of the data area)
_INSET_PLACES = ((0.6, 0.6), (0.08, 0.6), (0.6, 0.1), (0.08, 0.1), (0.35, 0.6), (0.35, 0.1))


def inset_overlaps(ax: Axes, sub: Axes) -> bool:
    """Whether any curve point of ``ax`` lies inside the inset ``sub`` with its labels."""
    renderer = ax.figure.canvas.get_renderer()
    box = sub.get_tightbbox(renderer).padded(2)
    for line in ax.get_lines():
        xy = ax.transData.transform(np.column_stack([line.get_xdata(), line.get_ydata()]))
        inside = (xy[:, 0] >= box.x0) & (xy[:, 0] <= box.x1) & (xy[:, 1] >= box.y0) & (xy[:, 1] <= box.y1)
        if inside.any():
            return True
    legend = ax.get_legend()
    return legend is not None and legend.get_window_extent(renderer).overlaps(box)


def _place_inset(ax: Axes, sub: Axes) -> None:
    """Move the inset to the first of _INSET_PLACES where it covers no curve (nor the legend);
    where there is none, raise the top of the y axis by steps of 25 % to make room."""
    low, high = ax.get_ylim()
    for step in range(9):
        for x0, y0 in _INSET_PLACES:
            sub.set_axes_locator(_locator(ax, x0, y0, 0.36, 0.33))
            if not inset_overlaps(ax, sub):
                return
        ax.set_ylim(low, high + 0.25 * (step + 1) * (high - low))


def _locator(ax: Axes, x0: float, y0: float, width: float, height: float):
    from matplotlib.transforms import Bbox, TransformedBbox

    def locate(_axes, _renderer):
        return TransformedBbox(Bbox.from_bounds(x0, y0, width, height),
                               ax.transAxes - ax.figure.transSubfigure)
    return locate


def curve_figure(panels: Sequence[dict[str, Any]], size: tuple[float, float] = (7.5, 4.5)) -> Figure:
    """A row of :func:`draw_curves` panels (each a dict of its arguments after ``ax``), each
    ``size`` inches; insets placed after the layout, where they cover no curve."""
    fig = Figure(figsize=(size[0] * len(panels), size[1]))
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, panel in zip(axes, panels):
        draw_curves(ax, **panel)
    fig.tight_layout()
    for ax in axes:
        for sub in ax.child_axes:
            _place_inset(ax, sub)
    return fig


def plot_curve_panels(path: str | Path, panels: Sequence[dict[str, Any]],
                      size: tuple[float, float] = (7.5, 4.5)) -> Path:
    """:func:`curve_figure` saved as PNG at ``path``."""
    _require_png(path)
    return _save(curve_figure(panels, size), path)


def plot_curves(path: str | Path, t: np.ndarray, curves: np.ndarray, labels: Sequence[str],
                ylabel: str, title: str, inset: tuple[np.ndarray, np.ndarray] | None = None,
                inset_label: str = "q [rad]") -> Path:
    """Curves (T, M) over t [s] in one axes, optionally with a small inset (t, y) that covers
    no curve (:func:`draw_curves`), saved as PNG at ``path``."""
    return plot_curve_panels(path, [dict(t=t, curves=curves, labels=labels, ylabel=ylabel, title=title,
                                         inset=inset, inset_label=inset_label)])


# ---------------------------------------------------------------------------------------
# closed-loop simulations


def simulation_figure(simulations: Sequence[Simulation]) -> Figure:
    """Simulations of one motion (``planner.simulate``, e.g. elastic and rigid feed-forward):
    one row each, the tracking error |q - q_desired| [rad] per joint over the whole run on a
    log scale (left) and the residual vibration q - q_goal [mrad] per joint after the end
    (right); a last row the tool error |p(q) - p(q_desired)| [mm] of all of them (log scale).
    The end of the motion is a dotted line. Axes are labelled ``"<feedforward> tracking
    error"``, ``"<feedforward> residual vibration"`` and ``"tool error"``."""
    if not simulations:
        raise InputError("simulation_figure needs at least one simulation")
    rows = len(simulations) + 1
    fig = Figure(figsize=(13.0, 3.0 * rows))
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(rows, 2)
    end = simulations[0].duration
    for r, s in enumerate(simulations):
        error, residual = fig.add_subplot(grid[r, 0]), fig.add_subplot(grid[r, 1])
        error.set_label(f"{s.feedforward} tracking error")
        residual.set_label(f"{s.feedforward} residual vibration")
        after = s.t >= end
        for j, joint in enumerate(s.joints):
            error.semilogy(s.t, np.maximum(np.abs(s.q[:, j] - s.q_desired[:, j]), 1e-16), lw=1.0, label=joint)
            residual.plot(s.t[after], 1e3 * (s.q[after, j] - s.q_goal[j]), lw=1.0, label=joint)
        error.set_title(f"{s.feedforward} feed-forward: |q - q_desired| [rad], max "
                        f"{np.max(s.tracking_error):.3g}", fontsize=9)
        residual.set_title(f"{s.feedforward} feed-forward: q - q_goal after the end [mrad], max "
                           f"|.| {1e3 * np.max(s.residual_vibration):.3g}", fontsize=9)
        error.axvline(end, color="gray", ls=":", lw=1.0)
        error.legend(fontsize=7, ncol=2, loc="lower right")
    tool = fig.add_subplot(grid[rows - 1, :])
    tool.set_label("tool error")
    for s in simulations:
        tool.semilogy(s.t, np.maximum(1e3 * s.tool_distance, 1e-16), lw=1.2,
                      label=f"{s.feedforward}: max {1e3 * s.tool_error:.3g} mm, after the end "
                            f"{1e3 * s.tool_vibration:.3g} mm")
    tool.axvline(end, color="gray", ls=":", lw=1.0)
    tool.set_title(f"tool ({simulations[0].frame}): distance from where it should be [mm]", fontsize=9)
    tool.legend(fontsize=8, loc="lower right")
    for ax in fig.axes:
        ax.set_xlabel("t [s]", fontsize=8)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    fig.suptitle(f"{simulations[0].robot}: {end:.4g} s motion, simulated in closed loop", fontsize=11)
    fig.tight_layout()
    return fig


def plot_simulations(simulations: Sequence[Simulation], path: str | Path) -> Path:
    """:func:`simulation_figure` saved as PNG at ``path``; returns the path."""
    _require_png(path)
    return _save(simulation_figure(simulations), path)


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
