"""Free foot on compliant ground in Pinocchio: the foot-contact mode's own engine.

The robot is :attr:`tulip_qp.model.Robot.floating_model`: the foot is a body
free in the sagittal plane (coordinates ``[x, z, pitch]``, pitch about +y)
with its URDF mass and inertia, the joints above it as in the fixed model.
The ground acts on the heel and toe points through
:class:`tulip_qp.contact.CompliantContact`; those forces and the push enter
Pinocchio's ABA as external forces, the torques and the mechanical stops as
joint torques. RK4 with the stiction anchors held within a step and dragged
after it; ``config.substeps`` RK4 steps per control step (0.25 ms by default).

``reset`` puts the foot at its static equilibrium under the robot at rest
(foot x = 0, height and pitch solved so the foot's accelerations vanish with
gravity-compensating joint torques), so a robot at rest starts at rest.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.optimize import fsolve

from tulip_qp.contact import CompliantContact
from tulip_qp.model import Robot
from tulip_qp.plants.base import StepReport, rk4_step
from tulip_qp.push import GaussianPush, PushApplicator
from tulip_qp.stops import MechanicalStops

BASE = 3  # foot coordinates ahead of the joints


class PinocchioFootContact:
    """The foot-contact plant (module docstring); ``config`` is a :class:`tulip_qp.simulation.SimulationConfig`."""

    free_foot = True

    def __init__(self, robot: Robot, config) -> None:
        self.robot = robot
        self.config = config
        self.model = robot.floating_model
        self.data = self.model.createData()
        self.stops = MechanicalStops(robot, config.stop_joints, config.stop_stiffness, config.stop_damping)
        self.contact = CompliantContact(config.contact_parameters, robot.sole_z)
        self.points = [self.model.getFrameId("heel"), self.model.getFrameId("toe")]
        self.foot_joint = 1
        self.q = np.zeros(self.model.nq)
        self.v = np.zeros(self.model.nv)
        self.applicator: PushApplicator | None = None

    def reset(self, q: np.ndarray, v: np.ndarray, push: GaussianPush) -> None:
        """Joint state (q, v), foot at its static equilibrium (module docstring)."""
        if push.model != "force":
            raise ValueError(f"contact mode 'foot' supports only push model 'force', got '{push.model}'")
        self.applicator = PushApplicator(self.robot, push)
        joints = np.array(q, dtype=float)
        rest = np.zeros(self.model.nv)
        self.contact.reset(np.array([self.robot.heel_x, self.robot.toe_x]))

        def residual(unknowns: np.ndarray) -> np.ndarray:
            configuration = np.concatenate([[0.0, unknowns[0], unknowns[1]], joints])
            tau = np.array(pin.computeGeneralizedGravity(self.model, self.data, configuration))
            tau[:BASE] = 0.0
            return self._acceleration(configuration, rest, tau, None)[1:BASE]

        weight = (self.robot.mass + self.robot.foot_mass) * self.robot.gravity
        sinking = weight / (2.0 * self.config.contact_parameters.stiffness)
        solution = fsolve(residual, np.array([-sinking, 0.0]), xtol=1e-14)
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
        """World ``[[x, z], ...]`` positions (m) and velocities (m/s) of heel and toe."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q, v)
        points, velocities = np.empty((2, 2)), np.empty((2, 2))
        for i, frame in enumerate(self.points):
            placement = pin.updateFramePlacement(model, data, frame)
            velocity = pin.getFrameVelocity(model, data, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).linear
            points[i] = placement.translation[[0, 2]]
            velocities[i] = velocity[[0, 2]]
        return points, velocities

    def _acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, t: float | None) -> np.ndarray:
        """Accelerations (ABA) with contact forces, stops and the push at time t (None: no push)."""
        model, data = self.model, self.data
        points, velocities = self.point_states(q, v)  # also leaves data.oMi at q
        forces, _ = self.contact.forces(points, velocities)
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        if t is not None:
            force_x = self.applicator.push.force(t)
            if force_x != 0.0:
                fext = self.applicator.floating_external_forces(data, force_x)
        total = pin.Force.Zero()
        for point, force in zip(points, forces, strict=True):
            linear = np.array([force[0], 0.0, force[1]])
            total += pin.Force(linear, np.cross(np.array([point[0], 0.0, point[1]]), linear))
        fext[self.foot_joint] = fext[self.foot_joint] + data.oMi[self.foot_joint].actInv(total)
        generalised = tau.copy()
        if self.stops:
            generalised[BASE:] += self.stops.torque(q[BASE:], v[BASE:])
        return np.array(pin.aba(model, data, q, v, generalised, fext))

    def step(self, tau: np.ndarray, t: float) -> StepReport:
        """``substeps`` RK4 steps with ``tau`` (N m) held; reports the contact at the step start."""
        points, velocities = self.point_states(self.q, self.v)
        forces, _ = self.contact.forces(points, velocities)
        moment = sum(point[1] * force[0] - point[0] * force[1] for point, force in zip(points, forces, strict=True))
        wrench = np.array([forces[:, 0].sum(), forces[:, 1].sum(), moment])
        generalised = np.concatenate([np.zeros(BASE), tau])
        h = self.config.dt / self.config.substeps
        for substep in range(self.config.substeps):
            self.q, self.v = rk4_step(self._acceleration, self.q, self.v, generalised, t + substep * h, h)
            self.contact.slide_anchors(*self.point_states(self.q, self.v))
        return StepReport(np.array(tau, dtype=float), wrench, forces.reshape(-1))

    def energy(self) -> float:
        """Kinetic + gravitational + contact-spring energy (J) of the current state."""
        model, data = self.model, self.data
        kinetic = pin.computeKineticEnergy(model, data, self.q, self.v)
        potential = pin.computePotentialEnergy(model, data, self.q)
        return float(kinetic + potential + self.contact.stored_energy(self.point_states(self.q, self.v)[0]))
