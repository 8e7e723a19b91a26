"""The ``batch`` and ``size`` subcommands of limit-check: their parsers (plugged into
``planner.cli.build_parser``) and implementations (``args.handler``), with their output files.

Building the parsers is light (limit-check --help stays fast): the robot spec, the check
(Drake), the executors (Dask) and the sizing are loaded in one place, :func:`_engine`, when a
command runs. Bad input raises ``InputError``; limit-check prints it as one line, exit 2.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Iterable, Iterator, Sequence

from .. import _commandline as options
from .._validate import InputError
from .catalogue import OBJECTIVES, Catalogue

__all__ = ["BATCH_HELP", "SIZE_HELP", "add_batch_parser", "add_engine_options", "add_size_parser",
           "batch_command", "executor_from_args", "exit_status", "size_command"]

BATCH_HELP = """\
Check many trajectory files (CSV, NPZ or ROS 2 bags, as for `limit-check check`; a
directory stands for every entry that looks like one -- *.csv, *.npz, *.db3, *.mcap, bag
folders -- sorted) against the limits of one robot, each on its own:
one summary row per file, in input order, printed as the results arrive, with a progress
line on stderr. The checks run on a local Dask cluster of --workers processes on this
machine (default and at most: one per CPU; --workers 0 checks in this process), or on the Dask
cluster whose scheduler --scheduler names (its workers need this package installed and
the robot and trajectory files at the same paths).

Rows: file, verdict (feasible | violated | undecided | error), binding (the worst check,
e.g. "a2 motor torque"), headroom_percent (its headroom to the nominal limit), duration
[s], error (the message `limit-check check` gives for the file; "internal error: ..." for
a bug). A bad file gives an error row and never stops the others. --csv OUT writes these
columns, --json OUT a JSON array of objects with these keys (OUT "-" is stdout, instead of
the table); both files appear complete at the end, or neither. An output that is one of
the inputs (a trajectory file, the robot YAML or its URDF, also through links) or the other
output is refused before any work.

