"""``limit-check``: check a trajectory file, or plan the fastest feasible motion, against
the motor limits of an elastic-joint robot (``check``, ``plan``); ``batch`` (many files on a
Dask cluster) and ``size`` (drive sizing) are planner.batch.commands, plugged in here."""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Sequence

import numpy as np

from dynamics._lazy import LazyNamespace, defer_import
from dynamics._version import version
from dynamics.errors import InfeasibleError, InputError, SearchError

from . import _commandline as options
from ._commandline import add as _option
from ._commandline import one_line
from ._validate import MAX_SAMPLES
from .batch.commands import add_batch_parser, add_size_parser
from .io.outputs import Output, Outputs, file_inputs
from .simulation.commands import add_simulate_parser

if TYPE_CHECKING:  # and the modules of LIBRARY, loaded on first use
    import models
    from dynamics.robot import ElasticRobot

    from .io import export_feedforward, load_trajectory, read_joint_vectors, read_poses
    from .limits import check_limits
    from .limits.files import check_file
    from .motion_page import write_motion_page
    from .planning import plan
    from .planning.retime import retime
    from .plotting import plot_report
    from .trajectories import smooth

# scipy.special (the samples' statistics, the filtered step) imports numpy.f2py and numpy.testing
# through its array-API layer and never uses them (0.1-0.3 s of a command): they load on first use
defer_import("numpy.f2py")
defer_import("numpy.testing")

EPILOG = """\
exit status: 0 every limit holds (verdict feasible), 1 a limit is violated, the motion
is not smooth enough (a jump in a derivative the robot needs continuous), or no motion
is feasible, 2 bad input: an option, robot or file that is wrong (one line on stderr:
"limit-check: error: ..."), 3 an internal error, a bug worth reporting (one line:
"limit-check: internal error: <type>: ..."; LIMIT_CHECK_DEBUG=1 shows the traceback),
4 undecided: a file whose uncertainty band of some peak straddles its limit (the report's
"undecided:" line says what would decide it: more digits, a shorter period, --smooth),
130 interrupted (Ctrl-C), 143 terminated (SIGTERM; 129 SIGHUP): nothing of the run is
written, no temporary file stays ("limit-check: terminated by SIGTERM" on stderr).

--json prints one object on every exit, errors included (stable schema; an error gives
{"error": str, "exit_status": int, "verdict": null, ...} with the keys known so far):
  {"feasible": bool, "verdict": "feasible" | "violated" | "undecided",
   "exit_status": int, "robot": str, "duration": float [s] (null if no plan exists),
   "tail": float [s], "rate": float [Hz], "margin": float (fraction),
   "joints": [str, ...],
   "checks": [{"joint": str, "quantity": "motor_torque" | "motor_velocity" |
               "spring_torque" | "deflection" | "position", "unit": str,
               "peak": float (signed value at the largest utilization),
               "time": float [s], "limit": float (nominal), "margin_percent": float
               (headroom to the nominal limit, 100 (1 - |peak|/limit)),
               "violations": [[t0, t1], ...] [s], "rigid_peak": float}, ...],
   "notes": [str, ...],
   "bands": [{"joint", "quantity", "peak_percent", "band_percent": [lo, hi],
              "time_band": [t0, t1], "allowed_percent", "verdict"}, ...] | null
            (logs reconstructed from fewer derivatives than the robot needs),
   "jumps": [str, ...] (derivatives that jump: not smooth enough),
   "noise": str | null (a file's noise model: quantum, clock, jitter),
   "decide": str | null (an undecided verdict: what would decide it, one line),
   "trajectory": {"file": str, "samples": int, "interpolation": str} | null,
   "plan": {"method": str, "duration": float, "evaluations": int,
            "parameters": {...}, "history": [{"duration", "utilization",
            "feasible", "worst"}, ...], "alternatives": [{"method", "duration"
            (null: none feasible), "exact": bool (false: its plan is longer than
            duration), "evaluations", "note"}, ...], "poses": [{"name", "frame",
            "position", "rotation", "q", "position_error", "angle_error"}, ...]} | null,
   "error": str | null}
--export writes the feed-forward at t = k / rate exactly (k = 0, 1, ... up to the end of
the motion and its tail; the end itself only when it lies on that grid), to exactly the
path given: NPZ arrays t (T,), q, q_dot, q_ddot, theta, theta_dot, tau, u (T, N) and
joint_names; CSV columns t, q_<joint>..., q_dot_<joint>..., q_ddot_<joint>...,
theta_<joint>..., theta_dot_<joint>..., tau_<joint>..., u_<joint>...  (rad, rad/s,
rad/s^2, motor rad, rad/s, Nm, Nm).
--export, --plot and --html appear all or none: each is written beside its target and
renamed into place when all are complete; an output that is one of the inputs (the
trajectory file, --waypoints, the robot YAML or its URDF, also through links) or another
output is refused before any work (exit 2). A goal equal to the start plans holding
still: duration 0, checked (and exported) over a 0.1 s tail at rest.
"""

