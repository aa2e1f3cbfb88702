"""Fixed flat foot in Pinocchio: forward dynamics of the fixed-base chain, fixed-step RK4.

One control step (period ``dt``, zero-order hold) is split into ``substeps``
RK4 steps of the joint state (q, v). At the start of each RK4 step:

- the ground-reaction wrench [F_x, F_z, M_y] on the fixed foot is computed
  from the dynamics (ABA for the accelerations, then RNEA's ankle joint
  wrench plus the foot's weight), not assumed to be m g;
- a flat foot can only transmit an ankle torque whose CoP lies between heel
  and toe: if the CoP leaves the foot the ankle torque is saturated to the
  limit with the *true* F_z (the thesis's eq. 7-2 with F_z = m g). The wrench
  is affine in the ankle torque, so the limit is exact. ``cop_limit
  "thesis-mg"`` clips it with m g instead, as the thesis did.

Mechanical stops (:mod:`tulip_qp.plants.stops`) add their torque in every stage.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from tulip_qp.dynamics import ground_wrench
from tulip_qp.model import Robot
from tulip_qp.plants.base import StepReport, cop_limited, fixed_foot_step, rk4_step
from tulip_qp.plants.stops import MechanicalStops
from tulip_qp.push import GaussianPush, PushApplicator


class PinocchioFixedFoot:
    """The fixed-foot plant (module docstring); ``config`` is a :class:`tulip_qp.simulation.SimulationConfig`."""

    free_foot = False

    def __init__(self, robot: Robot, config) -> None:
        self.robot = robot
        self.config = config
        self.data = robot.data()
        self.stops = MechanicalStops(robot, config.stop_joints, config.stop_stiffness, config.stop_damping)
        self._has_stops = bool(self.stops)
        self.q = np.zeros(robot.nq)
        self.v = np.zeros(robot.nq)
        self.applicator: PushApplicator | None = None
        self._start_torque: np.ndarray | None = None  # the torques of the last wrench, and their ABA
        self._start_acceleration = np.zeros(robot.nq)
        # the push's external forces, zero but at its joint: one vector, filled in place
        self._push_forces = pin.StdVec_Force()
        self._push_forces.extend(pin.Force.Zero() for _ in range(robot.model.njoints))

    def reset(self, q: np.ndarray, v: np.ndarray, push: GaussianPush) -> None:
        """Start at joint state (q, v) with ``push`` to come."""
        self.q, self.v = np.array(q, dtype=float), np.array(v, dtype=float)
        self.applicator = PushApplicator(self.robot, push)

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions (rad) and velocities (rad/s)."""
        return self.q.copy(), self.v.copy()

    def foot_state(self) -> tuple[np.ndarray, np.ndarray]:
        """The foot does not move: zeros."""
        return np.zeros(3), np.zeros(3)

    def step(self, tau: np.ndarray, t: float) -> StepReport:
        """``substeps`` RK4 steps with the CoP-limited torques of each step's start (module docstring)."""

        def advance(applied: np.ndarray, time: float, h: float) -> None:
            # the wrench's ABA at the step's start is RK4's first stage when the torques were not limited
            first = self._start_acceleration if applied is self._start_torque else None
            self.q, self.v = rk4_step(self.acceleration, self.q, self.v, applied, time, h, first)

        return fixed_foot_step(
            self.robot,
            self.config,
            t,
            lambda time: self.contact(self.q, self.v, tau, time),
            advance,
            lambda applied, time: self.wrench(self.q, self.v, applied, time),
        )

    def _inputs(self, q: np.ndarray, force_x: float):
        """Extra generalised torque, ABA external forces, RNEA external forces, ankle correction."""
        robot, data, applicator = self.robot, self.data, self.applicator
        if force_x == 0.0:  # ABA and RNEA need no placements; ground_wrench runs its own kinematics
            return None, None, None, 0.0
        pin.forwardKinematics(robot.model, data, q)
        physical = applicator.external_forces(data, force_x, self._push_forces)
        if applicator.push.model == "force":
            return None, physical, physical, 0.0
        printed = applicator.generalised_force(data, q, force_x)
        true = applicator.generalised_force_physical(data, q, force_x)
        pin.forwardKinematics(robot.model, data, q)
        return printed, None, physical, float(printed[robot.ankle] - true[robot.ankle])

    def _torque(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, extra: np.ndarray | None) -> np.ndarray:
        """The joint torques with the stops' and the push's generalised torque ``extra`` (None: none) added."""
        total = tau + self.stops.torque(q, v) if self._has_stops else tau
        return total if extra is None else total + extra

    def acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, t: float) -> np.ndarray:
        """Joint accelerations (rad/s^2) by ABA with the stops and the push at time t."""
        extra, fext, _, _ = self._inputs(q, self.applicator.push.force(t))
        total = self._torque(q, v, tau, extra)
        if fext is None:
            return pin.aba(self.robot.model, self.data, q, v, total)
        return pin.aba(self.robot.model, self.data, q, v, total, fext)

    def wrench(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, t: float) -> np.ndarray:
        """Ground wrench [F_x, F_z, M_y] (N, N m) at state (q, v) with joint torques ``tau``."""
        robot, data, model = self.robot, self.data, self.robot.model
        extra, fext, fext_rnea, correction = self._inputs(q, self.applicator.push.force(t))
        total = self._torque(q, v, tau, extra)
        a = pin.aba(model, data, q, v, total) if fext is None else pin.aba(model, data, q, v, total, fext)
        self._start_torque, self._start_acceleration = tau, a.copy()
        return ground_wrench(robot, data, q, v, a, fext_rnea, correction)

    def contact(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray, bool]:
        """Saturate the ankle torque so the CoP stays in the foot; return (tau, wrench, saturated)."""
        return cop_limited(self.robot, self.config.cop_limit, tau, lambda torques: self.wrench(q, v, torques, t))
