"""What a series-elastic actuator can deliver soon: bounds on the torque around the measured one.

A velocity-sourced series-elastic actuator changes its spring torque only through the motor's
motion, ``tau_s' = k_s (w - qdot)`` with the motor speed ``|w| <= w_max`` (joint side; Pratt &
Williamson 1995). TULip's torque bandwidth is limited by exactly this saturation (thesis
sections 2-2-2 and 10-1-2). From the measured spring torque ``tau_m``, within a horizon ``h``:

    tau_m + k_s (-w_max - qdot) h  <=  tau  <=  tau_m + k_s (w_max - qdot) h

so the QP plans torques the actuators can reach, and its CoP and friction rows hold for the
torques that will act rather than for commands the springs cannot follow. Without a measurement
(ideal actuators) there is no band.
"""

from __future__ import annotations

import numpy as np

from tulip_qp.validation import check_number


class TorqueRateConstraint:
    """The reachable band ``tau_m + k_s (-w_max - qdot) h <= tau <= tau_m + k_s (w_max - qdot) h`` (N m).

    Its bounds narrow the torque rows of :class:`~tulip_qp.qp.constraints.torque_limits.TorqueLimitConstraint`
    (module docstring there); it has no rows of its own.

    Parameters
    ----------
    spring_stiffness
        ``k_s`` (N m / rad).
    speed_limit
        ``w_max``, the motor speed at the joint (rad/s).
    horizon
        ``h`` (s): how far ahead the planned torque must be reachable.
    """

    name = "torque_rate"

    def __init__(self, spring_stiffness: float, speed_limit: float, horizon: float) -> None:
        named = (("spring_stiffness", spring_stiffness), ("speed_limit", speed_limit), ("horizon", horizon))
        for label, value in named:
            check_number("torque-rate", label, value, 0, strict_minimum=True)
        self.reach = spring_stiffness * horizon  # N m per rad/s of motor-minus-joint speed
        self.speed_limit = speed_limit
        self.torque: np.ndarray | None = None
        self.joint_velocity: np.ndarray | None = None

    def set_measurement(self, torque: np.ndarray | None, joint_velocity: np.ndarray) -> None:
        """The spring torques measured now (None: no band) and the joint velocities (rad/s)."""
        self.torque = None if torque is None else np.asarray(torque, dtype=float)
        self.joint_velocity = np.asarray(joint_velocity, dtype=float)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper torque bounds (N m) of the current measurement."""
        lower = self.torque + self.reach * (-self.speed_limit - self.joint_velocity)
        upper = self.torque + self.reach * (self.speed_limit - self.joint_velocity)
        return lower, upper