CHECK_HELP = """\
Trajectory files:
  CSV  header row (UTF-8), then one row per sample: t [s], one column per joint named
       <joint> or q_<joint> [rad]; optional derivative columns q_dot_<joint>,
       q_ddot_<joint>, q_d3_<joint>, ... (each order for all joints); the theta_, tau_,
       u_ ... columns of an export are ignored (an --export file checks as it is). A
       column naming no joint of the robot, or a duplicate column, is refused.
  NPZ  t (T,), q (T, N), optionally qd (T, K+1, N) with qd[:, k] the k-th derivative
       (or q_dot, q_ddot, ... arrays) and joint_names (N,): columns are mapped by name.
Samples that carry every derivative the robot needs (K) are joined by Hermite
polynomials of the highest orders, the lower ones integrated (refused when two admissible
interpolants differ by more than 2 % of a limit). Logs with fewer derivatives (positions,
maybe velocities) are reconstructed by a least-squares spline weighted by the file's noise
model (printed in every report: the quantum of each column -- printed digits, a decimal or
encoder grid, float32 -- and the controller clock behind jittered time stamps; --time-jitter
S states a jitter of the values' times); every peak gets an uncertainty band, and the
verdict is feasible (0), violated (1; also when the samples show a jump in a derivative the
robot needs continuous) or undecided (4: a band straddles a limit). Refused: too few
samples, non-increasing t, t in milliseconds, derivative columns that are not the
derivatives of q. Time stamps since the epoch count from the first (as a bag's do).
  bag  a ROS 2 bag (rosbag2 folder, .db3 or .mcap): the sensor_msgs/JointState messages of
       --topic (default /joint_states), joints mapped by name, t from the header stamps.
--smooth checks the motion smoothed exactly (moving averages of --smooth-width, 10 ms by
default) to the order the robot needs, and says how much time the smoothing adds. Logs
longer than one fit (about 10 s) are checked in one pass over their samples, with progress
lines on stderr (up to 4,000,000 samples).

examples:
  limit-check check motion.csv --robot lbr2 --margin 0.1 --plot motion.png
  limit-check check log.csv --robot lbr2 --smooth
  limit-check check recording/ --robot lbr2 --topic /robot/joint_states
"""

