"""Joint torque limits: ``|tau_i| <= effort_i`` (URDF) with ``tau = M_jj a + bias - S_stop^T lambda``.

With series-elastic actuators the same rows also carry the torque band the springs can reach within
the planning horizon (:mod:`tulip_qp.qp.constraints.torque_rate`): the bounds are the intersection of
the two, so the rows are not duplicated (a pair of identical rows makes an active-set solver cycle).
"""

from __future__ import annotations

import numpy as np

from tulip_qp.model import Robot
from tulip_qp.qp.constraints.torque_rate import TorqueRateConstraint
from tulip_qp.qp.problem import QpLayout, torque_columns
from tulip_qp.qp.state import StepState


class TorqueLimitConstraint:
    """``-effort - bias <= [M_jj, -S^T, 0] x <= effort - bias`` (N m), one row per joint.

    ``margin`` (<= 1) scales the effort limits; ``reach`` (a :class:`TorqueRateConstraint`)
    narrows them to the torques the actuators can reach.
    """

    name = "torque_limits"
    equality = False

    def __init__(
        self,
        robot: Robot,
        layout: QpLayout,
        stop_joints: tuple[int, ...],
        margin: float = 1.0,
        reach: TorqueRateConstraint | None = None,
    ) -> None:
        self.layout = layout
        self.reach = reach
        self.limit = margin * robot.effort_limit
        self.negative_limit = -self.limit
        self.C = np.zeros((layout.nq, layout.nx))
        torque_columns(layout, stop_joints, self.C)
        self.lower = np.zeros(layout.nq)
        self.upper = np.zeros(layout.nq)
        self.labels = [(f"{name} torque min", f"{name} torque max") for name in robot.joint_names]
        self.bind()

    def bind(self) -> None:
        """Cache the view of the ``M_jj`` block (again after a QpProblem moved ``C``)."""
        self._joint_block = self.C[:, self.layout.accelerations]

    def compute(self, state: StepState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The ``M_jj`` block and the bounds of this step."""
        self._joint_block[:] = state.mass_matrix
        if self.reach is None or self.reach.torque is None:
            np.subtract(self.negative_limit, state.bias, out=self.lower)
            np.subtract(self.limit, state.bias, out=self.upper)
        else:
            reach_lower, reach_upper = self.reach.bounds()
            np.subtract(np.maximum(self.negative_limit, reach_lower), state.bias, out=self.lower)
            np.subtract(np.minimum(self.limit, reach_upper), state.bias, out=self.upper)
        return self.C, self.lower, self.upper
