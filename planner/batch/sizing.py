"""Drive sizing: per joint, the cheapest (or lightest) catalogue drive that keeps every motion
of a duty cycle feasible, verified together at the end; on the executors of check_many.

Python::

    result = planner.size_drives("lbr2", ["cycle1.csv", step], "drives.yaml",
                                 executor=None, objective="cost")
    result.feasible, result.choices["a2"].candidate.name, result.choices["a2"].margins
    print(result.table())

Command line (planner.batch.commands)::

    limit-check size --robot lbr2 --motions cycle/*.csv --catalogue drives.yaml [--objective mass]

The catalogue: planner.batch.catalogue. Algorithm (:func:`size_drives`):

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

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

from .._validate import InputError
from ..limits.ranges import QUANTITIES
from .catalogue import OBJECTIVES, Candidate, Catalogue
from .executors import NO_WORKER_PATIENCE, options, run_tasks
from .rows import DRIVE_QUANTITIES, Row
from .spec import RobotSpec, load_checked, motion_payloads, require_motion_files

__all__ = ["JointChoice", "SizingResult", "Trial", "size_drives"]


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
        head = ["joint", "drive", "cost", "mass [kg]"] + [f"{QUANTITIES[q][1]} headroom" for q in quantities] + ["tried"]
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
                worst_value, worst = margin, f"{label} {QUANTITIES[quantity][1]} {margin:.1f} %"
    return passed, margins, worst


def size_drives(robot: Any, motions: Sequence[Any], catalogue: Catalogue | str | Path | dict,
                executor: Any = None, *, objective: str = "cost", margin: float = 0.0,
                rate: float = 1000.0, max_rounds: int | None = None,
                progress: Callable[[str], None] | None = None,
                patience: float = NO_WORKER_PATIENCE) -> SizingResult:
    """Choose per joint of the catalogue the cheapest (``objective="cost"``) or lightest
    (``"mass"``) candidate for which every motion stays feasible; see the module docstring
    for the algorithm. ``robot``, ``motions``, ``executor``, ``margin``, ``rate`` as for
    :func:`planner.check_many` (the robot travels as its spec: every candidate is a modified
    copy of its YAML). ``progress``: called with one line per round of checks. Raises
    ``planner.InputError`` for a bad catalogue, a joint it names that the robot lacks, or a
    motion that cannot be checked on the robot as it is. ``patience`` [s]: as for
    :func:`planner.batch.executors.run_tasks` (a Dask cluster without any worker)."""
    if objective not in OBJECTIVES:
        raise InputError(f"objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    if not isinstance(catalogue, Catalogue):
        catalogue = (Catalogue.from_data(catalogue) if isinstance(catalogue, dict)
                     else Catalogue.from_file(catalogue))
    base = RobotSpec.of(robot)
    joint_names = list(load_checked(base, f"robot {base.source}").joint_names)
    missing = [j for j in catalogue.joints if j not in joint_names]
    if missing:
        raise InputError(f"{catalogue.path}: joint(s) {', '.join(missing)} not in robot {base.name} "
                         f"(joints: {', '.join(joint_names)})")
    motions = list(motions)
    if not motions:
        raise InputError("size_drives needs at least one motion")
    require_motion_files(motions)
    prepared = motion_payloads(motions, ship=executor is not None)
    labels = [label for _, label in prepared]
    margin, rate = options(margin, rate)
    counter = {"checks": 0, "rounds": 0}

    def run(specs: list[RobotSpec], what: str) -> list[list[Any]]:
        """Check every motion on every spec, all at once; outcomes[spec][motion]."""
        if progress is not None:
            progress(f"round {counter['rounds'] + 1}: {what}, {len(specs) * len(prepared)} checks")
        tasks = [(spec, payload, label, margin, rate, True) for spec in specs for payload, label in prepared]
        out: list[Any] = [None] * len(tasks)
        for i, outcome in run_tasks(executor, tasks, patience):
            out[i] = outcome
        counter["checks"] += len(tasks)
        counter["rounds"] += 1
        n = len(prepared)
        return [out[k * n:(k + 1) * n] for k in range(len(specs))]

    # 1. baseline
    (baseline,) = run([base], "the robot as it is")
    errors = [o.row for o in baseline if o.row.verdict == "error"]
    if errors:
        raise InputError(f"motion {errors[0].file}: {errors[0].error}"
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
