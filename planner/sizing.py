"""Drive sizing: per joint, the cheapest (or lightest) catalogue drive that keeps every motion
of a duty cycle feasible, verified together at the end; on the executors of planner.batch.

Python::

    result = planner.sizing.size_drives("lbr2", ["cycle1.csv", step], "drives.yaml",
                                        executor=None, objective="cost")
    result.feasible, result.choices["a2"].candidate.name, result.choices["a2"].margins
    print(result.table())

Command line::

    limit-check size --robot lbr2 --motions cycle/*.csv --catalogue drives.yaml [--objective mass]

Catalogue (YAML; see the README)::

    drives:                        # optional: candidates shared by several joints
      - name: CSG-25-160 + 70 mm motor
        reduction: 160             # N
        rotor_inertia: 1.2e-4      # [kg m^2] motor rotor + wave generator
        max_motor_torque: 1.8      # [Nm] at the motor shaft
        max_motor_velocity: 750    # [rad/s]
        stiffness: 1.4e+4          # [Nm/rad] joint (gear + torque sensor)
        max_joint_torque: 229      # optional [Nm]: replaces the YAML's, kept when not given
        max_deflection: 0.02       # optional [rad]: as above
        mass: 1.9                  # optional [kg]: the objective (and totals) only
        cost: 2400                 # optional: the objective
        source: "..."              # optional text: where the figures come from
    joints:                        # the joints to size; the others keep their YAML drive
      a1: [CSG-25-160 + 70 mm motor, {name: custom, reduction: 100, ...}]

Algorithm (:func:`size_drives`):

1. baseline: every motion is checked on the robot as its YAML has it (a motion that cannot be
   read is an error: sizing stops before any candidate is tried);
2. per joint, candidates from the cheapest up (``objective`` cost, falling back to mass where a
   candidate lacks a cost; ties: the other, then catalogue order), the other joints at their
   YAML drives; a candidate is taken when every motion keeps *that joint's* drive limits
   (motor torque and velocity, spring torque, deflection). The joints are tried in rounds:
   round k checks the k-th candidate of every joint still without one, all motions at once;
3. the choices together: rotors couple (the rotor of joint j spins on link j-1 and its
   inertia enters the torques of the joints further in), so the combination is checked on
   every motion; each sized joint whose drive limits fail there moves on to its next
   candidate, and the combination is checked again -- at most ``max_rounds`` times (default:
   the number of candidates, so every move is to a new, dearer candidate). No cheaper
   candidate is re-tried after a move: the result is feasible and verified, but after a
   move it is not guaranteed to be the cheapest feasible combination.

Drive masses are the objective only: the robot's link masses and inertias (which include
rotors and gears in the URDF) are not changed. Joint ranges ("position" checks) do not
depend on the drives: a motion that leaves one makes the sizing infeasible.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

import yaml

from . import batch
from .batch import DRIVE_QUANTITIES, RobotSpec, Row

__all__ = ["Candidate", "Catalogue", "JointChoice", "SizingResult", "size_drives",
           "size_command", "add_size_parser"]

_DRIVE_KEYS = ("reduction", "rotor_inertia", "max_motor_torque", "max_motor_velocity", "stiffness")
_OPTIONAL_LIMITS = ("max_joint_torque", "max_deflection")
_CANDIDATE_KEYS = ("name",) + _DRIVE_KEYS + _OPTIONAL_LIMITS + ("mass", "cost", "source")
_TOP_LEVEL = ("drives", "joints", "sources", "notes")
OBJECTIVES = ("cost", "mass")


def _fail(message: str) -> Exception:
    import planner

    return planner.InputError(message)


@dataclass(frozen=True)
class Candidate:
    """One drive: the robot-YAML keys it sets, plus mass [kg] and cost where given."""

    name: str
    reduction: float
    rotor_inertia: float
    max_motor_torque: float
    max_motor_velocity: float
    stiffness: float
    max_joint_torque: float | None = None
    max_deflection: float | None = None
    mass: float | None = None
    cost: float | None = None
    source: str = ""

    def drive(self) -> dict[str, float]:
        """The joint-entry keys of the robot YAML this candidate replaces."""
        out = {k: getattr(self, k) for k in _DRIVE_KEYS}
        out.update({k: getattr(self, k) for k in _OPTIONAL_LIMITS if getattr(self, k) is not None})
        return out

    @classmethod
    def parse(cls, where: str, entry: Any) -> "Candidate":
        if not isinstance(entry, dict):
            raise _fail(f"{where}: a candidate must be a mapping with keys {', '.join(_CANDIDATE_KEYS)}")
        unknown = sorted(set(entry) - set(_CANDIDATE_KEYS))
        if unknown:
            raise _fail(f"{where}: unknown key(s) {unknown}; expected {', '.join(_CANDIDATE_KEYS)}")
        missing = [k for k in ("name",) + _DRIVE_KEYS if k not in entry]
        if missing:
            raise _fail(f"{where}: missing {', '.join(missing)}")
        if not isinstance(entry["name"], str) or not entry["name"].strip():
            raise _fail(f"{where}: 'name' must be a non-empty string")
        where = f"{where} '{entry['name']}'"
        values: dict[str, Any] = {"name": entry["name"], "source": str(entry.get("source", ""))}
        for key in _DRIVE_KEYS + _OPTIONAL_LIMITS + ("mass", "cost"):
            if key in entry:
                values[key] = _positive(where, key, entry[key], allow_zero=key == "cost")
        return cls(**values)


def _positive(where: str, key: str, value: Any, allow_zero: bool = False) -> float:
    try:
        x = float(value) if not isinstance(value, bool) else math.nan
    except (TypeError, ValueError):
        x = math.nan
    if not math.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
        raise _fail(f"{where}: '{key}' must be a {'non-negative' if allow_zero else 'positive'} "
                    f"number, got {value!r}")
    return x


@dataclass(frozen=True)
class Catalogue:
    """Candidates per joint, in catalogue order."""

    joints: dict[str, tuple[Candidate, ...]]
    path: str = ""

    @classmethod
    def from_file(cls, path: str | Path) -> "Catalogue":
        path = Path(path)
        if not path.is_file():
            raise _fail(f"catalogue file '{path}' not found")
        try:
            data = yaml.safe_load(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError) as err:
            raise _fail(f"catalogue file '{path}' cannot be read: {err}") from None
        except yaml.YAMLError as err:
            raise _fail(f"{path}: not valid YAML: {str(err).splitlines()[0]}") from None
        return cls.from_data(data, str(path))

    @classmethod
    def from_data(cls, data: Any, path: str = "catalogue") -> "Catalogue":
        if not isinstance(data, dict) or not isinstance(data.get("joints"), dict) or not data["joints"]:
            raise _fail(f"{path}: expected a mapping with 'joints' (joint name -> list of candidates) "
                        f"and optionally 'drives' (shared candidates)")
        unknown = sorted(set(data) - set(_TOP_LEVEL))
        if unknown:
            raise _fail(f"{path}: unknown key(s) {unknown}; expected {', '.join(_TOP_LEVEL)}")
        shared: dict[str, Candidate] = {}
        drives = data.get("drives") or []
        if not isinstance(drives, list):
            raise _fail(f"{path}: 'drives' must be a list of candidates")
        for i, entry in enumerate(drives):
            c = Candidate.parse(f"{path}: drives[{i}]", entry)
            if c.name in shared:
                raise _fail(f"{path}: drive '{c.name}' is listed twice in 'drives'")
            shared[c.name] = c
        joints: dict[str, tuple[Candidate, ...]] = {}
        for joint, entries in data["joints"].items():
            where = f"{path}: joint {joint}"
            if not isinstance(entries, list) or not entries:
                raise _fail(f"{where}: expected a non-empty list of drive names or candidates")
            cands = []
            for i, entry in enumerate(entries):
                if isinstance(entry, str):
                    if entry not in shared:
                        raise _fail(f"{where}: '{entry}' is not in 'drives'"
                                    + (f" (drives: {', '.join(shared)})" if shared else " (there is no 'drives' list)"))
                    cands.append(shared[entry])
                else:
                    cands.append(Candidate.parse(f"{where}[{i}]", entry))
            names = [c.name for c in cands]
            if len(set(names)) != len(names):
                raise _fail(f"{where}: a candidate is listed twice ({', '.join(names)})")
            joints[str(joint)] = tuple(cands)
        return cls(joints, path)

    def ordered(self, joint: str, objective: str) -> tuple[list[Candidate], str]:
        """The joint's candidates, cheapest first, and how they were ordered."""
        cands = list(self.joints[joint])
        other = "mass" if objective == "cost" else "cost"
        for key, second in ((objective, other), (other, objective)):
            if all(getattr(c, key) is not None for c in cands):
                rank = {c.name: i for i, c in enumerate(cands)}
                cands.sort(key=lambda c: (getattr(c, key), getattr(c, second) if getattr(c, second) is not None
                                          else math.inf, rank[c.name]))
                return cands, key
        return cands, "catalogue order"


