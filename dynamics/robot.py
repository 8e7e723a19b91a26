"""``ElasticRobot``: a robot description (URDF/SDF) plus its elastic drivetrains (YAML).

The robot is built once: the Drake plant, the constant model (``model.py``), the structural zeros
of the link-rotor coupling and the derivative orders (``structure.py``).  Results of computations
live elsewhere (``inverse.py``), as Pinocchio keeps ``Model`` apart from ``Data``.
See the README for the YAML format and its conventions.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import MultibodyForces_

from .model import ChainModel, extract_chain
from .structure import analyse

__all__ = ["ElasticRobot"]

_REQUIRED = ("name", "reduction", "stiffness", "rotor_inertia", "max_motor_torque", "max_motor_velocity")
_OPTIONAL = ("rotor_axis", "max_joint_torque", "max_deflection")
_TOP_LEVEL = ("description", "gravity", "joints")


def _number(value) -> float | None:
    """A finite float, or None.  Accepts numeric strings: YAML 1.1 reads ``1e-4`` (no dot) as text."""
    if isinstance(value, bool):
        return None
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def _positive(where: str, key: str, value) -> float:
    x = _number(value)
    if x is None or x <= 0:
        raise ValueError(f"{where}: '{key}' must be a positive number, got {value!r}")
    return x


def _vector3(where: str, key: str, value) -> np.ndarray:
    xs = [_number(x) for x in value] if isinstance(value, (list, tuple)) and len(value) == 3 else [None]
    if None in xs:
        raise ValueError(f"{where}: '{key}' must be a list of 3 finite numbers, got {value!r}")
    return np.asarray(xs, dtype=float)


def _read_yaml(path: Path) -> dict:
    if not path.is_file():
        raise FileNotFoundError(f"robot file '{path}' not found")
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError) as err:
        raise OSError(f"robot file '{path}' cannot be read: {err}") from None
    except yaml.YAMLError as err:
        raise ValueError(f"{path}: not valid YAML: {str(err).splitlines()[0]}") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a mapping with keys {', '.join(_TOP_LEVEL)}")
    unknown = set(data) - set(_TOP_LEVEL)
    if unknown:
        raise ValueError(f"{path}: unknown key(s) {sorted(unknown)}; expected {', '.join(_TOP_LEVEL)}")
    if not isinstance(data.get("description"), str):
        raise ValueError(f"{path}: 'description' must name the URDF or SDF file")
    joints = data.get("joints")
    if not isinstance(joints, list) or not joints or not all(isinstance(j, dict) for j in joints):
        raise ValueError(f"{path}: 'joints' must be a non-empty list of joint entries")
    return data


def _parse_joint(path: Path, index: int, entry: dict) -> dict:
    where = f"{path}: joint {index + 1}" + (f" '{entry['name']}'" if "name" in entry else "")
    missing = [k for k in _REQUIRED if k not in entry]
    if missing:
        raise ValueError(f"{where}: missing {', '.join(missing)}")
    unknown = set(entry) - set(_REQUIRED) - set(_OPTIONAL)
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {sorted(unknown)}; expected {', '.join(_REQUIRED + _OPTIONAL)}")
    if not isinstance(entry["name"], str):
        raise ValueError(f"{where}: 'name' must be a string")
    joint = {"name": entry["name"]}
    for key in _REQUIRED[1:] + _OPTIONAL[1:]:
        joint[key] = _positive(where, key, entry[key]) if key in entry else math.nan
    joint["rotor_axis"] = None
    if "rotor_axis" in entry:
        axis = _vector3(where, "rotor_axis", entry["rotor_axis"])
        if abs(np.linalg.norm(axis) - 1.0) > 1e-6:
            raise ValueError(f"{where}: 'rotor_axis' must be a unit vector, got norm {np.linalg.norm(axis):.6g}")
        joint["rotor_axis"] = axis
    return joint


def parse_description(description: Path, gravity: np.ndarray) -> MultibodyPlant:
    """Parse the description into a new plant and weld a floating root link to the world;
    the plant is not finalized yet."""
    if not description.is_file():
        raise FileNotFoundError(f"robot description '{description}' not found")
    if description.suffix.lower() not in (".urdf", ".sdf"):
        raise ValueError(f"robot description '{description}' must be a .urdf or .sdf file")
    plant = MultibodyPlant(time_step=0.0)
    try:
        instances = Parser(plant).AddModels(str(description))
    except Exception as err:  # Drake raises RuntimeError with a long message
        raise ValueError(f"{description}: Drake cannot parse it: {str(err).splitlines()[0]}") from None
    children = {plant.get_joint(j).child_body().index() for j in plant.GetJointIndices()}
    roots = [
        plant.get_body(b)
        for inst in instances
        for b in plant.GetBodyIndices(inst)
        if b not in children and b != plant.world_body().index()
    ]
    if len(roots) > 1:
        names = ", ".join(b.name() for b in roots)
        raise ValueError(f"{description}: more than one root link ({names}); expected one chain")
    for root in roots:
        plant.WeldFrames(plant.world_frame(), root.body_frame())
    plant.mutable_gravity_field().set_gravity_vector(gravity)
    return plant


class ElasticRobot:
    """A robot with rigid links, linear joint springs and motor rotors on the carrier links.

    Attributes: ``name``, ``source`` (YAML path), ``description`` (URDF/SDF path), ``plant`` (the
    Drake MultibodyPlant of the rigid links), ``num_joints``, ``joint_names`` (base to tip),
    per joint (N,) arrays ``reduction`` [-], ``stiffness`` [Nm/rad], ``rotor_inertia`` [kg m^2],
    ``max_motor_torque`` [Nm], ``max_motor_velocity`` [rad/s], ``max_joint_torque`` [Nm] and
    ``max_deflection`` [rad] (NaN where not given), ``joint_lower``/``joint_upper`` [rad],
    ``gravity`` (3,) [m/s^2], ``rotor_axis`` (N, 3) unit axes in the carrier (parent) body frames;
    ``model`` (the constant operators), ``S_zero``/``C_zero`` (the
    permanent zeros of eq. 29/30), ``joint_orders`` and ``required_order`` (``structure.py``).
    """

    def __init__(self, source: Path, description: Path, gravity: np.ndarray, joints: list[dict]):
        self.source = source
        self.name = source.stem
        self.description = description
        self.gravity = gravity
        self.plant = parse_description(description, gravity)
        self.plant.Finalize()
        self.joint_names = [j["name"] for j in joints]
        if len(set(self.joint_names)) != len(self.joint_names):
            raise ValueError(f"{source}: a joint is listed twice in {self.joint_names}")
        drake_joints = [self._revolute(name) for name in self.joint_names]
        self._check_all_joints_listed()
        self.num_joints = len(joints)

        def column(key: str) -> np.ndarray:
            return np.array([j[key] for j in joints], dtype=float)

        self.reduction, self.stiffness, self.rotor_inertia = (column(k) for k in _REQUIRED[1:4])
        self.max_motor_torque, self.max_motor_velocity = column("max_motor_torque"), column("max_motor_velocity")
        self.max_joint_torque, self.max_deflection = column("max_joint_torque"), column("max_deflection")
        self.joint_lower = np.array([j.position_lower_limits()[0] for j in drake_joints])
        self.joint_upper = np.array([j.position_upper_limits()[0] for j in drake_joints])
        self.position_index = np.array([j.position_start() for j in drake_joints])
        self.rotor_axis = np.array([
            j["rotor_axis"] if j["rotor_axis"] is not None
            else d.frame_on_parent().GetFixedPoseInBodyFrame().rotation().matrix() @ d.revolute_axis()
            for j, d in zip(joints, drake_joints)
        ])
        self.model: ChainModel
        self.model, self.S_zero, self.C_zero = analyse(extract_chain(
            self.plant, drake_joints, list(self.rotor_axis),
            self.reduction, self.stiffness, self.rotor_inertia,
        ))
        self._context = self.plant.CreateDefaultContext()

    @classmethod
    def from_file(cls, path: str | Path) -> "ElasticRobot":
        """Load a robot from its drivetrain YAML (which names the URDF/SDF)."""
        path = Path(path)
        data = _read_yaml(path)
        gravity = _vector3(str(path), "gravity", data.get("gravity", [0.0, 0.0, -9.81]))
        joints = [_parse_joint(path, i, e) for i, e in enumerate(data["joints"])]
        return cls(path, (path.parent / data["description"]).resolve(), gravity, joints)

    def _revolute(self, name: str):
        if not self.plant.HasJointNamed(name):
            known = [self.plant.get_joint(j).name() for j in self.plant.GetJointIndices()
                     if self.plant.get_joint(j).num_positions() > 0]
            raise ValueError(f"{self.source}: joint '{name}' is not in {self.description.name}; "
                             f"its movable joints are {', '.join(known)}")
        joint = self.plant.GetJointByName(name)
        if joint.type_name() != "revolute":
            raise ValueError(f"{self.source}: joint '{name}' is {joint.type_name()} in "
                             f"{self.description.name}; only revolute joints can be elastic")
        return joint

    def _check_all_joints_listed(self) -> None:
        for index in self.plant.GetJointIndices():
            joint = self.plant.get_joint(index)
            if joint.num_positions() > 0 and joint.name() not in self.joint_names:
                raise ValueError(f"{self.source}: joint '{joint.name()}' ({joint.type_name()}) of "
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
        """Drake's rigid inverse dynamics incl. gravity, without rotor spin: (T, N) [Nm]."""
        q, qdot, qddot = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, qdot, qddot))
        out = np.empty(q.shape)
        forces = MultibodyForces_[float](self.plant)
        for t in range(q.shape[0]):  # Drake's API is per state
            self.plant.SetPositions(self._context, self._to_plant(q[t]))
            self.plant.SetVelocities(self._context, self._to_plant(qdot[t]))
            self.plant.CalcForceElementsContribution(self._context, forces)
            tau = self.plant.CalcInverseDynamics(self._context, self._to_plant(qddot[t]), forces)
            out[t] = tau[self.position_index]
        return out

    def __repr__(self) -> str:
        return (f"ElasticRobot('{self.name}', joints={self.joint_names}, "
                f"required_order={self.required_order})")
