"""Coulomb friction at the heel and toe: ``|f_x| <= mu f_z`` at each point, two constant rows per point."""

from __future__ import annotations

import numpy as np

from tulip_qp.qp.problem import QpLayout
from tulip_qp.qp.state import StepState


class FrictionConstraint:
    """``f_x - mu' f_z <= 0`` and ``-f_x - mu' f_z <= 0`` per contact point, ``mu' = margin * mu``.

    The planar friction cone of each point (mu dimensionless, the simulator's default 0.7);
    ``margin`` (< 1) keeps the forces off the cone's edge, where a real foot starts to slide.
    """

    name = "friction"
    constant = True
    equality = False

    def __init__(self, layout: QpLayout, mu: float, margin: float) -> None:
        mu_used = mu * margin
        self.C = np.zeros((4, layout.nx))
        for point in range(2):
            tangential, normal = layout.force(point, 0), layout.force(point, 1)
            unit = layout.force_unit  # rows in N
            self.C[2 * point, [tangential, normal]] = unit, -mu_used * unit
            self.C[2 * point + 1, [tangential, normal]] = -unit, -mu_used * unit
        self.lower = np.full(4, -np.inf)
        self.upper = np.zeros(4)
        self.labels = [("", "friction heel")] * 2 + [("", "friction toe")] * 2

    def compute(self, state: StepState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Constant rows."""
        return self.C, self.lower, self.upper
