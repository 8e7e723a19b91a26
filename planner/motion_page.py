"""A self-contained HTML page that plays a checked motion in 3D, beside its limit plots.

:func:`write_motion_page` draws the robot's own visual geometry with Drake's Meshcat (the
scene ``robot.visual`` builds, ``dynamics.description.VisualModel``: this module parses no
file), records the motion offline (no server is needed to view the page), takes Meshcat's
``StaticHtml()`` and adds a panel: the utilization of every checked limit over time per
joint, with a time cursor that follows the animation (clicking or dragging in a plot seeks
it), and links tinted by the utilization of their joint. The page fetches nothing from the
network: the viewer's JavaScript, the meshes and the data are inlined.
"""

from __future__ import annotations

import gc
import html
import json
import logging
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
from pydrake.geometry import Meshcat, MeshcatParams, MeshcatVisualizer
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import DiagramBuilder

from ._validate import InputError, positive_number
from .io import outputs
from .limits.ranges import QUANTITIES, admissible_ranges
from .limits.report import LimitReport

__all__ = ["write_motion_page", "frame_times", "frame_positions", "page_data"]

FRAME_RATE = 30.0  # [frames/s] of the recording, in real time
MAX_FRAMES = 20_000  # a longer recording is made at a lower frame rate (the page's size)
MAX_PLOT_POINTS = 2_000  # per curve; longer grids are reduced to the maximum of each bucket
BACKGROUND = (0.93, 0.94, 0.96)  # RGB of the 3D view's background, 0..1
VISUALIZER_PATH = "/drake/visualizer"  # where MeshcatVisualizer puts the geometry frames
GHOST = "ghost"  # the model-name prefix of the ghost arm (its Meshcat path VISUALIZER_PATH/ghost)
_LOG = logging.getLogger(__name__)
_JS = Path(__file__).with_name("motion_page.js")
_CSS = Path(__file__).with_name("motion_page.css")
_LABELS = {  # what a plot shows, in % of the nominal limit
    "motor_torque": "|tau| / max_motor_torque",
    "motor_velocity": "|theta_dot| / max_motor_velocity",
    "spring_torque": "|u| / max_joint_torque",
    "deflection": "|q - theta/N| / max_deflection",
    "position": "|q - centre| / half range",
}


def write_motion_page(path: str | Path, robot: Any, report: LimitReport, *,
                      title: str | None = None, frame_rate: float = FRAME_RATE,
                      motion: tuple[Any, Any] | None = None, ghost: tuple[Any, Any] | None = None) -> Path:
    """Write ``report``'s motion of ``robot`` as one self-contained HTML file at ``path``.

    ``robot`` is the ``dynamics.ElasticRobot`` the report was computed for (its visual model
    ``robot.visual`` is drawn) and ``report`` a :class:`~planner.limits.LimitReport` of
    :func:`planner.check_limits` (or ``plan(...).report``): it holds the time grid
    ``report.t`` [s], the joint positions ``report.q`` [rad] and all the signals. The page
    plays q(t) over the report's whole span, the motion and its tail, in real time at
    ``frame_rate`` frames per second (frame k shows q(min(k / frame_rate, t_end)), linearly
    interpolated in the report's grid); the scene is Drake's world frame, z up, metres.
    The panel shows, per checked quantity, the utilization |x - c| / h of every joint in %
    of the nominal limit (the ``margin_percent`` of the report is 100 minus its peak), the
    allowed level, the violations, and a time cursor tied to the animation.

    ``motion`` = (t (T,) [s], q (T, N) [rad]) plays that motion instead of the report's (a
    simulated one, say: ``planner.simulate``); ``ghost``, alike, adds a second, translucent
    arm (the planned motion beside the simulated one). Both are interpolated as the report's
    q is, held at their ends.

    Geometry that cannot be drawn (a mesh file that is missing, a ``package://`` URI that
    does not resolve, a glTF whose buffer or image file is missing) is left out; the page says
    so and each is logged as a warning (logger ``planner.motion_page``). The file appears only
    when it is complete (written next to ``path``, then renamed). Returns ``path``. Raises ValueError
    (InputError) for a path that does not end in .html/.htm, a report of another robot,
    a bad frame rate, or visual geometry Drake cannot parse; FileNotFoundError if the directory
    of ``path`` does not exist.
    """
    path = Path(path)
    if path.suffix.lower() not in (".html", ".htm"):
        raise InputError(f"motion page file '{path}' must end in .html or .htm")
    if not path.parent.is_dir():
        raise FileNotFoundError(f"motion page file '{path}': directory '{path.parent}' does not exist")
    outputs.check_output(path, "motion page file")
    outputs.refuse_inputs(path, outputs.file_inputs(robot), "motion page file")
    _require_report(robot, report)
    frame_rate = positive_number("frame_rate", frame_rate, "frames/s")
    end = float(report.t[-1])
    notes = []
    if end * frame_rate + 1 > MAX_FRAMES:
        lower = (MAX_FRAMES - 1) / max(end, 1e-300)
        notes.append(f"recorded at {lower:.3g} frames/s instead of {frame_rate:g} "
                     f"(at most {MAX_FRAMES} frames)")
        frame_rate = lower
    times = frame_times(end, frame_rate)
    shown, ghosted = (_motion_frames(name, value, robot, times)
                      for name, value in (("motion", motion), ("ghost", ghost)))
    scene = _Scene(robot, ghost=ghosted is not None)
    try:
        static_html = scene.record(frame_positions(report, times) if shown is None else shown, frame_rate,
                                   ghost=ghosted)
        links, ghost_path, notes = scene.links, scene.ghost_path, notes + scene.notes
    finally:
        del scene
        gc.collect()  # pydrake ties a Diagram and its DiagramBuilder in a reference cycle, so the
        # scene's Meshcat dies in a garbage collection; its destructor must run on the thread that
        # made it (Drake asserts so, and the process aborts), so it dies here, not on any thread
        # that happens to start a later collection (a kernel's helper thread, a user's)
    data = page_data(robot, report, title=title)
    data.update(frame_rate=frame_rate, frames=len(times), scene=VISUALIZER_PATH, links=links,
                ghost=ghost_path, notes=data["notes"] + notes)
    _write_atomically(path, _inject(static_html, data))
    return path


