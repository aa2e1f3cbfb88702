"""Joint posture: a PD on each selected joint's acceleration towards a reference posture.

``qddot_i,des = K_p (q_i,ref - q_i) - K_d qdot_i``, one row per joint. With a
dominant weight on the hip this is the hip lock of ``qp-ankle`` (the QP
counterpart of the thesis's eq. 6-5); with a small weight it only removes the
posture's null-space drift.
"""

from __future__ import annotations

import numpy as np

from tulip_qp.qp_problem import QpProblem, StepState


class PostureTask:
    """Joint-space PD rows on ``joints``.

    Parameters
    ----------
    joints
        Indices in q.
    reference
        q_ref for those joints (rad).
    weight
        Task weight (per (rad/s^2)^2).
    stiffness, damping
        K_p (1/s^2) and K_d (1/s).
    """

    name = "posture"

    def __init__(
        self,
        joints: list[int],
        reference: np.ndarray,
        weight: float = 1e-4,
        stiffness: float = 10.0,
        damping: float = 6.0,
    ) -> None:
        self.joints = list(joints)
        self.reference = np.asarray(reference, dtype=float)
        self.weight = weight
        self.stiffness = stiffness
        self.damping = damping

    def add_to(self, problem: QpProblem, state: StepState) -> None:
        """Rows ``a_i = K_p (q_ref,i - q_i) - K_d v_i``, skipping joints on a stop this step."""
        for joint, reference in zip(self.joints, self.reference, strict=True):
            if joint in state.stops:
                continue
            row = np.zeros(state.nx)
            row[joint] = 1.0
            target = self.stiffness * (reference - state.q[joint]) - self.damping * state.v[joint]
            problem.add_cost(row, np.array([target]), self.weight)
