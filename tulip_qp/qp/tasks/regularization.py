"""Regularisation: small costs on accelerations and normalised torques so the QP is well posed.

``w_a ||a||^2 + w_tau ||M a / tau_max||^2`` (the torque beyond the bias
torques ``h`` and the stop torques, ``tau - h + S^T lambda = M a``),
``w_lambda ||lambda / tau_max||^2`` on mechanical-stop torques, and
``w_f ((f_x_heel - f_x_toe) / (m g))^2``, which shares the tangential ground
force between heel and toe (the foot rows fix only its sum). The torque
term is measured from the static torques, not from zero, so that at rest the
optimum is exactly ``a = 0`` with gravity compensation and the
regularisation does not bias the standing posture.
"""

from __future__ import annotations

import numpy as np

from tulip_qp.model import Robot
from tulip_qp.qp.problem import QpLayout
from tulip_qp.qp.state import StepState


class RegularizationTask:
    """Small damping of the solution: ``2 nq + stops + 1`` rows with ``b = 0``.

    Parameters
    ----------
    robot
        The robot (effort limits for the normalisation, m g for the force split).
    layout
        The QP's variables.
    stop_joints
        Joints with a mechanical stop, one ``lambda`` each.
    acceleration_weight, torque_weight, stop_weight, force_split_weight
        ``w_a`` (per (rad/s^2)^2), ``w_tau``, ``w_lambda`` and ``w_f`` (dimensionless).
    """

    name = "regularization"

    def __init__(
        self,
        robot: Robot,
        layout: QpLayout,
        stop_joints: tuple[int, ...],
        acceleration_weight: float,
        torque_weight: float,
        stop_weight: float,
        force_split_weight: float,
    ) -> None:
        nq, nx, stops = layout.nq, layout.nx, len(stop_joints)
        self.scale = (1.0 / robot.effort_limit)[:, None]
        self.A = np.zeros((2 * nq + stops + 1, nx))
        self.A[:nq, :nq] = np.eye(nq)
        self.nq = nq
        self.bind()
        for column, joint in enumerate(stop_joints):
            self.A[2 * nq + column, nq + column] = 1.0 / robot.effort_limit[joint]
        split = layout.force_unit / (robot.mass_above_ankle * robot.gravity)
        self.A[-1, layout.force(0, 0)], self.A[-1, layout.force(1, 0)] = split, -split
        self.b = np.zeros(len(self.A))
        self.weights = np.array(
            [acceleration_weight] * nq + [torque_weight] * nq + [stop_weight] * stops + [force_split_weight]
        )

    def bind(self) -> None:
        """Cache the view of the torque rows (again after a QpProblem moved ``A``)."""
        self._torque_rows = self.A[self.nq : 2 * self.nq, : self.nq]

    def compute(self, state: StepState) -> tuple[np.ndarray, np.ndarray]:
        """The torque rows ``M_jj / tau_max``; the rest is constant."""
        np.multiply(state.mass_matrix, self.scale, out=self._torque_rows)
        return self.A, self.b