# ---------------------------------------------------------------------------------------
# frames


def frame_times(end: float, frame_rate: float) -> np.ndarray:
    """Times [s] of the recorded frames k / frame_rate, k = 0 ... ceil(end * frame_rate):
    the last frame is the first at or after ``end``."""
    count = int(np.ceil(end * frame_rate - 1e-9)) + 1
    return np.arange(max(count, 1)) / frame_rate


def frame_positions(report: LimitReport, times: np.ndarray) -> np.ndarray:
    """Joint positions q [rad] (F, N) at ``times`` [s]: the report's q linearly
    interpolated in its grid, held at the ends."""
    return _interpolated(np.asarray(report.t, dtype=float), np.asarray(report.q, dtype=float), times)


def _interpolated(t: np.ndarray, q: np.ndarray, times: np.ndarray) -> np.ndarray:
    times = np.clip(np.asarray(times, dtype=float), t[0], t[-1])
    return np.column_stack([np.interp(times, t, q[:, j]) for j in range(q.shape[1])])


def _motion_frames(name: str, value: Any, robot: Any, times: np.ndarray) -> np.ndarray | None:
    """The frames of ``motion`` or ``ghost`` = (t (T,), q (T, N)) at ``times``; None for None."""
    if value is None:
        return None
    try:
        t, q = (np.asarray(x, dtype=float) for x in value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be (t, q): times (T,) [s] and joint positions (T, N) [rad]") from None
    n = len(getattr(robot, "joint_names", []))
    if t.ndim != 1 or t.size < 1 or q.shape != (t.size, n) or not (np.all(np.isfinite(t)) and np.all(np.isfinite(q))):
        raise InputError(f"{name} must be finite (t, q) with t (T,) and q (T, {n}), got t {t.shape}, q {q.shape}")
    if np.any(np.diff(t) <= 0):
        raise InputError(f"{name}: its times must increase")
    return _interpolated(t, q, times)


# ---------------------------------------------------------------------------------------
# the data of the panel


def page_data(robot: Any, report: LimitReport, *, title: str | None = None) -> dict:
    """What the panel shows, as embedded in the page (JSON): ``t`` [s] and, per quantity
    with a limit, per joint, the utilization in % of the nominal limit (``percent``) with
    the check's refined peak, its time and violation intervals. Grids longer than
    MAX_PLOT_POINTS are reduced to the maximum of each of MAX_PLOT_POINTS buckets (a peak
    is kept; its time moves by at most half a bucket)."""
    _require_report(robot, report)
    t = np.asarray(report.t, dtype=float)
    buckets = _buckets(len(t))
    signals = report.signals("elastic")
    checks = {(c.joint, c.quantity): c for c in report.checks}
    quantities = []
    for r in admissible_ranges(robot, report.margin):
        rho = r.utilization(np.asarray(signals[r.quantity], dtype=float))
        series = []
        for j, joint in enumerate(report.joints):
            check = checks.get((joint, r.quantity))
            if check is None:  # no limit for this joint and quantity
                continue
            series.append({
                "joint": joint, "index": j, "percent": _rounded(100.0 * _reduce(rho[:, j], buckets)),
                "peak_percent": round(100.0 - check.margin_percent, 4), "time": check.time,
                "peak": check.peak, "limit": check.limit, "violations": check.violations})
        if series:
            unit, label = QUANTITIES[r.quantity]
            quantities.append({"quantity": r.quantity, "label": label, "unit": unit,
                               "definition": _LABELS[r.quantity],
                               "allowed_percent": 100.0 * r.allowed, "series": series})
    return {
        "version": 1,
        "title": title or f"{report.robot}: {report.duration:.4g} s motion",
        "robot": report.robot, "joints": list(report.joints), "feasible": report.feasible,
        "summary": report.summary(), "duration": report.duration, "tail": report.tail,
        "end": float(t[-1]), "margin": report.margin,
        "t": _rounded(t if buckets is None else _bucket_times(t, buckets), 6),
        "quantities": quantities, "notes": list(report.notes),
    }


def _buckets(samples: int) -> np.ndarray | None:
    """Index edges of MAX_PLOT_POINTS buckets, or None to keep every sample."""
    if samples <= MAX_PLOT_POINTS:
        return None
    return np.linspace(0, samples, MAX_PLOT_POINTS + 1).round().astype(int)


def _reduce(x: np.ndarray, buckets: np.ndarray | None) -> np.ndarray:
    return x if buckets is None else np.maximum.reduceat(x, buckets[:-1])


def _bucket_times(t: np.ndarray, buckets: np.ndarray) -> np.ndarray:
    return 0.5 * (t[buckets[:-1]] + t[buckets[1:] - 1])


def _rounded(x: np.ndarray, decimals: int = 3) -> list[float]:
    return np.round(np.asarray(x, dtype=float), decimals).tolist()


# ---------------------------------------------------------------------------------------
# the 3D scene


class _Scene:
    """The robot's visual scene (``robot.visual``, built by the description) in its own diagram
    with Meshcat: ``notes`` says what could not be drawn, ``links`` are the bodies to tint."""

    def __init__(self, robot: Any, ghost: bool = False):
        self.ghost_path = f"{VISUALIZER_PATH}/{GHOST}" if ghost else None
        builder = DiagramBuilder()
        self.scene = robot.visual.add_to(builder, ("", GHOST) if ghost else ("",))
        self.notes = list(self.scene.notes)
        for note in self.notes:  # on stderr too (where nothing else handles the logger)
            _LOG.warning("motion page: %s", note)
        with _quiet_drake():  # "Meshcat listening for connections at ..."
            self.meshcat = Meshcat(MeshcatParams(host="localhost"))
        MeshcatVisualizer.AddToBuilder(builder, self.scene.scene_graph, self.meshcat)
        self.plant = self.scene.plant
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()
        self.plant_context = self.plant.GetMyMutableContextFromRoot(self.context)
        self.links = [{"path": f"{VISUALIZER_PATH}/{frame.replace('::', '/')}", "joint": joint}
                      for frame, joint in self.scene.links]

    def _set(self, q: np.ndarray, ghost: np.ndarray | None = None) -> None:
        self.plant.SetPositions(self.plant_context, self.scene.positions(q) if ghost is None
                                else self.scene.positions(q, ghost))

    def record(self, q: np.ndarray, frame_rate: float, ghost: np.ndarray | None = None) -> str:
        """Meshcat's static page with the frames q (F, N) recorded at k / frame_rate (and the
        ghost's frames (F, N), if any)."""
        ghost = q if ghost is None and self.ghost_path else ghost
        self._aim_camera(q)
        self._set(q[0], None if ghost is None else ghost[0])
        self.diagram.ForcedPublish(self.context)  # sends the geometry, first pose
        self.meshcat.StartRecording(frames_per_second=frame_rate,
                                    set_visualizations_while_recording=False)
        for k, q_k in enumerate(q):
            # the recording files a publish at time s under frame floor(s * frame_rate):
            # the middle of frame k's interval is safe from rounding
            self.context.SetTime((k + 0.5) / frame_rate)
            self._set(q_k, None if ghost is None else ghost[k])
            self.diagram.ForcedPublish(self.context)
        self.meshcat.StopRecording()
        self.meshcat.PublishRecording()
        return self.meshcat.StaticHtml()

    def _aim_camera(self, q: np.ndarray) -> None:
        """Look at the box around all body origins over the motion, from the front right."""
        bodies = [self.plant.get_body(BodyIndex(b)) for b in range(1, self.plant.num_bodies())]
        points = [np.zeros(3)]
        for q_k in q[:: max(1, len(q) // 100)]:
            self._set(q_k, q_k if self.ghost_path else None)
            points += [self.plant.EvalBodyPoseInWorld(self.plant_context, b).translation()
                       for b in bodies]
        low, high = np.min(points, axis=0), np.max(points, axis=0)
        radius = 0.5 * np.linalg.norm(high - low) + 0.15  # the links' own size beyond origins
        target = 0.5 * (low + high)
        direction = np.array([0.55, -1.0, 0.45])
        self.meshcat.SetCameraPose(target + 1.6 * radius * direction / np.linalg.norm(direction),
                                   target)
        for side in ("top_color", "bottom_color"):  # plain: the gradient shows seams from above
            self.meshcat.SetProperty("/Background/<object>", side, list(BACKGROUND))


@contextmanager
def _quiet_drake():
    logger = logging.getLogger("drake")
    level = logger.level
    logger.setLevel(logging.WARNING)
    try:
        yield
    finally:
        logger.setLevel(level)


# ---------------------------------------------------------------------------------------
# the page


def _inject(static_html: str, data: dict) -> str:
    """Meshcat's page with the title, the panel's style, data and script added."""
    head, body = static_html.find("</head>"), static_html.rfind("</body>")
    if head < 0 or body < head:
        raise RuntimeError("Meshcat's StaticHtml() has no </head> ... </body>: unknown layout")
    payload = json.dumps(data, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    script = _JS.read_text(encoding="utf-8")
    if "</script" in script.lower():
        raise RuntimeError(f"{_JS.name} must not contain '</script'")
    title = f"<title>{html.escape(data['title'])}</title>"
    start = static_html.find("<title>")
    end = static_html.find("</title>", start)
    page = (static_html[:start] + title + static_html[end + len("</title>"):head]
            if 0 <= start < end < head else static_html[:head] + title)
    return (page
            + f'<style id="motion-page-style">\n{_CSS.read_text(encoding="utf-8")}</style>\n'
            + static_html[head:body]
            + '<div id="motion-panel"></div>\n'
            + f'<script type="application/json" id="motion-page-data">{payload}</script>\n'
            + f'<script id="motion-page-script">\n{script}</script>\n'
            + static_html[body:])


def _require_report(robot: Any, report: Any) -> None:
    for attribute in ("t", "q", "elastic", "checks", "joints", "margin"):
        if not hasattr(report, attribute):
            raise InputError(f"report must be a LimitReport (planner.check_limits), got {report!r}")
    names = list(getattr(robot, "joint_names", []))
    if list(report.joints) != names or not hasattr(robot, "visual"):
        raise InputError(f"the report is of robot {report.robot} (joints {list(report.joints)}), "
                         f"not of this robot {getattr(robot, 'name', robot)!r} (joints {names})")
    t, q = np.asarray(report.t), np.asarray(report.q)
    if t.ndim != 1 or t.size < 1 or q.shape != (t.size, len(names)):
        raise InputError(f"report.t {t.shape} and report.q {q.shape} do not match "
                         f"{len(names)} joints")


def _write_atomically(path: Path, text: str) -> None:
    """Write ``text`` to a new file beside ``path`` and rename it to ``path``."""
    with outputs.atomic_file(path, "w", what="motion page file", encoding="utf-8") as stream:
        stream.write(text)
