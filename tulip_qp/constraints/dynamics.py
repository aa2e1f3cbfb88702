"""The rigid-body dynamics and the ground wrench of the fixed-foot model, as exact affine maps.

The equation of motion of the fixed-base chain (Featherstone; the thesis's
eq. B-7 for the DIPM),

    M(q) a + h(q, v) = tau + S^T lambda,

and the ground-reaction wrench on the massless foot,

    w = [F_x, F_z, M_y] = A_w(q) a + b_w(q, v)

(Newton-Euler of the whole chain about the foot-frame origin, ``M_y`` about
+y; Koolen et al. 2016 eq. (3) with the foot as the only contact), are the
hard equalities of the QP. With the reduced decision variables
``x = [a, lambda]`` of :mod:`tulip_qp.qp_problem` they hold *by construction*:
``tau`` and ``w`` are not variables but affine functions of ``x``, so this
constraint adds no rows; it builds the maps (:meth:`FixedFootDynamics.state`)
that the other constraints and tasks use. The foot stays flat as long as the
CoP, friction and normal-force constraints hold (:mod:`.cop`,
:mod:`.friction`, :mod:`.normal_force`).
"""

from __future__ import annotations

import numpy as np

from tulip_qp.model import Robot
from tulip_qp.qp_problem import QpProblem, StepState, step_state


class FixedFootDynamics:
    """Builds the :class:`StepState` (``M, h, A_w, b_w``) of each step with Pinocchio; no rows of its own."""

    name = "dynamics"

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.data = robot.data()

    def state(
        self,
        q: np.ndarray,
        v: np.ndarray,
        stops: list[int] | None = None,
        external: np.ndarray | None = None,
        external_force_x: float = 0.0,
    ) -> StepState:
        """The step's dynamic quantities (see :func:`tulip_qp.qp_problem.step_state`)."""
        return step_state(self.robot, self.data, q, v, stops, external, external_force_x)

    def add_to(self, problem: QpProblem, state: StepState) -> None:
        """Nothing to add: the dynamics are exact in the variable choice (module docstring)."""