PLAN_HELP = """\
Joint vectors are comma-separated radians, one per joint, e.g. --goal 2,2,2,2,2,2,2 or
--goal -1,0.5; --pose x,y,z[,roll,pitch,yaw] [m, rad] asks for a pose of --frame instead
(Drake's inverse kinematics, the solution nearest --start). The search brackets and refines
a family's time scale until the feasible duration is within --tolerance of the shortest;
without --method every family that applies is searched and the shortest plan wins:
  filtered_step  the step through a critically damped filter of --order; its duration
  ruckig         Ruckig (jerk-limited, smoothed); link-side velocity/acceleration/jerk
                 bounds from the drivetrain, all stretched by one time factor
  toppra         TOPP-RA (also through --waypoints or --waypoint-poses); velocity and
                 acceleration bounds as above
--from FILE retimes a given motion (a log, an export, a bag) instead: the fastest feasible
uniform time scaling of it, smoothed to the robot's order where needed (--no-smooth: as it is).

examples:
  limit-check plan --robot lbr2 --goal 2,2,2,2,2,2,2
  limit-check plan --robot iiwa14 --pose 0.5,0.2,0.6,0,3.1416,0
  limit-check plan --robot lbr2 --goal 1,1,0,1,0,0,0 --method ruckig --margin 0.1 --json
  limit-check plan --robot arm3 --method toppra --waypoints path.csv --export ff.npz
  limit-check plan --robot planar2 --goal 1,1 --tolerance 0.005 --max-duration 10 --rate 2000
  limit-check plan --robot lbr2 --from log.csv --export faster.csv
"""


VECTOR_OPTIONS = ("--goal", "--start", "--pose")  # their values may start with a minus sign


class _VersionAction(argparse.Action):
    """``--version``: the installed distribution's version, read when asked (its metadata costs
    every other command ~20 ms of importlib.metadata)."""

    def __init__(self, option_strings: Sequence[str], dest: str = argparse.SUPPRESS, help: str | None = None):
        super().__init__(option_strings, dest=dest, default=argparse.SUPPRESS, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):  # noqa: ANN001 -- argparse's signature
        sys.stdout.write(f"{parser.prog} {version()}\n")
        parser.exit()


class _Parser(argparse.ArgumentParser):
    """argparse with the one-line error format of limit-check (exit status 2)."""

    def error(self, message: str):
        raise InputError(message)


def _payload(text: str) -> tuple[float, tuple[float, float, float]]:
    """--payload MASS[,CX,CY,CZ]: mass [kg] > 0 and centre of mass [m] in the tip link's frame."""
    values = [options.number(x) for x in text.split(",")]
    if len(values) not in (1, 4) or values[0] <= 0:
        raise argparse.ArgumentTypeError(f"must be MASS or MASS,CX,CY,CZ with MASS > 0 [kg], got {text!r}")
    return values[0], tuple(values[1:]) or (0.0, 0.0, 0.0)


_tolerance = options.ranged(0.0, 1.0, False, "a fraction in (0, 1), e.g. 0.01 for 1 %")
_duration = options.ranged(0.0, np.inf, False, "a positive duration [s]")
_jitter = options.ranged(0.0, 1.0, True, "a non-negative time [s] below 1 s")


def _common(parser: argparse.ArgumentParser) -> None:
    options.add_common(parser, f"sampling rate in {{range}} of --export and of the check grid "
                       f"(default 1000); at most {MAX_SAMPLES:,} samples over the motion")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table (schema below)")
    _option(parser, "--export", "write the feed-forward (q, derivatives, motor angle/velocity/torque, "
            "spring torque) at --rate", "--export ff.npz", metavar="OUT.csv|OUT.npz")
    _option(parser, "--plot", "plot every checked quantity per joint (motor torque and velocity, "
            "spring torque, deflection, q), elastic and rigid overlaid with their difference, "
            "limits, margins and violations", "--plot motion.png", metavar="OUT.png")
    _option(parser, "--html", "write one self-contained page that plays the motion in 3D beside its "
            "limit plots (offline)", "--html motion.html", metavar="OUT.html")
    _option(parser, "--payload", "a payload of MASS kg at the tip link (or --payload-frame), centre of "
            "mass CX,CY,CZ [m] in its frame (default 0,0,0)", "--payload 4 or --payload 2,0,0,0.08",
            type=_payload, metavar="MASS[,CX,CY,CZ]")
    _option(parser, "--payload-frame", "the link or <frame> of the description that carries the "
            "--payload (default: the tip link; a robot with several tips needs it)",
            "--payload-frame l_forearm", default=None, metavar="FRAME")


