"""The drive catalogue of the sizing: candidate drives per joint, read and validated.

Catalogue (YAML; unknown keys are errors; see the README)::

    drives:                        # optional: candidates shared by several joints
      - name: CSG-25-160 + 70 mm motor
        reduction: 160             # N
        rotor_inertia: 1.2e-4      # [kg m^2] motor rotor + wave generator
        max_motor_torque: 1.8      # [Nm] at the motor shaft
        max_motor_velocity: 750    # [rad/s]
        stiffness: 1.4e+4          # [Nm/rad] joint (gear + torque sensor)
        max_joint_torque: 229      # optional [Nm]: replaces the YAML's, kept when not given
        max_deflection: 0.02       # optional [rad]: as above
        stiffness_cubic: 4.0e+7    # optional [Nm/rad^3]: the drive's hardening (default 0: the
                                   # candidate's spring replaces the YAML's, cubic term included)
        motor_friction: {viscous: 1.0e-4, coulomb: 0.15, stribeck_velocity: 0.5}  # optional:
                                   # replaces the YAML's, kept when not given
        mass: 1.9                  # optional [kg]: the objective (and totals) only
        cost: 2400                 # optional: the objective
        source: "..."              # optional text: where the figures come from
    joints:                        # the joints to size; the others keep their YAML drive
      a1: [CSG-25-160 + 70 mm motor, {name: custom, reduction: 100, ...}]
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dynamics.values import cubic_stiffness, drive_value, excerpt, read_yaml

from .._validate import InputError

__all__ = ["OBJECTIVES", "Candidate", "Catalogue"]

_DRIVE_KEYS = ("reduction", "rotor_inertia", "max_motor_torque", "max_motor_velocity", "stiffness")
_OPTIONAL_LIMITS = ("max_joint_torque", "max_deflection")
_CANDIDATE_KEYS = ("name",) + _DRIVE_KEYS + _OPTIONAL_LIMITS + ("stiffness_cubic", "motor_friction", "mass", "cost",
                                                                 "source")
_TOP_LEVEL = ("drives", "joints", "sources", "notes")
OBJECTIVES = ("cost", "mass")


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
    stiffness_cubic: float = 0.0
    motor_friction: tuple | None = None  # ((key, value), ...) of the robot YAML's mapping
    mass: float | None = None
    cost: float | None = None
    source: str = ""

    def drive(self) -> dict[str, float]:
        """The joint-entry keys of the robot YAML this candidate replaces."""
        out = {k: getattr(self, k) for k in _DRIVE_KEYS}
        out.update({k: getattr(self, k) for k in _OPTIONAL_LIMITS if getattr(self, k) is not None})
        out["stiffness_cubic"] = self.stiffness_cubic  # the spring is the candidate's, cubic term too
        if self.motor_friction is not None:
            out["motor_friction"] = dict(self.motor_friction)
        return out

    @classmethod
    def parse(cls, where: str, entry: Any) -> "Candidate":
        if not isinstance(entry, dict):
            raise InputError(f"{where}: a candidate must be a mapping with keys {', '.join(_CANDIDATE_KEYS)}")
        unknown = sorted(map(str, set(entry) - set(_CANDIDATE_KEYS)))
        if unknown:
            raise InputError(f"{where}: unknown key(s) {excerpt(unknown)}; expected {', '.join(_CANDIDATE_KEYS)}")
        missing = [k for k in ("name",) + _DRIVE_KEYS if k not in entry]
        if missing:
            raise InputError(f"{where}: missing {', '.join(missing)}")
        if not isinstance(entry["name"], str) or not entry["name"].strip():
            raise InputError(f"{where}: 'name' must be a non-empty string")
        where = f"{where} {excerpt(entry['name'])}"
        values: dict[str, Any] = {"name": entry["name"], "source": str(entry.get("source", ""))}
        for key in _DRIVE_KEYS + _OPTIONAL_LIMITS + ("mass", "cost"):
            if key in entry:
                values[key] = drive_value(where, key, entry[key], zero=key == "cost")  # as the robot reads it
        if "stiffness_cubic" in entry:
            values["stiffness_cubic"] = cubic_stiffness(where, "stiffness_cubic", entry["stiffness_cubic"])
        if "motor_friction" in entry:  # the robot YAML's rule (dynamics.robot; it loads Drake: on use)
            from dynamics.robot import parse_friction

            values["motor_friction"] = tuple(sorted(parse_friction(where, "motor_friction", entry["motor_friction"]).items()))
        return cls(**values)


@dataclass(frozen=True)
class Catalogue:
    """Candidates per joint, in catalogue order."""

    joints: dict[str, tuple[Candidate, ...]]
    path: str = ""

    @classmethod
    def from_file(cls, path: str | Path) -> "Catalogue":
        path = Path(path)
        try:
            data = read_yaml(path, "catalogue file")  # bounded: size, nesting, aliases
        except OSError as err:
            raise InputError(str(err)) from None
        return cls.from_data(data, str(path))

    @classmethod
    def from_data(cls, data: Any, path: str = "catalogue") -> "Catalogue":
        if not isinstance(data, dict) or not isinstance(data.get("joints"), dict) or not data["joints"]:
            raise InputError(f"{path}: expected a mapping with 'joints' (joint name -> list of candidates) "
                             f"and optionally 'drives' (shared candidates)")
        unknown = sorted(map(str, set(data) - set(_TOP_LEVEL)))
        if unknown:
            raise InputError(f"{path}: unknown key(s) {excerpt(unknown)}; expected {', '.join(_TOP_LEVEL)}")
        shared: dict[str, Candidate] = {}
        drives = data.get("drives") or []
        if not isinstance(drives, list):
            raise InputError(f"{path}: 'drives' must be a list of candidates")
        for i, entry in enumerate(drives):
            c = Candidate.parse(f"{path}: drives[{i}]", entry)
            if c.name in shared:
                raise InputError(f"{path}: drive '{c.name}' is listed twice in 'drives'")
            shared[c.name] = c
        joints: dict[str, tuple[Candidate, ...]] = {}
        for joint, entries in data["joints"].items():
            where = f"{path}: joint {excerpt(joint) if not isinstance(joint, str) else joint[:80]}"
            if not isinstance(entries, list) or not entries:
                raise InputError(f"{where}: expected a non-empty list of drive names or candidates")
            cands = []
            for i, entry in enumerate(entries):
                if isinstance(entry, str):
                    if entry not in shared:
                        raise InputError(f"{where}: {excerpt(entry)} is not in 'drives'"
                                         + (f" (drives: {', '.join(shared)})" if shared else " (there is no 'drives' list)"))
                    cands.append(shared[entry])
                else:
                    cands.append(Candidate.parse(f"{where}[{i}]", entry))
            names = [c.name for c in cands]
            if len(set(names)) != len(names):
                raise InputError(f"{where}: a candidate is listed twice ({', '.join(names)})")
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
