"""The ``simulate`` subcommand of limit-check: its parser (plugged into
``planner.cli.build_parser``) and its implementation (``args.handler``).

Building the parser is light (limit-check --help stays fast): the robot, the files, the
planner, the check, the simulation, the plots and the page are loaded in one place,
:func:`_engine`, when the command runs. Bad input raises ``InputError``; limit-check prints
it as one line (exit 2; with --json one object).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from types import SimpleNamespace
from typing import Any

from dynamics.errors import InfeasibleError, InputError

from .. import _commandline as options

__all__ = ["SIMULATE_HELP", "add_simulate_parser", "simulate_command"]

FEEDFORWARDS = ("elastic", "rigid", "none")  # = planner.simulation.closed_loop.FEEDFORWARDS

SIMULATE_HELP = """\
Play a motion on the simulated elastic-joint robot (Drake: a rotor body per drive, springs,
gears, damping; motor-side PD control with the motor torque saturated at max_motor_torque)
with each feed-forward of --feedforward, and compare what the links do with the plan:
  elastic  motor angles, velocities and torques from the elastic inverse dynamics
  rigid    the same from the rigid model (theta = N q: what a rigid planner commands)
  none     the rigid motor references, no feed-forward torque (PD alone)
The robot starts as the elastic model says at t = 0 (at rest, the springs holding gravity)
and is simulated for --settle seconds past the end. The motion: TRAJ (a file, as for
`limit-check check`), or --goal (planned by `limit-check plan`'s planner, --method and
--start as there). The motion is also checked (`limit-check check`) over the same span.

Table (one column per feed-forward): per joint the tracking error max |q - q_desired|, the
residual vibration max |q - q_goal| after the end and the static error |q_rest - q_goal|
(q_rest: where the loop comes to rest) [rad]; the tool frame's (--frame, default the last
link) largest distance from where it should be, after the end, and at rest [mm]; the
settling time (every joint within --tolerance of q_rest from then on) and whether a motor
torque saturated.

--plot draws per feed-forward the tracking error and q - q_goal after the end per joint,
and the tool error; --html writes the motion page (as `limit-check check --html`) playing
the simulated arm of the last --feedforward with the planned arm ghosted, beside the
check's limit plots. --json prints one object: {"robot", "trajectory", "plan", "check":
{"verdict", "summary"}, "simulations": [{figures by name, as planner.simulate's
to_dict(series=False)}, ...], "notes", "error", "exit_status"}.

exit status: 0 no limit violated and no motor torque saturated; 1 the check finds a
violation, or a motor torque saturated in a simulation, or no plan to --goal is feasible;
2 bad input; 3 internal error; 130/143/129 interrupted (nothing written).

examples:
  limit-check simulate --robot iiwa14 --goal 1,1,1,1,1,1,1 --method ruckig
  limit-check simulate ff.npz --robot lbr2 --feedforward rigid --settle 2 --plot sim.png
  limit-check simulate --robot lbr2 --goal 2,2,2,2,2,2,2 --html sim.html --json
