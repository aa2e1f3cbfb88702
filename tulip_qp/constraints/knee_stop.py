"""A joint resting on its mechanical stop (the TULip knee on 0 rad): a unilateral constraint torque.

The simulator models the stop as a stiff unilateral spring-damper; the
controller models it as rigid. While the joint is within ``contact_band`` of
its lower limit, the QP gets one extra variable, the stop torque
``lambda >= lambda_min > 0`` (N m, it can only push the joint away from the
stop), enters the equation of motion as ``tau = M a + h - S^T lambda``
(:mod:`tulip_qp.qp_problem`), and the joint's acceleration is fixed to a
damping of its motion, ``a_i = -d v_i`` (an equality row): the joint stays on
the stop, pressed with at least ``lambda_min``, and its torque is whatever
the rest of the chain needs. The stop torque is internal to the chain, so it
does not change the ground wrench. Off the stop the joint is an ordinary
joint (posture task, Del Prete bounds on the other side).
"""

from __future__ import annotations

import numpy as np

from tulip_qp.model import Robot
from tulip_qp.qp_problem import QpProblem, StepState


class MechanicalStopConstraint:
    """Joints on their lower stop: ``lambda >= lambda_min`` and ``a_i = -d v_i``.

    Parameters
    ----------
    robot
        The robot.
    joints
        Indices in q of the joints whose lower limit is a mechanical stop.
    contact_band
        A joint is on its stop while ``q_i <= lower_i + contact_band`` (rad).
    minimum_torque
        ``lambda_min`` (N m): how hard the stop must at least be pressed.
    damping
        ``d`` (1/s).
    """

    name = "knee_stop"

    def __init__(
        self,
        robot: Robot,
        joints: tuple[int, ...],
        contact_band: float = 0.01,
        minimum_torque: float = 2.0,
        damping: float = 20.0,
    ) -> None:
        self.robot = robot
        self.joints = tuple(joints)
        self.contact_band = contact_band
        self.minimum_torque = minimum_torque
        self.damping = damping

    def in_contact(self, q: np.ndarray) -> list[int]:
        """Joints on their stop at q."""
        return [j for j in self.joints if q[j] <= self.robot.lower[j] + self.contact_band]

    def add_to(self, problem: QpProblem, state: StepState) -> None:
        """For each stop in ``state.stops``: the equality on its acceleration and the bound on its torque."""
        for column, joint in enumerate(state.stops):
            row = np.zeros(state.nx)
            row[joint] = 1.0
            problem.add_equality(row, np.array([-self.damping * state.v[joint]]))
            torque = np.zeros(state.nx)
            torque[state.nq + column] = 1.0
            problem.add_inequality(torque, np.array([self.minimum_torque]), np.array([np.inf]))
