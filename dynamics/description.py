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
  bodies merge into the parent link); a ``<mimic>`` joint (Drake couples it to another by a
  constraint that its inverse dynamics ignores) and any other constraint are refused, naming
  the joint; every other kind (prismatic, planar, ball, universal,
  screw, a floating joint) is refused.  A root link the description leaves unattached is welded
  to the world; one it explicitly attaches with a ``floating`` joint is refused.
- **Link physics**: every ``<inertial>`` must be physical -- a finite mass >= 0 and a rotational
  inertia that is positive semidefinite and satisfies the triangle inequality -- or it is refused
  naming the link and the value (Drake would warn and substitute values of its own, and a verdict
  would be given for another robot than the one described). Drake parses strictly: any warning of
  its parser is an error.
- **Geometry** is never loaded into the dynamics' plant: it has no SceneGraph, so visual and
  collision meshes, ``package://`` URIs included, are not resolved and cannot stop a model from
  loading.  The robot's :class:`VisualModel` (as Pinocchio's ``RobotWrapper`` keeps the visual
  model beside the model) builds the visual scene on demand -- a plant with a SceneGraph, for the
  motion page -- through the same parse (:func:`_add_robot`: strict parser, the same welds, the
  same friction rewrite), from a copy of the description whose geometry resolves inside the
  model's folders (``description_files.drawable_copy``); what cannot be drawn is left out with a
  note.
- **Payloads** (``payload.py``) are rigid bodies welded to a frame of the description (they have
  no geometry: the visual scene has none of them).
"""

from __future__ import annotations

import math
import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import BodyIndex, FrameIndex, RigidBodyFrame, RotationalInertia, SpatialInertia

from .description_files import REMOTE_PACKAGE, drawable_copy, zero_friction
from .errors import InputError
from .payload import Payload
from .values import excerpt, inertia_problem, number

__all__ = ["Description", "VisualModel", "VisualScene", "load_description", "frame_names", "SUPPORTED_JOINTS"]

SUPPORTED_JOINTS = "only revolute (and continuous) joints are supported; fixed joints are welded"
MIMIC = "joints coupled by a mimic or a constraint are not supported; give each joint its own drive"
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
    leaves the child free, which would then be welded: refused), mimic joints (Drake adds a
    coupler constraint that its inverse dynamics ignores: refused) and Coulomb friction (Drake
    ignores it): returned as {joint name: C [Nm]} where nonzero."""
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
        mimic = re.search(r"<(?:drake:)?mimic\b([^>]*)>", body)
        if mimic:
            raise InputError(f"{description}: joint '{name}' mimics joint '{_attribute(mimic.group(1), 'joint') or '?'}' "
                             f"(<mimic>: Drake couples the two positions by a constraint); the elastic model "
                             f"drives every joint through its own spring and motor: {MIMIC}")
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


def _root_bodies(plant: MultibodyPlant, instances) -> list:
    children = {plant.get_joint(j).child_body().index() for j in plant.GetJointIndices()}
    return [plant.get_body(b) for inst in instances for b in plant.GetBodyIndices(inst)
            if b not in children and b != plant.world_body().index()]


def _add_robot(plant: MultibodyPlant, description: Path, text: str, prefix: str = "") -> list:
    """Add the robot of the file ``description`` (whose content is ``text``) to ``plant``: the one
    way this robot's files become a Drake plant (the dynamics' plant, the rotor plant's, the visual
    scene's). Drake's strict parser (a warning is an error), the network package REMOTE_PACKAGE
    unknown (nothing is fetched), Coulomb friction zeroed where the text gives it (the strict
    parser refuses it; the toolkit models it, ``drives.py``), the root link the description leaves
    unattached welded to the world (identity pose). ``prefix`` (e.g. "ghost") scopes the model
    instances of a second copy ("ghost::iiwa14"). Returns the model instances; raises Drake's
    RuntimeError for what it cannot parse, InputError for more than one root link."""
    parser = Parser(plant, prefix) if prefix else Parser(plant)
    parser.SetStrictParsing()  # a warning (a value Drake would replace by its own) is an error
    parser.package_map().Remove(REMOTE_PACKAGE)
    zeroed = zero_friction(text)
    if zeroed != text:  # the same lines, so that Drake's messages point at the file's
        instances = parser.AddModelsFromString(zeroed, description.suffix[1:].lower())
    else:
        instances = parser.AddModels(str(description))
    roots = _root_bodies(plant, instances)
    if len(roots) > 1:
        names = ", ".join(b.name() for b in roots)
        raise InputError(f"{description}: more than one root link ({names}); expected one chain or tree")
    for root in roots:
        plant.WeldFrames(plant.world_frame(), root.body_frame())
    return instances


