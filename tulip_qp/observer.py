"""External-torque observer: what the robot's own state history says about an unknown push.

The controllers see only (q, v), as on the robot, but a controller may
remember its past states and the torques it sent. Over the last control
period the mean acceleration is a = (v_k - v_{k-1}) / dt, and the equation of
motion at the period's midpoint gives the generalised force that the
commanded torques do not explain:

    tau_ext = RNEA(q_mid, v_mid, a) - tau_{k-1}

(Pinocchio RNEA; q_mid, v_mid the midpoint averages). It is the estimate of
a push's generalised force one period late; a Gaussian push of 6 N s changes
by at most about 8 N per millisecond, so the lag is small.

Assuming the push is a horizontal force on the trunk, the ankle and hip rows
also give its size and height (:func:`horizontal_force_on_trunk`): the size
is what the friction rows need, and for a joint resting on a mechanical stop
(whose residual mixes the push with the stop's own torque, which the QP
models separately) the push's share is taken from that force. If the new
state does not follow from the previous one (positions off the trapezoidal
rule q_k = q_{k-1} + dt (v_k + v_{k-1}) / 2 by more than ``tolerance``: a
reset, a test, a jump), the estimate is zero. This is a finite-difference version of the
momentum-based disturbance observers used on torque-controlled robots.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from tulip_qp.model import Robot


def horizontal_force_on_trunk(
    robot: Robot, data: pin.Data, q: np.ndarray, external: np.ndarray
) -> tuple[float, np.ndarray]:
    """Horizontal force F (N) on the trunk that explains the ankle and hip rows of ``external``.

    A horizontal force F at height dz above the hip gives joint j the torque
    F (dx_hip/dq_j + domega_y/dq_j dz) (Pinocchio joint Jacobian of the hip). The hip row gives
    F dz, the ankle row then F. Returns F and the generalised force it implies on every joint
    (used for joints on a stop, whose own row the observer cannot read). (0, zeros) where
    the ankle's lever vanishes.
    """
    model = robot.model
    pin.computeJointJacobians(model, data, q)
    jacobian = pin.getJointJacobian(model, data, robot.trunk_joint, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    linear, angular = jacobian[0], jacobian[4]
    ankle, hip = robot.ankle, robot.hip
    if abs(linear[ankle]) < 1e-6 or abs(angular[hip]) < 1e-12:
        return 0.0, np.zeros(robot.nq)
    force_times_height = external[hip] / angular[hip]
    force = (external[ankle] - angular[ankle] * force_times_height) / linear[ankle]
    return float(force), force * linear + angular * force_times_height


class ExternalTorqueObserver:
    """Estimates the external generalised force (N m per joint) from consecutive states and torques."""

    def __init__(self, robot: Robot, dt: float, tolerance: float = 1e-4) -> None:
        self.robot = robot
        self.dt = dt
        self.tolerance = tolerance
        self.data = robot.data()
        self.reset()

    def reset(self) -> None:
        """Forget the history."""
        self.previous: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.estimate = np.zeros(self.robot.nq)
        self.force_x = 0.0

    def update(self, q: np.ndarray, v: np.ndarray, stops: list[int]) -> np.ndarray:
        """Estimate for the coming step from the new state; call :meth:`commit` with the torques sent."""
        self.force_x = 0.0
        if self.previous is None:
            self.estimate = np.zeros(self.robot.nq)
            return self.estimate
        q_previous, v_previous, tau_previous = self.previous
        if np.max(np.abs(q - q_previous - 0.5 * self.dt * (v + v_previous)), initial=0.0) > self.tolerance:
            self.estimate = np.zeros(self.robot.nq)
            return self.estimate
        acceleration = (v - v_previous) / self.dt
        needed = pin.rnea(self.robot.model, self.data, 0.5 * (q + q_previous), 0.5 * (v + v_previous), acceleration)
        estimate = np.array(needed) - tau_previous
        if not np.all(np.isfinite(estimate)):
            self.estimate = np.zeros(self.robot.nq)
            return self.estimate
        self.force_x, implied = horizontal_force_on_trunk(self.robot, self.data, q, estimate)
        estimate[stops] = implied[stops]  # a stop's own row mixes the push with the stop torque
        self.estimate = estimate
        return self.estimate

    def commit(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> None:
        """Remember the state and the torques sent at it."""
        self.previous = (np.array(q, dtype=float), np.array(v, dtype=float), np.array(tau, dtype=float))
