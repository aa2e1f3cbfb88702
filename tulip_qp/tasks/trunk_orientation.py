"""Trunk orientation in the world: a PD on the trunk's angular acceleration (a low-weight task).

The trunk's world pitch (thesis sign, positive tilts back) of a planar chain
is the signed sum of the joint angles below it, so its angular acceleration
is ``trunk_row . a`` with no drift term. The task asks

    thetaddot_des = K_p (theta_des - theta) - K_d thetadot,

weighted far below the linear-momentum task so that the trunk is the
"reservoir" of angular momentum while the CoP is saturated (Koolen et al.
2016, Sec. IV: angular momentum weighted low), and comes back slowly after.
"""

from __future__ import annotations

import numpy as np

from tulip_qp.qp_problem import QpProblem, StepState


class TrunkOrientationTask:
    """PD on the trunk pitch (rad/s^2 residual).

    Parameters
    ----------
    weight
        Task weight (per (rad/s^2)^2).
    stiffness, damping
        K_p (1/s^2) and K_d (1/s).
    pitch_desired
        theta_des (rad, thesis sign); 0 is upright.
    """

    name = "trunk_orientation"

    def __init__(self, weight: float = 1e-3, stiffness: float = 10.0, damping: float = 6.0, pitch_desired: float = 0.0):
        self.weight = weight
        self.stiffness = stiffness
        self.damping = damping
        self.pitch_desired = pitch_desired

    def add_to(self, problem: QpProblem, state: StepState) -> None:
        """One row ``trunk_row . a = thetaddot_des``."""
        row = np.zeros(state.nx)
        row[: state.nq] = state.trunk_row
        target = self.stiffness * (self.pitch_desired - state.trunk_pitch) - self.damping * state.trunk_rate
        problem.add_cost(row, np.array([target]), self.weight)
