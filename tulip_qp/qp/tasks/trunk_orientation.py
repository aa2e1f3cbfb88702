"""Trunk orientation in the world: a PD on the trunk's angular acceleration (a low-weight task).

The trunk's world pitch (thesis sign, positive tilts back) of a planar chain
is the signed sum of the joint angles below it, so its angular acceleration
is ``trunk_row . a`` with no drift term (the foot held still). The task asks

    thetaddot_des = K_p (theta_des - theta) - K_d thetadot,

weighted far below the linear-momentum task so that the trunk is the
"reservoir" of angular momentum while the CoP is saturated (Koolen et al.
2016, Sec. IV: angular momentum weighted low), and comes back slowly after.

With ``yield_ratio`` < 1 the weight yields as the ICP leaves its target for a sole edge: it is
``w (r + (1 - r) s)`` with ``s = 1 - |x_ICP - x_ICP,des| / (x_edge - x_ICP,des)`` clipped to
[0, 1] (the edge the ICP moves toward), so the trunk is held upright while the ankle alone can
capture the ICP and gives way to the lunge as it cannot (the hip-ankle strategy, thesis ch. 5).
"""

from __future__ import annotations

import numpy as np

from tulip_qp.qp.problem import QpLayout
from tulip_qp.qp.state import StepState


class TrunkOrientationTask:
    """PD on the trunk pitch (rad/s^2 residual), one row ``trunk_row . a = thetaddot_des``.

    Parameters
    ----------
    layout
        The QP's variables.
    trunk_row
        ``d theta / d q`` (:attr:`tulip_qp.qp.state.StepState.trunk_row`).
    weight
        Task weight (per (rad/s^2)^2).
    stiffness, damping
        K_p (1/s^2) and K_d (1/s).
    pitch_desired
        theta_des (rad, thesis sign); 0 is upright.
    yield_ratio
        ``r``: the share of ``weight`` left with the ICP at a sole edge (1: constant; module docstring).
    edges
        ``(x_ICP,des, x_heel, x_toe)`` (m, foot frame) for the yielding weight.
    icp
        A callable returning the ICP (m) the step's momentum task used, for the yielding weight.
    """

    name = "trunk_orientation"

    def __init__(
        self,
        layout: QpLayout,
        trunk_row: np.ndarray,
        weight: float,
        stiffness: float,
        damping: float,
        pitch_desired: float,
        yield_ratio: float = 1.0,
        edges: tuple[float, float, float] = (0.0, -1.0, 1.0),
        icp=None,
    ) -> None:
        self.weight, self.yield_ratio, self.edges, self.icp = weight, yield_ratio, edges, icp
        self.stiffness = stiffness
        self.damping = damping
        self.pitch_desired = pitch_desired
        self.A = np.zeros((1, layout.nx))
        self.A[0, layout.accelerations] = trunk_row
        self.b = np.zeros(1)
        self.weights = np.array([weight])

    def compute(self, state: StepState) -> tuple[np.ndarray, np.ndarray]:
        """``b = K_p (theta_des - theta) - K_d thetadot``; ``A`` is constant."""
        self.b[0] = self.stiffness * (self.pitch_desired - state.trunk_pitch) - self.damping * state.trunk_rate
        if self.yield_ratio < 1.0 and self.icp is not None:
            target, heel, toe = self.edges
            icp = self.icp()
            if icp == icp:  # not NaN
                room = (toe - target) if icp >= target else (target - heel)
                share = min(max(1.0 - abs(icp - target) / room, 0.0), 1.0) if room > 0.0 else 1.0
                self.weights[0] = self.weight * (self.yield_ratio + (1.0 - self.yield_ratio) * share)
        return self.A, self.b
