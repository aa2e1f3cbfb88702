"""Certify a bound: replay the optimal torques in the package's own simulator under a tracking feedback.

The optimiser's trajectory is a claim about the simulator's physics. This module tests the claim
with :class:`tulip_qp.simulation.Simulator` itself: a controller sends the optimal torques u*_k plus
a time-varying LQR correction, u_k = clip(u*_k - K_k (x_k - x*_k), -effort, effort), and the run
must recover with every constraint held as the simulator measures it (no CoP saturation, no torque
beyond the effort, no slipping, F_z >= F_min, every joint in range, the ICP back at the desired
ICP 3 s after the push).

TVLQR (Tedrake, *Underactuated Robotics*, ch. "Linear Quadratic Regulators", finite-horizon
discrete-time form): along the reference, Pinocchio's analytical derivatives
(``pin.computeABADerivatives``, Carpentier & Mansard 2018) give the continuous linearisation
d/dt dx = A_c dx + B_c du with A_c = [[0, I], [d qdd/d q, d qdd/d qd]], B_c = [[0], [M^-1]], a
stop joint's spring-damper added (d tau_stop / d q = -k, d tau_stop / d qd = -d on its stop); the
zero-order-hold discretisation over the control period dt is A, B = expm([[A_c, B_c], [0, 0]] dt).
The Riccati recursion P_k = Q + A^T P_{k+1} (A - B K_k), K_k = (R + B^T P_{k+1} B)^-1 B^T P_{k+1} A
runs backwards from the infinite-horizon solution at the final rest state, which also holds the
robot after the reference ends.

On a joint resting on its stop the simulator's stop is a stiff spring (:mod:`tulip_qp.plants.stops`), the
optimiser's a rigid one: the reference puts such a joint at its range end less tau_stop / k, where
the spring carries the optimiser's stop torque.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.linalg import expm, solve_discrete_are

from tulip_qp.model import Robot
from tulip_qp.optimal.trajectory import Trajectory
from tulip_qp.push import GaussianPush, PushApplicator
from tulip_qp.simulation import SimulationConfig, Simulator

#: LQR weights: joint angles (1/rad^2), rates (s^2/rad^2) and torques (1/(N m)^2).
Q_ANGLE, Q_RATE, R_TORQUE = 1e4, 1e2, 1.0


class TrackingController:
    """u = clip(u* - K (x - x*)) along a reference sampled at the control period (module docstring).

    Parameters
    ----------
    robot : Robot
        The robot.
    reference : Trajectory
        States at the control steps t_k = k dt and the torques held over each step.
    push : GaussianPush
        The push the reference was computed for (its force enters the linearisation).
    config : SimulationConfig
        The simulator's settings (control period, stops).
    """

    name = "optimal+tvlqr"

    def __init__(self, robot: Robot, reference: Trajectory, push: GaussianPush, config: SimulationConfig) -> None:
        self.robot, self.config = robot, config
        self.simulator = Simulator(robot, config)
        self.reference = self._with_stop_compression(reference)
        self.applicator = PushApplicator(robot, push)
        self.gains = self._gains()
        self.final_torque = self._hold_torque(self.reference.q[-1])
        self.k = 0

    def _with_stop_compression(self, reference: Trajectory) -> Trajectory:
        """The reference with each stop joint pressed into its spring so that the spring carries the stop torque.

        The simulator's stop torque is k depth + d d(depth)/dt while pressed (depth past the range
        end, :mod:`tulip_qp.plants.stops`); the depth that makes it the optimiser's lambda(t) follows the
        first-order lag d(depth)/dt = (lambda - k depth) / d, integrated exactly over each held step.
        """
        q, v = reference.q.copy(), reference.v.copy()
        stiffness, damping, dt = self.config.stop_stiffness, self.config.stop_damping, self.config.dt
        decay = np.exp(-stiffness * dt / damping)
        for index in self.simulator.stop_indices:
            at_lower = reference.q[0, index] <= self.robot.lower[index]
            limit, side = (self.robot.lower[index], 1.0) if at_lower else (self.robot.upper[index], -1.0)
            load = side * reference.stop[:, index]
            depth = np.zeros(reference.steps + 1)
            depth[0] = load[0] / stiffness
            for k in range(reference.steps):
                depth[k + 1] = load[k] / stiffness + (depth[k] - load[k] / stiffness) * decay
            q[:, index] = limit - side * depth
            v[:-1, index] = -side * np.diff(depth) / dt
            v[-1, index] = 0.0
        return Trajectory(reference.t, q, v, reference.tau, reference.impulse, stop=reference.stop)

    def _hold_torque(self, q: np.ndarray) -> np.ndarray:
        """Torques that hold q at rest: gravity less what the stops carry."""
        gravity = pin.computeGeneralizedGravity(self.robot.model, self.robot.data(), q)
        return np.array(gravity) - self.simulator.stop_torque(q, np.zeros(self.robot.nq))

    def _linearisation(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        """ZOH-discretised (A, B) of the simulator's dynamics at (q, v, tau, t) (module docstring)."""
        model, n = self.robot.model, self.robot.nq
        data = model.createData()
        pin.forwardKinematics(model, data, q)
        fext = self.applicator.external_forces(data, self.applicator.push.force(t))
        total = tau + self.simulator.stop_torque(q, v)
        pin.computeABADerivatives(model, data, q, v, total, fext)
        dq, dv = np.array(data.ddq_dq), np.array(data.ddq_dv)
        inverse = np.array(data.Minv)
        for index in self.simulator.stop_indices:
            dq[:, index] -= inverse[:, index] * self.config.stop_stiffness
            dv[:, index] -= inverse[:, index] * self.config.stop_damping
        augmented = np.zeros((3 * n, 3 * n))
        augmented[:n, n : 2 * n] = np.eye(n)
        augmented[n : 2 * n, :n], augmented[n : 2 * n, n : 2 * n] = dq, dv
        augmented[n : 2 * n, 2 * n :] = inverse
        discrete = expm(augmented * self.config.dt)
        return discrete[: 2 * n, : 2 * n], discrete[: 2 * n, 2 * n :]

    def _gains(self) -> list[np.ndarray]:
        """TVLQR gains K_k backwards from the infinite-horizon gain at the final rest state."""
        n, ref = self.robot.nq, self.reference
        weights = np.diag(np.concatenate([np.full(n, Q_ANGLE), np.full(n, Q_RATE)]))
        cost = R_TORQUE * np.eye(n)
        final_q = ref.q[-1]
        A, B = self._linearisation(final_q, np.zeros(n), self._hold_torque(final_q), ref.t[-1])
        P = solve_discrete_are(A, B, weights, cost)
        self.final_gain = np.linalg.solve(cost + B.T @ P @ B, B.T @ P @ A)
        gains = [None] * ref.steps
        for k in reversed(range(ref.steps)):
            A, B = self._linearisation(ref.q[k], ref.v[k], ref.tau[k], ref.t[k])
            gain = np.linalg.solve(cost + B.T @ P @ B, B.T @ P @ A)
            P = weights + A.T @ P @ (A - B @ gain)
            P = 0.5 * (P + P.T)
            gains[k] = gain
        return gains

    def reset(self) -> None:
        """Back to the first control step."""
        self.k = 0

    def __call__(self, q: np.ndarray, v: np.ndarray, **_) -> np.ndarray:
        """Torques for this control step (N m); the steps are counted from :meth:`reset`."""
        ref, k = self.reference, self.k
        self.k += 1
        if k < ref.steps:
            error = np.concatenate([q - ref.q[k], v - ref.v[k]])
            command = ref.tau[k] - self.gains[k] @ error
        else:
            error = np.concatenate([q - ref.q[-1], v])
            command = self.final_torque - self.final_gain @ error
        return np.clip(command, -self.robot.effort_limit, self.robot.effort_limit)


