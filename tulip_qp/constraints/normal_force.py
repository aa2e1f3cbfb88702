"""Unilateral contact: the ground pushes, ``F_z >= F_min > 0`` (N), one row linear in the wrench."""

from __future__ import annotations

import numpy as np

from tulip_qp.qp_problem import QpProblem, StepState


class NormalForceConstraint:
    """``F_z >= minimum`` (N)."""

    name = "normal_force"

    def __init__(self, minimum: float = 10.0) -> None:
        self.minimum = minimum

    def add_to(self, problem: QpProblem, state: StepState) -> None:
        """Row ``W_z x >= F_min - w0_z``."""
        W, w0 = state.wrench_map()
        problem.add_inequality(W[1], np.array([self.minimum - w0[1]]), np.array([np.inf]))
