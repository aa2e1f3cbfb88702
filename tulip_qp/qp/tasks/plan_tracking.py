"""Tracking of a receding-horizon plan: desired joint accelerations from the plan's reference.

The plan (:mod:`tulip_qp.mpc.planner`) gives, at the current time, a reference ``(q_r, v_r, a_r)``
for the joints it moves. The task asks each of them for

    qddot_des = a_r + K_p (q_r - q) + K_d (v_r - v),

the feedforward acceleration of the plan and a PD on the plan's error (computed-torque tracking).
Weighted above the QP's ICP task, it sets the motion while a plan is active; the QP's hard rows
(CoP, friction, torque, joint range) still decide what is done. Without a plan its rows are zero
(:meth:`PlanTrackingTask.clear`) and the QP's own tasks act alone.

With ``ankle`` given (``MpcSettings.leg_angle``) the ankle is tracked as the leg's angle to the
ground. The plan holds the foot still at the pitch it had at the plan's start, and measures the
ankle from that foot; a foot that pitches by ``p`` (about +y, rate ``p'``) turns the leg as the
ankle angle ``q - s p`` on a flat foot would (``s`` the ankle's
:meth:`tulip_qp.model.Robot.pitch_sign`). The ankle's errors are then

    (q_r - s p_r) - (q - s p),   v_r - (v - s p'),

with ``p_r`` the plan's foot pitch. Measured from the foot (the default), a light foot on a stiff
floor puts its own pitch rate into the ankle's damping term with the whole leg's inertia behind
it, and with torque sources the ankle torque alternates between the CoP's two ends from one 1 kHz
step to the next (``python examples/compliant_floor_chatter.py``); with the leg's angle the raw
foot rate is in the damping term instead, which the experiment's series-elastic actuators and
sensing do not survive (docs/mpc.md). On the fixed foot ``p = p_r = 0`` and both are the same.
"""

from __future__ import annotations

import numpy as np

from tulip_qp.qp.problem import QpLayout
from tulip_qp.qp.state import StepState


class PlanTrackingTask:
    """PD-plus-feedforward rows ``a_i = a_r,i + K_p (q_r,i - q_i) + K_d (v_r,i - v_i)`` on ``joints``.

    Parameters
    ----------
    layout
        The QP's variables.
    joints
        Indices in q of the planned joints.
    weight
        Task weight (per (rad/s^2)^2).
    stiffness, damping
        K_p (1/s^2) and K_d (1/s).
    ankle, pitch_sign
        Index of the ankle in q, tracked as the leg's angle (None: from the foot), and its pitch
        sign ``s`` (module docstring).
    """

    name = "plan_tracking"

    def __init__(
        self,
        layout: QpLayout,
        joints: list[int],
        weight: float,
        stiffness: float,
        damping: float,
        ankle: int | None = None,
        pitch_sign: float = 1.0,
    ) -> None:
        self.joints = list(joints)
        self.stiffness = stiffness
        self.damping = damping
        self.ankle, self.pitch_sign = ankle, pitch_sign
        self.A = np.zeros((len(self.joints), layout.nx))
        self.b = np.zeros(len(self.joints))
        self.weights = np.full(len(self.joints), weight)
        self.reference: tuple[list[float], list[float], list[float]] | None = None
        self.foot_pitch = 0.0

    def set_reference(self, q: np.ndarray, v: np.ndarray, a: np.ndarray, foot_pitch: float = 0.0) -> None:
        """The plan's ``(q_r, v_r, a_r)`` of this step (rad, rad/s, rad/s^2; all joints) and the foot
        pitch ``p_r`` (rad) the plan holds."""
        self.reference = (q.tolist(), v.tolist(), a.tolist())
        self.foot_pitch = float(foot_pitch)

    def clear(self) -> None:
        """No plan: the rows become zero."""
        self.reference = None

    def compute(self, state: StepState) -> tuple[np.ndarray, np.ndarray]:
        """``b_i`` from the reference and the state; zero rows without a reference."""
        if self.reference is None:
            self.A[:] = 0.0
            self.b[:] = 0.0
            return self.A, self.b
        q_ref, v_ref, a_ref = self.reference
        q, v = state.q_values, state.v_values
        for row, joint in enumerate(self.joints):
            self.A[row, joint] = 1.0
            position_error, velocity_error = q_ref[joint] - q[joint], v_ref[joint] - v[joint]
            if joint == self.ankle:  # the leg's angle to the ground (module docstring)
                sign = self.pitch_sign
                position_error += sign * (float(state.foot_q[2]) - self.foot_pitch)
                velocity_error += sign * float(state.foot_v[2])
            self.b[row] = a_ref[joint] + self.stiffness * position_error + self.damping * velocity_error
        return self.A, self.b
