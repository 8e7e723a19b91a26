"""Random serial elastic-joint arms (URDF + drivetrain YAML) for tests and benchmarks.

Conventions are those of the bundled models: rotor j sits at the origin of joint j on its
carrier (parent) body and its mass ``ROTOR_MASS`` and inertia (axial I, transverse I/2) are
lumped into the carrier's URDF ``<inertial>``. Lengths in m, masses in kg, inertias in kg m^2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

ROTOR_MASS = 0.05  # [kg] rotor mass lumped into each carrier body
MAX_ELASTIC_FREQUENCY = 150.0  # [rad/s] per-joint bound on sqrt(K/J), see _drivetrain
_RPY_STEP = np.pi / 2  # joint-origin rotations of orthogonal-axes arms are multiples of this


def _rotation(rpy: np.ndarray) -> np.ndarray:
    """URDF roll-pitch-yaw (fixed axes x, y, z) to a rotation matrix."""
    from scipy.spatial.transform import Rotation  # on first use: ``import models`` stays light

    return Rotation.from_euler("xyz", rpy).as_matrix()


def _unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def _shift(mass: float, d: np.ndarray) -> np.ndarray:
    """Parallel-axis term [kg m^2] of a point mass at offset d [m]."""
    return mass * (d @ d * np.eye(3) - np.outer(d, d))


@dataclass
class _Body:
    """Rigid body in its link frame: COM [m], rotational inertia about the COM [kg m^2];
    ``rpy`` orients the URDF inertial frame."""

    name: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    rpy: np.ndarray

    def lump(self, mass: float, position: np.ndarray, central_inertia: np.ndarray) -> None:
        """Merge a body with the given mass, COM position and central inertia into this one."""
        total = self.mass + mass
        com = (self.mass * self.com + mass * position) / total
        self.inertia = (self.inertia + _shift(self.mass, self.com - com)
                        + central_inertia + _shift(mass, position - com))
        self.mass, self.com = total, com

    def inertia_about_line(self, axis: np.ndarray) -> float:
        """Moment of inertia [kg m^2] about the line through the frame origin along unit ``axis``."""
        d = self.com - (self.com @ axis) * axis
        return float(axis @ self.inertia @ axis + self.mass * d @ d)

    def urdf(self) -> str:
        R = _rotation(self.rpy)
        I = R.T @ self.inertia @ R  # expressed in the inertial frame
        return (f'  <link name="{self.name}">\n    <inertial>\n'
                f'      <origin xyz="{_fmt(self.com)}" rpy="{_fmt(self.rpy)}"/>\n'
                f'      <mass value="{self.mass:.12g}"/>\n'
                f'      <inertia ixx="{I[0, 0]:.12g}" ixy="{I[0, 1]:.12g}" ixz="{I[0, 2]:.12g}" '
                f'iyy="{I[1, 1]:.12g}" iyz="{I[1, 2]:.12g}" izz="{I[2, 2]:.12g}"/>\n'
                f'    </inertial>\n  </link>\n')


@dataclass
class _Joint:
    name: str
    parent: str
    child: str
    xyz: np.ndarray
    rpy: np.ndarray
    axis: np.ndarray | None = None  # unit, joint frame; None for a fixed joint
    drivetrain: dict = field(default_factory=dict)

    def urdf(self) -> str:
        kind = "fixed" if self.axis is None else "revolute"
        s = (f'  <joint name="{self.name}" type="{kind}">\n'
             f'    <parent link="{self.parent}"/>\n    <child link="{self.child}"/>\n'
             f'    <origin xyz="{_fmt(self.xyz)}" rpy="{_fmt(self.rpy)}"/>\n')
        if self.axis is not None:
            n = self.drivetrain["reduction"]
            s += (f'    <axis xyz="{_fmt(self.axis)}"/>\n'
                  f'    <limit lower="{-np.pi:.12g}" upper="{np.pi:.12g}" '
                  f'effort="{50.0 * n:.12g}" velocity="{1e4 / n:.12g}"/>\n')
        return s + "  </joint>\n"


def _fmt(v: np.ndarray) -> str:
    return " ".join(f"{x:.12g}" for x in v)


def _random_body(rng: np.random.Generator, name: str, axis: np.ndarray | None) -> _Body:
    """Box of 0.5-3 kg, sides 6-25 cm, random orientation; with ``axis`` its COM lies
    6-15 cm off that line through the origin, else within 10 cm of the origin."""
    mass = rng.uniform(0.5, 3.0)
    a, b, c = rng.uniform(0.06, 0.25, 3) ** 2
    rpy = rng.uniform(-np.pi, np.pi, 3)
    R = _rotation(rpy)
    inertia = R @ np.diag(mass / 12 * np.array([b + c, a + c, a + b])) @ R.T
    if axis is None:
        com = rng.uniform(-0.1, 0.1, 3)
    else:
        off = _unit(rng)
        off -= (off @ axis) * axis
        com = rng.uniform(-0.1, 0.1) * axis + rng.uniform(0.06, 0.15) * off / np.linalg.norm(off)
    return _Body(name, mass, com, inertia, rpy)


def _random_origin(rng: np.random.Generator, general: bool) -> tuple[np.ndarray, np.ndarray]:
    """Joint origin: offset 5-30 cm in a random direction; rpy random (multiples of 90 deg if
    not ``general``, so that frame-aligned axes stay frame-aligned)."""
    xyz = rng.uniform(0.05, 0.3) * _unit(rng)
    rpy = rng.uniform(-np.pi, np.pi, 3) if general else rng.integers(-1, 3, 3) * _RPY_STEP
    return xyz, rpy


def _general_axis(rng: np.random.Generator) -> np.ndarray:
    """Random unit vector not within ~25 deg of any frame axis."""
    while True:
        a = _unit(rng)
        if np.max(np.abs(a)) < 0.9:
            return a


def _orthogonal_axis(rng: np.random.Generator, previous: np.ndarray | None, R: np.ndarray) -> np.ndarray:
    """Frame-aligned axis (joint frame) orthogonal to ``previous`` (parent frame, frame-aligned)."""
    if previous is None:
        in_parent = np.array([0.0, 0.0, 1.0])
    else:
        choices = [e for e in np.eye(3) if abs(e @ previous) < 0.5]
        in_parent = choices[rng.integers(len(choices))]
    return np.rint(R.T @ in_parent) + 0.0  # + 0.0 turns -0.0 into 0.0


def _parallel_axis(rng: np.random.Generator, previous: np.ndarray | None, R: np.ndarray) -> np.ndarray:
    """The previous joint's axis (parent frame) in this joint's frame: consecutive axes parallel."""
    if previous is None:
        return _general_axis(rng)
    return R.T @ previous / np.linalg.norm(previous)


_AXES = {"general": lambda rng, previous, R: _general_axis(rng),
         "orthogonal": _orthogonal_axis, "parallel": _parallel_axis}


def _skewed_axis(rng: np.random.Generator, joint_axis: np.ndarray) -> np.ndarray:
    """Random unit vector at least 30 deg away from the line of ``joint_axis``."""
    while True:
        u = _unit(rng)
        if abs(u @ joint_axis) < np.cos(np.radians(30)):
            return u


def _drivetrain(rng: np.random.Generator, j: int, child: _Body, axis: np.ndarray,
                axis_in_parent: np.ndarray, skewed: bool) -> dict:
    """YAML entry of joint j; the stiffness keeps sqrt(K/J) <= MAX_ELASTIC_FREQUENCY for J the
    child's inertia about the joint axis (a lower bound of M_jj(q)) and for J = I N^2."""
    reduction = int(rng.integers(50, 161))
    rotor_inertia = float(f"{rng.uniform(1e-5, 1e-4):.3g}")
    rotor_axis = _skewed_axis(rng, axis_in_parent) if skewed else axis_in_parent
    j_min = min(child.inertia_about_line(axis), rotor_inertia * reduction**2)
    stiffness = min(rng.uniform(1000.0, 3000.0), MAX_ELASTIC_FREQUENCY**2 * j_min)
    entry = {"name": f"j{j}", "reduction": reduction, "stiffness": math.floor(1e3 * stiffness) / 1e3,
             "rotor_inertia": rotor_inertia}
    if skewed:
        entry["rotor_axis"] = [float(x) for x in rotor_axis]
    return entry | {"max_motor_torque": 50.0, "max_motor_velocity": 1.0e4}


