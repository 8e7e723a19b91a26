"""``ElasticRobot``: a robot description (URDF/SDF) plus its elastic drivetrains (YAML).

The robot is built once: the Drake plant, the constant model (``model.py``), the structural zeros
of the link-rotor coupling and the derivative orders (``structure.py``).  Results of computations
live elsewhere (``inverse.py``), as Pinocchio keeps ``Model`` apart from ``Data``.
See the README for the YAML format and its conventions.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import TYPE_CHECKING, Sequence

import numpy as np

from . import robot_cache
from .errors import InputError
from .model import ChainModel
from .payload import Payload, make_payload
from .values import cubic_stiffness, drive_value, excerpt, number, read_yaml

if TYPE_CHECKING:  # Drake is imported where a robot is read through it (a cached robot needs none)
    from pydrake.multibody.plant import MultibodyPlant

    from .description import Description, VisualModel

__all__ = ["ElasticRobot", "parse_description", "parse_friction", "tip_links"]

_REQUIRED = ("name", "stiffness", "max_motor_torque", "max_motor_velocity")
_DRIVE = ("reduction", "rotor_inertia")  # required unless the description's transmission gives them
_OPTIONAL = _DRIVE + ("rotor_axis", "max_joint_torque", "max_deflection", "damping", "stiffness_cubic",
                      "motor_friction", "joint_friction")
#: the friction mappings of a joint entry: key -> (its keys, ChainModel fields of coulomb, stribeck_velocity)
_FRICTION = {"motor_friction": ("viscous", "coulomb", "stribeck_velocity"),
             "joint_friction": ("coulomb", "stribeck_velocity")}
#: drive terms beyond the seed paper: ChainModel field -> (entry key, its key, value when not given)
_DRIVE_TERMS = {"stiffness_cubic": ("stiffness_cubic", None, 0.0),
                "motor_viscous": ("motor_friction", "viscous", 0.0),
                "motor_coulomb": ("motor_friction", "coulomb", 0.0),
                "motor_stribeck": ("motor_friction", "stribeck_velocity", 1.0),
                "joint_coulomb": ("joint_friction", "coulomb", 0.0),
                "joint_stribeck": ("joint_friction", "stribeck_velocity", 1.0)}
_TOP_LEVEL = ("name", "description", "gravity", "joints", "payload")
_PAYLOAD_KEYS = ("mass", "com", "inertia", "frame")
_TRANSMISSION = {"reduction": "drake:gear_ratio", "rotor_inertia": "drake:rotor_inertia"}


#: the largest |gravity| [m/s^2] (100 g)
MAX_GRAVITY = 1e3


def _vector3(where: str, key: str, value) -> np.ndarray:
    xs = [number(x) for x in value] if isinstance(value, (list, tuple)) and len(value) == 3 else [None]
    if None in xs:
        raise InputError(f"{where}: '{key}' must be a list of 3 finite numbers, got {excerpt(value)}")
    return np.asarray(xs, dtype=float)


def parse_friction(where: str, key: str, value) -> dict:
    """A ``motor_friction`` or ``joint_friction`` mapping, validated: each value >= 0, the Stribeck
    velocity > 0; a Coulomb term needs its Stribeck velocity."""
    keys = _FRICTION[key]
    if not isinstance(value, dict):
        raise InputError(f"{where}: '{key}' must be a mapping with keys {', '.join(keys)}, got {value!r}")
    unknown = set(value) - set(keys)
    if unknown:
        raise InputError(f"{where}: '{key}' has unknown key(s) {sorted(unknown)}; expected {', '.join(keys)}")
    out = {k: drive_value(where, f"{key}.{k}", v, zero=k != "stribeck_velocity")
           for k, v in value.items()}
    if out.get("coulomb", 0.0) > 0 and "stribeck_velocity" not in out:
        velocity = "theta_dot" if key == "motor_friction" else "qdot"
        raise InputError(f"{where}: '{key}' gives coulomb {out['coulomb']:g} Nm without 'stribeck_velocity' "
                         f"[rad/s]: the Coulomb term is coulomb * tanh({velocity} / stribeck_velocity), smooth so "
                         f"that the motor torque has every derivative the elastic model needs (a sign function "
                         f"would make it jump at zero velocity); give stribeck_velocity")
    return out


def _gravity(where: str, value) -> np.ndarray:
    g = _vector3(where, "gravity", value)
    if math.hypot(*g) > MAX_GRAVITY:
        raise InputError(f"{where}: 'gravity' {excerpt(value)} has magnitude {math.hypot(*g):.4g} "
                         f"m/s^2, more than the {MAX_GRAVITY:g} (100 g) accepted; give it in m/s^2")
    return g


def _read_yaml(path: Path) -> dict:
    data = read_yaml(path, "robot file")  # bounded: size, nesting, aliases
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a mapping with keys {', '.join(_TOP_LEVEL)}")
    unknown = set(data) - set(_TOP_LEVEL)
    if unknown:
        raise InputError(f"{path}: unknown key(s) {excerpt(sorted(map(str, unknown)))}; expected "
                         f"{', '.join(_TOP_LEVEL)}")
    if not isinstance(data.get("description"), str):
        raise InputError(f"{path}: 'description' must name the URDF or SDF file")
    if "name" in data and not (isinstance(data["name"], str) and data["name"].strip()):
        raise InputError(f"{path}: 'name' must be a non-empty string, got {excerpt(data['name'])}")
    joints = data.get("joints")
    if not isinstance(joints, list) or not joints or not all(isinstance(j, dict) for j in joints):
        raise InputError(f"{path}: 'joints' must be a non-empty list of joint entries")
    return data


def _parse_joint(path: Path, index: int, entry: dict) -> dict:
    where = f"{path}: joint {index + 1}" + (f" {excerpt(entry['name'])}" if "name" in entry else "")
    missing = [k for k in _REQUIRED if k not in entry]
    if missing:
        raise InputError(f"{where}: missing {', '.join(missing)}")
    unknown = set(entry) - set(_REQUIRED) - set(_OPTIONAL)
    if unknown:
        raise InputError(f"{where}: unknown key(s) {excerpt(sorted(map(str, unknown)))}; expected "
                         f"{', '.join(_REQUIRED + _OPTIONAL)}")
    if not isinstance(entry["name"], str):
        raise InputError(f"{where}: 'name' must be a string")
    joint = {"name": entry["name"], "where": where}
    for key in _REQUIRED[1:] + _DRIVE + ("max_joint_torque", "max_deflection"):
        joint[key] = drive_value(where, key, entry[key]) if key in entry else math.nan
    joint["damping"] = drive_value(where, "damping", entry["damping"], zero=True) if "damping" in entry else None
    joint["rotor_axis"] = None
    if "rotor_axis" in entry:
        axis = _vector3(where, "rotor_axis", entry["rotor_axis"])
        if abs(np.linalg.norm(axis) - 1.0) > 1e-6:
            raise InputError(f"{where}: 'rotor_axis' must be a unit vector, got norm {np.linalg.norm(axis):.6g}")
        joint["rotor_axis"] = axis
    joint["stiffness_cubic"] = (cubic_stiffness(where, "stiffness_cubic", entry["stiffness_cubic"])
                                if "stiffness_cubic" in entry else 0.0)
    for key in _FRICTION:
        joint[key] = parse_friction(where, key, entry[key]) if key in entry else {}
    return joint


def _parse_payload(path: Path, entry) -> Payload:
    where = f"{path}: payload"
    if not isinstance(entry, dict):
        raise InputError(f"{where} must be a mapping with keys {', '.join(_PAYLOAD_KEYS)}, got {excerpt(entry)}")
    unknown = set(entry) - set(_PAYLOAD_KEYS)
    if unknown:
        raise InputError(f"{where}: unknown key(s) {excerpt(sorted(map(str, unknown)))}; expected "
                         f"{', '.join(_PAYLOAD_KEYS)}")
    if "mass" not in entry:
        raise InputError(f"{where}: missing mass")
    return make_payload(str(path), entry["mass"], entry.get("com", (0.0, 0.0, 0.0)), entry.get("inertia"),
                        entry.get("frame"))


def _agree(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-9 * max(abs(a), abs(b))


def _resolve_drive(source: Path, description: Path, joint: dict, read: Description) -> dict:
    """The joint entry with reduction, rotor_inertia and damping from the YAML or the description;
    a value given in both places must agree."""
    joint = dict(joint)
    name = joint["name"]
    for key, table in (("reduction", read.gear_ratio), ("rotor_inertia", read.rotor_inertia)):
        given, described = joint[key], table.get(name)
        if described is None:
            if math.isnan(given):
                raise InputError(f"{joint['where']}: missing {key} (the YAML does not give it and "
                                 f"{description.name} has no transmission {_TRANSMISSION[key]} for this joint)")
        elif math.isnan(given):
            joint[key] = drive_value(f"{joint['where']} ({_TRANSMISSION[key]} in {description.name})", key, described)
        elif not _agree(given, described):
            raise InputError(f"{joint['where']}: {key} {given:g} in {source.name} differs from "
                             f"{_TRANSMISSION[key]} {described:g} in {description.name}; give it in one place "
                             f"or make both agree")
    described, given = read.friction.get(name, 0.0), joint["joint_friction"]
    if described != 0.0:
        if "stribeck_velocity" not in given:
            raise InputError(f"{description}: joint '{name}' has Coulomb friction {described:g} Nm "
                             f"(<dynamics friction>), which the elastic model takes as the smooth "
                             f"{described:g} tanh(qdot / v) only with a Stribeck velocity v: give "
                             f"'joint_friction: {{stribeck_velocity: v}}' [rad/s] for '{name}' in {source.name}, "
                             f"or set the friction to 0 in {description.name}")
        if "coulomb" in given and not _agree(given["coulomb"], described):
            raise InputError(f"{joint['where']}: joint_friction coulomb {given['coulomb']:g} in {source.name} "
                             f"differs from <dynamics friction> {described:g} in {description.name}; give it "
                             f"in one place or make both agree")
        joint["joint_friction"] = {**given, "coulomb": described}
    described = read.damping.get(name, 0.0)
    if joint["damping"] is None:
        joint["damping"] = described
    elif described != 0.0 and not _agree(joint["damping"], described):
        raise InputError(f"{joint['where']}: damping {joint['damping']:g} in {source.name} differs from "
                         f"<dynamics damping> {described:g} in {description.name}; give it in one place "
                         f"or make both agree")
    return joint


def _drive_notes(robot: "ElasticRobot") -> list[str]:
    """What the report says about the drive terms beyond the seed paper that a robot uses."""
    notes = []
    for field, text in (("stiffness_cubic", "hardening springs u = K d + K3 d^3, K3 [Nm/rad^3]"),
                        ("motor_coulomb", "motor friction b theta_dot + C tanh(theta_dot / v) at the motor shaft, "
                                          "C [Nm]"),
                        ("motor_viscous", "viscous motor friction b [Nm s/rad]"),
                        ("joint_coulomb", "link-side friction C tanh(qdot / v) in u, C [Nm]")):
        values = getattr(robot, field)
        if np.any(values > 0):
            notes.append(f"{text} " + ", ".join(f"{n} {x:g}" for n, x in zip(robot.joint_names, values) if x > 0))
    return notes


def parse_description(description: Path, gravity: np.ndarray) -> MultibodyPlant:
    """The description's plant as ``description.load_description`` builds it (transmissions
    neutralised, root welded, gravity set), not finalized."""
    from .description import load_description

    return load_description(Path(description), np.asarray(gravity, dtype=float)).plant


def tip_links(plant: MultibodyPlant, joint_names: Sequence[str]) -> list[str]:
    """The tip links of the joints ``joint_names`` of ``plant``: each the child link of a joint
    that carries no further joint (a chain has one, a tree one per branch), in joint order."""
    bodies = [plant.GetJointByName(n).child_body() for n in joint_names]
    carriers = {b.index() for n in joint_names
                for b in plant.GetBodiesWeldedTo(plant.GetJointByName(n).parent_body())}
    return [b.name() for b in bodies if b.index() not in carriers]


class ElasticRobot:
    """A robot with rigid links, linear joint springs and motor rotors on the carrier links.

    Attributes: ``name`` (the YAML's ``name:``, default the file name), ``source`` (YAML path),
    ``description`` (URDF/SDF path), ``plant`` (the Drake MultibodyPlant of the rigid links, with
    the payloads, without reflected rotor inertia), ``num_joints``, ``joint_names`` (base to tip),
    per joint (N,) arrays ``reduction`` [-], ``stiffness`` [Nm/rad], ``rotor_inertia`` [kg m^2],
    ``damping`` [Nm s/rad], ``max_motor_torque`` [Nm], ``max_motor_velocity`` [rad/s],
    ``max_joint_torque`` [Nm] and ``max_deflection`` [rad] (NaN where not given),
    ``joint_lower``/``joint_upper`` [rad], ``gravity`` (3,) [m/s^2], ``rotor_axis`` (N, 3) unit axes
    in the carrier (parent) body frames; ``payloads`` (``payload.Payload``), ``notes`` (what was
    read from the description); ``visual`` (``description.VisualModel``: what draws the robot, the
    motion page's scene); ``model`` (the constant operators), ``S_zero``/``C_zero`` (the
    permanent zeros of eq. 29/30), ``joint_orders`` and ``required_order`` (``structure.py``).

    What the robot reads through Drake (all of the above but the plant) is stored in the robot
    model cache after the first successful read (``robot_cache.py``); a robot built from it
    imports no Drake until its ``plant`` is first used.
    """

    def __init__(self, source: Path, description: Path, gravity: np.ndarray, joints: list[dict], *,
                 name: str | None = None, payloads: tuple[Payload, ...] = ()):
        self.source = Path(source)
        self.name = name if name else self.source.stem
        self.description = Path(description)
        self.gravity = np.asarray(gravity, dtype=float)
        self._entries = [dict(j) for j in joints]
        self.joint_names = [j["name"] for j in joints]
        if len(set(self.joint_names)) != len(self.joint_names):
            raise InputError(f"{source}: a joint is listed twice in {self.joint_names}")
        self._plant = self._context = None
        cache_key = robot_cache.key(self.description, (str(self.source), str(self.description), self.name,
                                                       self.gravity, self._entries, tuple(payloads)))
        state = robot_cache.load(cache_key) if cache_key else None
        if state is not None:  # read through Drake by an earlier process: the plant is built on first use
            vars(self).update(state)
            return
        self._read(joints, payloads)
        if cache_key:
            robot_cache.store(cache_key, {k: v for k, v in vars(self).items() if k not in ("_plant", "_context")})

    def _read(self, joints: list[dict], payloads: tuple[Payload, ...]) -> None:
        """Read the robot through Drake: the joints checked against the description, the drives
        resolved, the limits, rotor axes and constant model read off the plant."""
        from .description import load_description
        from .model import extract_chain
        from .structure import analyse

        read = load_description(self.description, self.gravity)
        probe = read.plant
        probe.Finalize()
        for joint_name in self.joint_names:
            self._revolute(probe, joint_name)
        self._check_all_joints_listed(probe)
        joints = [_resolve_drive(self.source, self.description, j, read) for j in joints]
        self.num_joints = len(joints)

        def column(key: str) -> np.ndarray:
            return np.array([j[key] for j in joints], dtype=float)

        self.reduction, self.stiffness, self.rotor_inertia = (column(k) for k in ("reduction", "stiffness",
                                                                                  "rotor_inertia"))
        self.damping = column("damping")
        for field, (key, sub, default) in _DRIVE_TERMS.items():  # drives.py's terms beyond the paper
            setattr(self, field, np.array([j[key] if sub is None else j[key].get(sub, default) for j in joints]))
        self.max_motor_torque, self.max_motor_velocity = column("max_motor_torque"), column("max_motor_velocity")
        self.max_joint_torque, self.max_deflection = column("max_joint_torque"), column("max_deflection")
        self.payloads = tuple(self._place(probe, p) for p in payloads)
        self.notes = list(read.notes)
        if np.any(self.damping > 0):
            self.notes.append("viscous joint damping d [Nm s/rad] "
                              + ", ".join(f"{n} {d:g}" for n, d in zip(self.joint_names, self.damping) if d > 0)
                              + ": u = H^T f + d qdot in the elastic model, -d qdot on Drake's joints")
        self.notes += _drive_notes(self)
        if self.payloads or any(read.damping.get(n, 0.0) != d for n, d in zip(self.joint_names, self.damping)):
            self._plant = self._finalized_plant()
        else:
            self._plant = probe
        drake_joints = [self.plant.GetJointByName(n) for n in self.joint_names]
        self.joint_lower = np.array([j.position_lower_limits()[0] for j in drake_joints])
        self.joint_upper = np.array([j.position_upper_limits()[0] for j in drake_joints])
        self.position_index = np.array([j.position_start() for j in drake_joints])
        self.rotor_axis = np.array([
            j["rotor_axis"] if j["rotor_axis"] is not None
            else d.frame_on_parent().GetFixedPoseInBodyFrame().rotation().matrix() @ d.revolute_axis()
            for j, d in zip(joints, drake_joints)
        ])
        self.model: ChainModel
        self.model, self.S_zero, self.C_zero = analyse(dataclasses.replace(extract_chain(
            self.plant, drake_joints, list(self.rotor_axis),
            self.reduction, self.stiffness, self.rotor_inertia, self.damping,
        ), **{field: getattr(self, field) for field in _DRIVE_TERMS}))

    @property
    def plant(self) -> MultibodyPlant:
        """The Drake plant of the rigid links with the payloads (finalized); built on first use
        where the robot came from the model cache (``robot_cache.py``)."""
        if self._plant is None:
            self._plant = self._finalized_plant()
        return self._plant

    def _finalized_plant(self) -> MultibodyPlant:
        plant = self.build_plant()
        plant.Finalize()
        return plant

    @property
    def visual(self) -> VisualModel:
        """What draws the robot (``description.VisualModel``): the motion page's scene."""
        from .description import VisualModel

        return VisualModel(self.description, tuple(self.joint_names))

    @classmethod
    def from_file(cls, path: str | Path) -> "ElasticRobot":
        """Load a robot from its drivetrain YAML (which names the URDF/SDF)."""
        path = Path(path)
        data = _read_yaml(path)
        gravity = _gravity(str(path), data.get("gravity", [0.0, 0.0, -9.81]))
        joints = [_parse_joint(path, i, e) for i, e in enumerate(data["joints"])]
        payloads = (_parse_payload(path, data["payload"]),) if "payload" in data else ()
        return cls(path, (path.parent / data["description"]).resolve(), gravity, joints,
                   name=data.get("name"), payloads=payloads)

    def build_plant(self) -> MultibodyPlant:
        """A new, unfinalized plant of the description as this robot uses it: transmissions
        neutralised, the robot's joint damping, the payloads welded, the root welded, gravity
        (for plants that add bodies of their own, as the rotor plant does)."""
        from .description import load_description

        return load_description(self.description, self.gravity, damping=dict(zip(self.joint_names, self.damping)),
                                payloads=self.payloads).plant

    def with_payload(self, mass: float, com=(0.0, 0.0, 0.0), inertia=None, frame: str | None = None) -> "ElasticRobot":
        """A new robot that also carries a payload (the original is unchanged).

        mass [kg] > 0; com (3,) [m] its centre of mass in ``frame``; inertia (3, 3) [kg m^2] about
        the centre of mass in the axes of ``frame`` (default zero: a point mass); frame the name of
        a link or ``<frame>`` of the description (default: the tip link, the child link of the
        last joint; a tree needs it named).  Payloads add up: a YAML payload stays.
        """
        return self.with_payloads(self.payloads + (make_payload(f"{self.name}.with_payload", mass, com,
                                                                 inertia, frame),))

    def with_payloads(self, payloads: Sequence[Payload]) -> "ElasticRobot":
        """A new robot of the same files carrying exactly ``payloads`` (``payload.Payload``; the
        YAML's own payload is replaced): how a robot with payloads is rebuilt elsewhere, e.g. in
        the worker processes of ``planner.check_many``."""
        return ElasticRobot(self.source, self.description, self.gravity, self._entries, name=self.name,
                            payloads=tuple(payloads))

    def _place(self, plant: MultibodyPlant, payload: Payload) -> Payload:
        """The payload with its frame checked, or the default tip frame filled in."""
        from .description import frame_names

        if payload.frame is None:
            tips = tip_links(plant, self.joint_names)
            if len(tips) != 1:
                raise InputError(f"{self.source}: the robot has {len(tips)} tip links ({', '.join(tips)}): "
                                 f"name the frame that carries the payload (its 'frame' in the YAML, "
                                 f"frame= in Python, --payload-frame on the command line)")
            return dataclasses.replace(payload, frame=tips[0])
        frames = frame_names(plant)
        if payload.frame not in frames:
            raise InputError(f"{self.source}: payload frame '{payload.frame}' is not a frame of "
                             f"{self.description.name}; its frames are {', '.join(frames)}")
        return payload

    @staticmethod
    def _movable(plant: MultibodyPlant) -> list:
        return [plant.get_joint(j) for j in plant.GetJointIndices() if plant.get_joint(j).num_positions() > 0]

    def _revolute(self, plant: MultibodyPlant, name: str):
        from .description import SUPPORTED_JOINTS

        if not plant.HasJointNamed(name):
            known = [j.name() for j in self._movable(plant)]
            raise InputError(f"{self.source}: joint '{name}' is not in {self.description.name}; "
                             f"its movable joints are {', '.join(known)}")
        joint = plant.GetJointByName(name)
        if joint.type_name() != "revolute":
            raise InputError(f"{self.source}: joint '{name}' is {joint.type_name()} in "
                             f"{self.description.name}; {SUPPORTED_JOINTS}")
        return joint

    def _check_all_joints_listed(self, plant: MultibodyPlant) -> None:
        for joint in self._movable(plant):
            if joint.name() not in self.joint_names:
                raise InputError(f"{self.source}: joint '{joint.name()}' ({joint.type_name()}) of "
                                 f"{self.description.name} has no drivetrain entry in the YAML")

    @property
    def joint_orders(self) -> np.ndarray:
        """o_j (N,): the highest derivative of theta_j the elastic solution needs."""
        return self.model.joint_orders

    @property
    def required_order(self) -> int:
        """Highest derivative of q the elastic inverse dynamics needs (``structure.py``)."""
        return self.model.required_order

    @property
    def generic_order(self) -> int:
        """2N + 2: the order a chain without structural zeros would need (Sec. III)."""
        return self.model.generic_order

    def _to_plant(self, x: np.ndarray) -> np.ndarray:
        out = np.zeros(self.plant.num_positions())
        out[self.position_index] = x
        return out

    def rigid_joint_torque(self, q, qdot, qddot) -> np.ndarray:
        """Drake's rigid inverse dynamics incl. gravity, without rotor spin [Nm]: joint positions
        [rad], velocities [rad/s] and accelerations [rad/s^2] of one sample (N,) give (N,); of T
        samples (T, N) give (T, N)."""
        given = [np.asarray(x, dtype=float) for x in (q, qdot, qddot)]
        n = self.num_joints
        if given[0].ndim not in (1, 2) or any(x.shape != given[0].shape or x.shape[-1] != n for x in given):
            raise InputError(f"q, qdot, qddot must have one shape, ({n},) or (T, {n}) for the joints "
                             f"{', '.join(self.joint_names)}; got {', '.join(str(x.shape) for x in given)}")
        if given[0].ndim == 1:
            return self.rigid_joint_torque(*(x[None] for x in given))[0]
        from pydrake.multibody.tree import MultibodyForces_

        q, qdot, qddot = given
        out = np.empty(q.shape)
        forces = MultibodyForces_[float](self.plant)
        if self._context is None:
            self._context = self.plant.CreateDefaultContext()
        for t in range(q.shape[0]):  # Drake's API is per state
            self.plant.SetPositions(self._context, self._to_plant(q[t]))
            self.plant.SetVelocities(self._context, self._to_plant(qdot[t]))
            self.plant.CalcForceElementsContribution(self._context, forces)
            tau = self.plant.CalcInverseDynamics(self._context, self._to_plant(qddot[t]), forces)
            out[t] = tau[self.position_index]
        return out

    def __repr__(self) -> str:
        names = self.joint_names
        shown = ", ".join(names) if len(names) <= 8 else f"{', '.join(names[:3])}, ..., {names[-1]}"
        payload = (f", payload {sum(p.mass for p in self.payloads):g} kg" if self.payloads else "")
        return (f"ElasticRobot({self.name!r}, {len(names)} joints [{shown}], "
                f"required_order={self.required_order}{payload})")
