"""What a series-elastic actuator can deliver soon: bounds on the torque around the measured one.

A velocity-sourced series-elastic actuator changes its spring torque only through the motor's
motion, ``tau_s' = k_s (w - qdot)`` with the motor speed ``|w| <= w_max`` (joint side; Pratt &
Williamson 1995). TULip's torque bandwidth is limited by exactly this saturation (thesis
sections 2-2-2 and 10-1-2). From the measured spring torque ``tau_m``, within a horizon ``h``:

    tau_m + k_s (-w_max - qdot) h  <=  tau  <=  tau_m + k_s (w_max - qdot) h

so the QP plans torques the actuators can reach, and its CoP and friction rows hold for the
torques that will act rather than for commands the springs cannot follow. Without a measurement
(ideal actuators) its rows have infinite bounds.
"""

from __future__ import annotations

import math

import numpy as np

from tulip_qp.qp_problem import QpLayout, torque_columns
from tulip_qp.step_state import StepState


class TorqueRateConstraint:
    """``tau_m + k_s (-w_max - qdot) h <= T x + t <= tau_m + k_s (w_max - qdot) h`` (N m), module docstring.

    Parameters
    ----------
    layout
        The QP's variables.
    stop_joints
        Joints with a mechanical stop (their stop torque is part of the joint torque).
    spring_stiffness
        ``k_s`` (N m / rad).
    speed_limit
        ``w_max``, the motor speed at the joint (rad/s).
    horizon
        ``h`` (s): how far ahead the planned torque must be reachable.
    """

    name = "torque_rate"
    equality = False

    def __init__(
        self,
        layout: QpLayout,
        stop_joints: tuple[int, ...],
        spring_stiffness: float,
        speed_limit: float,
        horizon: float,
    ) -> None:
        named = (("spring_stiffness", spring_stiffness), ("speed_limit", speed_limit), ("horizon", horizon))
        for label, value in named:
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"torque-rate {label} must be a positive number, got {value}")
        self.reach = spring_stiffness * horizon  # N m per rad/s of motor-minus-joint speed
        self.speed_limit = speed_limit
        self.torque: np.ndarray | None = None
        self.joint_velocity: np.ndarray | None = None
        self.layout = layout
        self.C = np.zeros((layout.nq, layout.nx))
        torque_columns(layout, stop_joints, self.C)
        self.lower = np.full(layout.nq, -np.inf)
        self.upper = np.full(layout.nq, np.inf)
        self.bind()

    def bind(self) -> None:
        """Cache the view of the ``M_jj`` block (again after a QpProblem moved ``C``)."""
        self._joint_block = self.C[:, self.layout.accelerations]

    def set_measurement(self, torque: np.ndarray | None, joint_velocity: np.ndarray) -> None:
        """The spring torques measured now (None: no rows) and the joint velocities (rad/s)."""
        self.torque = None if torque is None else np.asarray(torque, dtype=float)
        self.joint_velocity = np.asarray(joint_velocity, dtype=float)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper torque bounds (N m) of the current measurement."""
        lower = self.torque + self.reach * (-self.speed_limit - self.joint_velocity)
        upper = self.torque + self.reach * (self.speed_limit - self.joint_velocity)
        return lower, upper

    def compute(self, state: StepState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One two-sided row per joint; infinite bounds without a measurement."""
        self._joint_block[:] = state.mass_matrix
        if self.torque is None:
            self.lower[:] = -np.inf
            self.upper[:] = np.inf
        else:
            lower, upper = self.bounds()
            np.subtract(lower, state.bias, out=self.lower)
            np.subtract(upper, state.bias, out=self.upper)
        return self.C, self.lower, self.upper