def _chain(rng: np.random.Generator, num_joints: int, axes: str, fixed_joint: bool,
           skewed_rotor: bool) -> tuple[list[_Body], list[_Joint]]:
    """Bodies and joints of the random arm, rotors lumped into their carriers."""
    mount = num_joints // 2 if fixed_joint else -1
    skewed = set()
    if skewed_rotor and num_joints >= 2:
        skewed = {j for j in range(2, num_joints + 1) if rng.random() < 0.3}
        skewed.add(int(rng.integers(2, num_joints + 1)))
    carrier = _random_body(rng, "l0", None)
    bodies, joints = [carrier], []
    general_origins = axes != "orthogonal"  # orthogonal arms keep frame-aligned axes
    previous = None  # previous revolute axis in the carrier frame
    for j in range(1, num_joints + 1):
        if j - 1 == mount:
            xyz, rpy = _random_origin(rng, general_origins)
            body = _random_body(rng, f"m{mount}", None)
            joints.append(_Joint(f"fix{mount}", carrier.name, body.name, xyz, rpy))
            if previous is not None:
                previous = _rotation(rpy).T @ previous
                previous = previous if general_origins else np.rint(previous)
            carrier = body
            bodies.append(body)
        xyz, rpy = _random_origin(rng, general_origins)
        R = _rotation(rpy)
        axis = _AXES[axes](rng, previous, R)
        child = _random_body(rng, f"l{j}", axis)
        entry = _drivetrain(rng, j, child, axis, R @ axis, j in skewed)
        u, I = np.array(entry.get("rotor_axis", R @ axis)), entry["rotor_inertia"]
        carrier.lump(ROTOR_MASS, xyz, I / 2 * (np.eye(3) + np.outer(u, u)))
        joints.append(_Joint(f"j{j}", carrier.name, child.name, xyz, rpy, axis, entry))
        bodies.append(child)
        carrier, previous = child, axis
    return bodies, joints


