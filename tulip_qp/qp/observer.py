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
give its size and height (the hip row gives F dz, the ankle row then F): the size is
what the friction rows need, and from it come the push's share in the foot
rows and, for a joint resting on a mechanical stop (whose residual mixes the
push with the stop's own torque), in that joint's row. If the new state does
not follow from the previous one (positions off the trapezoidal rule by more
than ``tolerance``: a reset, a test, a jump) the observer starts afresh.

It reads ``M``, ``g`` and the trunk's Jacobian from the controller's Pinocchio pass
(:class:`tulip_qp.qp.state.StepState`) and adds one pass of its own, the Coriolis matrix.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from tulip_qp.model import Robot
from tulip_qp.qp.state import FOOT, StepState

#: :func:`observer_kernel`'s statuses: no history (estimate zero), an estimate, a reset (not committed).
OBSERVER_FRESH, OBSERVER_ESTIMATE, OBSERVER_RESET = 0, 1, 2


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
        nq, nv = self.robot.nq, self.nv
        self.has_previous = False
        self.residual = np.zeros(nq)
        self.estimate = np.zeros(nv)
        self.force_x = 0.0
        self.pending = False  # True after an update that awaits its commit
        # [configuration, velocity] of the last committed and the pending state, beta, torques, momentum
        self._previous_state, self._state = np.zeros(2 * nv), np.zeros(2 * nv)
        self._previous_beta, self._beta = np.zeros(nq), np.zeros(nq)
        self._previous_tau, self._momentum = np.zeros(nq), np.zeros(nq)
        self._on_stop = np.zeros(nq, dtype=np.bool_)

    def update(self, state: StepState, applied: np.ndarray | None = None) -> np.ndarray:
        """Estimate (free-foot coordinates) at the state of this step; then call :meth:`commit` with the torques sent.

        ``applied``: the joint torques that acted over the last period where they are measured (a
        series-elastic actuator's spring), instead of the torques sent then.
        """
        for index, joint in enumerate(state.stop_joints):
            self._on_stop[joint] = state.on_stop[index]
        if applied is not None:
            self._previous_tau[:] = applied
        status, self.force_x = observer_kernel(
            state.mass,
            state.gravity_torque,
            state.coriolis(),
            state.trunk_jacobian(),
            state.configuration,
            state.velocity,
            self.has_previous,
            self.dt,
            self.bandwidth,
            self.tolerance,
            FOOT + self.robot.ankle,
            FOOT + self.robot.hip,
            self._on_stop,
            self._previous_state,
            self._state,
            self._previous_beta,
            self._beta,
            self._previous_tau,
            self._momentum,
            self.residual,
            self.estimate,
        )
        self.has_previous = status == OBSERVER_ESTIMATE
        self.pending = status != OBSERVER_RESET
        return self.estimate

    def commit(self, tau: np.ndarray) -> None:
        """Remember the torques sent at the state of the last :meth:`update`."""
        self._previous_state[:] = self._state
        self._previous_beta[:] = self._beta
        self._previous_tau[:] = tau
        self.has_previous = True
        self.pending = False


@njit(cache=True)
def observer_kernel(
    mass: np.ndarray,
    gravity: np.ndarray,
    coriolis: np.ndarray,
    trunk_jacobian: np.ndarray,
    configuration: np.ndarray,
    velocity: np.ndarray,
    has_previous: bool,
    dt: float,
    gain: float,
    tolerance: float,
    ankle: int,
    hip: int,
    on_stop: np.ndarray,
    previous_state: np.ndarray,
    state: np.ndarray,
    previous_beta: np.ndarray,
    beta: np.ndarray,
    previous_tau: np.ndarray,
    momentum: np.ndarray,
    residual: np.ndarray,
    estimate: np.ndarray,
) -> tuple[int, float]:
    """One observer step in place (module docstring): returns (status, F_x in N).

    Writes this step's state and ``beta = g - C^T v`` (joint rows) for :meth:`MomentumObserver.commit`,
    the residual and the estimate; ``momentum`` holds ``p_j`` of the last step. The history is
    dropped (all zeros; status ``OBSERVER_FRESH``) on a jump off the trapezoidal rule or a non-finite
    momentum; a non-finite residual resets the observer (``OBSERVER_RESET``: this step is not committed).
    Compiled (numba): as Python it cost four times the Coriolis pass it reads.
    """
    nv = len(configuration)
    nq = nv - FOOT
    state[:nv] = configuration
    state[nv:] = velocity
    finite = True
    for j in range(nq):
        row = FOOT + j
        beta[j] = gravity[row]
        p = 0.0
        for k in range(nv):
            beta[j] -= velocity[k] * coriolis[k, row]  # (C^T v)_j = C[:, j] . v
            p += mass[row, k] * velocity[k]
        momentum_previous, momentum[j] = momentum[j], p
        residual_next = residual[j] + gain * (
            p - (momentum_previous + dt * (previous_tau[j] + residual[j] - 0.5 * (previous_beta[j] + beta[j])))
        )
        finite = finite and math.isfinite(p)
        estimate[row] = residual_next  # the residual, kept below if the history holds
    if has_previous:
        jump = 0.0
        for k in range(nv):
            jump = max(jump, abs(state[k] - previous_state[k] - 0.5 * dt * (state[nv + k] + previous_state[nv + k])))
        has_previous = jump <= tolerance and finite  # NaN fails the first test
    for j in range(nq):
        residual[j] = estimate[FOOT + j] if has_previous else 0.0
        finite = finite and math.isfinite(residual[j])
    estimate[:] = 0.0
    if not has_previous or not finite:
        residual[:] = 0.0
        return OBSERVER_RESET if has_previous else OBSERVER_FRESH, 0.0
    return OBSERVER_ESTIMATE, _fitted_push(trunk_jacobian, residual, ankle, hip, on_stop, estimate)


@njit(cache=True)
def _fitted_push(
    trunk_jacobian: np.ndarray, residual: np.ndarray, ankle: int, hip: int, on_stop: np.ndarray, estimate: np.ndarray
) -> float:
    """The joint residuals as a horizontal push F on the trunk (returned, N) and the generalised force it
    implies, written to ``estimate``: on the foot's rows and a joint on its stop the implied one, on the
    other joints their residual."""
    # a horizontal force F at height dz above the hip gives coordinate k the force F (dx/dq_k + dtheta/dq_k dz)
    lever, hip_arm = trunk_jacobian[0, ankle], trunk_jacobian[4, hip]
    if abs(lever) < 1e-6 or abs(hip_arm) < 1e-12:
        force_x, force_times_height = 0.0, 0.0
    else:
        force_times_height = residual[hip - FOOT] / hip_arm
        force_x = (residual[ankle - FOOT] - trunk_jacobian[4, ankle] * force_times_height) / lever
    # foot rows from the fitted force: their measured rows hold the ground's forces; a joint on
    # its stop keeps the fitted value too, its row mixes the push with the stop's torque
    for k in range(len(estimate)):
        implied = force_x * trunk_jacobian[0, k] + trunk_jacobian[4, k] * force_times_height
        estimate[k] = implied if k < FOOT or on_stop[k - FOOT] else residual[k - FOOT]
    return force_x