def _smoothing_options(parser: argparse.ArgumentParser) -> None:
    _option(parser, "--smooth-width", "width of each moving average of --smooth [s] (default 0.01, "
            "at most a quarter of the duration in all)", "--smooth-width 0.02", type=_duration,
            metavar="S")


def _topic(parser: argparse.ArgumentParser) -> None:
    _option(parser, "--topic", "the sensor_msgs/JointState topic of a ROS 2 bag (default "
            "/joint_states)", "--topic /robot/joint_states", default=None, metavar="TOPIC")


def build_parser() -> argparse.ArgumentParser:
    formatter = argparse.RawDescriptionHelpFormatter
    parser = _Parser(
        prog="limit-check", formatter_class=formatter, epilog=EPILOG,
        description="Check motions of elastic-joint robots against motor torque and velocity, "
                    "spring torque, deflection and joint limits with the elastic inverse "
                    "dynamics, or plan the fastest motion that keeps them.")
    parser.add_argument("--version", action=_VersionAction,
                        help="print the version (of the installed elastic-motion) and exit")
    sub = parser.add_subparsers(dest="command", required=True, metavar="{check,plan,batch,size,simulate}")
    check = sub.add_parser("check", help="check a trajectory file (CSV or NPZ)",
                           formatter_class=formatter, description=CHECK_HELP, epilog=EPILOG)
    check.add_argument("trajectory", metavar="TRAJ",
                       help="trajectory file: .csv, .npz, or a ROS 2 bag (folder, .db3 or .mcap)")
    _common(check)
    check.add_argument("--smooth", action="store_true",
                       help="check the motion smoothed exactly to the robot's required order + 1 "
                            "(moving averages; the report says how much time they add), e.g. "
                            "check log.csv --robot lbr2 --smooth")
    _smoothing_options(check)
    _topic(check)
    _option(check, "--time-jitter", "a stated std [s] of the times of the logged values about their "
            "clock or stamps (errors in variables: it adds |q_dot| S to the noise of q; default 0, the "
            "stamps' own jitter is estimated from them)", "--time-jitter 2e-6", type=_jitter,
            default=None, metavar="S")
    plan = sub.add_parser("plan", help="plan the fastest feasible motion and check it",
                          formatter_class=formatter, description=PLAN_HELP, epilog=EPILOG)
    _common(plan)
    _option(plan, "--goal", "goal joint positions [rad]; optional with --waypoints (then the last "
            "waypoint is the goal)", "--goal 1,0.5", metavar="Q1,Q2,...")
    _option(plan, "--start", "start joint positions [rad] (default zeros)", "--start -0.5,0",
            metavar="Q1,Q2,...")
    _option(plan, "--pose", "goal pose of --frame in the world instead of --goal: position [m], "
            "optionally roll, pitch, yaw [rad] (else any orientation)", "--pose 0.5,0,0.6,0,3.1416,0",
            type=options.numbers, metavar="X,Y,Z[,R,P,Y]")
    _option(plan, "--frame", "the frame of --pose and --waypoint-poses (default: the tip link)",
            "--frame iiwa_link_ee", metavar="NAME")
    _option(plan, "--method", "trajectory family (default: every family that applies, the "
            "shortest plan wins)", "--method ruckig", choices=("filtered_step", "ruckig", "toppra"),
            default=None)
    _option(plan, "--from", "retime this motion (a trajectory file or ROS 2 bag): its fastest "
            "feasible uniform time scaling, smoothed to the robot's order where needed; not with "
            "--goal, --start, --pose, --method, --waypoints, --order", "--from log.csv", dest="source",
            metavar="FILE")
    plan.add_argument("--smooth", action=argparse.BooleanOptionalAction, default=None,
                      help="with --from: smooth the motion to the robot's required order + 1 where "
                           "it is less smooth (default; --no-smooth retimes it as it is), e.g. "
                           "--from log.csv --no-smooth")
    _smoothing_options(plan)
    _topic(plan)
    _option(plan, "--waypoints", "CSV (one joint vector per row; a header row naming the joints "
            "maps the columns by name, without one by position) or NPY (M, N) of intermediate "
            "positions [rad]; TOPP-RA only", "--waypoints path.csv", metavar="FILE")
    _option(plan, "--waypoint-poses", "CSV (rows x,y,z[,roll,pitch,yaw] [m, rad], a header row "
            "optional) or NPY of intermediate poses of --frame, solved in sequence from --start; "
            "TOPP-RA only", "--waypoint-poses poses.csv", metavar="FILE")
    _option(plan, "--order", "filter order of filtered_step, above the robot's required derivative "
            "order (default 16)", "--order 20", type=options.integer, default=None)
    _option(plan, "--tolerance", "relative accuracy of the shortest duration, in (0, 1) (default "
            "0.01)", "--tolerance 0.005", type=_tolerance, default=0.01, metavar="FRACTION")
    _option(plan, "--max-duration", "give up beyond this duration [s], positive (default 120)",
            "--max-duration 10", type=_duration, default=None, metavar="S")
    plan.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    add_batch_parser(sub)  # many checks on a Dask cluster, drive sizing: planner.batch.commands
    add_size_parser(sub)
    add_simulate_parser(sub)  # closed-loop simulation: planner.simulation.commands
    return parser


