"""Push observer: a generalised-momentum disturbance observer on the joint rows.

De Luca & Mattone (2005), Haddadin, De Luca & Albu-Schaeffer (2017, sec. 4.2).
With the generalised momentum ``p = M(q) v`` of the free-foot model, the
equation of motion gives

    pdot = S^T tau + J_c^T f + tau_ext - beta(q, v),    beta = g(q) - C(q, v)^T v

(Pinocchio: CRBA, Coriolis matrix, generalised gravity). The ground's forces
act on the foot only, and the foot is the root of the chain, so the *joint*
rows of ``J_c^T f`` are zero: on those rows everything but the push is known.
The observer's residual on the joint rows,

    r(t) = K_O (p_j(t) - p_j(0) - integral_0^t (tau + r - beta_j) ds),

obeys ``rdot = K_O (tau_ext,j - r)``: a first-order low-pass of the joint
rows of the push with bandwidth ``K_O`` (rad/s), whatever the foot and the
ground do. Discretised at the control period ``dt`` (``beta`` by the
trapezoidal rule, the torques held over the period), ``K_O dt = 1`` is the
one-period finite difference, ``K_O dt < 1`` a filter; stable for
``K_O dt < 2``.

Why the joint rows only: the previous estimate used the fixed-foot model,
whose every row contains the ground's reaction, so a foot rocking on a
compliant floor was read as a push and fed back with a loop gain above 1.

Assuming the push is a horizontal force on the trunk, the ankle and hip rows
give its size and height (:func:`horizontal_force_on_trunk`): the size is
what the friction rows need, and from it come the push's share in the foot
rows and, for a joint resting on a mechanical stop (whose residual mixes the
push with the stop's own torque), in that joint's row. If the new state does
not follow from the previous one (positions off the trapezoidal rule by more
than ``tolerance``: a reset, a test, a jump) the observer starts afresh.

It reads ``M``, ``g`` and the trunk's Jacobian from the controller's Pinocchio pass
(:class:`tulip_qp.step_state.StepState`) and adds one pass of its own, the Coriolis matrix.
"""

from __future__ import annotations

import math

import numpy as np

from tulip_qp.model import Robot
from tulip_qp.step_state import FOOT, StepState


def horizontal_force_on_trunk(
    robot: Robot, trunk_jacobian: np.ndarray, joint_rows: list[float]
) -> tuple[float, list[float]]:
    """Horizontal force F (N) on the trunk that explains the ankle and hip rows of ``joint_rows``.

    ``trunk_jacobian`` (6 x nv, world-aligned at the trunk joint) belongs to the free-foot model
    (foot first); ``joint_rows`` is a generalised force on the joints. A horizontal force F at
    height dz above the hip gives coordinate j the force F (dx_hip/dq_j + domega_y/dq_j dz). The hip
    row gives F dz, the ankle row then F. Returns F and the generalised force it implies on every
    coordinate, the foot's included. (0, zeros) where the ankle's lever vanishes.
    """
    linear, angular = trunk_jacobian[0].tolist(), trunk_jacobian[4].tolist()
    ankle, hip = FOOT + robot.ankle, FOOT + robot.hip
    lever, hip_arm = linear[ankle], angular[hip]
    if abs(lever) < 1e-6 or abs(hip_arm) < 1e-12:
        return 0.0, [0.0] * len(linear)
    force_times_height = joint_rows[robot.hip] / hip_arm
    force = (joint_rows[robot.ankle] - angular[ankle] * force_times_height) / lever
    return force, [force * dx + dtheta * force_times_height for dx, dtheta in zip(linear, angular, strict=True)]


