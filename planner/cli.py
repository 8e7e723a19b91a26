"""``limit-check``: check a trajectory file, or plan the fastest feasible motion, against
the motor limits of an elastic-joint robot."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any, Sequence

import numpy as np

EPILOG = """\
exit status: 0 every limit holds, 1 a limit is violated (or no motion is feasible),
2 bad input (message on stderr: "limit-check: error: ...").

--json prints one object (stable schema):
  {"feasible": bool, "robot": str, "duration": float [s] (null if no plan exists),
   "tail": float [s], "rate": float [Hz], "margin": float (fraction),
   "joints": [str, ...],
   "checks": [{"joint": str, "quantity": "motor_torque" | "motor_velocity" |
               "spring_torque" | "deflection" | "position", "unit": str,
               "peak": float (signed value at the largest utilisation),
               "time": float [s], "limit": float (nominal), "margin_percent": float
               (headroom to the nominal limit, 100 (1 - |peak|/limit)),
               "violations": [[t0, t1], ...] [s], "rigid_peak": float}, ...],
   "notes": [str, ...],
   "trajectory": {"file": str, "samples": int, "interpolation": str} | null,
   "plan": {"method": str, "duration": float, "evaluations": int,
            "parameters": {...}, "history": [{"duration", "utilization",
            "feasible", "worst"}, ...]} | null,
   "error": str | null}
--export writes the feed-forward sampled at --rate: NPZ arrays t (T,), q, q_dot, q_ddot,
theta, theta_dot, tau, u (T, N) and joint_names; CSV columns t, q_<joint>...,
q_dot_<joint>..., q_ddot_<joint>..., theta_<joint>..., theta_dot_<joint>...,
tau_<joint>..., u_<joint>...  (rad, rad/s, rad/s^2, motor rad, rad/s, Nm, Nm).
"""

CHECK_HELP = """\
Trajectory files:
  CSV  header row, then one row per sample: t [s], one column per joint named <joint> or
       q_<joint> [rad]; optional derivative columns q_dot_<joint>, q_ddot_<joint>,
       q_d3_<joint>, ... ; other columns are ignored (an --export file checks as it is).
  NPZ  t (T,), q (T, N), optionally qd (T, K+1, N) with qd[:, k] the k-th derivative.
Samples that carry every derivative the robot needs are joined by Hermite polynomials
matching them; otherwise q is interpolated by an exact odd-degree spline of degree above
the robot's required derivative order (the output says so). Too few samples, samples so
coarse that the spline rings, or non-increasing t are refused.

example:
  limit-check check motion.csv --robot lbr2 --margin 0.1 --plot motion.png
"""

PLAN_HELP = """\
Joint vectors are comma-separated radians, e.g. --goal 2,2,2,2,2,2,2 (write
--goal=-1,0.5 when the first value is negative). The search brackets and refines the
family's time scale until the feasible duration is within --tolerance of the shortest.
  filtered_step  the step through a critically damped filter of --order; its duration
  ruckig         Ruckig (jerk-limited, smoothed); link-side velocity/acceleration/jerk
                 bounds from the drivetrain, all stretched by one time factor
  toppra         TOPP-RA through --waypoints; velocity/acceleration bounds as above

examples:
  limit-check plan --robot lbr2 --goal 2,2,2,2,2,2,2
  limit-check plan --robot lbr2 --goal 1,1,0,1,0,0,0 --method ruckig --margin 0.1 --json
  limit-check plan --robot arm3 --method toppra --waypoints path.csv --export ff.npz
