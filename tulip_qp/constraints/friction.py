"""Coulomb friction at the foot: ``|F_x| <= mu F_z`` as two rows linear in the wrench."""

from __future__ import annotations

import numpy as np

from tulip_qp.qp_problem import QpProblem, StepState


class FrictionConstraint:
    """``F_x - mu F_z <= 0`` and ``-F_x - mu F_z <= 0`` (mu dimensionless, default the simulator's 0.7).

    ``margin`` (< 1) tightens mu to ``margin * mu``.
    """

    name = "friction"

    def __init__(self, mu: float = 0.7, margin: float = 0.95) -> None:
        self.mu = mu
        self.margin = margin

    def add_to(self, problem: QpProblem, state: StepState) -> None:
        """Two rows in ``w = W x + w0``."""
        W, w0 = state.wrench_map()
        mu = self.mu * self.margin
        rows = np.vstack([W[0] - mu * W[1], -W[0] - mu * W[1]])
        offsets = np.array([w0[0] - mu * w0[1], -w0[0] - mu * w0[1]])
        problem.add_inequality(rows, np.full(2, -np.inf), -offsets)
