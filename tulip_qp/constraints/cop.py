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
eq. 3-3 with the true F_z instead of m g, eq. 7-2.)

Margins absorb what the controller cannot see: an unknown push changes the
realised F_z (by up to ~0.1 N per N of push on the DIPM, ~0.5 N per N on
TULip with the trunk bent), and with the ankle torque fixed the CoP moves
with it. Besides the distance ``margin`` (m), ``force_margin`` (N) replaces
F_z by ``F_z - force_margin`` in both rows, so the CoP stays in the foot as
long as the realised F_z is at most ``force_margin`` below the QP's.
"""

from __future__ import annotations

import numpy as np

from tulip_qp.model import Robot
from tulip_qp.qp_problem import QpProblem, StepState


class CopConstraint:
    """CoP within ``[heel + margin, toe - margin]`` (m), robust to an F_z drop of ``force_margin`` (N)."""

    name = "cop"

    def __init__(self, robot: Robot, margin: float = 0.005, force_margin: float = 5.0) -> None:
        self.robot = robot
        self.margin = margin
        self.force_margin = force_margin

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
        fz0 = w0[1] - self.force_margin
        offsets = np.array([moment_0 - toe * fz0, heel * fz0 - moment_0])
        problem.add_inequality(rows, np.full(2, -np.inf), -offsets)
