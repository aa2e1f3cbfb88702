"""Centre of pressure between heel and toe, as two rows linear in the ground wrench.

With the wrench ``[F_x, F_z, M_y]`` about the foot-frame origin (``M_y`` about
+y), the moment about a sole point ``(x, sole_z)`` vanishes at

    x_CoP = (sole_z F_x - M_y) / F_z       (tulip_qp.capture.cop_from_wrench),

so, for ``F_z > 0`` (guaranteed by :mod:`.normal_force`),
``x_heel + margin <= x_CoP <= x_toe - margin`` is

    (sole_z F_x - M_y) - (x_toe - margin) F_z <= 0,
    (x_heel + margin) F_z - (sole_z F_x - M_y) <= 0,

two rows in ``w = W x + w0``. (For the packaged models ``sole_z = 0`` and the
ankle is at the origin, so these read ``-M_y <= x_toe F_z``, the thesis's
eq. 3-3 with the true F_z instead of m g, eq. 7-2.) The margin absorbs what
the controller cannot see: the push changes F_z, and the CoP moves with it.
"""

from __future__ import annotations

import numpy as np

from tulip_qp.model import Robot
from tulip_qp.qp_problem import QpProblem, StepState


class CopConstraint:
    """CoP within ``[heel + margin, toe - margin]`` (m)."""

    name = "cop"

    def __init__(self, robot: Robot, margin: float = 0.005) -> None:
        self.robot = robot
        self.margin = margin

    def bounds(self) -> tuple[float, float]:
        """(lowest, highest) CoP allowed (m)."""
        return self.robot.heel_x + self.margin, self.robot.toe_x - self.margin

    def add_to(self, problem: QpProblem, state: StepState) -> None:
        """Rows ``heel' F_z <= sole_z F_x - M_y <= toe' F_z`` as ``C x <= 0`` with the affine wrench."""
        W, w0 = state.wrench_map()
        heel, toe = self.bounds()
        sole_z = self.robot.sole_z
        moment_row = sole_z * W[0] - W[2]
        moment_0 = sole_z * w0[0] - w0[2]
        rows = np.vstack([moment_row - toe * W[1], heel * W[1] - moment_row])
        offsets = np.array([moment_0 - toe * w0[1], heel * w0[1] - moment_0])
        problem.add_inequality(rows, np.full(2, -np.inf), -offsets)
