"""Unilateral contact: the ground pushes, ``F_z = f_z_heel + f_z_toe >= F_min > 0`` (N), one constant row."""

from __future__ import annotations

import numpy as np

from tulip_qp.qp.problem import QpLayout
from tulip_qp.qp.state import StepState


class NormalForceConstraint:
    """``F_z >= minimum`` (N)."""

    name = "normal_force"
    constant = True
    equality = False

    def __init__(self, layout: QpLayout, minimum: float) -> None:
        self.C = np.zeros((1, layout.nx))
        self.C[0, [layout.force(0, 1), layout.force(1, 1)]] = layout.force_unit
        self.lower = np.array([minimum])
        self.upper = np.array([np.inf])
        self.labels = [("normal force", "")]

    def compute(self, state: StepState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Constant row."""
        return self.C, self.lower, self.upper
