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
(:meth:`tulip_qp.qp_problem.StepState.torque_map`).
"""

from __future__ import annotations

import numpy as np

from tulip_qp.model import Robot
from tulip_qp.qp_problem import QpProblem, StepState, step_state


class FootDynamics:
    """Builds each step's :class:`StepState` with Pinocchio and adds the three foot rows."""

    name = "dynamics"

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        self.data = robot.floating_model.createData()

    def state(
        self,
        q: np.ndarray,
        v: np.ndarray,
        stops: list[int] | None = None,
        external: np.ndarray | None = None,
        external_force_x: float = 0.0,
        foot: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> StepState:
        """The step's dynamic quantities (see :func:`tulip_qp.qp_problem.step_state`)."""
        return step_state(self.robot, self.data, q, v, stops, external, external_force_x, foot)

    def add_to(self, problem: QpProblem, state: StepState) -> None:
        """``[M_fj, 0, -B] x = -foot_bias``."""
        rows = np.zeros((3, state.nx))
        rows[:, : state.nq] = state.foot_matrix
        rows[:, state.force_columns] = -state.contact_matrix
        problem.add_equality(rows, -state.foot_bias)
