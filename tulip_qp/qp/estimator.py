"""Joint velocities from quantised encoder angles and the controller's own accelerations: a Kalman filter.

Differentiating 7500-count encoders at 1 kHz gives velocity spikes of one count per period
(0.84 rad/s) that a low-pass only spreads out; a QP that feeds its ICP and damping tasks with
them chatters between the foot's edges (README, experiment section). A QP knows the joint
accelerations it asked for, so per joint it can run the steady-state Kalman filter of a double
integrator driven by that known input (Kalman 1960; the usual encoder-plus-model velocity
observer, e.g. Belanger 1992):

    predict:  q- = q + v dt + a dt^2 / 2,    v- = v + a dt        (a: the last planned acceleration)
    correct:  q = q- + K_q (z - q-),         v = v- + K_v (z - q-)  (z: the encoder's angle)

The measurement noise is the quantisation's, sigma_z = count / sqrt(12); the process noise is
what the plan does not know (pushes, actuator lag, model error), a white acceleration of
standard deviation ``acceleration_noise`` (rad/s^2). The gains ``K = [K_q, K_v]`` solve the
discrete algebraic Riccati equation once (:func:`scipy.linalg.solve_discrete_are`); each step is a
few multiplications.

On a free foot the planned accelerations are the QP's, whose model holds the foot still: its
ankle acceleration is the *leg's* acceleration relative to the ground, not the ankle's relative to
a foot that rocks. Filtered from the foot, the ankle's angle mixes the two, and the rocking (a
few mrad at tens of Hz on MuJoCo's soft floor) comes out of a 10 Hz filter late, as a leg motion
that is not there, which the QP's ICP feedback then drives (docs/experiment.md, "The velocity
filter, on a foot that rocks"). :meth:`JointVelocityEstimator.update_on_foot` therefore filters
the leg's angle ``q_a - s p`` (``p`` the foot's measured pitch, ``s`` the ankle's pitch sign),
the quantity the process model describes, and adds the foot's measured rate back unfiltered:
``v_a = v_leg + s p'``.
"""

from __future__ import annotations

import math

import numpy as np

from tulip_qp.hardware.sensing import ENCODER_COUNTS
from tulip_qp.validation import check_integer, check_number


def kalman_gains(dt: float, measurement_noise: float, acceleration_noise: float) -> np.ndarray:
    """Steady-state gains ``[K_q, K_v]`` of the double integrator (module docstring)."""
    for name, value in (
        ("dt", dt),
        ("measurement_noise", measurement_noise),
        ("acceleration_noise", acceleration_noise),
    ):
        check_number("Kalman filter", name, value, 0, strict_minimum=True)
    transition = np.array([[1.0, dt], [0.0, 1.0]])
    input_map = np.array([[0.5 * dt * dt], [dt]])
    process = acceleration_noise**2 * input_map @ input_map.T
    observe = np.array([[1.0, 0.0]])
    # the filter's Riccati equation is the control one of the transposed system
    from scipy.linalg import solve_discrete_are  # here: a slow import few runs need

    covariance = solve_discrete_are(transition.T, observe.T, process, np.array([[measurement_noise**2]]))
    innovation = observe @ covariance @ observe.T + measurement_noise**2
    return (covariance @ observe.T / innovation).ravel()


class JointVelocityEstimator:
    """Per-joint Kalman filter of (q, v) from encoder angles and planned accelerations (module docstring).

    Parameters
    ----------
    joints
        Number of joints.
    dt
        Control period (s).
    acceleration_noise
        Standard deviation of the accelerations the plan does not know (rad/s^2).
    encoder_counts
        Counts per revolution of the joint encoders (TULip: 7500, thesis section 2-3).
    """

    def __init__(self, joints: int, dt: float, acceleration_noise: float, encoder_counts: int = ENCODER_COUNTS) -> None:
        check_integer("Kalman filter", "encoder_counts", encoder_counts, 1)
        self.dt = dt
        count = 2.0 * math.pi / encoder_counts
        self.gains = kalman_gains(dt, count / math.sqrt(12.0), acceleration_noise)
        self.joints = joints
        self.reset()

    def reset(self) -> None:
        """Forget the state; the next :meth:`update` starts from its measurement."""
        self.q: np.ndarray | None = None
        self.v = np.zeros(self.joints)

    def update(self, q_measured: np.ndarray, v_initial: np.ndarray, acceleration: np.ndarray) -> np.ndarray:
        """Velocity estimate (rad/s) after the new angles ``q_measured``.

        ``acceleration`` is what the controller planned over the last period (rad/s^2); on the
        first call the filter starts at ``(q_measured, v_initial)``.
        """
        q_measured = np.asarray(q_measured, dtype=float)
        if self.q is None or not np.all(np.isfinite(self.q)):
            self.q, self.v = q_measured.copy(), np.array(v_initial, dtype=float)
            return self.v.copy()
        dt = self.dt
        q_predicted = self.q + self.v * dt + 0.5 * dt * dt * acceleration
        v_predicted = self.v + dt * acceleration
        innovation = q_measured - q_predicted
        self.q = q_predicted + self.gains[0] * innovation
        self.v = v_predicted + self.gains[1] * innovation
        return self.v.copy()

    def update_on_foot(
        self,
        q_measured: np.ndarray,
        v_initial: np.ndarray,
        acceleration: np.ndarray,
        ankle: int,
        sign: float,
        foot_pitch: float,
        foot_rate: float,
    ) -> np.ndarray:
        """:meth:`update` with the ankle filtered as the leg's angle to the ground (module docstring).

        ``foot_pitch`` (rad about +y) and ``foot_rate`` (rad/s) are the foot's measured pitch and
        rate, ``sign`` the ankle's :meth:`tulip_qp.model.Robot.pitch_sign`. With a still foot
        (both 0) this is :meth:`update`, to the bit."""
        leg_q = np.array(q_measured, dtype=float)
        leg_v = np.array(v_initial, dtype=float)
        leg_q[ankle] -= sign * foot_pitch
        leg_v[ankle] -= sign * foot_rate
        estimate = self.update(leg_q, leg_v, acceleration)
        estimate[ankle] += sign * foot_rate
        return estimate