def random_arm(num_joints: int, seed: int, directory: str | Path, *, axes: str = "general",
               fixed_joint: bool = True, skewed_rotor: bool = True) -> Path:
    """Write ``<directory>/arm<N>_<seed>.urdf`` and ``.yaml`` for a random serial elastic arm
    and return the YAML path. Deterministic in ``seed`` (and the flags, which the file names
    do not record).

    Revolute joints j1..jN join links l0..lN (l0 is the floating root; loaders weld it).
    ``axes``: "general" (random joint axes off the frame axes), "orthogonal" (frame-aligned
    axes, consecutive axes orthogonal in every configuration, as on alternating-axis arms) or
    "parallel" (every axis parallel to the first, a random direction: a planar-like chain). ``fixed_joint``: a body
    ``m<k>`` (k = N // 2) is welded to l<k> and carries joint j<k+1>. ``skewed_rotor``: some
    joints j >= 2 (at least one when N >= 2) get a ``rotor_axis`` off their joint axis.
    Drivetrains: reduction 50-160, rotor inertia 1e-5..1e-4 kg m^2, stiffness <= 3000 Nm/rad
    (see ``_drivetrain``), motor limits 50 Nm and 1e4 rad/s.
    """
    if num_joints < 1:
        raise ValueError(f"num_joints must be >= 1, got {num_joints}")
    if axes not in _AXES:
        raise ValueError(f"axes must be one of {', '.join(_AXES)}, got {axes!r}")
    bodies, joints = _chain(np.random.default_rng(seed), num_joints, axes, fixed_joint, skewed_rotor)
    call = (f"models.random_arm({num_joints}, {seed}, axes={axes!r}, "
            f"fixed_joint={fixed_joint}, skewed_rotor={skewed_rotor})")
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    stem = f"arm{num_joints}_{seed}"
    urdf = directory / f"{stem}.urdf"
    urdf.write_text(f'<?xml version="1.0"?>\n<!-- generated by {call} -->\n<robot name="{stem}">\n'
                    + "".join(b.urdf() for b in bodies) + "".join(jt.urdf() for jt in joints) + "</robot>\n")
    spec = {"description": urdf.name, "gravity": [0.0, 0.0, -9.81],
            "joints": [jt.drivetrain for jt in joints if jt.axis is not None]}
    path = directory / f"{stem}.yaml"
    path.write_text(f"# generated by {call}\n" + yaml.safe_dump(spec, sort_keys=False))
    return path
