"""Joint torque limits from the URDF: ``|tau_i| <= effort_i`` with ``tau = M a + h - S^T lambda``."""

from __future__ import annotations

from tulip_qp.model import Robot
from tulip_qp.qp_problem import QpProblem, StepState


class TorqueLimitConstraint:
    """``-effort <= T x + t <= effort`` (N m); ``margin`` (< 1) scales the effort limits."""

    name = "torque_limits"

    def __init__(self, robot: Robot, margin: float = 1.0) -> None:
        self.robot = robot
        self.margin = margin

    def add_to(self, problem: QpProblem, state: StepState) -> None:
        """One two-sided row per joint."""
        T, t = state.torque_map()
        limit = self.margin * self.robot.effort_limit
        problem.add_inequality(T, -limit - t, limit - t)
