"""Coulomb friction at the heel and toe: ``|f_x| <= mu f_z`` at each point, two rows per point."""

from __future__ import annotations

import numpy as np

from tulip_qp.qp_problem import QpProblem, StepState


class FrictionConstraint:
    """``f_x - mu' f_z <= 0`` and ``-f_x - mu' f_z <= 0`` per contact point, ``mu' = margin * mu``.

    The planar friction cone of each point (mu dimensionless, default the simulator's 0.7);
    ``margin`` (< 1) keeps the forces off the cone's edge, where a real foot starts to slide.
    """

    name = "friction"

    def __init__(self, mu: float = 0.7, margin: float = 0.95) -> None:
        self.mu = mu
        self.margin = margin

    def add_to(self, problem: QpProblem, state: StepState) -> None:
        """Four rows on the contact-force columns of ``x``."""
        mu = self.mu * self.margin
        rows = np.zeros((4, state.nx))
        first = state.force_columns.start
        for point in range(2):
            tangential, normal = first + 2 * point, first + 2 * point + 1
            rows[2 * point, [tangential, normal]] = 1.0, -mu
            rows[2 * point + 1, [tangential, normal]] = -1.0, -mu
        problem.add_inequality(rows, np.full(4, -np.inf), np.zeros(4))