#: the commands' implementations, each imported on first use (dynamics._lazy): the one place where
#: the command line loads the heavy layers (the dynamics with Drake, the limit check, the planner
#: with toppra and Ruckig, files, plots), so that ``limit-check --help`` and argument errors do
#: not wait for them, and a check does not load the planner or the plots it does not use
LIBRARY = {
    "ElasticRobot": "dynamics.robot",
    "load_trajectory": "planner.io", "read_joint_vectors": "planner.io", "read_poses": "planner.io",
    "export_feedforward": "planner.io",
    "check_limits": "planner.limits", "check_file": "planner.limits.files",
    "plan": "planner.planning", "retime": "planner.planning.retime", "smooth": "planner.trajectories",
    "plot_report": "planner.plotting", "write_motion_page": "planner.motion_page",
}


def _library() -> LazyNamespace:
    """The library the commands use (a test replaces it to see that no work starts)."""
    return LazyNamespace(LIBRARY, ("models",))


_input = options.reading  # bad input while reading ``what`` (planner._commandline.reading)


def _load(args: argparse.Namespace, path: str, robot: ElasticRobot, lib: LazyNamespace) -> Any:
    with _input(f"trajectory file {path}"):
        return lib.load_trajectory(path, robot, topic=args.topic)


def _check(args: argparse.Namespace, robot: ElasticRobot, lib: LazyNamespace) -> tuple[Any, Any, dict]:
    with _input("the check request", (InputError,)):  # the file's errors are check_file's
        report = lib.check_file(robot, args.trajectory, margin=args.margin, rate=args.rate,
                                smooth=args.smooth, smooth_width=args.smooth_width, topic=args.topic,
                                time_jitter=args.time_jitter, progress=True)
    return report.source.trajectory, report, {"plan": None}


