"""The reference model: a Drake plant in which every rotor is its own body on a revolute joint.

This is the elastic-joint robot of eq. 2-5 without the gyrostat shortcut: rotor j is a rigid body
spinning about ``rotor_axis_j`` on its carrier link, the spring and the gear act as generalized
forces (``u_j = K_j (theta_j/N_j - q_j)`` on joint j, ``tau_j - u_j/N_j`` on rotor j), and Drake
computes everything else (mass matrix, Coriolis, gravity, the joint damping ``-d qdot`` of the
description, payloads).  It is built from ``robot.build_plant()``: like the robot's plant it
never carries the reflected inertia N^2 I of the description's transmissions.  The rotor's mass and inertia are
lumped into the carrier link in the description, so here they are taken out of the carrier
again and given to the rotor body.  Used to verify ``inverse_dynamics`` and to simulate.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    MultibodyForces_,
    RevoluteJoint,
    RotationalInertia,
    SpatialInertia,
)
from scipy.integrate import solve_ivp

from .drives import drive_forces
from .model import _frame_with_z_along
from .robot import ElasticRobot

__all__ = ["RotorPlant"]


def _spatial_inertia(M6: np.ndarray) -> SpatialInertia:
    """A Drake SpatialInertia about the frame origin from its 6x6 matrix [[I, m c~], [-m c~, m 1]]."""
    m = M6[3, 3]
    mc = np.array([M6[2, 4], M6[0, 5], M6[1, 3]])  # m c from the skew block m c~
    c = mc / m
    I_central = M6[:3, :3] - m * (np.dot(c, c) * np.eye(3) - np.outer(c, c))
    I = I_central  # noqa: E741 (the inertia tensor)
    return SpatialInertia.MakeFromCentralInertia(
        m, c, RotationalInertia(I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]))


class RotorPlant:
    """Augmented plant: coordinates (q, theta) with theta_j the angle of rotor j relative to its
    carrier; all arrays in the robot's joint order."""

    def __init__(self, robot: ElasticRobot, rotor_mass: float = 0.05):
        self.robot = robot
        plant = robot.build_plant()  # no reflected inertia; the robot's damping and payloads
        joints = [plant.GetJointByName(name) for name in robot.joint_names]
        rotors, carriers = [], []
        for j, joint in enumerate(joints):
            carrier = joint.parent_body()
            # Where the rotor sits on its carrier does not matter (its mass is lumped there and its
            # spin momentum is a free vector); at the carrier's centre of mass the carrier's
            # inertia stays physically valid once the rotor is taken out.
            p_com = carrier.default_com()
            frame = plant.AddFrame(FixedOffsetFrame(
                f"rotor_frame_{j}", carrier.body_frame(),
                RigidTransform(_frame_with_z_along(robot.rotor_axis[j]), p_com)))
            I = robot.rotor_inertia[j]
            mass = min(rotor_mass, 0.1 * carrier.default_mass()) if carrier.default_mass() > 0 else rotor_mass
            M_rotor = SpatialInertia.MakeFromCentralInertia(mass, np.zeros(3), RotationalInertia(I / 2, I / 2, I))
            body = plant.AddRigidBody(f"rotor_{j}", joint.model_instance(), M_rotor)
            rotors.append(plant.AddJoint(RevoluteJoint(
                f"rotor_joint_{j}", frame, body.body_frame(), [0.0, 0.0, 1.0])))
            carriers.append((carrier, frame, M_rotor))
        plant.Finalize()
        self.plant = plant
        self.context = plant.CreateDefaultContext()
        fixed = {b.index() for b in plant.GetBodiesWeldedTo(plant.world_body())}
        #: {body index: (carrier body, its spatial inertia without its rotors)}: parameters of
        #: every context (a carrier of several rotors loses each of them in turn)
        self.carrier_inertias = {}
        for carrier, frame, M_rotor in carriers:  # take the lumped rotor out of its carrier
            if carrier.index() in fixed:  # a rotor on the base: nothing moves it
                continue
            X_CR = frame.GetFixedPoseInBodyFrame()
            M_R_C = M_rotor.ReExpress(X_CR.rotation()).Shift(-X_CR.translation())
            M_C = carrier.CalcSpatialInertiaInBodyFrame(self.context)
            try:
                rest = _spatial_inertia(M_C.CopyToFullMatrix6() - M_R_C.CopyToFullMatrix6())
            except RuntimeError:
                raise ValueError(f"{robot.source}: the carrier '{carrier.name()}' is lighter than the rotor "
                                 f"lumped into it (rotor mass {M_rotor.get_mass()} kg, axial inertia "
                                 f"{M_rotor.CalcRotationalInertia().get_moments()[2]:.3g} kg m^2)") from None
            carrier.SetSpatialInertiaInBodyFrame(self.context, rest)
            self.carrier_inertias[carrier.index()] = (carrier, rest)
        self.q_index = np.array([j.position_start() for j in joints])
        self.theta_index = np.array([r.position_start() for r in rotors])
        self._forces = MultibodyForces_[float](plant)

    def set_parameters(self, context) -> None:
        """Give the carriers in ``context`` (a context of :attr:`plant`) their inertia without
        the rotor: Drake keeps body inertias as context parameters, so every new context of the
        plant needs this once (``self.context`` has it)."""
        for carrier, inertia in self.carrier_inertias.values():
            carrier.SetSpatialInertiaInBodyFrame(context, inertia)

    def _vector(self, q: np.ndarray, theta: np.ndarray) -> np.ndarray:
        x = np.zeros(self.plant.num_positions())
        x[self.q_index], x[self.theta_index] = q, theta
        return x

    def set_state(self, q, theta, qdot, theta_dot, context=None) -> None:
        """The state (each (N,), robot order) into ``context`` (a context of :attr:`plant`;
        default :attr:`context`)."""
        context = self.context if context is None else context
        self.plant.SetPositions(context, self._vector(q, theta))
        self.plant.SetVelocities(context, self._vector(qdot, theta_dot))

    def mass_matrix(self, q, theta) -> np.ndarray:
        """Mass matrix (2N, 2N) in the order (q, theta)."""
        self.set_state(q, theta, np.zeros_like(q), np.zeros_like(theta))
        M = self.plant.CalcMassMatrix(self.context)
        order = np.concatenate([self.q_index, self.theta_index])
        return M[np.ix_(order, order)]

    def generalized_forces(self, q, theta, qdot, theta_dot, qddot, theta_ddot) -> tuple[np.ndarray, np.ndarray]:
        """Drake's inverse dynamics incl. gravity: the forces on the q and the theta coordinates."""
        self.set_state(q, theta, qdot, theta_dot)
        forces = MultibodyForces_[float](self.plant)
        self.plant.CalcForceElementsContribution(self.context, forces)
        f = self.plant.CalcInverseDynamics(self.context, self._vector(qddot, theta_ddot), forces)
        return f[self.q_index], f[self.theta_index]

    def simulate(self, tau: Callable[[float], np.ndarray], x0: np.ndarray, t_final: float,
                 t_eval: np.ndarray, rtol: float = 1e-11, atol: float = 1e-12):
        """Integrate the elastic robot driven by motor torques ``tau(t)`` (N,) from the state
        ``x0 = [q, theta, qdot, theta_dot]``; returns scipy's solution (``.y`` is (4N, len(t_eval)))."""
        n = self.robot.num_joints

        def rhs(t: float, x: np.ndarray) -> np.ndarray:
            if not np.isfinite(x).all():  # a trial step out of range (a hardening spring wound far
                return np.full_like(x, np.nan)  # up): the integrator rejects it and shortens the step
            v = x[2 * n:]
            return np.concatenate([v, self.accelerations(x[:n], x[n:2 * n], v[:n], v[n:], tau(t))])

        return solve_ivp(rhs, (0.0, t_final), x0, method="DOP853", t_eval=t_eval, rtol=rtol, atol=atol)

    def accelerations(self, q, theta, qdot, theta_dot, tau) -> np.ndarray:
        """The equations of motion solved for the accelerations: ``M vdot = f_drives - bias``
        with the drive forces of ``drives.drive_forces``; returns [qddot, theta_ddot] (2N,)."""
        plant, ctx = self.plant, self.context
        self.set_state(q, theta, qdot, theta_dot)
        applied = np.concatenate(drive_forces(self.robot, q, theta, qdot, theta_dot, tau))
        order = np.concatenate([self.q_index, self.theta_index])
        M = plant.CalcMassMatrix(ctx)[np.ix_(order, order)]
        # everything but M vdot: Coriolis, gravity and Drake's joint damping (force elements)
        plant.CalcForceElementsContribution(ctx, self._forces)
        bias = plant.CalcInverseDynamics(ctx, np.zeros(plant.num_velocities()), self._forces)[order]
        return np.linalg.solve(M, applied - bias)
