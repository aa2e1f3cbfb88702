"""Unilateral heel and toe contact: each sole edge can only push, ``f_z_heel, f_z_toe >= f_min`` (N).

With the ground's forces at the heel and toe as the QP's variables
(:mod:`tulip_qp.qp.problem`), the centre of pressure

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

from tulip_qp.qp.problem import QpLayout
from tulip_qp.qp.state import StepState


class ContactForceConstraint:
    """Bounds ``f_z >= minimum`` (N) on the heel's and the toe's normal force (module docstring)."""

    name = "contact_forces"
    constant = True

    def __init__(self, layout: QpLayout, minimum: float) -> None:
        self.minimum = minimum
        self.variables = np.array([layout.force(0, 1), layout.force(1, 1)])
        self.lower = np.full(2, minimum / layout.force_unit)
        self.upper = np.full(2, np.inf)
        # the heel's normal force at its minimum puts the CoP at the toe, and the other way round
        self.labels = [("cop at toe", ""), ("cop at heel", "")]

    def compute(self, state: StepState) -> tuple[np.ndarray, np.ndarray]:
        """Constant bounds."""
        return self.lower, self.upper
