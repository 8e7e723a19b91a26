"""A robot description (URDF/SDF) read into the Drake plant of the rigid links.

Everything a description says about the joints is used in one way, in every plant built from it
(the robot's plant, the rotor plant of ``rotor_plant.py``), or refused:

- **Transmissions.**  Drake turns a ``<transmission>`` with ``drake:gear_ratio`` N and
  ``drake:rotor_inertia`` I (SDF: ``<drake:gear_ratio>``, ``<drake:rotor_inertia>`` in the joint)
  into a ``JointActuator`` and adds the reflected inertia N^2 I to the joint's mass matrix.  The
  toolkit models the rotors itself (the elastic model, the rotor plant), so the values are read
  off the actuators as the drive's ``reduction`` and ``rotor_inertia`` and the actuators are set
  to gear ratio 1 and rotor inertia 0: the link plant never carries reflected inertia.  Drake's
  defaults (gear ratio 1, rotor inertia 0) count as "not given".
- **Joint damping** ``<dynamics damping="d">`` [Nm s/rad] is viscous friction between the links:
  Drake applies ``-d qdot`` to the joint (``CalcForceElementsContribution``), the elastic model
  adds ``d qdot`` to the spring torque (the spring supplies it).  Damping the YAML gives is set on
  the plant's joint, so Drake and the elastic model always use the same value.
- **Coulomb friction** ``<dynamics friction="C">`` [Nm] is read (``Description.friction``), but
  Drake's continuous plant ignores it: the robot takes it as the smooth link-side friction
  C tanh(qdot / v) of ``drives.py`` only where its YAML gives the Stribeck velocity v
  (``joint_friction: {stribeck_velocity: v}``), and refuses it otherwise.
- **Joints**: revolute and continuous joints are elastic joints; fixed joints are welded (their
  bodies merge into the parent link); every other kind (prismatic, planar, ball, universal,
  screw, a floating joint) is refused.  A root link the description leaves unattached is welded
  to the world; one it explicitly attaches with a ``floating`` joint is refused.
- **Link physics**: every ``<inertial>`` must be physical -- a finite mass >= 0 and a rotational
  inertia that is positive semidefinite and satisfies the triangle inequality -- or it is refused
  naming the link and the value (Drake would warn and substitute values of its own, and a verdict
  would be given for another robot than the one described). Drake parses strictly: any warning of
  its parser is an error.
- **Geometry** is never loaded: the plant has no SceneGraph, so visual and collision meshes,
  ``package://`` URIs included, are not resolved and cannot stop a model from loading.
- **Payloads** (``payload.py``) are rigid bodies welded to a frame of the description.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import FrameIndex, RigidBodyFrame, RotationalInertia, SpatialInertia

from .errors import InputError
from .payload import Payload
from .values import excerpt, inertia_problem, number

__all__ = ["Description", "load_description", "frame_names", "SUPPORTED_JOINTS"]

SUPPORTED_JOINTS = "only revolute (and continuous) joints are supported; fixed joints are welded"
_KINDS = {"prismatic": "a sliding joint", "planar": "a planar joint (3 DOF)", "ball_rpy": "a ball joint (3 DOF)",
          "universal": "a universal joint (2 DOF)", "screw": "a screw joint",
          "quaternion_floating": "a floating joint (6 DOF)", "rpy_floating": "a floating joint (6 DOF)"}


@dataclass
class Description:
    """An unfinalized plant read from a description, and what the description says per joint.

    gear_ratio, rotor_inertia   {joint name: value} where the description's transmission gives
                                them (read before the actuators were neutralised)
    damping                     {joint name: d [Nm s/rad]} of every revolute joint, as set on the plant
    friction                    {joint name: C [Nm]} of the joints with a nonzero <dynamics friction>
    notes                       what was read or ignored, for ``robot.notes``
    """

    plant: MultibodyPlant
    gear_ratio: dict[str, float] = field(default_factory=dict)
    rotor_inertia: dict[str, float] = field(default_factory=dict)
    damping: dict[str, float] = field(default_factory=dict)
    friction: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def _without_comments(text: str) -> str:
    return re.sub(r"<!--.*?-->", "", text, flags=re.S)


def _attribute(tag: str, name: str) -> str | None:
    m = re.search(rf"\b{name}\s*=\s*[\"']([^\"']*)[\"']", tag)
    return m.group(1) if m else None


def _check_text(description: Path, text: str) -> dict[str, float]:
    """What Drake reads without a word but the toolkit must see itself: floating joints (Drake
    leaves the child free, which would then be welded: refused) and Coulomb friction (Drake ignores
    it): returned as {joint name: C [Nm]} where nonzero."""
    friction = {}
    urdf = description.suffix.lower() == ".urdf"
    for m in re.finditer(r"<joint\b([^>]*)>(.*?)</joint>", text, flags=re.S):
        head, body = m.group(1), m.group(2)
        name = _attribute(head, "name") or "?"
        if (_attribute(head, "type") or "").strip() == "floating":
            child = re.search(r"<child\b[^>]*\blink\s*=\s*[\"']([^\"']*)", body) if urdf else None
            what = f" attaches '{child.group(1)}'" if child else ""
            raise InputError(f"{description}: joint '{name}'{what} as a floating joint (a floating base); "
                             f"{SUPPORTED_JOINTS}, and a root link left unattached is welded to the world")
        if urdf:
            frictions = [_attribute(d, "friction") for d in re.findall(r"<dynamics\b[^>]*>", body)]
        else:
            frictions = [f for d in re.findall(r"<dynamics>(.*?)</dynamics>", body, flags=re.S)
                         for f in re.findall(r"<friction>\s*([^<\s]+)\s*</friction>", d)]
        for value in frictions:
            try:
                x = float(value) if value is not None else 0.0
            except ValueError:
                x = math.nan
            if not (math.isfinite(x) and x >= 0):
                raise InputError(f"{description}: joint '{name}': <dynamics friction> must be a number >= 0 [Nm], "
                                 f"got {value!r}")
            if x != 0.0:
                friction[name] = x
    return friction


_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _inertials(text: str, urdf: bool):
    """(link name, mass text, {ixx: text, ...}) of every link's ``<inertial>`` (URDF attributes,
    SDF elements); None where the inertial does not give it."""
    for m in re.finditer(r"<link\b([^>]*?)(?:/>|>(.*?)</link>)", text, flags=re.S):
        name, body = _attribute(m.group(1), "name") or "?", m.group(2) or ""
        inertial = re.search(r"<inertial\b[^>]*>(.*?)</inertial>", body, flags=re.S)
        if inertial is None:
            continue
        inner = inertial.group(1)
        if urdf:
            mass = re.search(r"<mass\b[^>]*>", inner)
            inertia = re.search(r"<inertia\b[^>]*>", inner)
            yield (name, _attribute(mass.group(0), "value") if mass else None,
                   {k: _attribute(inertia.group(0), k) for k in _INERTIA_KEYS} if inertia else None)
        else:
            mass = re.search(r"<mass>\s*([^<]*?)\s*</mass>", inner)
            inertia = re.search(r"<inertia>(.*?)</inertia>", inner, flags=re.S)
            values = None
            if inertia:
                values = {k: (v.group(1) if (v := re.search(rf"<{k}>\s*([^<]*?)\s*</{k}>", inertia.group(1)))
                              else None) for k in _INERTIA_KEYS}
            yield name, mass.group(1) if mass else None, values


def _check_link_physics(description: Path, text: str) -> None:
    """Every link's inertial is physical (mass finite >= 0; rotational inertia finite, positive
    semidefinite, triangle inequality), else InputError naming the link and the value."""
    for name, mass, inertia in _inertials(text, description.suffix.lower() == ".urdf"):
        if mass is not None and (number(mass) is None or number(mass) < 0):
            raise InputError(f"{description}: link '{name}' has mass {mass[:40]} kg; a link's mass must "
                             f"be a finite number >= 0 (Drake would put a value of its own in its place)")
        if inertia is None:
            continue
        given = {k: (0.0 if v is None and k in ("ixy", "ixz", "iyz") else number(v)) for k, v in inertia.items()}
        bad = [k for k, v in given.items() if v is None]
        if bad:
            raise InputError(f"{description}: link '{name}': inertia {bad[0]} = {excerpt(inertia[bad[0]])} "
                             f"must be a finite number [kg m^2]")
        xx, xy, xz, yy, yz, zz = (given[k] for k in _INERTIA_KEYS)
        J = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        problem = inertia_problem(J)
        if problem is None and mass is not None and number(mass) == 0 and np.any(J != 0):
            problem = "is not zero, but the link's mass is 0 (a massless link has no inertia)"
        if problem:
            listing = ", ".join(f"{k}={inertia[k][:24]}" for k in _INERTIA_KEYS if inertia[k] is not None)
            raise InputError(f"{description}: link '{name}': its inertia ({listing}) {problem}; Drake "
                             f"would put a value of its own in its place")


def _drake_message(err: Exception, text: str) -> str:
    """Drake's message in one line: the link of the line it names (in ``text``, the file), its
    first line and, where that ends mid-sentence (a matrix follows), the last one, at most 300
    characters."""
    lines = [line.strip() for line in str(err).splitlines() if line.strip()]
    message = lines[0] if lines else type(err).__name__
    if len(lines) > 1 and not message.endswith("."):
        message += " ... " + lines[-1]
    message = message if len(message) <= 300 else message[:297] + "..."
    where = re.search(r":(\d+): (?:error|warning):", message)
    if where:  # the link whose element starts last before that line
        head = "\n".join(text.splitlines()[:int(where.group(1))])
        links = re.findall(r"<link\b[^>]*\bname\s*=\s*[\"']([^\"']*)", head)
        if links:
            return f"link '{links[-1]}': {message}"
    return message


def _zero_friction(text: str) -> str:
    """The description with every <dynamics> Coulomb friction set to 0 (URDF attribute, SDF
    element; the same lines, so Drake's messages point at the file's)."""
    text = re.sub(r"(<dynamics\b[^>]*?\bfriction\s*=\s*[\"'])[^\"']*", r"\g<1>0", text)
    return re.sub(r"<dynamics>.*?</dynamics>", lambda m: re.sub(r"<friction>[^<]*</friction>", "<friction>0</friction>",
                                                            m.group(0)), text, flags=re.S)


def _root_bodies(plant: MultibodyPlant, instances) -> list:
    children = {plant.get_joint(j).child_body().index() for j in plant.GetJointIndices()}
    return [plant.get_body(b) for inst in instances for b in plant.GetBodyIndices(inst)
            if b not in children and b != plant.world_body().index()]


def frame_names(plant: MultibodyPlant) -> list[str]:
    """Frames a payload can be welded to: every link of the description and every ``<frame>``
    (not the frames Drake makes for joint origins, not the world)."""
    joint_frames = set()
    for j in plant.GetJointIndices():
        joint = plant.get_joint(j)
        joint_frames |= {joint.frame_on_parent().index(), joint.frame_on_child().index()}
    names = []
    for i in range(plant.num_frames()):
        frame = plant.get_frame(FrameIndex(i))
        if frame.body().index() == plant.world_body().index() or frame.name() in ("", "__model__"):
            continue
        if isinstance(frame, RigidBodyFrame) or frame.index() not in joint_frames:
            names.append(frame.name())
    return names


def load_description(description: Path, gravity: np.ndarray, *, damping: dict[str, float] | None = None,
                     payloads: tuple[Payload, ...] = ()) -> Description:
    """Parse the description into a new plant (not finalized): transmissions read and
    neutralised, joints checked, ``damping`` {joint: d} set on the joints it names, a root link
    left floating welded to the world, ``payloads`` welded to their frames, gravity set."""
    if not description.is_file():  # a FIFO or a device could block or never end: not read
        if description.exists():
            raise InputError(f"robot description '{description}' is not a regular file")
        raise FileNotFoundError(f"robot description '{description}' not found")
    if description.suffix.lower() not in (".urdf", ".sdf"):
        raise InputError(f"robot description '{description}' must be a .urdf or .sdf file")
    try:
        raw = description.read_text()
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"robot description '{description}' cannot be read: {err}") from None
    text = _without_comments(raw)
    friction = _check_text(description, text)
    _check_link_physics(description, text)
    plant = MultibodyPlant(time_step=0.0)  # no SceneGraph: geometry (and its URIs) is never loaded
    parser = Parser(plant)
    parser.SetStrictParsing()  # a warning (a value Drake would replace by its own) is an error
    try:
        if friction:  # read above; Drake's strict parser refuses it, the toolkit models it (drives.py)
            instances = parser.AddModelsFromString(_zero_friction(raw), description.suffix[1:].lower())
        else:
            instances = parser.AddModels(str(description))
    except Exception as err:  # Drake raises RuntimeError with a long message
        raise InputError(f"{description}: Drake cannot parse it: {_drake_message(err, raw)}") from None
    out = Description(plant, friction=friction)
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.num_positions() > 0 and joint.type_name() != "revolute":
            kind = _KINDS.get(joint.type_name(), "a joint the elastic model does not support")
            raise InputError(f"{description}: joint '{joint.name()}' is {joint.type_name()} ({kind}); "
                             f"{SUPPORTED_JOINTS}")
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        name = actuator.joint().name()
        ratio, inertia = actuator.default_gear_ratio(), actuator.default_rotor_inertia()
        if inertia != 0.0 or ratio != 1.0:
            if not (math.isfinite(ratio) and ratio > 0):
                raise InputError(f"{description}: joint '{name}': drake:gear_ratio must be positive, got {ratio}")
            out.gear_ratio[name] = float(ratio)
        if inertia != 0.0:
            if not (math.isfinite(inertia) and inertia > 0):
                raise InputError(f"{description}: joint '{name}': drake:rotor_inertia must be positive, "
                                 f"got {inertia}")
            out.rotor_inertia[name] = float(inertia)
        actuator.set_default_gear_ratio(1.0)  # the rotors are modelled by the toolkit, not as N^2 I
        actuator.set_default_rotor_inertia(0.0)
    if out.gear_ratio:
        out.notes.append(f"{description.name}: transmissions give gear ratio / rotor inertia of "
                         f"{', '.join(out.gear_ratio)}; used as the drives' reduction / rotor_inertia, "
                         f"not as Drake's reflected inertia")
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.type_name() != "revolute":
            continue
        if damping and joint.name() in damping:
            joint.set_default_damping(float(damping[joint.name()]))
        out.damping[joint.name()] = float(joint.default_damping())
    if "package://" in text:
        out.notes.append(f"{description.name}: geometry is not loaded, so its package:// URIs are not resolved "
                         f"(the dynamics need no geometry)")
    roots = _root_bodies(plant, instances)
    if len(roots) > 1:
        names = ", ".join(b.name() for b in roots)
        raise InputError(f"{description}: more than one root link ({names}); expected one chain or tree")
    for root in roots:
        plant.WeldFrames(plant.world_frame(), root.body_frame())
    for k, payload in enumerate(payloads):
        weld_payload(plant, payload, "payload" if k == 0 else f"payload_{k + 1}")
    plant.mutable_gravity_field().set_gravity_vector(gravity)
    return out


def weld_payload(plant: MultibodyPlant, payload: Payload, name: str) -> None:
    """Add the payload as a rigid body welded to its frame (identity pose)."""
    while plant.HasBodyNamed(name):
        name += "_"
    I = payload.inertia  # noqa: E741 (the inertia tensor about the centre of mass)
    M = SpatialInertia.MakeFromCentralInertia(
        payload.mass, payload.com, RotationalInertia(I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]))
    frame = plant.GetFrameByName(payload.frame)
    body = plant.AddRigidBody(name, frame.body().model_instance(), M)
    plant.WeldFrames(frame, body.body_frame(), RigidTransform())