"""


class UsageError(ValueError):
    """Bad command-line input."""


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--robot", required=True, metavar="NAME|YAML",
                        help="a bundled model (lbr2, planar2, arm3, ...) or a robot YAML file")
    parser.add_argument("--margin", type=float, default=0.0, metavar="FRACTION",
                        help="safety margin: 0.1 allows 90 %% of every motor/spring limit (default 0)")
    parser.add_argument("--rate", type=float, default=1000.0, metavar="HZ",
                        help="sampling rate of the check grid and of --export (default 1000)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table (schema below)")
    parser.add_argument("--export", metavar="OUT.csv|OUT.npz",
                        help="write the feed-forward (q, derivatives, motor angle/velocity/torque, spring torque)")
    parser.add_argument("--plot", metavar="OUT.png",
                        help="plot motor torques and velocities, elastic beside rigid, with the limits")


def build_parser() -> argparse.ArgumentParser:
    formatter = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(
        prog="limit-check", formatter_class=formatter, epilog=EPILOG,
        description="Check motions of elastic-joint robots against motor torque and velocity, "
                    "spring torque, deflection and joint limits with the elastic inverse "
                    "dynamics, or plan the fastest motion that keeps them.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="{check,plan}")
    check = sub.add_parser("check", help="check a trajectory file (CSV or NPZ)",
                           formatter_class=formatter, description=CHECK_HELP, epilog=EPILOG)
    check.add_argument("trajectory", metavar="TRAJ", help="trajectory file, .csv or .npz")
    _common(check)
    plan = sub.add_parser("plan", help="plan the fastest feasible motion and check it",
                          formatter_class=formatter, description=PLAN_HELP, epilog=EPILOG)
    _common(plan)
    plan.add_argument("--goal", metavar="Q1,Q2,...", help="goal joint positions [rad]; "
                      "optional with --waypoints (then the last waypoint is the goal)")
    plan.add_argument("--start", metavar="Q1,Q2,...", help="start joint positions [rad] (default zeros)")
    plan.add_argument("--method", choices=("filtered_step", "ruckig", "toppra"),
                      default="filtered_step", help="trajectory family (default filtered_step)")
    plan.add_argument("--waypoints", metavar="FILE",
                      help="CSV (one joint vector per row, optional header) or NPY (M, N) of "
                           "intermediate positions [rad]; needs --method toppra")
    plan.add_argument("--order", type=int, default=16, help="filter order of filtered_step (default 16)")
    plan.add_argument("--tolerance", type=float, default=0.01, metavar="FRACTION",
                      help="relative accuracy of the shortest duration (default 0.01)")
    plan.add_argument("--max-duration", type=float, default=120.0, metavar="S",
                      help="give up beyond this duration [s] (default 120)")
    plan.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    return parser


def load_robot(spec: str) -> Any:
    """A bundled model by name, or a robot YAML file by path."""
    import dynamics
    import models

    if spec in models.names():
        return models.load(spec)
    path = Path(spec)
    if path.suffix.lower() in (".yaml", ".yml") or path.exists():
        return dynamics.ElasticRobot.from_file(path)
    raise UsageError(f"unknown robot '{spec}': neither a bundled model "
                     f"({', '.join(models.names())}) nor a YAML file")


def parse_vector(option: str, text: str, robot: Any) -> np.ndarray:
    """Comma-separated joint values [rad], one per joint of the robot."""
    try:
        values = np.array([float(v) for v in text.split(",")], dtype=float)
    except ValueError:
        raise UsageError(f"{option} must be comma-separated numbers, got '{text}'") from None
    if values.size != robot.num_joints:
        raise UsageError(f"{option} has {values.size} values; robot {robot.name} has "
                         f"{robot.num_joints} joints ({', '.join(robot.joint_names)})")
    if not np.all(np.isfinite(values)):
        raise UsageError(f"{option} must be finite numbers, got '{text}'")
    return values


def _check(args: argparse.Namespace, robot: Any) -> tuple[Any, Any, dict]:
    from .io import load_trajectory
    from .limits import check_limits

    trajectory = load_trajectory(args.trajectory, robot)
    report = check_limits(robot, trajectory, margin=args.margin, rate=args.rate)
    shift = f", times relative to its first sample t = {trajectory.start_time:g} s" if trajectory.start_time else ""
    report.notes.append(f"trajectory {args.trajectory}: {len(trajectory.times)} samples over "
                        f"{trajectory.duration:g} s{shift}; {trajectory.method}")
    extra = {"trajectory": {"file": str(args.trajectory), "samples": len(trajectory.times),
                            "interpolation": trajectory.method}, "plan": None}
    return trajectory, report, extra


def _plan(args: argparse.Namespace, robot: Any) -> tuple[Any, Any, dict]:
    from .io import read_joint_vectors
    from .search import plan

    goal = parse_vector("--goal", args.goal, robot) if args.goal else None
    start = parse_vector("--start", args.start, robot) if args.start else None
    waypoints = read_joint_vectors(args.waypoints, robot.num_joints) if args.waypoints else None
    if goal is None and waypoints is None:
        raise UsageError("plan needs --goal (or --waypoints)")
    result = plan(robot, goal, start, method=args.method, waypoints=waypoints, margin=args.margin,
                  order=args.order, rate=args.rate, tolerance=args.tolerance,
                  max_duration=args.max_duration, progress=not args.quiet)
    result.report.notes.append(
        f"plan: {result.method}, shortest feasible duration {result.duration:.4f} s "
        f"(to {100 * args.tolerance:g} %), {result.evaluations} inverse-dynamics evaluations")
    return result.trajectory, result.report, {"trajectory": None, "plan": result.to_dict()}


def _infeasible(args: argparse.Namespace, robot: Any, err: Exception) -> int:
    report = getattr(err, "report", None)
    print(f"limit-check: infeasible: {err}", file=sys.stderr)
    if args.json:
        data = report.to_dict() if report is not None else {
            "feasible": False, "robot": robot.name, "tail": 0.0, "rate": args.rate,
            "margin": args.margin, "joints": list(robot.joint_names), "checks": [], "notes": []}
        data.update(duration=None, trajectory=None, plan=None, error=str(err))
        print(json.dumps(data, indent=2))
    return 1


def run(args: argparse.Namespace) -> int:
    from .io import export_feedforward
    from .search import InfeasibleError

    if not 0.0 <= args.margin < 1.0:
        raise UsageError(f"--margin must be a fraction in [0, 1), got {args.margin:g}")
    if not (np.isfinite(args.rate) and args.rate > 0):
        raise UsageError(f"--rate must be positive, got {args.rate:g}")
    for option, name, suffixes in (("--export", args.export, (".csv", ".npz")), ("--plot", args.plot, (".png",))):
        if name and Path(name).suffix.lower() not in suffixes:
            raise UsageError(f"{option} file '{name}' must end in {' or '.join(suffixes)}")
    robot = load_robot(args.robot)
    try:
        trajectory, report, extra = (_check if args.command == "check" else _plan)(args, robot)
    except InfeasibleError as err:
        return _infeasible(args, robot, err)
    if args.export:
        export_feedforward(args.export, robot, trajectory, rate=args.rate, tail=report.tail)
        report.notes.append(f"feed-forward written to {args.export} at {args.rate:g} Hz")
    if args.plot:
        from .plotting import plot_report

        plot_report(report, args.plot)
        report.notes.append(f"plot written to {args.plot}")
    if args.json:
        print(json.dumps({**report.to_dict(), **extra, "error": None}, indent=2))
    else:
        print(report.table())
    return 0 if report.feasible else 1


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return run(args)
    except KeyboardInterrupt:
        print("limit-check: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader of stdout went away (e.g. `| head`)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except Exception as err:  # bad input of any kind: one line, no traceback
        if os.environ.get("LIMIT_CHECK_DEBUG"):
            raise
        known = isinstance(err, (ValueError, OSError, KeyError, IndexError))
        message = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        if isinstance(err, KeyError):
            message = f"missing {message}"
        if not known:
            message = f"{type(err).__name__}: {message}"
        print(f"limit-check: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
