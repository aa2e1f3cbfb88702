"""Receding-horizon balance planning for :class:`tulip_qp.controllers.mpc.MpcController`.

:mod:`tulip_qp.mpc.node_rows` (the robot's constraint rows at one node, from the RNEA and its
derivatives), :mod:`tulip_qp.mpc.terminal` (the terminal ICP row), :mod:`tulip_qp.mpc.planner`
(the condensed real-time-iteration QP over joint accelerations).
"""

from tulip_qp.mpc.planner import BalancePlanner, Plan, PlanSettings

__all__ = ["BalancePlanner", "Plan", "PlanSettings"]
