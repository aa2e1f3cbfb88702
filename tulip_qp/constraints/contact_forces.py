"""Unilateral heel and toe contact: each sole edge can only push, ``f_z_heel, f_z_toe >= f_min`` (N).

With the ground's forces at the heel and toe as the QP's variables
(:mod:`tulip_qp.qp_problem`), the centre of pressure

    x_CoP = (x_heel f_z_heel + x_toe f_z_toe) / (f_z_heel + f_z_toe)

lies between heel and toe exactly when both normal forces are non-negative:
the thesis's CoP condition (eq. 3-3, 7-2) as a condition on forces, the
form TSID and IHMC's controller use for a flat foot. The minimum ``f_min``
keeps the CoP ``f_min (x_toe - x_heel) / F_z`` inside each edge (about 1 mm
for TULip's weight and 1 N) and leaves room for what the controller cannot
see: an unobserved part of the push changes the realised forces, and on a
compliant floor an edge that carries no force is about to lift.
"""

from __future__ import annotations

import numpy as np

from tulip_qp.qp_problem import QpProblem, StepState


class ContactForceConstraint:
    """``f_z >= minimum`` (N) at the heel and at the toe (module docstring)."""

    name = "contact_forces"

    def __init__(self, minimum: float = 1.0) -> None:
        self.minimum = minimum

    def add_to(self, problem: QpProblem, state: StepState) -> None:
        """Two rows on the normal-force columns of ``x``."""
        rows = np.zeros((2, state.nx))
        first = state.force_columns.start
        rows[0, first + 1] = 1.0  # f_z_heel
        rows[1, first + 3] = 1.0  # f_z_toe
        problem.add_inequality(rows, np.full(2, self.minimum), np.full(2, np.inf))
