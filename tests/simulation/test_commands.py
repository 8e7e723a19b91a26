"""limit-check simulate: in-process calls of planner.cli.main. The figures it prints are
planner.simulate's (tested against the dynamics in test_closed_loop.py); here the command:
its table and JSON, the outputs (all or none, never over an input), bad input (exit 2)."""

from __future__ import annotations

import json
import os

os.environ.setdefault("MPLBACKEND", "Agg")

import matplotlib.image  # noqa: E402
import pytest  # noqa: E402

from planner import cli  # noqa: E402


@pytest.fixture
def run(capsys):
    """limit-check in this process: run(*args) -> (status, stdout, stderr)."""
    def call(*args):
        status = cli.main([str(a) for a in args])
        out = capsys.readouterr()
        return status, out.out, out.err
    return call


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """A feasible planar2 motion exported by limit-check plan (0.9 s filtered step)."""
    path = tmp_path_factory.mktemp("simulate") / "ff.npz"
    assert cli.main(["plan", "--robot", "planar2", "--goal", "0.5,-0.5", "--export", str(path), "--quiet"]) == 0
    return path


@pytest.mark.slow
def test_table_json_plot_and_page(run, exported, tmp_path):
    """Elastic and rigid side by side; --json one object with the figures by name; the plot
    and the page written; exit 0 (feasible, nothing saturated) or 1."""
    plot, page = tmp_path / "sim.png", tmp_path / "sim.html"
    status, out, err = run("simulate", exported, "--robot", "planar2", "--settle", "0.2", "--plot", plot,
                           "--html", page, "--quiet")
    assert err == ""
    assert "elastic feed-forward" in out and "rigid feed-forward" in out and "j2 tracking error [rad]" in out
    assert "check: FEASIBLE" in out and f"plot written to {plot}" in out
    saturated = next(line for line in out.splitlines() if line.startswith("motor torque saturated"))
    assert status == (1 if "yes" in saturated else 0)
    assert matplotlib.image.imread(plot).shape[2] in (3, 4)
    text = page.read_text(encoding="utf-8")
    assert '"ghost":"/drake/visualizer/ghost"' in text  # the recording: tests/test_motion_page.py
    status_json, out, _ = run("simulate", exported, "--robot", "planar2", "--settle", "0.2", "--json",
                              "--feedforward", "elastic", "--quiet")
    data = json.loads(out)
    assert data["exit_status"] == status_json == 0 and data["error"] is None
    assert data["trajectory"]["file"] == str(exported) and data["check"]["verdict"] == "feasible"
    (elastic,) = data["simulations"]
    assert elastic["feedforward"] == "elastic" and "t" not in elastic
    assert max(elastic["tracking_error"]) <= 1e-6 and elastic["saturated"] is False


def test_bad_input_is_one_line_exit_2_and_writes_nothing(run, exported, tmp_path):
    plot = tmp_path / "keep.png"
    plot.write_bytes(b"old")
    cases = [
        (("simulate", "--robot", "planar2"), "TRAJ or --goal"),
        (("simulate", exported, "--robot", "planar2", "--goal", "1,1"), "TRAJ or --goal"),
        (("simulate", exported, "--robot", "planar2", "--feedforward", "stiff"), "--feedforward"),
        (("simulate", exported, "--robot", "planar2", "--start", "0,0"), "--start"),
        (("simulate", "--robot", "planar2", "--goal", "1,1,1"), "3 values"),
        (("simulate", exported, "--robot", "planar2", "--settle", "-1"), "--settle"),
        (("simulate", exported, "--robot", "planar2", "--plot", exported.with_suffix(".png"), "--html", exported),
         "must end in .html"),
        (("simulate", exported, "--robot", "planar2", "--plot", tmp_path / "no" / "x.png"), "does not exist"),
        (("simulate", tmp_path / "missing.csv", "--robot", "planar2"), "missing.csv"),
        (("simulate", exported, "--robot", "planar2", "--frame", "hand"), "frame"),
    ]
    for args, words in cases:
        status, out, err = run(*args)
        lines = err.strip().splitlines()
        assert status == 2 and len(lines) == 1 and lines[0].startswith("limit-check: error: "), (args, err)
        assert words in lines[0], (args, lines[0])
    status, out, err = run("simulate", exported, "--robot", "planar2", "--frame", "hand", "--json",
                           "--plot", plot)
    data = json.loads(out)
    assert status == data["exit_status"] == 2 and "frame" in data["error"]
    assert plot.read_bytes() == b"old"


def test_an_output_that_is_an_input_is_refused(run, exported, tmp_path):
    copy = tmp_path / "ff.npz"
    copy.write_bytes(exported.read_bytes())
    html = copy.with_suffix(".html")
    os.symlink(copy, html)
    status, _, err = run("simulate", copy, "--robot", "planar2", "--html", html)
    assert status == 2 and "trajectory file" in err
    assert copy.read_bytes() == exported.read_bytes()


def test_the_commands_feedforwards_are_the_librarys():
    from planner.simulation import FEEDFORWARDS, commands

    assert commands.FEEDFORWARDS == FEEDFORWARDS


def test_help_has_examples(run):
    status, out, _ = run("simulate", "--help")
    assert status == 0 and "limit-check simulate --robot iiwa14 --goal" in out and "--feedforward" in out
    assert all(word in out for word in ("exit status", "ghost", "static error"))