@dataclass
class Trial:
    """One candidate of one joint on every motion: ``passed`` (that joint's drive limits), the
    smallest headroom per quantity over the motions, and the worst (motion, check, headroom)."""

    candidate: Candidate
    passed: bool
    margins: dict[str, float]
    worst: str
    stage: str  # "alone" (others at their YAML drives) or "combined"


@dataclass
class JointChoice:
    joint: str
    candidate: Candidate | None  # None: not sized (YAML drive kept) or no candidate works
    sized: bool
    ordered_by: str
    margins: dict[str, float] = field(default_factory=dict)  # final verification
    trials: list[Trial] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        c = self.candidate
        return {"joint": self.joint, "sized": self.sized, "ordered_by": self.ordered_by,
                "candidate": None if c is None else c.name,
                "cost": None if c is None else c.cost, "mass": None if c is None else c.mass,
                "drive": None if c is None else c.drive(), "margins": self.margins,
                "trials": [{"candidate": t.candidate.name, "stage": t.stage, "passed": t.passed,
                            "margins": t.margins, "worst": t.worst} for t in self.trials]}


@dataclass
class SizingResult:
    """``feasible``: every motion keeps every limit with the chosen drives (the final combined
    check, ``rows``). ``choices`` per joint (catalogue joints sized, the others at their YAML
    drives), ``spec`` the robot with the chosen drives (``spec.write_yaml(path)``)."""

    robot: str
    objective: str
    motions: list[str]
    feasible: bool
    choices: dict[str, JointChoice]
    spec: RobotSpec
    rows: list[Row]
    baseline: list[Row]
    rounds: int
    checks: int
    notes: list[str] = field(default_factory=list)

    @property
    def total_cost(self) -> float | None:
        values = [c.candidate.cost for c in self.choices.values() if c.sized and c.candidate]
        return sum(values) if values and None not in values else None

    @property
    def total_mass(self) -> float | None:
        values = [c.candidate.mass for c in self.choices.values() if c.sized and c.candidate]
        return sum(values) if values and None not in values else None

    def to_dict(self) -> dict[str, Any]:
        return {"robot": self.robot, "objective": self.objective, "feasible": self.feasible,
                "motions": self.motions, "total_cost": self.total_cost, "total_mass": self.total_mass,
                "rounds": self.rounds, "checks": self.checks,
                "joints": [c.to_dict() for c in self.choices.values()],
                "verification": [r.to_dict() for r in self.rows],
                "baseline": [r.to_dict() for r in self.baseline], "notes": self.notes}

    def table(self) -> str:
        quantities = [q for q in DRIVE_QUANTITIES if any(q in c.margins for c in self.choices.values())]
        head = ["joint", "drive", "cost", "mass [kg]"] + [f"{batch._LABELS[q]} headroom" for q in quantities] + ["tried"]
        rows = [head]
        for c in self.choices.values():
            cand = c.candidate
            name = cand.name if cand else ("(YAML drive)" if not c.sized else "NONE FEASIBLE")
            tried = "; ".join(f"{t.candidate.name} " + ("ok" if t.passed else f"x ({_reason(t.worst)}"
                                                               + (", together)" if t.stage == "combined" else ")"))
                              for t in c.trials) or "-"
            rows.append([c.joint, name, _num(cand.cost if cand else None), _num(cand.mass if cand else None)]
                        + [f"{c.margins[q]:.1f} %" if q in c.margins else "-" for q in quantities] + [tried])
        widths = [max(len(r[k]) for r in rows) for k in range(len(head))]
        lines = ["  ".join(s.ljust(w) for s, w in zip(r, widths)).rstrip() for r in rows]
        lines.insert(1, "  ".join("-" * w for w in widths))
        bad = [r for r in self.rows if r.verdict != "feasible"]
        none = [c.joint for c in self.choices.values() if c.sized and c.candidate is None]
        if self.feasible:
            verdict = "FEASIBLE: every motion keeps every limit with these drives together"
        elif none:
            verdict = f"INFEASIBLE: no candidate of joint(s) {', '.join(none)} keeps every motion feasible"
        else:
            verdict = (f"INFEASIBLE: {len(bad)} of {len(self.rows)} motions fail with the drives together: "
                       + "; ".join(f"{r.file} {r.verdict} ({r.binding or r.error}, {_num(r.headroom_percent)} %)"
                                   for r in bad[:3]))
        totals = f"total cost {_num(self.total_cost)}, total mass {_num(self.total_mass)} kg (sized joints)"
        return "\n".join([f"drive sizing of {self.robot} for {len(self.motions)} motion(s), objective "
                          f"{self.objective}; {self.checks} checks in {self.rounds} round(s); headroom: the "
                          f"smallest over the motions, with the drives together", *self.notes, "",
                          *lines, "", totals, verdict])


