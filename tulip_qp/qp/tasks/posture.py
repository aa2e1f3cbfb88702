"""Joint posture: a PD on each selected joint's acceleration towards a reference posture.

``qddot_i,des = K_p (q_i,ref - q_i) - K_d qdot_i``, one row per joint. With a
dominant weight on the hip this is the hip lock of ``qp-ankle`` (the QP
counterpart of the thesis's eq. 6-5); with a small weight it only removes the
posture's null-space drift. A joint resting on its mechanical stop has its
acceleration fixed by the stop (:mod:`tulip_qp.qp.constraints.knee_stop`): its row is
zero while it rests there.
"""

from __future__ import annotations

import numpy as np

from tulip_qp.qp.problem import QpLayout
from tulip_qp.qp.state import StepState


class PostureTask:
    """Joint-space PD rows ``a_i = K_p (q_ref,i - q_i) - K_d v_i`` on ``joints``.

    Parameters
    ----------
    layout
        The QP's variables.
    joints
        Indices in q.
    reference
        q_ref for those joints (rad).
    weight
        Task weight (per (rad/s^2)^2).
    stiffness, damping
        K_p (1/s^2) and K_d (1/s).
    stop_joints
        Joints with a mechanical stop, in the order of :attr:`StepState.on_stop`.
    """

    name = "posture"

    def __init__(
        self,
        layout: QpLayout,
        joints: list[int],
        reference: np.ndarray,
        weight: float,
        stiffness: float,
        damping: float,
        stop_joints: tuple[int, ...] = (),
    ) -> None:
        self.joints = list(joints)
        self.reference = [float(value) for value in reference]
        self.stiffness = stiffness
        self.damping = damping
        # the stop index of each row's joint, or -1
        self.stop_index = [stop_joints.index(j) if j in stop_joints else -1 for j in self.joints]
        self.A = np.zeros((len(self.joints), layout.nx))
        self.A[np.arange(len(self.joints)), self.joints] = 1.0
        self.b = np.zeros(len(self.joints))
        self.weights = np.full(len(self.joints), weight)

    def compute(self, state: StepState) -> tuple[np.ndarray, np.ndarray]:
        """``b_i = K_p (q_ref,i - q_i) - K_d v_i``; a joint on its stop gets a zero row."""
        q, v, on_stop = state.q_values, state.v_values, state.on_stop
        for row, joint in enumerate(self.joints):
            stop = self.stop_index[row]
            if stop >= 0 and on_stop[stop]:
                self.A[row, joint] = 0.0
                self.b[row] = 0.0
            else:
                self.A[row, joint] = 1.0
                self.b[row] = self.stiffness * (self.reference[row] - q[joint]) - self.damping * v[joint]
        return self.A, self.b