def certify(robot: Robot, reference: Trajectory, push: GaussianPush, min_normal_force: float) -> dict:
    """Replay ``reference`` under TVLQR in the simulator (module docstring); the measured checks.

    ``reference`` must be sampled at the simulator's control period. Returns ``certified`` (the run
    recovered and held every constraint), the simulator's outcome and counts, the smallest F_z, the
    largest tracking error and feedback torque.
    """
    config = SimulationConfig()
    if abs(reference.t[1] - reference.t[0] - config.dt) > 1e-12:
        raise ValueError(f"certification needs a reference on the simulator's {config.dt} s grid")
    controller = TrackingController(robot, reference, push, config)
    log = Simulator(robot, config).run(controller, push, reference.q[0])
    steps = min(len(log.t), reference.steps)
    reference_q = controller.reference.q[:steps]
    feedback = np.abs(log.tau_command[:steps] - reference.tau[:steps])
    checks = {
        "recovered": bool(log.outcome.recovered),
        "reason": log.outcome.reason,
        "ankle_saturated_steps": int(log.ankle_saturated.sum()),
        "torque_saturated_steps": int(log.torque_saturated.sum()),
        "slipping_steps": int(log.slipping.sum()),
        "min_normal_force_N": float(log.wrench[:, 1].min()),
        "tracking_error_max_rad": float(np.abs(log.q[:steps] - reference_q).max()),
        "feedback_torque_max_Nm": float(feedback.max()),
        "cop_range_m": [float(log.cop.min()), float(log.cop.max())],
        "com_range_m": [float(log.com[:, 0].min()), float(log.com[:, 0].max())],
        "final_icp_error_m": float(abs(log.icp[-1] - robot.foot_middle_x)),
    }
    checks["certified"] = bool(
        checks["recovered"]
        and checks["ankle_saturated_steps"] == 0
        and checks["torque_saturated_steps"] == 0
        and checks["slipping_steps"] == 0
        and checks["min_normal_force_N"] >= min_normal_force
    )
    return checks