@dataclass(frozen=True, repr=False)
class VisualScene:
    """The robot's visual geometry in a diagram under construction (:meth:`VisualModel.add_to`).

    plant, scene_graph   the finalized MultibodyPlant of the copies and its SceneGraph
    position_index       per copy, (N,) indices into the plant's positions of the robot's joints,
                         in the robot's joint order
    links                (SceneGraph frame name, joint index) of every body of the first copy
                         that an elastic joint moves (the first movable joint inboard, through
                         welds); bodies fixed to the world are left out
    notes                what could not be drawn (left out of the scene)
    """

    plant: MultibodyPlant
    scene_graph: SceneGraph
    position_index: tuple[np.ndarray, ...]
    links: tuple[tuple[str, int], ...]
    notes: tuple[str, ...]

    def positions(self, *q: np.ndarray) -> np.ndarray:
        """The plant's positions with the copies' joints at ``q`` (N,) [rad] each, in order."""
        x = np.zeros(self.plant.num_positions())
        for index, q_k in zip(self.position_index, q):
            x[index] = q_k
        return x

    def __repr__(self) -> str:
        return f"VisualScene({len(self.position_index)} copies, {len(self.links)} moving links)"


@dataclass(frozen=True)
class VisualModel:
    """What draws the robot: its description (URDF/SDF path) and its joint order, beside the
    dynamics' plant (as Pinocchio's ``RobotWrapper`` keeps the visual model beside the model)."""

    description: Path
    joint_names: tuple[str, ...]

    def add_to(self, builder, prefixes: tuple[str, ...] = ("",)) -> VisualScene:
        """Add a plant with a SceneGraph to ``builder`` (a ``DiagramBuilder``) holding one copy of
        the robot's visual geometry per prefix ("" the robot itself, "ghost" a second copy whose
        model instances are "ghost::<model>"), parsed as the dynamics' plant is (:func:`_add_robot`)
        from the description with its collision geometry and what cannot be drawn left out
        (``description_files.drawable_copy``; ``notes`` says what). The plant is finalized; its
        bodies are at the dynamics' poses for the same joint positions. InputError where Drake
        cannot parse the geometry."""
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
        with tempfile.TemporaryDirectory(prefix="visual-model-") as scratch:
            drawable, notes = drawable_copy(self.description, Path(scratch))
            text = drawable.read_text(encoding="utf-8")
            try:
                instances = [_add_robot(plant, drawable, text, prefix) for prefix in prefixes]
            except RuntimeError as err:  # a mesh Drake cannot read, say
                raise InputError(f"{self.description}: Drake cannot parse its visual geometry: "
                                 f"{str(err).splitlines()[0]}") from None
        plant.Finalize()
        index = tuple(np.array([_joint(plant, copy, name).position_start() for name in self.joint_names])
                      for copy in instances)
        return VisualScene(plant, scene_graph, index, self._moving_links(plant, scene_graph, instances[0]),
                           tuple(notes))

    def _moving_links(self, plant: MultibodyPlant, scene_graph, instances: list) -> tuple[tuple[str, int], ...]:
        inspector = scene_graph.model_inspector()
        inboard = {plant.get_joint(j).child_body().index(): plant.get_joint(j) for j in plant.GetJointIndices()}
        links = []
        for b in range(1, plant.num_bodies()):
            body = plant.get_body(BodyIndex(b))
            if body.model_instance() not in instances:
                continue
            joint = inboard.get(body.index())
            while joint is not None and joint.num_positions() == 0:
                joint = inboard.get(joint.parent_body().index())
            frame = plant.GetBodyFrameIdIfExists(body.index())
            if joint is None or joint.name() not in self.joint_names or frame is None:
                continue
            links.append((inspector.GetName(frame), self.joint_names.index(joint.name())))
        return tuple(links)

    def __repr__(self) -> str:
        return f"VisualModel({self.description.name!r}, {len(self.joint_names)} joints)"


def _joint(plant: MultibodyPlant, instances: list, name: str):
    """The joint ``name`` of one of the model ``instances``."""
    for instance in instances:
        if plant.HasJointNamed(name, instance):
            return plant.GetJointByName(name, instance)
    raise InputError(f"the description has no joint '{name}'")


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
    try:
        _add_robot(plant, description, raw)
    except InputError:
        raise
    except Exception as err:  # Drake raises RuntimeError with a long message
        raise InputError(f"{description}: Drake cannot parse it: {_drake_message(err, raw)}") from None
    if plant.num_constraints():  # a constraint element of Drake's own (<drake:ball_constraint>, ...)
        raise InputError(f"{description}: Drake adds {plant.num_constraints()} constraint(s) between its bodies "
                         f"or joints; {MIMIC}")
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