"""

_positive = options.ranged(0.0, float("inf"), False, "a positive number")
_settle = options.ranged(0.0, float("inf"), True, "a time >= 0 [s]")


def _feedforwards(text: str) -> tuple[str, ...]:
    """--feedforward elastic,rigid: names from FEEDFORWARDS, each once."""
    names = tuple(dict.fromkeys(n.strip() for n in text.split(",")))
    unknown = [n for n in names if n not in FEEDFORWARDS]
    if unknown or not names:
        raise argparse.ArgumentTypeError(f"must be one or more of {', '.join(FEEDFORWARDS)} "
                                         f"(comma-separated), got {text!r}")
    return names


def add_simulate_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``simulate`` to limit-check's subparsers; ``args.handler`` is :func:`simulate_command`."""
    parser = subparsers.add_parser("simulate", help="simulate a motion in closed loop with elastic "
                                   "and rigid feed-forward", description=SIMULATE_HELP,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("trajectory", nargs="?", metavar="TRAJ",
                        help="trajectory file (.csv, .npz, ROS 2 bag); or give --goal")
    options.add_common(parser, "rate in {range} of the logged samples and of the check grid "
                       "(default 1000)")
    options.add(parser, "--goal", "plan the motion to these joint positions [rad] instead of a file",
                "--goal 1,1,1,1,1,1,1", metavar="Q1,Q2,...")
    options.add(parser, "--start", "with --goal: start joint positions [rad] (default zeros)",
                "--start=-0.5,0", metavar="Q1,Q2,...")
    options.add(parser, "--method", "with --goal: the trajectory family (default: the planner's, the "
                "shortest of every family that applies)",
                "--method ruckig", choices=("filtered_step", "ruckig", "toppra"), default=None)
    options.add(parser, "--feedforward", f"the feed-forwards simulated, comma-separated, from "
                f"{', '.join(FEEDFORWARDS)} (default elastic,rigid)", "--feedforward rigid",
                type=_feedforwards, default=("elastic", "rigid"), metavar="NAME[,NAME...]")
    options.add(parser, "--settle", "seconds simulated after the end of the motion (default 1)",
                "--settle 2", type=_settle, default=1.0, metavar="S")
    options.add(parser, "--tolerance", "settled: every joint within this of where it comes to rest [rad] "
                "(default 1e-4)", "--tolerance 1e-5", type=_positive, default=1e-4, metavar="RAD")
    options.add(parser, "--frame", "the tool frame: a link or frame of the description (default: "
                "the child link of the last joint)", "--frame tool0", metavar="NAME")
    options.add(parser, "--bandwidth", "of the motor PD loops on the rotor inertia [Hz] (default 50)",
                "--bandwidth 30", type=_positive, default=None, metavar="HZ")
    options.add(parser, "--damping-ratio", "of the motor PD loops (default 1)", "--damping-ratio 0.7",
                type=_positive, default=None, metavar="ZETA")
    parser.add_argument("--smooth", action="store_true",
                        help="simulate TRAJ smoothed exactly to the robot's order (as check --smooth), "
                             "e.g. simulate log.csv --robot lbr2 --smooth")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    options.add(parser, "--plot", "plot tracking errors, residual vibration and tool error",
                "--plot sim.png", metavar="OUT.png")
    options.add(parser, "--html", "the motion page: the simulated arm, the planned one ghosted, "
                "the limit plots", "--html sim.html", metavar="OUT.html")
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    parser.set_defaults(handler=simulate_command)
    return parser


def _engine() -> SimpleNamespace:
    """What the command runs on: the one place where it loads the robot (Drake), the files,
    the planner, the check, the simulation, the plots and the page."""
    import models
    from dynamics.robot import ElasticRobot

    from ..io import load_trajectory
    from ..io.outputs import Output, Outputs, file_inputs
    from ..limits import check_limits
    from ..motion_page import write_motion_page
    from ..planning import plan
    from ..plotting import plot_simulations
    from ..trajectories import smooth
    from .closed_loop import simulate
    from .result import comparison_table

    return SimpleNamespace(models=models, ElasticRobot=ElasticRobot, load_trajectory=load_trajectory,
                           Output=Output, Outputs=Outputs, file_inputs=file_inputs,
                           check_limits=check_limits,
                           write_motion_page=write_motion_page, plan=plan, plot_simulations=plot_simulations,
                           smooth=smooth, simulate=simulate, comparison_table=comparison_table)


_reading = options.reading  # bad input while reading ``what``


def _progress(args: argparse.Namespace, text: str) -> None:
    if not args.quiet:
        print(f"limit-check simulate: {text}", file=sys.stderr, flush=True)


def _motion(args: argparse.Namespace, robot: Any, engine: SimpleNamespace) -> tuple[Any, dict]:
    """The motion (a file's, or planned to --goal) and what the JSON says of it."""
    if (args.trajectory is None) == (args.goal is None):
        raise InputError("simulate needs a trajectory file TRAJ or --goal (one of them)")
    if args.goal is None:
        given = [o for o, v in (("--start", args.start), ("--method", args.method)) if v is not None]
        if given:
            raise InputError(f"{', '.join(given)} apply to --goal only, not to a trajectory file")
        with _reading(f"trajectory file {args.trajectory}"):
            loaded = engine.load_trajectory(args.trajectory, robot)
            motion = engine.smooth(loaded, robot.required_order + 1) if args.smooth else loaded
        return motion, {"trajectory": {"file": str(args.trajectory), "samples": len(loaded.times),
                                       "smoothed": args.smooth}, "plan": None}
    if args.smooth:
        raise InputError("--smooth applies to a trajectory file, not to --goal")
    goal = options.parse_vector("--goal", args.goal, robot)
    start = options.parse_vector("--start", args.start, robot) if args.start else None
    method = {} if args.method is None else {"method": args.method}
    _progress(args, "planning the motion to --goal")
    with _reading("the plan request"):
        result = engine.plan(robot, goal, start, margin=args.margin, rate=args.rate, **method)
    return result.trajectory, {"trajectory": None, "plan": result.to_dict()}


def simulate_command(args: argparse.Namespace) -> int:
    """``limit-check simulate``: returns the exit status (see SIMULATE_HELP)."""
    engine = _engine()
    inputs = {"trajectory file": args.trajectory}
    if Path(args.robot).suffix.lower() in (".yaml", ".yml") or Path(args.robot).exists():
        inputs["robot file"] = args.robot
    with _reading("the output paths"):  # all of them, before any work
        staged = engine.Outputs([engine.Output("--plot", args.plot, (".png",)),
                                 engine.Output("--html", args.html, (".html", ".htm"))],
                                {k: v for k, v in inputs.items() if v})
    with _reading(f"robot {args.robot}"):
        robot = engine.models.load(args.robot)
    staged.refuse(engine.file_inputs(robot))
    try:
        motion, described = _motion(args, robot, engine)
    except InfeasibleError as err:
        return _infeasible(args, robot, err)
    with _reading("the check request"):
        report = engine.check_limits(robot, motion, margin=args.margin, rate=args.rate, tail=args.settle)
    gains = {k: v for k, v in (("bandwidth", args.bandwidth), ("damping_ratio", args.damping_ratio)) if v}
    simulations = []
    for feedforward in args.feedforward:
        begun = time.perf_counter()
        with _reading("the simulation request"):
            simulations.append(engine.simulate(robot, motion, feedforward=feedforward, settle=args.settle,
                                               rate=args.rate, frame=args.frame, tolerance=args.tolerance,
                                               **gains))
        _progress(args, f"{simulations[-1]!r} in {time.perf_counter() - begun:.1f} s")
    notes = []
    with staged:
        if args.plot:
            with _reading(f"--plot {args.plot}"):
                staged.write(args.plot, "--plot", lambda p: engine.plot_simulations(simulations, p))
            notes.append(f"plot written to {args.plot}")
        if args.html:
            shown = simulations[-1]
            with _reading(f"--html {args.html}"):
                staged.write(args.html, "--html", lambda p: engine.write_motion_page(
                    p, robot, report, title=f"{robot.name}: {shown.feedforward} feed-forward, simulated "
                    f"(planned arm ghosted)", motion=(shown.t, shown.q), ghost=(shown.t, shown.q_desired)))
            notes.append(f"motion page written to {args.html} ({shown.feedforward} feed-forward)")
        with _reading("the outputs"):
            staged.commit()
    status = 1 if not report.feasible or any(s.saturated for s in simulations) else 0
    if args.json:
        print(json.dumps({"robot": robot.name, **described,
                          "check": {"verdict": report.verdict, "summary": report.summary()},
                          "simulations": [s.to_dict(series=False) for s in simulations],
                          "notes": notes, "error": None, "exit_status": status}, indent=2))
    else:
        print("\n".join([engine.comparison_table(simulations), "", f"check: {report.summary()}", *notes]))
    return status


def _infeasible(args: argparse.Namespace, robot: Any, err: InfeasibleError) -> int:
    """No feasible plan to --goal: nothing to simulate (exit 1)."""
    print(f"limit-check: infeasible: {options.one_line(err)}", file=sys.stderr)
    if args.json:
        print(json.dumps({"robot": robot.name, "trajectory": None, "plan": None, "check": None,
                          "simulations": [], "notes": [], "error": str(err), "exit_status": 1}, indent=2))
    return 1
