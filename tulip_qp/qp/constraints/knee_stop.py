"""A joint resting on its mechanical stop (the TULip knee on 0 rad): a unilateral constraint torque.

The simulator models the stop as a stiff unilateral spring-damper; the
controller models it as rigid. While the joint is within the stop band of its
lower limit (:attr:`tulip_qp.qp.state.StepState.on_stop`), its stop torque
``lambda >= lambda_min > 0`` (N m, it can only push the joint away from the
stop) enters the equation of motion as ``tau = M a + h - S^T lambda``
(:mod:`tulip_qp.qp.problem`), and the joint's acceleration is fixed to a
damping of its motion, ``a_i = -d v_i``: the joint stays on the stop, pressed
with at least ``lambda_min``, and its torque is whatever the rest of the chain
needs. The stop torque is internal to the chain, so it does not change the
ground wrench. Off the stop the joint is an ordinary joint (posture task,
joint-range bounds) and ``lambda = 0``.

Two rows per stop joint, fixed in the layout: ``a_i`` (``-d v_i`` on the stop, free off it) and
``lambda`` (``>= lambda_min`` on the stop, ``= 0`` off it).
"""

from __future__ import annotations

import math

import numpy as np

from tulip_qp.qp.problem import QpLayout
from tulip_qp.qp.state import StepState


class MechanicalStopConstraint:
    """Joints on their lower stop: ``a_i = -d v_i`` and ``lambda >= lambda_min``; off it ``lambda = 0``.

    Parameters
    ----------
    layout
        The QP's variables (one ``lambda`` per stop joint).
    joints
        Indices in q of the joints whose lower limit is a mechanical stop.
    minimum_torque
        ``lambda_min`` (N m): how hard the stop must at least be pressed.
    damping
        ``d`` (1/s).
    joint_names
        The robot's joint names, for the rows' labels (:mod:`tulip_qp.explain.active_constraints`).
    """

    name = "knee_stop"
    equality = False

    def __init__(
        self,
        layout: QpLayout,
        joints: tuple[int, ...],
        minimum_torque: float,
        damping: float,
        joint_names: tuple[str, ...] = (),
    ) -> None:
        self.joints = tuple(joints)
        self.minimum_torque = minimum_torque
        self.damping = damping
        count = len(self.joints)
        self.C = np.zeros((2 * count, layout.nx))
        for index, joint in enumerate(self.joints):
            self.C[2 * index, joint] = 1.0
            self.C[2 * index + 1, layout.nq + index] = 1.0
        self.lower = np.zeros(2 * count)
        self.upper = np.zeros(2 * count)
        # the acceleration row is an equality exactly while the joint rests on its stop
        names = [joint_names[joint] if joint < len(joint_names) else f"joint {joint}" for joint in self.joints]
        self.labels = [pair for name in names for pair in ((f"{name} stop", f"{name} stop"), ("", ""))]

    def compute(self, state: StepState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Bounds of this step (rows are constant)."""
        lower, upper = self.lower, self.upper
        for index, joint in enumerate(self.joints):
            if state.on_stop[index]:
                lower[2 * index] = upper[2 * index] = -self.damping * state.v_values[joint]
                lower[2 * index + 1], upper[2 * index + 1] = self.minimum_torque, math.inf
            else:
                lower[2 * index], upper[2 * index] = -math.inf, math.inf
                lower[2 * index + 1] = upper[2 * index + 1] = 0.0
        return self.C, lower, upper
