"""The foot's equation of motion with its contact forces: three equality rows (TSID's dynamics constraint).

With the foot held still while it stands flat (``a_foot = 0``, TSID's and
IHMC's contact condition), the foot rows of
``M a + h = S^T tau + J_c^T f + tau_ext`` read

    M_fj a_j - B f = -(h_f - tau_ext,f)

(Featherstone; Del Prete et al. 2016, TSID; the contact-force form of
Koolen et al. 2016 eq. (3)): the ground's forces at heel and toe must
provide exactly the momentum rate the joint accelerations ask of the whole
robot, against gravity, with the foot's own mass in it. The joint rows need
no equality: the torques are an affine map of ``x``
(:mod:`tulip_qp.qp.problem`). ``B``'s force rows are constant; its moment row
moves with the foot's pitch.
"""

from __future__ import annotations

import numpy as np

from tulip_qp.qp.problem import QpLayout
from tulip_qp.qp.state import StepState


class FootDynamics:
    """``[M_fj, 0, -B f_unit] x = -foot_bias`` (N, N, N m)."""

    name = "dynamics"
    equality = True

    def __init__(self, layout: QpLayout) -> None:
        self.layout = layout
        self.C = np.zeros((3, layout.nx))
        self.C[0, [layout.force(0, 0), layout.force(1, 0)]] = -layout.force_unit
        self.C[1, [layout.force(0, 1), layout.force(1, 1)]] = -layout.force_unit
        self.negative_unit = -layout.force_unit
        self.lower = np.zeros(3)
        self.upper = np.zeros(3)
        self.bind()

    def bind(self) -> None:
        """Cache the views of the changing blocks (again after a QpProblem moved ``C``)."""
        self._joint_block = self.C[:, self.layout.accelerations]
        self._moment_row = self.C[2, self.layout.forces]

    def compute(self, state: StepState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The joint block, the moment row of ``-B`` and the right-hand side of this step."""
        self._joint_block[:] = state.foot_matrix
        np.multiply(state.contact_matrix[2], self.negative_unit, out=self._moment_row)
        np.negative(state.foot_bias, out=self.lower)
        self.upper[:] = self.lower
        return self.C, self.lower, self.upper