exit status (as `limit-check check` gives each file's verdict, the worst of them): 0 every
file feasible, 1 some violated (or not smooth: a jump), 4 some undecided (none violated),
2 some error row, or bad input (an option or the robot: one line "limit-check: error: ..."),
3 an internal error of the command itself; 130 Ctrl-C, 143 SIGTERM, 129 SIGHUP: no output
file is written and the local cluster is closed. --smooth checks every file smoothed exactly
(as `limit-check check --smooth`).

examples:
  limit-check batch programs/*.csv --robot lbr2
  limit-check batch library/ --robot my_arm/robot.yaml --workers 8 --csv rows.csv
  limit-check batch a.npz b.npz --robot lbr2 --scheduler tcp://scheduler.example:8786 --json -
"""


SIZE_HELP = """\
Choose, per joint of the catalogue, the cheapest (--objective cost, the default) or lightest
(--objective mass) drive for which every motion keeps that joint's motor torque and
velocity, spring torque and deflection limits, then check the choices together (rotors
couple: a joint that fails there moves on to its next candidate). The joints the catalogue
does not name keep the robot YAML's drives. Drive masses enter the objective only.
The checks run on the same engines as `limit-check batch` (--workers, --scheduler).

Catalogue YAML: optional `drives:` (a list of candidates shared by joints), `joints:` (joint
name -> a list of candidates: names from `drives` or mappings). A candidate: name,
reduction, rotor_inertia [kg m^2], max_motor_torque [Nm], max_motor_velocity [rad/s],
stiffness [Nm/rad]; optional max_joint_torque [Nm], max_deflection [rad] (replace the
YAML's; kept when not given), stiffness_cubic [Nm/rad^3] (default 0: the candidate's spring
replaces the YAML's), motor_friction {viscous, coulomb, stribeck_velocity} (replaces the YAML's;
kept when not given), mass [kg], cost, source (text).

exit status: 0 a feasible choice, verified together; 1 no feasible choice; 2 bad input (an
option, the robot, the catalogue, or a motion that cannot be checked), 3 internal error;
130 Ctrl-C, 143 SIGTERM, 129 SIGHUP (nothing written).

examples:
  limit-check size --robot lbr2 --motions cycle/*.csv --catalogue examples/lbr2_drives_catalogue.yaml
  limit-check size --robot arm.yaml --motions a.npz b.npz --catalogue drives.yaml --objective mass \\
      --output arm_sized.yaml --json result.json --workers 4
"""


_workers = options.ranged(0, math.inf, True, "a non-negative integer", options.integer)
_seconds = options.ranged(0.0, math.inf, False, "a positive number of seconds")


def add_engine_options(parser: argparse.ArgumentParser) -> None:
    """--robot, --margin, --rate, --workers | --scheduler, --timeout, --quiet (batch and size)."""
    options.add_common(parser, "check grid rate in {range} (default 1000; never below 1000 for the check)")
    engine = parser.add_mutually_exclusive_group()
    options.add(engine, "--workers", "worker processes of the local Dask cluster, at most one per CPU "
                "this process may use (the default); 0 checks in this process", "--workers 4",
                type=_workers, default=None, metavar="N")
    options.add(engine, "--scheduler", "use the Dask cluster of this scheduler instead",
                "tcp://host:8786", metavar="ADDRESS")
    options.add(parser, "--timeout", "seconds each step of reaching the --scheduler may take: the "
                "connection, its answer that it is a Dask scheduler, its first worker (default 10)",
                "--timeout 30", type=_seconds, default=10.0, metavar="S")
    parser.add_argument("--quiet", action="store_true", help="no progress line on stderr")


def add_batch_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``batch`` to limit-check's subparsers; ``args.handler`` is :func:`batch_command`."""
    parser = subparsers.add_parser("batch", help="check many trajectory files (on a Dask cluster)",
                                   description=BATCH_HELP,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("files", nargs="+", metavar="FILE",
                        help="trajectory files (.csv, .npz, ROS 2 bags) or directories")
    add_engine_options(parser)
    options.add(parser, "--topic", "the sensor_msgs/JointState topic of ROS 2 bags (default "
                "/joint_states)", "--topic /robot/joint_states", default=None, metavar="TOPIC")
    parser.add_argument("--smooth", action="store_true",
                        help="check every file smoothed exactly to the robot's required order + 1 "
                             "(as check --smooth), e.g. batch logs/ --robot lbr2 --smooth")
    options.add(parser, "--csv", "write the rows as CSV to OUT ('-': stdout)", "--csv rows.csv", metavar="OUT")
    options.add(parser, "--json", "write the rows as a JSON array to OUT ('-': stdout)", "--json rows.json",
                metavar="OUT")
    parser.set_defaults(handler=batch_command)
    return parser


def add_size_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``size`` to limit-check's subparsers; ``args.handler`` is :func:`size_command`."""
    parser = subparsers.add_parser("size", help="size the drives for a duty cycle (on a Dask cluster)",
                                   description=SIZE_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_engine_options(parser)
    options.add(parser, "--motions", "trajectory files (.csv, .npz) or directories: the duty cycle",
                "--motions cycle/*.csv", nargs="+", required=True, metavar="FILE")
    options.add(parser, "--catalogue", "candidate drives per joint",
                "--catalogue examples/lbr2_drives_catalogue.yaml", required=True, metavar="YAML")
    options.add(parser, "--objective", "minimise cost (default; falls back to mass where costs are "
                "missing) or mass", "--objective mass", choices=OBJECTIVES, default="cost")
    options.add(parser, "--output", "write the robot YAML with the chosen drives (description path "
                "absolute)", "--output lbr2_sized.yaml", metavar="ROBOT.yaml")
    options.add(parser, "--json", "write the result as JSON to OUT ('-': stdout, instead of the table)",
                "--json sizing.json", metavar="OUT")
    parser.set_defaults(handler=size_command)
    return parser


def _engine() -> SimpleNamespace:
    """What the commands run on: the one place where they load the robot spec (models, the
    dynamics), the check, the executors (Dask on first use), the output and the sizing, so
    that building limit-check's parser does not wait for them."""
    from ..io.outputs import Output, Outputs, file_inputs, is_staging
    from .executors import connect, in_order, local_cluster, run_tasks, tasks
    from .output import CsvRows, JsonRows, Progress, TableRows
    from .sizing import size_drives
    from .spec import RobotSpec, load_checked, require_motion_files

    return SimpleNamespace(connect=connect, in_order=in_order, local_cluster=local_cluster,
                           run_tasks=run_tasks, tasks=tasks, CsvRows=CsvRows, JsonRows=JsonRows,
                           Progress=Progress, TableRows=TableRows, size_drives=size_drives,
                           RobotSpec=RobotSpec, load_checked=load_checked,
                           require_motion_files=require_motion_files, Output=Output,
                           Outputs=Outputs, file_inputs=file_inputs, is_staging=is_staging)


#: what a directory entry must end in to be taken for an input (trajectory files, ROS 2 bags)
INPUT_SUFFIXES = (".csv", ".npz", ".db3", ".mcap")


def _expand(engine: SimpleNamespace, files: Sequence[str]) -> list[str]:
    """The files; a directory stands for every entry of it that looks like an input, sorted: a
    name ending in .csv, .npz, .db3 or .mcap (whatever it is: a FIFO, a device or a dangling
    link gets its error row) or a ROS 2 bag folder; the staging files of an unfinished write
    are not inputs."""
    out = []
    for f in files:
        p = Path(f)
        if p.is_dir() and not (p / "metadata.yaml").is_file():  # a bag folder is one file
            found = sorted(str(c) for c in p.iterdir() if not engine.is_staging(c.name) and (
                c.suffix.lower() in INPUT_SUFFIXES or (c.is_dir() and (c / "metadata.yaml").is_file())))
            if not found:
                raise InputError(f"directory {f} has no trajectory files ({', '.join(INPUT_SUFFIXES)}) "
                                 f"or ROS 2 bags")
            out.extend(found)
        else:
            out.append(f)
    return out


def _robot(engine: SimpleNamespace, text: str) -> tuple[Any, Any]:
    """The spec of --robot and its robot, loaded once here so that a bad robot is one error,
    not N rows (and its files are known before any output is written)."""
    spec = engine.RobotSpec.of(text)
    return spec, engine.load_checked(spec, f"robot {text}")


@contextlib.contextmanager
def _writing() -> Iterator[None]:
    """An output file that cannot be written is bad input (its message names it)."""
    try:
        yield
    except OSError as err:
        raise InputError(str(err)) from None


@contextlib.contextmanager
def executor_from_args(args: argparse.Namespace, engine: SimpleNamespace | None = None) -> Iterator[Any]:
    """--scheduler ADDRESS -> Client; --workers 0 -> None (this process); --workers N (default
    the CPUs this process may use) -> a LocalCluster of N processes."""
    engine = engine or _engine()
    if getattr(args, "scheduler", None) is not None:
        with engine.connect(args.scheduler, getattr(args, "timeout", 10.0)) as client:
            yield client
    elif args.workers == 0:
        yield None
    else:
        with engine.local_cluster(args.workers) as client:
            yield client


def _patience(args: argparse.Namespace) -> dict[str, float]:
    """On a --scheduler, checks wait at most --timeout for a worker when the cluster has none
    (planner.batch.executors.run_tasks); a local cluster's nannies restart their workers."""
    return {"patience": args.timeout} if getattr(args, "scheduler", None) is not None else {}


def exit_status(rows: Iterable[Any]) -> int:
    """2 some error row, else the exit status ``limit-check check`` gives the worst verdict
    (planner.limits.report.VERDICTS): 1 some violated, 4 some undecided, 0 every one feasible."""
    from ..limits.report import VERDICTS, worst_verdict  # the one verdict table (loaded once rows exist)

    verdicts = {r.verdict for r in rows}
    if "error" in verdicts:
        return 2
    return VERDICTS[worst_verdict(verdicts)]


def batch_command(args: argparse.Namespace) -> int:
    """``limit-check batch``: returns the exit status (see BATCH_HELP)."""
    engine = _engine()
    files = _expand(engine, args.files)
    outputs = engine.Outputs([engine.Output("--csv", args.csv, stdout=True),
                              engine.Output("--json", args.json, stdout=True)],
                             [("trajectory file", f) for f in files])
    spec, robot = _robot(engine, args.robot)
    outputs.refuse(engine.file_inputs(robot))
    rows = []
    with executor_from_args(args, engine) as executor, outputs:
        with _writing():
            sinks = [sink(outputs.text(path, option)) for option, path, sink in (
                ("--csv", args.csv, engine.CsvRows), ("--json", args.json, engine.JsonRows)) if path]
        if "-" not in (args.csv, args.json):
            sinks.append(engine.TableRows(sys.stdout, files))
        progress = engine.Progress(len(files), "batch", quiet=args.quiet)
        progress.restart()
        arrived = ((i, o.row) for i, o in engine.run_tasks(
            executor, engine.tasks(spec, files, executor, args.margin, args.rate, topic=args.topic,
                                   smooth=args.smooth), **_patience(args)))
        for _, row in engine.in_order(_counted(arrived, progress)):
            progress.clear()
            for sink in sinks:
                sink.row(row)
            rows.append(row)
            progress.update()
        with _writing():
            for sink in sinks:
                sink.close()
            outputs.commit()  # the files appear when everything is written
    progress.finish()
    return exit_status(rows)


def _counted(results: Iterable[tuple[int, Any]], progress: Any) -> Iterator[tuple[int, Any]]:
    for i, row in results:
        progress.update(row.verdict)
        yield i, row


def _stderr_line(text: str) -> None:
    print(f"limit-check size: {text}", file=sys.stderr, flush=True)


def size_command(args: argparse.Namespace) -> int:
    """``limit-check size``: returns the exit status (see SIZE_HELP)."""
    engine = _engine()
    motions = _expand(engine, args.motions)
    outputs = engine.Outputs([engine.Output("--json", args.json, stdout=True),
                              engine.Output("--output", args.output, (".yaml", ".yml"))],
                             [("trajectory file", f) for f in motions] + [("catalogue file", args.catalogue)])
    spec, robot = _robot(engine, args.robot)
    outputs.refuse(engine.file_inputs(robot))
    catalogue = Catalogue.from_file(args.catalogue)
    engine.require_motion_files(motions)  # a motion that cannot be read: before any cluster starts
    with executor_from_args(args, engine) as executor:
        if not args.quiet:
            print(f"limit-check size: {len(motions)} motion(s), {sum(len(c) for c in catalogue.joints.values())} "
                  f"candidate(s) for {len(catalogue.joints)} joint(s)", file=sys.stderr)
        result = engine.size_drives(spec, motions, catalogue, executor, objective=args.objective,
                                    margin=args.margin, rate=args.rate, **_patience(args),
                                    progress=None if args.quiet else _stderr_line)
    with outputs, _writing():  # the files appear when everything is written
        if args.json != "-":
            print(result.table())
        if args.json:
            outputs.text(args.json, "--json").write(json.dumps(result.to_dict(), indent=2) + "\n")
        if args.output:
            outputs.text(args.output, "--output").write(result.spec.yaml_text(
                f"{result.spec.name} with the drives chosen by limit-check size "
                f"({'feasible' if result.feasible else 'INFEASIBLE'})"))
        outputs.commit()
    return 0 if result.feasible else 1
