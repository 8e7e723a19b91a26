"""limit-check batch on logs: a row of a log whose samples show a jump says so, undecided exits
4 as limit-check check does, --smooth checks every file smoothed (the verdict table is
planner.limits.report.VERDICTS for both commands)."""

from __future__ import annotations

import numpy as np

import models
import planner
from planner.cli import main
from planner.limits.report import VERDICTS
from tests.io.shared import GOALS
from tests.io.test_logs import write_log

ROBOT = models.load("planar2")


def logs(tmp_path):
    smooth = planner.filtered_step([0.0, 0.0], GOALS["planar2"], order=16, duration=1.5)
    exact = planner.check_limits(ROBOT, smooth, tail=0.5)
    quintic_goal = np.asarray(GOALS["planar2"], float)

    def quintic(t):  # its jerk jumps at 0.5 s and 1.5 s
        s = np.clip(t - 0.5, 0, 1)[:, None]
        inside = ((t >= 0.5) & (t <= 1.5))[:, None]
        q = quintic_goal * (10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5)
        v = quintic_goal * (30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) * inside
        return np.stack([q, v], axis=1)

    paths = {"smooth": write_log(tmp_path / "smooth.csv", ROBOT, lambda t: smooth.derivatives(t, 1), 1000.0, 6),
             "jump": write_log(tmp_path / "jump.csv", ROBOT, quintic, 1000.0, 9)}
    worst = max(exact.checks, key=lambda c: 100 - c.margin_percent)
    return paths, 1.0 - (100 - worst.margin_percent) / 100  # the margin at the exact peak


def test_batch_rows_name_jumps_and_exit_like_check(tmp_path, capsys):
    paths, margin = logs(tmp_path)
    out = tmp_path / "rows.json"
    status = main(["batch", str(paths["smooth"]), str(paths["jump"]), "--robot", "planar2", "--workers", "0",
                   "--json", str(out), "--quiet"])
    rows = {r["file"]: r for r in __import__("json").loads(out.read_text())}
    assert status == VERDICTS["violated"]
    jump = rows[str(paths["jump"])]
    assert jump["verdict"] == "violated" and "q_d3 jumps at t = " in jump["binding"]
    assert rows[str(paths["smooth"])]["verdict"] == "feasible"
    # the 6-digit log at the margin of its exact peak: undecided, 4, as `check` exits
    assert main(["check", str(paths["smooth"]), "--robot", "planar2", "--margin", f"{margin:.6f}"]) == 4
    assert main(["batch", str(paths["smooth"]), "--robot", "planar2", "--workers", "0", "--margin",
                 f"{margin:.6f}", "--quiet"]) == VERDICTS["undecided"]
    capsys.readouterr()


def test_batch_smooth_checks_the_files_smoothed(tmp_path, capsys):
    paths, _ = logs(tmp_path)
    assert main(["batch", str(paths["jump"]), "--robot", "planar2", "--workers", "0", "--smooth", "--quiet"]) == 0
    assert main(["check", str(paths["jump"]), "--robot", "planar2", "--smooth"]) == 0
    capsys.readouterr()


def test_batch_exits_with_the_worst_files_check_status(tmp_path, capsys):
    """The one verdict table: violated (1) outranks undecided (4), which outranks feasible (0);
    batch of several files exits as `check` does on the worst of them."""
    paths, margin = logs(tmp_path)
    tight = ["--robot", "planar2", "--margin", f"{margin:.6f}"]
    checks = {name: main(["check", str(p), *tight]) for name, p in paths.items()}
    assert checks == {"smooth": 4, "jump": 1}
    assert main(["batch", str(paths["smooth"]), str(paths["jump"]), *tight, "--workers", "0", "--quiet"]) == 1
    report = planner.check_file(models.load("planar2"), paths["smooth"], margin=margin)
    assert report.verdict == "undecided" and "UNDECIDED (" in repr(report)
    capsys.readouterr()
