"""Free foot on the ground in Pinocchio: the foot-contact mode's own engine.

The robot is :attr:`tulip_qp.model.Robot.floating_model`: the foot is a body
free in the sagittal plane (coordinates ``[x, z, pitch]``, pitch about +y)
with its URDF mass and inertia, the joints above it as in the fixed model.
The ground acts on the heel and toe points; the push enters as an external
force, the torques and the mechanical stops as joint torques. Two contact
laws (``config.contact_model``), ``config.substeps`` steps per control step
(0.25 ms by default):

- ``"rigid"`` (default): time stepping with contact impulses
  (:mod:`tulip_qp.plants.rigid_contact`), semi-implicit Euler: ``v+ = v + h ABA(q, v,
  tau) + M^-1 J^T lambda``, ``q+ = q + h v+``. The foot does not sink; it
  stays flat until the ground cannot hold it, then tips about an edge,
  slides or lifts. A hard floor, the QP's own assumption;
- ``"compliant"``: heel and toe on spring-dampers with stiction
  (:mod:`tulip_qp.plants.contact`), RK4 with the anchors held within a step. A soft
  sole whose stiffness can be swept; ``reset`` then puts the foot at its
  static equilibrium on the springs (the sinking that carries the weight at
  the CoM), so a robot at rest with gravity-compensating torques starts at
  rest.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from numba import njit

from tulip_qp.model import Robot
from tulip_qp.plants.base import StepReport, rk4_step
from tulip_qp.plants.contact import CompliantContact
from tulip_qp.plants.rigid_contact import RigidContact, contact_step
from tulip_qp.plants.stops import MechanicalStops
from tulip_qp.push import GaussianPush, PushApplicator

BASE = 3  # foot coordinates ahead of the joints


@njit(cache=True)
def rigid_points(rotation, translation, linear, angular, offsets, points, velocities) -> None:
    """World ``[x, z]`` and ``[x', z']`` of points fixed at ``offsets`` (rows, m) in a body of placement
    ``(rotation, translation)`` and velocity ``(linear, angular)`` in its own frame (m/s, rad/s).

    Compiled (numba): as numpy on 2 x 3 arrays this cost three times Pinocchio's frame calls.
    """
    for i in range(offsets.shape[0]):
        r = offsets[i]
        swept = (
            linear[0] + angular[1] * r[2] - angular[2] * r[1],
            linear[1] + angular[2] * r[0] - angular[0] * r[2],
            linear[2] + angular[0] * r[1] - angular[1] * r[0],
        )
        for column, axis in enumerate((0, 2)):
            position, velocity = translation[axis], 0.0
            for k in range(3):
                position += rotation[axis, k] * r[k]
                velocity += rotation[axis, k] * swept[k]
            points[i, column] = position
            velocities[i, column] = velocity


@njit(cache=True)
def local_wrench(rotation, offsets, forces, wrench) -> None:
    """``[f, r x f]`` (N, N m; 6) in a body's frame of world forces ``forces`` (rows ``[f_x, f_z]``)
    acting at points fixed at ``offsets`` (rows, m) in that body of world orientation ``rotation``."""
    wrench[:] = 0.0
    for i in range(offsets.shape[0]):
        r = offsets[i]
        f = (
            rotation[0, 0] * forces[i, 0] + rotation[2, 0] * forces[i, 1],
            rotation[0, 1] * forces[i, 0] + rotation[2, 1] * forces[i, 1],
            rotation[0, 2] * forces[i, 0] + rotation[2, 2] * forces[i, 1],
        )  # R^T [f_x, 0, f_z]
        for k in range(3):
            wrench[k] += f[k]
        wrench[3] += r[1] * f[2] - r[2] * f[1]
        wrench[4] += r[2] * f[0] - r[0] * f[2]
        wrench[5] += r[0] * f[1] - r[1] * f[0]


class PinocchioFootContact:
    """The foot-contact plant (module docstring); ``config`` is a :class:`tulip_qp.simulation.SimulationConfig`."""

    free_foot = True

    def __init__(self, robot: Robot, config) -> None:
        self.robot = robot
        self.config = config
        self.model = robot.floating_model
        self.data = self.model.createData()
        self.stops = MechanicalStops(robot, config.stop_joints, config.stop_stiffness, config.stop_damping)
        self.rigid = config.contact_model == "rigid"
        self.contact = CompliantContact(config.contact_parameters, robot.sole_z)
        self.solver = RigidContact(config.friction)
        self.contact_work = 0.0  # J, work of the rigid contact's impulses since reset (never positive)
        self.points = [self.model.getFrameId("heel"), self.model.getFrameId("toe")]
        self.foot_joint = 1
        # heel and toe in the foot joint's frame (the free foot is the floating model's first body)
        self._offsets = np.array([self.model.frames[frame].placement.translation for frame in self.points])
        if any(self.model.frames[frame].parentJoint != self.foot_joint for frame in self.points):
            raise ValueError("the heel and toe frames must be on the foot")
        # external forces: the ground's alone, and the push's with the ground's; vectors filled in place
        self._zero_forces, self._push_forces = pin.StdVec_Force(), pin.StdVec_Force()
        for forces in (self._zero_forces, self._push_forces):
            forces.extend(pin.Force.Zero() for _ in range(self.model.njoints))
        self.q = np.zeros(self.model.nq)
        self.v = np.zeros(self.model.nv)
        self.applicator: PushApplicator | None = None
        self._push_on_foot = False  # the push acts on the foot's own body (set at each reset)
        self._jacobian = np.zeros((4, self.model.nv))  # rows x, z of heel then toe
        self._points = np.zeros((2, 2))
        self._lower = np.tril_indices(self.model.nv, -1)

    def reset(self, q: np.ndarray, v: np.ndarray, push: GaussianPush) -> None:
        """Joint state (q, v), foot at its static equilibrium (module docstring)."""
        if push.model != "force":
            raise ValueError(f"contact mode 'foot' supports only push model 'force', got '{push.model}'")
        self.applicator = PushApplicator(self.robot, push)
        self._push_on_foot = self.applicator.floating_parent[0] == self.foot_joint
        joints = np.array(q, dtype=float)
        self.contact_work = 0.0
        if self.rigid:  # a hard floor: the foot rests flat at its nominal pose
            self.q = np.concatenate([np.zeros(BASE), joints])
            self.v = np.concatenate([np.zeros(BASE), np.array(v, dtype=float)])
            return
        # static equilibrium on two linear springs: normal forces from the whole CoM (weight W at x_G),
        # f_heel + f_toe = W and x_heel f_heel + x_toe f_toe = x_G W, sinking d_i = f_i / k; repeated
        # until the pitch settles, because the CoM moves with the pitch (a contraction: ~1e-3 per pass)
        robot, stiffness = self.robot, self.config.contact_parameters.stiffness
        weight = (robot.mass_above_ankle + robot.foot_mass) * robot.gravity
        height, pitch = 0.0, 0.0
        for _ in range(20):
            configuration = np.concatenate([[0.0, height, pitch], joints])
            com_x = float(pin.centerOfMass(self.model, self.data, configuration)[0])
            # world x of the edges: RY(pitch) maps the sole point (x, sole_z) to x cos + sole_z sin
            heel, toe = (x * np.cos(pitch) + robot.sole_z * np.sin(pitch) for x in (robot.heel_x, robot.toe_x))
            toe_force = weight * (com_x - heel) / (toe - heel)
            heel_force = weight - toe_force
            # and to z = height + sole_z cos(pitch) - x sin(pitch); the ground is z = sole_z
            pitch = float(np.arcsin((toe_force - heel_force) / stiffness / (robot.toe_x - robot.heel_x)))
            height = robot.sole_z - heel_force / stiffness + robot.heel_x * np.sin(pitch) - robot.sole_z * np.cos(pitch)
        solution = np.array([height, pitch])
        self.q = np.concatenate([[0.0, solution[0], solution[1]], joints])
        self.v = np.concatenate([np.zeros(BASE), np.array(v, dtype=float)])
        self.contact.reset(self.point_states(self.q, self.v)[0][:, 0])

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions (rad) and velocities (rad/s)."""
        return self.q[BASE:].copy(), self.v[BASE:].copy()

    def foot_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Foot ``[x, z, pitch]`` (m, m, rad about +y) and rates."""
        return self.q[:BASE].copy(), self.v[:BASE].copy()

    def point_states(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World ``[[x, z], ...]`` positions (m) and velocities (m/s) of heel and toe.

        Both are fixed in the foot's joint frame at offsets ``r``: ``p = t + R r`` and
        ``p' = R (v + w x r)`` from the joint's placement ``(R, t)`` and its velocity ``(v, w)`` in
        its own frame, one forward-kinematics pass (the frame calls cost more than the arithmetic).
        """
        pin.forwardKinematics(self.model, self.data, q, v)
        placement, motion = self.data.oMi[self.foot_joint], self.data.v[self.foot_joint]
        points, velocities = np.empty((2, 2)), np.empty((2, 2))
        rigid_points(
            placement.rotation, placement.translation, motion.linear, motion.angular, self._offsets, points, velocities
        )
        return points, velocities

    def _acceleration(
        self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, t: float | None, contact: bool = True
    ) -> np.ndarray:
        """Accelerations (ABA) with the compliant contact's forces (if ``contact``), stops, push at t (None: none)."""
        model, data = self.model, self.data
        generalised = tau.copy()
        if self.stops:
            generalised[BASE:] += self.stops.torque(q[BASE:], v[BASE:])
        force_x = 0.0 if t is None else self.applicator.push.force(t)
        if not contact and force_x == 0.0:  # the rigid contact adds its impulses afterwards
            return np.array(pin.aba(model, data, q, v, generalised))
        if contact:
            points, velocities = self.point_states(q, v)  # also leaves data.oMi at q
            forces = self.contact.forces(points, velocities)[0]
        else:  # the push needs the placements only
            pin.forwardKinematics(model, data, q)
        if force_x == 0.0:
            fext = self._zero_forces
        else:
            fext = self.applicator.floating_external_forces(data, force_x, self._push_forces)
        # the foot's entry: the push's (just written, if it acts on the foot's body) and the ground's;
        # the vectors are reused, so an entry not written here is set
        pushed_foot = fext is self._push_forces and self._push_on_foot
        if contact:
            # the ground's forces on heel and toe as one wrench in the foot joint's frame
            local = np.empty(6)
            local_wrench(data.oMi[self.foot_joint].rotation, self._offsets, forces, local)
            ground = pin.Force(local)
            fext[self.foot_joint] = fext[self.foot_joint] + ground if pushed_foot else ground
        elif not pushed_foot:
            fext[self.foot_joint] = pin.Force.Zero()
        return np.array(pin.aba(model, data, q, v, generalised, fext))

    def step(self, tau: np.ndarray, t: float) -> StepReport:
        """``substeps`` steps with ``tau`` (N m) held; reports the contact of the first (rigid) or its start."""
        generalised = np.concatenate([np.zeros(BASE), tau])
        h = self.config.dt / self.config.substeps
        report = None
        lowest = np.full(2, np.inf)  # each edge's least normal force over the substeps (N)
        for substep in range(self.config.substeps):
            time = t + substep * h
            if self.rigid:
                points, forces = self._rigid_step(generalised, time, h)
            else:
                points, velocities = self.point_states(self.q, self.v)
                forces, _ = self.contact.forces(points, velocities)
                self.q, self.v = rk4_step(self._acceleration, self.q, self.v, generalised, time, h)
                self.contact.slide_anchors(*self.point_states(self.q, self.v))
            if report is None:
                wrench = np.array(
                    [forces[:, 0].sum(), forces[:, 1].sum(), points[:, 1] @ forces[:, 0] - points[:, 0] @ forces[:, 1]]
                )
                report = StepReport(np.array(tau, dtype=float), wrench, forces.reshape(-1))
            lowest = np.minimum(lowest, forces[:, 1])
        report.edge_force_min = lowest
        return report

    def _rigid_step(self, tau: np.ndarray, t: float, h: float) -> tuple[np.ndarray, np.ndarray]:
        """One time step of the rigid contact; returns the points (before it) and their mean forces (N)."""
        model, data = self.model, self.data
        q, v = self.q, self.v
        free_acceleration = self._acceleration(q, v, tau, t, contact=False)
        pin.computeJointJacobians(model, data, q)
        jacobian, points = self._jacobian, self._points
        for i, frame in enumerate(self.points):
            jacobian[2 * i : 2 * i + 2] = pin.getFrameJacobian(
                model, data, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            )[::2][:2]
            points[i] = pin.updateFramePlacement(model, data, frame).translation[::2]
        points = points.copy()
        inverse = pin.computeMinverse(model, data, q)
        gaps = points[:, 1] - self.robot.sole_z
        impulses, q_next, v_next = np.empty(4), np.empty_like(q), np.empty_like(v)
        work = contact_step(
            inverse, jacobian, q, v, free_acceleration, h, gaps, self.solver.friction, self.solver.baumgarte,
            impulses, q_next, v_next,
        )  # fmt: skip
        if math.isnan(work):  # no contact mode holds (never seen): projected Gauss-Seidel
            inverse[self._lower] = inverse.T[self._lower]
            mapped = inverse @ jacobian.T
            v_free = v + h * free_acceleration
            c_free = jacobian @ v_free
            impulses = self.solver.solve(jacobian @ mapped, c_free, gaps, h)
            v_next = v_free + mapped @ impulses
            q_next = q + h * v_next
            work = self.solver.work(impulses, c_free, jacobian @ v_next)
        self.q, self.v = q_next, v_next
        self.contact_work += work
        return points, impulses.reshape(2, 2) / h

    def energy(self) -> float:
        """Kinetic + gravitational (+ compliant contact's spring) energy (J) of the current state."""
        model, data = self.model, self.data
        kinetic = pin.computeKineticEnergy(model, data, self.q, self.v)
        potential = pin.computePotentialEnergy(model, data, self.q)
        stored = 0.0 if self.rigid else self.contact.stored_energy(self.point_states(self.q, self.v)[0])
        return float(kinetic + potential + stored)