class MomentumObserver:
    """Estimates the push's generalised force from the state history and the torques sent (module docstring).

    Parameters
    ----------
    robot
        The robot (its free-foot model).
    dt
        Control period (s).
    bandwidth
        ``K_O`` (rad/s); ``1 / dt`` is the one-period finite difference.
    tolerance
        Largest jump (rad or m) off the trapezoidal rule before the history is dropped.
    """

    def __init__(self, robot: Robot, dt: float, bandwidth: float, tolerance: float) -> None:
        if not 0.0 < bandwidth * dt < 2.0:
            raise ValueError(f"observer bandwidth must satisfy 0 < K_O dt < 2, got K_O = {bandwidth} 1/s")
        self.robot = robot
        self.dt = dt
        self.bandwidth = bandwidth
        self.tolerance = tolerance
        self.nv = robot.floating_model.nv
        self.reset()

    def reset(self) -> None:
        """Forget the history."""
        self.previous: tuple[list, list, list, list] | None = None
        self.residual = [0.0] * self.robot.nq
        self.estimate = np.zeros(self.nv)
        self.force_x = 0.0
        self._pending: tuple[list, list, list] | None = None

    def update(self, state: StepState, applied: np.ndarray | None = None) -> np.ndarray:
        """Estimate (free-foot coordinates) at the state of this step; then call :meth:`commit` with the torques sent.

        ``applied``: the joint torques that acted over the last period where they are measured (a
        series-elastic actuator's spring), instead of the torques sent then. The joint rows are
        short (nq = 2-3), so the filter runs on Python floats.
        """
        velocity = state.velocity
        configuration_values, velocity_values = state.configuration.tolist(), velocity.tolist()
        momentum = (state.mass[FOOT:] @ velocity).tolist()
        # beta = g - C^T v on the joint rows: (C^T v)_j = C[:, j] . v
        beta = (state.gravity_torque[FOOT:] - velocity @ state.coriolis()[:, FOOT:]).tolist()
        self.force_x = 0.0
        self._pending = (configuration_values, velocity_values, beta)
        if self.previous is not None:
            q_previous, v_previous, beta_previous, tau_previous = self.previous
            if applied is not None:
                tau_previous = applied.tolist()
            half_dt = 0.5 * self.dt
            jump = max(
                abs(q1 - q0 - half_dt * (v1 + v0))
                for q1, q0, v1, v0 in zip(configuration_values, q_previous, velocity_values, v_previous, strict=True)
            )
            if not jump <= self.tolerance or not math.isfinite(sum(momentum)):  # NaN fails the first test
                self.previous = None
        if self.previous is None:
            self.residual = [0.0] * self.robot.nq
            self.estimate = np.zeros(self.nv)
            self.momentum = momentum
            return self.estimate
        dt, gain = self.dt, self.bandwidth
        residual = [
            r + gain * (p - (p0 + dt * (tau + r - 0.5 * (b0 + b))))
            for r, p, p0, tau, b0, b in zip(
                self.residual, momentum, self.momentum, tau_previous, beta_previous, beta, strict=True
            )
        ]
        self.momentum = momentum
        if not math.isfinite(sum(residual)):
            self.reset()
            return self.estimate
        self.residual = residual
        self.force_x, implied = horizontal_force_on_trunk(self.robot, state.trunk_jacobian(), residual)
        # foot rows from the fitted force: their measured rows hold the ground's forces; a joint on
        # its stop keeps the fitted value too, its row mixes the push with the stop's torque
        estimate = implied[:FOOT] + residual
        for index, joint in enumerate(state.stop_joints):
            if state.on_stop[index]:
                estimate[FOOT + joint] = implied[FOOT + joint]
        self.estimate = np.array(estimate)
        return self.estimate

    @property
    def pending(self) -> bool:
        """True after an :meth:`update` that awaits its :meth:`commit`."""
        return self._pending is not None

    def commit(self, tau: np.ndarray) -> None:
        """Remember the torques sent at the state of the last :meth:`update`."""
        configuration, velocity, beta = self._pending
        self.previous = (configuration, velocity, beta, np.asarray(tau, dtype=float).tolist())
        self._pending = None