def _retime(args: argparse.Namespace, robot: ElasticRobot, lib: LazyNamespace) -> tuple[Any, Any, dict]:
    given = [option for option, value in (("--goal", args.goal), ("--start", args.start),
             ("--pose", args.pose), ("--frame", args.frame), ("--method", args.method),
             ("--waypoints", args.waypoints), ("--waypoint-poses", args.waypoint_poses),
             ("--order", args.order)) if value is not None]
    if given:
        raise InputError(f"--from retimes the motion of a file: {', '.join(given)} cannot be given with it")
    smooth = True if args.smooth is None else args.smooth
    if args.smooth_width is not None and not smooth:
        raise InputError("--smooth-width needs smoothing (not --no-smooth)")
    motion = _load(args, args.source, robot, lib)
    with _input("the plan request", (InputError,)):
        result = lib.retime(robot, motion, margin=args.margin, rate=args.rate,
                            tolerance=args.tolerance, max_duration=args.max_duration,
                            smooth=smooth, width=args.smooth_width, progress=not args.quiet)
    result.report.notes.extend(result.summary())
    return result.trajectory, result.report, {
        "trajectory": {"file": str(args.source), "samples": len(getattr(motion, "times", ())),
                       "interpolation": getattr(motion, "method", "")}, "plan": result.to_dict()}


def _plan(args: argparse.Namespace, robot: ElasticRobot, lib: LazyNamespace) -> tuple[Any, Any, dict]:
    if args.source is not None:
        return _retime(args, robot, lib)
    if args.smooth is not None or args.smooth_width is not None or args.topic is not None:
        raise InputError("--smooth, --no-smooth, --smooth-width and --topic apply to plan --from FILE only")
    max_duration = 120.0 if args.max_duration is None else args.max_duration
    with _input(f"waypoint file {args.waypoints}"):
        waypoints = lib.read_joint_vectors(args.waypoints, robot.joint_names) if args.waypoints else None
    with _input(f"waypoint pose file {args.waypoint_poses}"):
        waypoint_poses = lib.read_poses(args.waypoint_poses) if args.waypoint_poses else None
    vectors = {option: options.parse_vector(f"--{option}", text, robot) if text else None
               for option, text in (("goal", args.goal), ("start", args.start))}
    with _input("the plan request", (InputError,)):  # validated once, by the library
        result = lib.plan(robot, vectors["goal"], vectors["start"], method=args.method,
                          waypoints=waypoints, margin=args.margin, rate=args.rate,
                          tolerance=args.tolerance, max_duration=max_duration,
                          progress=not args.quiet, pose=args.pose, frame=args.frame,
                          waypoint_poses=waypoint_poses, order=16 if args.order is None else args.order)
    result.report.notes.extend(result.summary())
    return result.trajectory, result.report, {"trajectory": None, "plan": result.to_dict()}


def _infeasible(args: argparse.Namespace, robot: ElasticRobot, err: InfeasibleError) -> int:
    report = getattr(err, "report", None)
    print(f"limit-check: infeasible: {one_line(err)}", file=sys.stderr)
    if args.json:
        data = report.to_dict() if report is not None else {
            "feasible": False, "robot": robot.name, "tail": 0.0, "rate": args.rate,
            "margin": args.margin, "joints": list(robot.joint_names), "checks": [], "notes": []}
        data.update(duration=None, trajectory=None, plan=None, error=str(err), exit_status=1,
                    verdict="violated")
        print(json.dumps(data, indent=2))
    return 1


def _inputs(args: argparse.Namespace) -> dict[str, str]:
    """The run's input files known from its arguments (the robot's files follow its loading)."""
    found = {"trajectory file": getattr(args, "trajectory", None) or getattr(args, "source", None),
             "waypoint file": getattr(args, "waypoints", None),
             "waypoint pose file": getattr(args, "waypoint_poses", None)}
    if Path(args.robot).suffix.lower() in (".yaml", ".yml") or Path(args.robot).exists():
        found["robot file"] = args.robot
    return {label: path for label, path in found.items() if path}


def _write(staged: Outputs, what: str, path: str, writer: Callable[[Path], Any]) -> None:
    """``writer(staged file)`` for output ``path``; a failure names ``path`` (bad input)."""
    with _input(f"{what} {path}"):
        staged.write(path, what, writer)


