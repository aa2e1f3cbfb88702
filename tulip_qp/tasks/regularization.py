"""Regularisation: small costs on accelerations and normalised torques so the QP is strictly convex.

``w_a ||a||^2 + w_tau ||M a / tau_max||^2`` (the torque beyond the bias
torques ``h`` and the stop torques, ``tau - h + S^T lambda = M a``), and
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
from tulip_qp.qp_problem import QpProblem, StepState


class RegularizationTask:
    """Small damping of the solution.

    Parameters
    ----------
    robot
        The robot (effort limits for the normalisation).
    acceleration_weight, torque_weight, stop_weight, force_split_weight
        ``w_a`` (per (rad/s^2)^2), ``w_tau``, ``w_lambda`` and ``w_f`` (dimensionless).
    """

    name = "regularization"

    def __init__(
        self,
        robot: Robot,
        acceleration_weight: float = 1e-4,
        torque_weight: float = 1e-4,
        stop_weight: float = 1e-1,
        force_split_weight: float = 1e-3,
    ) -> None:
        self.robot = robot
        self.weight = acceleration_weight
        self.torque_weight = torque_weight
        self.stop_weight = stop_weight
        self.force_split_weight = force_split_weight

    def add_to(self, problem: QpProblem, state: StepState) -> None:
        """Add the three costs."""
        nq, nx = state.nq, state.nx
        problem.add_cost(np.eye(nq, nx), np.zeros(nq), self.weight)
        scale = 1.0 / self.robot.effort_limit
        dynamic = np.zeros((nq, nx))
        dynamic[:, :nq] = state.mass_matrix * scale[:, None]
        problem.add_cost(dynamic, np.zeros(nq), self.torque_weight)
        for column, joint in enumerate(state.stops):
            row = np.zeros(nx)
            row[nq + column] = scale[joint]
            problem.add_cost(row, np.zeros(1), self.stop_weight)
        split = np.zeros(nx)
        first = state.force_columns.start
        split[[first, first + 2]] = np.array([1.0, -1.0]) / (self.robot.mass * self.robot.gravity)
        problem.add_cost(split, np.zeros(1), self.force_split_weight)
