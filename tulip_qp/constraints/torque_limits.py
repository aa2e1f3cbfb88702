"""Joint torque limits from the URDF: ``|tau_i| <= effort_i`` with ``tau = M_jj a + bias - S_stop^T lambda``."""

from __future__ import annotations

import numpy as np

from tulip_qp.model import Robot
from tulip_qp.qp_problem import QpLayout, torque_columns
from tulip_qp.step_state import StepState


class TorqueLimitConstraint:
    """``-effort - bias <= [M_jj, -S^T, 0] x <= effort - bias`` (N m), one row per joint.

    ``margin`` (<= 1) scales the effort limits.
    """

    name = "torque_limits"
    equality = False

    def __init__(self, robot: Robot, layout: QpLayout, stop_joints: tuple[int, ...], margin: float = 1.0) -> None:
        self.layout = layout
        self.limit = margin * robot.effort_limit
        self.negative_limit = -self.limit
        self.C = np.zeros((layout.nq, layout.nx))
        torque_columns(layout, stop_joints, self.C)
        self.lower = np.zeros(layout.nq)
        self.upper = np.zeros(layout.nq)
        self.bind()

    def bind(self) -> None:
        """Cache the view of the ``M_jj`` block (again after a QpProblem moved ``C``)."""
        self._joint_block = self.C[:, self.layout.accelerations]

    def compute(self, state: StepState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The ``M_jj`` block and the bounds of this step."""
        self._joint_block[:] = state.mass_matrix
        np.subtract(self.negative_limit, state.bias, out=self.lower)
        np.subtract(self.limit, state.bias, out=self.upper)
        return self.C, self.lower, self.upper