def run(args: argparse.Namespace) -> int:
    """Carry out parsed arguments; returns the exit status (raises InputError on bad input).

    The outputs are one transaction (``planner.io.outputs.Outputs``): validated before any
    work, each written to a staged file beside its target, all renamed into place only once
    every one is complete; a run that fails leaves no output and every existing file as it was."""
    if getattr(args, "handler", None) is not None:  # batch, size: planner.batch.commands
        return args.handler(args)
    with _input("the output paths"):  # all of them, before any work
        staged = Outputs([Output("--export", args.export, (".csv", ".npz")), Output("--plot", args.plot, (".png",)),
                          Output("--html", args.html, (".html", ".htm"))], _inputs(args))
    lib = _library()
    with _input(f"robot {args.robot}"):
        robot = lib.models.load(args.robot)
        if args.payload:
            robot = robot.with_payload(args.payload[0], com=args.payload[1], frame=args.payload_frame)
        elif args.payload_frame is not None:
            raise InputError("--payload-frame needs --payload")
    staged.refuse(file_inputs(robot))
    try:
        trajectory, report, extra = (_check if args.command == "check" else _plan)(args, robot, lib)
    except InputError:  # also a path point outside a joint range (an InfeasibleError too)
        raise
    except InfeasibleError as err:
        return _infeasible(args, robot, err)
    except SearchError as err:  # the tolerance cannot be reached
        raise InputError(one_line(err)) from err
    written = []
    with staged:
        if args.export:  # reuses the report's arrays where it can
            _write(staged, "--export", args.export, lambda path: lib.export_feedforward(
                path, robot, trajectory, rate=args.rate, tail=report.tail, report=report))
            written.append(f"feed-forward written to {args.export} at {args.rate:g} Hz "
                           f"(t = k / {args.rate:g} s)")
        if args.plot:
            _write(staged, "--plot", args.plot, lambda path: lib.plot_report(report, path, robot=robot))
            written.append(f"plot written to {args.plot}")
        if args.html:
            _write(staged, "--html", args.html, lambda path: lib.write_motion_page(path, robot, report))
            written.append(f"motion page written to {args.html}")
        with _input("the outputs"):
            staged.commit()
    report.notes.extend(written)
    status = report.exit_status
    if args.json:
        print(json.dumps({**report.to_dict(), **extra, "error": None, "exit_status": status}, indent=2))
    else:
        print(report.table())
    return status


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point; returns the exit status (0 feasible, 1 violated or not smooth, 2 bad
    input, 3 internal error, 4 undecided)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    wants_json = "--json" in argv

    def failed(message: str, status: int) -> int:
        if wants_json:
            print(json.dumps({"feasible": False, "verdict": None, "exit_status": status,
                              "error": message, "checks": [], "notes": [], "bands": None,
                              "jumps": [], "trajectory": None, "plan": None}, indent=2))
        return status

    try:
        try:
            args = build_parser().parse_args(options.negative_values(argv, VECTOR_OPTIONS))
        except SystemExit as done:  # --help
            return int(done.code or 0)
        with options.termination_raises():
            return run(args)
    except KeyboardInterrupt:
        print("limit-check: interrupted", file=sys.stderr)
        return failed("interrupted", 130)
    except options.Terminated as stop:
        name = signal.Signals(stop.signum).name
        print(f"limit-check: terminated by {name}", file=sys.stderr)
        return failed(f"terminated by {name}", 128 + stop.signum)
    except BrokenPipeError:  # the reader of stdout went away (e.g. `| head`)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except InputError as err:
        print(f"limit-check: error: {one_line(err)}", file=sys.stderr)
        return failed(one_line(err), 2)
    except Exception as err:  # a bug: say so, do not pass it off as bad input
        if os.environ.get("LIMIT_CHECK_DEBUG"):
            raise
        print(f"limit-check: internal error: {type(err).__name__}: {one_line(err)}", file=sys.stderr)
        return failed(f"internal error: {type(err).__name__}: {one_line(err)}", 3)


if __name__ == "__main__":
    sys.exit(main())
