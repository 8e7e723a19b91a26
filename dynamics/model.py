"""The constant body-fixed spatial operators of an elastic-joint chain, read off a Drake plant.

Link frame ``i`` (the paper's F_i, i = 1..N; here 0-based and ``-1`` for the base/world) sits at
the origin of joint i, is fixed to the joint's child body and has its z axis along the joint axis,
so the joint projection is ``H[i] = [e_z; 0]`` (eq. 12-16).  The transform from the parent link
frame to link frame i is the constant part ``(E_i, r_i)`` followed by a rotation by ``q_i`` about
z; together they are the paper's ``phi_{i,i-1}``.  Bodies welded to a link (flanges, tools, the
root welded to the world) are merged into its spatial inertia ``M[i]``.

The model is constant, as Pinocchio's ``Model``: algorithms take it first
(``inverse_dynamics(model, qd)``) and return their results in objects of their own.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # Drake is imported where the operators are read (a cached robot needs none)
    from pydrake.math import RotationMatrix
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.multibody.tree import RevoluteJoint

__all__ = ["ChainModel", "extract_chain"]

#: the drive terms beyond the seed paper and their neutral values
_DRIVE_TERMS = {"stiffness_cubic": 0.0, "motor_viscous": 0.0, "motor_coulomb": 0.0, "motor_stribeck": 1.0,
                "joint_coulomb": 0.0, "joint_stribeck": 1.0}


@dataclass(frozen=True, repr=False)
class ChainModel:
    """Constant description of the chain or tree (the Pinocchio ``Model`` part); N joints.

    parent[i]        index of the parent link (-1: the base, fixed to the world); parents come
                     before their children, so a tree is a parent array (spatial_v2's lambda)
    E[i], r[i]       parent-link coordinates -> joint frame J_i: rotation (3, 3), J_i origin [m]
                     in parent-link coordinates
    inertia[i]       spatial inertia (6, 6) of link i about its origin, link coordinates [kg, m]
    rotor_axis[i]    unit axis of rotor i in the coordinates of its carrier link parent[i]
    reduction, stiffness, rotor_inertia   N [-], K [Nm/rad], I [kg m^2], each (N,)
    damping          d [Nm s/rad] (N,): viscous joint friction between the links, the
                     description's ``<dynamics damping>``; the spring supplies ``d qdot`` on top
    base_acceleration   (3,) the base's fictitious linear acceleration -g [m/s^2], world coordinates
    joint_names      (N,) names, base to tip
    joint_orders     o_j (N,) ints: the highest derivative of theta_j the solution needs
                     (``structure.joint_orders``); None until the structure is analysed
    stiffness_cubic  K3 [Nm/rad^3] (N,): the spring torque is u = K d + K3 d^3, d = theta/N - q
    motor_viscous, motor_coulomb, motor_stribeck   b [Nm s/rad], C [Nm], v [rad/s] (N,): the
                     motor friction b theta_dot + C tanh(theta_dot / v) at the motor shaft
    joint_coulomb, joint_stribeck   C [Nm], v [rad/s] (N,): the link-side friction
                     C tanh(qdot / v), supplied by the spring beside ``damping``
    (``drives.py`` states the force law; zeros: the seed paper's linear, frictionless drives;
    a Stribeck velocity is 1 where its Coulomb term is 0)
    """

    parent: np.ndarray
    E: np.ndarray
    r: np.ndarray
    inertia: np.ndarray
    rotor_axis: np.ndarray
    reduction: np.ndarray
    stiffness: np.ndarray
    rotor_inertia: np.ndarray
    damping: np.ndarray
    base_acceleration: np.ndarray
    joint_names: tuple[str, ...]
    joint_orders: np.ndarray | None = None
    stiffness_cubic: np.ndarray | None = None
    motor_viscous: np.ndarray | None = None
    motor_coulomb: np.ndarray | None = None
    motor_stribeck: np.ndarray | None = None
    joint_coulomb: np.ndarray | None = None
    joint_stribeck: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = len(self.parent)
        for name, default in _DRIVE_TERMS.items():  # not given: the paper's drives
            value = getattr(self, name)
            object.__setattr__(self, name, np.full(n, default) if value is None else np.asarray(value, float))

    @property
    def num_joints(self) -> int:
        return len(self.parent)

    @property
    def required_order(self) -> int:
        """Highest derivative of q the elastic solution needs: max_j o_j + 2."""
        if self.joint_orders is None:
            raise ValueError("the model's joint orders are not analysed yet (structure.analyse)")
        return int(np.asarray(self.joint_orders).max()) + 2

    @property
    def generic_order(self) -> int:
        """2N + 2: the order a chain without structural zeros would need (Sec. III)."""
        return 2 * self.num_joints + 2

    def __repr__(self) -> str:
        orders = "?" if self.joint_orders is None else self.required_order
        return f"ChainModel({self.num_joints} joints, required_order={orders})"

    def children(self, i: int) -> list[int]:
        """Joints whose parent link is i (-1 for the base)."""
        return [j for j in range(self.num_joints) if self.parent[j] == i]

    def path_to_base(self, i: int) -> list[int]:
        """Link i and its ancestors, outermost first (empty for the base)."""
        path = []
        while i >= 0:
            path.append(i)
            i = int(self.parent[i])
        return path


def _frame_with_z_along(axis: np.ndarray) -> RotationMatrix:
    """A rotation whose third column is ``axis`` (unit), chosen deterministically."""
    from pydrake.math import RotationMatrix

    z = axis / np.linalg.norm(axis)
    helper = np.eye(3)[np.argmin(np.abs(z))]
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return RotationMatrix(np.column_stack([x, np.cross(z, x), z]))


def extract_chain(
    plant: MultibodyPlant,
    joints: list[RevoluteJoint],
    rotor_axes: list[np.ndarray],
    reduction: np.ndarray,
    stiffness: np.ndarray,
    rotor_inertia: np.ndarray,
    damping: np.ndarray | None = None,
) -> ChainModel:
    """Read the operators of eq. 9-16 from a finalized plant at its zero configuration.

    ``joints`` are listed base to tip (every joint's parent link comes before it);
    ``rotor_axes[i]`` is the unit rotor axis in the frame of joint i's parent body;
    ``damping`` [Nm s/rad] defaults to zero.  The joint orders are left to ``structure``.
    """
    from pydrake.math import RigidTransform

    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, np.zeros(plant.num_positions()))
    world = plant.world_frame()

    def pose(frame) -> RigidTransform:
        return plant.CalcRelativeTransform(ctx, world, frame)

    # Link frames in the world at q = 0, where each joint's F and M frames coincide.
    X_WL = [pose(j.frame_on_parent()) @ RigidTransform(_frame_with_z_along(j.revolute_axis()), np.zeros(3))
            for j in joints]
    welded = [{b.index() for b in plant.GetBodiesWeldedTo(j.child_body())} for j in joints]
    base = {b.index() for b in plant.GetBodiesWeldedTo(plant.world_body())}

    def link_of(body_index) -> int:
        if body_index in base:
            return -1
        return next(i for i, bodies in enumerate(welded) if body_index in bodies)

    n = len(joints)
    parent = np.empty(n, dtype=int)
    E, r = np.empty((n, 3, 3)), np.empty((n, 3))
    inertia, axes = np.zeros((n, 6, 6)), np.empty((n, 3))
    for i, joint in enumerate(joints):
        p = link_of(joint.parent_body().index())
        if p >= i:
            raise ValueError(
                f"joints must be listed base to tip: '{joint.name()}' comes before the joint "
                f"'{joints[p].name()}' that carries it"
            )
        parent[i] = p
        X_WP = RigidTransform() if p < 0 else X_WL[p]
        X_PL = X_WP.inverse() @ X_WL[i]
        E[i] = X_PL.rotation().matrix().T
        r[i] = X_PL.translation()
        X_P_body = X_WP.inverse() @ pose(joint.parent_body().body_frame())
        axis = X_P_body.rotation().matrix() @ rotor_axes[i]
        axes[i] = axis / np.linalg.norm(axis)
        for index in welded[i]:
            body = plant.get_body(index)
            X_LB = X_WL[i].inverse() @ pose(body.body_frame())
            M_B = body.CalcSpatialInertiaInBodyFrame(ctx).ReExpress(X_LB.rotation())
            inertia[i] += M_B.Shift(-X_LB.translation()).CopyToFullMatrix6()
    return ChainModel(
        parent=parent,
        E=E,
        r=r,
        inertia=inertia,
        rotor_axis=axes,
        reduction=np.asarray(reduction, float),
        stiffness=np.asarray(stiffness, float),
        rotor_inertia=np.asarray(rotor_inertia, float),
        damping=np.zeros(n) if damping is None else np.asarray(damping, float),
        base_acceleration=-plant.gravity_field().gravity_vector(),
        joint_names=tuple(j.name() for j in joints),
    )
