"""The robot's rigid-body dynamics as CasADi expressions, built from the numbers of its Pinocchio model.

Pinocchio's CasADi bindings are not in the PyPI wheel, so the chain is rebuilt here from the
Pinocchio model itself (``model.parents``, ``model.jointPlacements``, ``model.inertias`` and each
joint's motion subspace S): the URDF is read once, by Pinocchio, and both codes use its numbers.
Only 1-DoF revolute joints on a fixed base are supported (every model :func:`load_robot` accepts).

Spatial algebra as in Pinocchio (Featherstone 2008, *Rigid Body Dynamics Algorithms*, ch. 2-5),
SI units, vectors ``(linear, angular)`` in each joint's local frame:

- placement of joint i in its parent: ^{p}M_i(q_i) = jointPlacement_i * Rot(s_i, q_i), with s_i the
  joint axis and Rot by Rodrigues' formula, R = I + sin(q) [s]x + (1 - cos(q)) [s]x^2;
- recursive Newton-Euler (RNEA): v_i = ^{i}X_p v_p + s_i qd_i, a_i = ^{i}X_p a_p + s_i qdd_i +
  v_i x s_i qd_i, with a_0 = -g (gravity as a base acceleration); f_i = I_i a_i + v_i x* I_i v_i -
  f_ext,i; backwards tau_i = s_i . f_i and f_p += ^{p}X_i^* f_i. f_1 (the first joint's force) is
  the wrench the foot transmits into the chain, as Pinocchio's ``data.f[1]``;
- mass matrix M(q) = d tau / d qdd (RNEA is affine in qdd) and forward dynamics qdd = M^-1
  (tau - RNEA(q, qd, 0)), the result of Pinocchio's ABA.

The push is a world-horizontal force F at a point r fixed in the frame of joint j; as an external
force in joint j's frame it is (R^T F e_x, r x R^T F e_x), as in :func:`tulip_qp.dynamics.push_forces`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from tulip_qp.model import ModelError, Robot
from tulip_qp.optimal.backend import require_casadi

ca = require_casadi()


def _skew(axis: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])


class SymbolicChain:
    """CasADi model of a robot's fixed-base chain (module docstring), from ``robot.model``.

    Parameters
    ----------
    robot : Robot
        The loaded robot; every joint must be a 1-DoF revolute joint (ModelError otherwise).
    push_joint : int, optional
        Pinocchio joint id of the body the push acts on (0: no push).
    push_point : array_like, optional
        The push point in that joint's frame (m).
    """

    def __init__(self, robot: Robot, push_joint: int = 0, push_point=(0.0, 0.0, 0.0)) -> None:
        model = robot.model
        data = model.createData()
        pin.forwardKinematics(model, data, pin.neutral(model), np.zeros(model.nv))
        self.robot = robot
        self.nq = model.nq
        self.gravity = np.array(model.gravity.linear)
        self.parents, self.rotations, self.translations, self.axes, self.inertias = [], [], [], [], []
        for joint in range(1, model.njoints):
            subspace = np.array(data.joints[joint].S).ravel()
            if subspace.shape != (6,) or np.linalg.norm(subspace[:3]) > 1e-12:
                raise ModelError(f"{robot.path}: joint '{model.names[joint]}' is not a revolute joint")
            placement = model.jointPlacements[joint]
            inertia = model.inertias[joint]
            self.parents.append(model.parents[joint])
            self.rotations.append(np.array(placement.rotation))
            self.translations.append(np.array(placement.translation))
            self.axes.append(subspace[3:] / np.linalg.norm(subspace[3:]))
            self.inertias.append((float(inertia.mass), np.array(inertia.lever), np.array(inertia.inertia)))
        self.push_joint = push_joint
        self.push_point = np.asarray(push_point, dtype=float)
        self.foot_weight = robot.foot_weight_wrench

    def _rotation(self, index: int, angle):
        skew = _skew(self.axes[index])
        return ca.DM(self.rotations[index]) @ (ca.DM.eye(3) + ca.sin(angle) * skew + (1 - ca.cos(angle)) * skew @ skew)

    def placements(self, q) -> list:
        """World rotation and translation (R, p) of every joint frame at configuration q."""
        world = []
        for index in range(self.nq):
            local = self._rotation(index, q[index])
            parent = self.parents[index] - 1
            if parent < 0:
                world.append((local, ca.DM(self.translations[index])))
            else:
                rotation, translation = world[parent]
                world.append((rotation @ local, translation + rotation @ self.translations[index]))
        return world

    def com(self, q):
        """World CoM ``[x, z]`` (m) of the bodies above the foot at configuration q."""
        total, moment = 0.0, 0
        for (rotation, translation), (mass, lever, _) in zip(self.placements(q), self.inertias, strict=True):
            total += mass
            moment = moment + mass * (translation + rotation @ lever)
        com = moment / total
        return ca.vertcat(com[0], com[2])

    def push_point_world(self, q):
        """World position ``[x, z]`` (m) of the push point."""
        rotation, translation = self.placements(q)[self.push_joint - 1]
        point = translation + rotation @ self.push_point
        return ca.vertcat(point[0], point[2])

    def rnea(self, q, v, a, push_force=0.0, gravity: bool = True):
        """Joint torques tau = M a + h - J^T F (N m) and the foot's wrench on the chain (module docstring).

        Parameters
        ----------
        q, v, a : casadi vectors or array_like
            Joint positions (rad), velocities (rad/s), accelerations (rad/s^2).
        push_force : casadi scalar or float
            Horizontal world force of the push (N, +x forward).
        gravity : bool
            False leaves gravity out (for M and the velocity terms alone).

        Returns
        -------
        tau : casadi vector (nq)
        ground : casadi vector (3)
            Ground wrench ``[F_x, F_z, M_y]`` on the fixed foot (N, N m about the world origin, M_y
            about +y): the first joint's transmitted wrench plus the foot's weight, as
            :func:`tulip_qp.dynamics.ground_wrench`.
        """
        world = self.placements(q)
        base_linear = ca.DM(-self.gravity) if gravity else ca.DM.zeros(3)
        velocities, accelerations, forces = [], [], []
        for index in range(self.nq):
            rotation = self._rotation(index, q[index]).T
            translation = ca.DM(self.translations[index])
            axis = ca.DM(self.axes[index])
            parent = self.parents[index] - 1
            if parent < 0:
                v_parent = (ca.DM.zeros(3), ca.DM.zeros(3))
                a_parent = (base_linear, ca.DM.zeros(3))
            else:
                v_parent, a_parent = velocities[parent], accelerations[parent]
            joint_rate = axis * v[index]
            linear = rotation @ (v_parent[0] - ca.cross(translation, v_parent[1]))
            angular = rotation @ v_parent[1] + joint_rate
            acc_linear = rotation @ (a_parent[0] - ca.cross(translation, a_parent[1])) + ca.cross(linear, joint_rate)
            acc_angular = rotation @ a_parent[1] + axis * a[index] + ca.cross(angular, joint_rate)
            velocities.append((linear, angular))
            accelerations.append((acc_linear, acc_angular))
            mass, lever, inertia = self.inertias[index]
            lever = ca.DM(lever)
            inertia = ca.DM(inertia)

            def momentum(lin, ang, mass=mass, lever=lever, inertia=inertia):
                h_linear = mass * (lin - ca.cross(lever, ang))
                return h_linear, inertia @ ang + ca.cross(lever, h_linear)

            f_linear, f_angular = momentum(acc_linear, acc_angular)
            h_linear, h_angular = momentum(linear, angular)
            f_linear = f_linear + ca.cross(angular, h_linear)
            f_angular = f_angular + ca.cross(angular, h_angular) + ca.cross(linear, h_linear)
            if index + 1 == self.push_joint:
                local_force = world[index][0].T @ ca.vertcat(push_force, 0.0, 0.0)
                f_linear = f_linear - local_force
                f_angular = f_angular - ca.cross(ca.DM(self.push_point), local_force)
            forces.append([f_linear, f_angular])
        tau = [None] * self.nq
        for index in reversed(range(self.nq)):
            f_linear, f_angular = forces[index]
            tau[index] = ca.dot(ca.DM(self.axes[index]), f_angular)
            parent = self.parents[index] - 1
            if parent >= 0:
                local = self._rotation(index, q[index])
                translation = ca.DM(self.translations[index])
                moved = local @ f_linear
                forces[parent][0] = forces[parent][0] + moved
                forces[parent][1] = forces[parent][1] + local @ f_angular + ca.cross(translation, moved)
        rotation, translation = world[0]
        f_linear, f_angular = forces[0]
        linear = rotation @ f_linear
        angular = rotation @ f_angular + ca.cross(translation, linear)
        ground = ca.vertcat(linear[0], linear[2], angular[1]) + ca.DM(self.foot_weight)
        return ca.vertcat(*tau), ground

    def mass_matrix(self, q):
        """Joint-space mass matrix M(q) (kg m^2), the derivative of RNEA with respect to qdd."""
        a = ca.SX.sym("a", self.nq)
        tau, _ = self.rnea(q, ca.DM.zeros(self.nq), a, 0.0, gravity=False)
        return ca.jacobian(tau, a)

    def aba(self, q, v, tau, push_force=0.0):
        """Forward dynamics qdd = M(q)^-1 (tau - RNEA(q, qd, 0, F)) (rad/s^2): Pinocchio's ABA."""
        bias, _ = self.rnea(q, v, ca.DM.zeros(self.nq), push_force)
        return ca.solve(self.mass_matrix(q), tau - bias)