def _reason(worst: str) -> str:
    """'file quantity -12.3 %' -> 'quantity -12.3 %' (the table names no file)."""
    parts = worst.split(" ", 1)
    return parts[1] if len(parts) == 2 else worst


def _num(x: float | None) -> str:
    return "-" if x is None else f"{x:.6g}"


def _joint_margins(outcomes: Iterable[Any], joint: str, labels: Sequence[str]) -> tuple[bool, dict[str, float], str]:
    """Over motions: did every drive check of ``joint`` pass, the smallest headroom per
    quantity, and the worst one as text."""
    passed, margins, worst, worst_value = True, {}, "", math.inf
    for outcome, label in zip(outcomes, labels):
        if outcome.row.verdict == "error":
            return False, {}, f"{label}: {outcome.row.error}"
        for j, quantity, margin, feasible in outcome.checks:
            if j != joint or quantity not in DRIVE_QUANTITIES:
                continue
            passed &= feasible
            margins[quantity] = min(margins.get(quantity, math.inf), margin)
            if margin < worst_value:
                worst_value, worst = margin, f"{label} {batch._LABELS[quantity]} {margin:.1f} %"
    return passed, margins, worst


def size_drives(robot: Any, motions: Sequence[Any], catalogue: Catalogue | str | Path | dict,
                executor: Any = None, *, objective: str = "cost", margin: float = 0.0,
                rate: float = 1000.0, max_rounds: int | None = None,
                progress: Callable[[str], None] | None = None) -> SizingResult:
    """Choose per joint of the catalogue the cheapest (``objective="cost"``) or lightest
    (``"mass"``) candidate for which every motion stays feasible; see the module docstring
    for the algorithm. ``robot``, ``motions``, ``executor``, ``margin``, ``rate`` as for
    :func:`planner.check_many` (the robot travels as its spec: every candidate is a modified
    copy of its YAML). ``progress``: called with one line per round of checks. Raises ``planner.InputError`` for a bad catalogue, a joint it names
    that the robot lacks, or a motion that cannot be checked on the robot as it is."""
    if objective not in OBJECTIVES:
        raise _fail(f"objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    if not isinstance(catalogue, Catalogue):
        catalogue = (Catalogue.from_data(catalogue) if isinstance(catalogue, dict)
                     else Catalogue.from_file(catalogue))
    base = RobotSpec.of(robot)
    try:
        joint_names = list(batch.load_robot(base).joint_names)
    except (ValueError, OSError, KeyError) as err:
        raise _fail(batch._bad_input(err, f"robot {base.source}")) from None
    missing = [j for j in catalogue.joints if j not in joint_names]
    if missing:
        raise _fail(f"{catalogue.path}: joint(s) {', '.join(missing)} not in robot {base.name} "
                    f"(joints: {', '.join(joint_names)})")
    motions = list(motions)
    if not motions:
        raise _fail("size_drives needs at least one motion")
    prepared = batch._motions(motions, ship=executor is not None)
    labels = [label for _, label in prepared]
    margin, rate = batch._options(margin, rate)
    counter = {"checks": 0, "rounds": 0}

    def run(specs: list[RobotSpec], what: str) -> list[list[Any]]:
        """Check every motion on every spec, all at once; outcomes[spec][motion]."""
        if progress is not None:
            progress(f"round {counter['rounds'] + 1}: {what}, {len(specs) * len(prepared)} checks")
        tasks = [(spec, payload, label, margin, rate, True) for spec in specs for payload, label in prepared]
        out: list[Any] = [None] * len(tasks)
        for i, outcome in batch._run(executor, tasks):
            out[i] = outcome
        counter["checks"] += len(tasks)
        counter["rounds"] += 1
        n = len(prepared)
        return [out[k * n:(k + 1) * n] for k in range(len(specs))]

    # 1. baseline
    (baseline,) = run([base], "the robot as it is")
    errors = [o.row for o in baseline if o.row.verdict == "error"]
    if errors:
        raise _fail(f"motion {errors[0].file}: {errors[0].error}"
                    + (f" (and {len(errors) - 1} more motion(s) in error)" if len(errors) > 1 else ""))
    notes = []
    ranges = sorted({f"{o.row.file} ({j})" for o in baseline for j, q, _, ok in o.checks if q == "position" and not ok})
    if ranges:
        notes.append(f"joint ranges are left by {', '.join(ranges)}: no drive changes that")

    # 2. per joint, cheapest first, the others at their YAML drives
    order: dict[str, list[Candidate]] = {}
    choices: dict[str, JointChoice] = {}
    for joint in joint_names:
        if joint in catalogue.joints:
            order[joint], how = catalogue.ordered(joint, objective)
            if how != objective:
                notes.append(f"joint {joint}: candidates ordered by {how} (not every candidate has a {objective})")
            choices[joint] = JointChoice(joint, None, True, how)
        else:
            choices[joint] = JointChoice(joint, None, False, "-")
    index = {j: 0 for j in order}
    pending = [j for j in order]
    while pending:
        specs = [base.with_drives({j: order[j][index[j]].drive()}) for j in pending]
        results = run(specs, "candidate " + ", ".join(f"{j} {order[j][index[j]].name}" for j in pending))
        still = []
        for joint, outcomes in zip(pending, results):
            cand = order[joint][index[joint]]
            passed, margins, worst = _joint_margins(outcomes, joint, labels)
            choices[joint].trials.append(Trial(cand, passed, margins, worst, "alone"))
            if passed:
                choices[joint].candidate = cand
            elif index[joint] + 1 < len(order[joint]):
                index[joint] += 1
                still.append(joint)
            else:
                notes.append(f"joint {joint}: no candidate keeps its limits on every motion "
                             f"(the last, {cand.name}: {worst})")
        pending = still

    # 3. the choices together; a joint that fails there moves on to its next candidate
    limit = max_rounds if max_rounds is not None else max(1, sum(len(c) for c in order.values()))
    spec = base
    rows: list[Row] = []
    feasible = False
    if all(choices[j].candidate is not None for j in order):
        for attempt in range(limit):
            spec = base.with_drives({j: choices[j].candidate.drive() for j in order})
            (outcomes,) = run([spec], "the choices together")
            rows = [o.row for o in outcomes]
            failing = []
            for joint in joint_names:
                passed, margins, worst = _joint_margins(outcomes, joint, labels)
                choices[joint].margins = margins
                if not passed:
                    failing.append((joint, worst))
            feasible = all(r.verdict == "feasible" for r in rows)
            if feasible or not failing:
                break
            stuck = False
            for joint, worst in failing:
                if joint not in order:
                    notes.append(f"joint {joint} (not in the catalogue, YAML drive kept) fails with the "
                                 f"sized drives together: {worst}")
                    stuck = True
                    continue
                choices[joint].trials.append(Trial(choices[joint].candidate, False, choices[joint].margins,
                                                   worst, "combined"))
                if index[joint] + 1 < len(order[joint]):
                    index[joint] += 1
                    choices[joint].candidate = order[joint][index[joint]]
                    notes.append(f"joint {joint}: {worst} with the drives together; next candidate "
                                 f"{choices[joint].candidate.name}")
                else:
                    notes.append(f"joint {joint}: no candidate left after failing with the drives together ({worst})")
                    stuck = True
            if stuck:
                break
        else:
            notes.append(f"the combination still fails after {limit} verification round(s) (max_rounds)")
    else:
        spec = base.with_drives({j: choices[j].candidate.drive() for j in order if choices[j].candidate})
    return SizingResult(robot=base.name, objective=objective, motions=labels, feasible=feasible,
                        choices=choices, spec=spec, rows=rows, baseline=[o.row for o in baseline],
                        rounds=counter["rounds"], checks=counter["checks"], notes=notes)


# ---------------------------------------------------------------------------------------
# the command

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
YAML's; kept when not given), mass [kg], cost, source (text).

exit status: 0 a feasible choice, verified together; 1 no feasible choice; 2 bad input (an
option, the robot, the catalogue, or a motion that cannot be checked), 3 internal error.

examples:
  limit-check size --robot lbr2 --motions cycle/*.csv --catalogue examples/lbr2_drives_catalogue.yaml
  limit-check size --robot arm.yaml --motions a.npz b.npz --catalogue drives.yaml --objective mass \\
      --output arm_sized.yaml --json result.json --workers 4
"""


def add_size_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``size`` to limit-check's subparsers; ``args.handler`` is :func:`size_command`."""
    parser = subparsers.add_parser("size", help="size the drives for a duty cycle (on a Dask cluster)",
                                   description=SIZE_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    batch.add_engine_options(parser)
    parser.add_argument("--motions", nargs="+", required=True, metavar="FILE",
                        help="trajectory files (.csv, .npz) or directories: the duty cycle, e.g. "
                             "--motions cycle/*.csv")
    parser.add_argument("--catalogue", required=True, metavar="YAML", help="candidate drives per joint, e.g. --catalogue examples/lbr2_drives_catalogue.yaml")
    parser.add_argument("--objective", choices=OBJECTIVES, default="cost",
                        help="minimise cost (default; falls back to mass where costs are missing) or mass, "
                             "e.g. --objective mass")
    parser.add_argument("--output", metavar="ROBOT.yaml",
                        help="write the robot YAML with the chosen drives (description path absolute), "
                             "e.g. --output lbr2_sized.yaml")
    parser.add_argument("--json", metavar="OUT", help="write the result as JSON to OUT ('-': stdout, instead of the table), "
                        "e.g. --json sizing.json")
    parser.set_defaults(handler=size_command)
    return parser


def _stderr_line(text: str) -> None:
    print(f"limit-check size: {text}", file=sys.stderr, flush=True)


@batch.report_errors
def size_command(args: argparse.Namespace) -> int:
    """``limit-check size``: returns the exit status (see SIZE_HELP)."""
    import json

    motions = batch._expand(args.motions)
    spec = batch._robot_spec_checked(args.robot)
    catalogue = Catalogue.from_file(args.catalogue)
    targets = []
    for option, path in (("--json", args.json), ("--output", args.output)):
        if path and path != "-":
            targets.append((option, batch.AtomicFile(path, option)))
    try:
        with batch.executor_from_args(args) as executor:
            if not args.quiet:
                print(f"limit-check size: {len(motions)} motion(s), {sum(len(c) for c in catalogue.joints.values())} "
                      f"candidate(s) for {len(catalogue.joints)} joint(s)", file=sys.stderr)
            result = size_drives(spec, motions, catalogue, executor, objective=args.objective,
                                 margin=args.margin, rate=args.rate,
                                 progress=None if args.quiet else _stderr_line)
        if args.json == "-":
            print(json.dumps(result.to_dict(), indent=2))
        else:
            print(result.table())
        for option, target in targets:
            if option == "--json":
                json.dump(result.to_dict(), target.file, indent=2)
                target.file.write("\n")
            else:
                target.file.write(f"# {result.spec.name} with the drives chosen by limit-check size "
                                  f"({'feasible' if result.feasible else 'INFEASIBLE'})\n"
                                  + yaml.safe_dump(result.spec.yaml_data(), sort_keys=False))
            target.commit()
    finally:
        for _, target in targets:
            target.discard()
    return 0 if result.feasible else 1
