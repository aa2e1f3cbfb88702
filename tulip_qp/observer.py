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
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from tulip_qp.model import Robot

FOOT = 3


def horizontal_force_on_trunk(
    robot: Robot, data: pin.Data, configuration: np.ndarray, external: np.ndarray
) -> tuple[float, np.ndarray]:
    """Horizontal force F (N) on the trunk that explains the ankle and hip rows of ``external``.

    ``configuration`` and ``external`` belong to the free-foot model (foot first). A horizontal
    force F at height dz above the hip gives coordinate j the force
    F (dx_hip/dq_j + domega_y/dq_j dz) (Pinocchio joint Jacobian of the hip). The hip row gives
    F dz, the ankle row then F. Returns F and the generalised force it implies on every
    coordinate, the foot's included. (0, zeros) where the ankle's lever vanishes.
    """
    model = robot.floating_model
    pin.computeJointJacobians(model, data, configuration)
    jacobian = pin.getJointJacobian(model, data, robot.trunk_joint + 1, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    linear, angular = jacobian[0], jacobian[4]
    ankle, hip = FOOT + robot.ankle, FOOT + robot.hip
    if abs(linear[ankle]) < 1e-6 or abs(angular[hip]) < 1e-12:
        return 0.0, np.zeros(model.nv)
    force_times_height = external[hip] / angular[hip]
    force = (external[ankle] - angular[ankle] * force_times_height) / linear[ankle]
    return float(force), force * linear + angular * force_times_height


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

    def __init__(self, robot: Robot, dt: float, bandwidth: float = 500.0, tolerance: float = 1e-4) -> None:
        if not 0.0 < bandwidth * dt < 2.0:
            raise ValueError(f"observer bandwidth must satisfy 0 < K_O dt < 2, got K_O = {bandwidth} 1/s")
        self.robot = robot
        self.dt = dt
        self.bandwidth = bandwidth
        self.tolerance = tolerance
        self.model = robot.floating_model
        self.data = self.model.createData()
        self.reset()

    def reset(self) -> None:
        """Forget the history."""
        self.previous: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
        self.residual = np.zeros(self.robot.nq)
        self.estimate = np.zeros(self.model.nv)
        self.force_x = 0.0
        self._pending: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def _momentum_and_beta(self, configuration: np.ndarray, velocity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joint rows of ``p = M v`` and of ``beta = g - C^T v``."""
        model, data = self.model, self.data
        mass = pin.crba(model, data, configuration)
        mass = np.triu(mass) + np.triu(mass, 1).T
        coriolis = pin.computeCoriolisMatrix(model, data, configuration, velocity)
        gravity = pin.computeGeneralizedGravity(model, data, configuration)
        return (mass @ velocity)[FOOT:], (gravity - coriolis.T @ velocity)[FOOT:]

    def update(
        self, configuration: np.ndarray, velocity: np.ndarray, stops: list[int], applied: np.ndarray | None = None
    ) -> np.ndarray:
        """Estimate (free-foot coordinates) from the new state; then call :meth:`commit` with the torques sent.

        ``applied``: the joint torques that acted over the last period where they are measured (a
        series-elastic actuator's spring), instead of the torques sent then.
        """
        momentum, beta = self._momentum_and_beta(configuration, velocity)
        self.force_x = 0.0
        if self.previous is not None:
            q_previous, v_previous, beta_previous, tau_previous = self.previous
            tau_previous = tau_previous if applied is None else np.asarray(applied, dtype=float)
            jump = np.max(np.abs(configuration - q_previous - 0.5 * self.dt * (velocity + v_previous)), initial=0.0)
            if jump > self.tolerance or not np.all(np.isfinite(momentum)):
                self.previous = None
        if self.previous is None:
            self.residual = np.zeros(self.robot.nq)
            self.estimate = np.zeros(self.model.nv)
            self.momentum = momentum
            self._pending = (configuration, velocity, beta)
            return self.estimate
        predicted = self.momentum + self.dt * (tau_previous + self.residual - 0.5 * (beta_previous + beta))
        residual = self.residual + self.bandwidth * (momentum - predicted)
        self.momentum = momentum
        self._pending = (configuration, velocity, beta)
        if not np.all(np.isfinite(residual)):
            self.reset()
            return self.estimate
        self.residual = residual
        external = np.concatenate([np.zeros(FOOT), residual])
        self.force_x, implied = horizontal_force_on_trunk(self.robot, self.data, configuration, external)
        estimate = implied.copy()  # foot rows from the fitted force: their measured rows hold the ground's forces
        joints = [j for j in range(self.robot.nq) if j not in stops]  # a stop's row mixes the push with the stop
        estimate[[FOOT + j for j in joints]] = residual[joints]
        self.estimate = estimate
        return self.estimate

    @property
    def pending(self) -> bool:
        """True after an :meth:`update` that awaits its :meth:`commit`."""
        return self._pending is not None

    def commit(self, tau: np.ndarray) -> None:
        """Remember the torques sent at the state of the last :meth:`update`."""
        configuration, velocity, beta = self._pending
        self.previous = (configuration, velocity, beta, np.array(tau, dtype=float))
        self._pending = None
