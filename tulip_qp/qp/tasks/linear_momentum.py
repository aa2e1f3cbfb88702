"""ICP feedback into a desired linear-momentum rate (the balance task that makes the hip strategy).

With the LIPM (thesis eq. 3-1, 3-9) the horizontal CoM acceleration is set
by the centroidal moment pivot (CMP), ``xddot_G = omega_0^2 (x_G - x_CMP)``,
and the ICP ``x_ICP = x_G + xdot_G / omega_0`` moves as
``xdot_ICP = omega_0 (x_ICP - x_CMP)``. The desired CMP is the ICP law of the
thesis (eq. 6-4) with a large gain ``k``,

    x_CMP_des = x_ICP + k (x_ICP - x_ICP_des)  =>  xdot_ICP = -k omega_0 (x_ICP - x_ICP_des),

so that the ICP is pushed back hard, and the task asks the ground force for

    F_x / m = xddot_G_des - F_push / m,          xddot_G_des = omega_0^2 (x_G - x_CMP_des),
    F_z / m = zddot_G_des + (m + m_foot) g / m,  zddot_G_des = -d_z zdot_G.

(``F = m cddot_G - m g``: the linear part of Koolen et al. 2016 eq. (3); the ground also carries
the resting foot, and the observed push ``F_push`` accelerates the CoM too.) The desired CMP is
not projected into the foot: when it lies beyond the toe, the CoP constraint saturates and the only
way left to produce ``F_x`` is to change the angular momentum about the CoM, i.e. to swing the
trunk. With this task weighted far above the trunk orientation (Stephens & Atkeson 2010, Koolen et
al. 2016) the hip strategy comes out of the QP, with no switch. The residuals are accelerations
(m/s^2): ``F_x = f_x_heel + f_x_toe`` and ``F_z = f_z_heel + f_z_toe``, so the rows are constant and
only ``b`` changes.
"""

from __future__ import annotations

import math

import numpy as np

from tulip_qp.model import Robot
from tulip_qp.qp.problem import QpLayout
from tulip_qp.qp.state import StepState


class IcpMomentumTask:
    """Desired linear-momentum rate from the ICP law (module docstring).

    Parameters
    ----------
    robot
        The robot (mass, foot mass, gravity, sole height).
    layout
        The QP's variables.
    icp_desired
        x_ICP_des (m, foot frame).
    icp_gain
        ``k`` of the desired CMP law (-).
    weight, vertical_weight
        Weights of the horizontal and vertical rows (per (m/s^2)^2).
    vertical_damping
        ``d_z`` (1/s) of the vertical row.
    """

    name = "linear_momentum"

    def __init__(
        self,
        robot: Robot,
        layout: QpLayout,
        icp_desired: float,
        icp_gain: float,
        weight: float,
        vertical_weight: float,
        vertical_damping: float,
    ) -> None:
        self.icp_desired = icp_desired
        self.icp_gain = icp_gain
        self.vertical_damping = vertical_damping
        self.mass, self.gravity, self.sole_z = robot.mass_above_ankle, robot.gravity, robot.sole_z
        self.carried = (robot.mass_above_ankle + robot.foot_mass) * robot.gravity / robot.mass_above_ankle
        self.A = np.zeros((2, layout.nx))
        for point in range(2):
            self.A[0, layout.force(point, 0)] = layout.force_unit / robot.mass_above_ankle
            self.A[1, layout.force(point, 1)] = layout.force_unit / robot.mass_above_ankle
        self.b = np.zeros(2)
        self.weights = np.array([weight, vertical_weight])
        self.last_icp = math.nan

    def desired_acceleration(self, state: StepState) -> tuple[float, float]:
        """(xddot_G_des, zddot_G_des) (m/s^2); stores the ICP it used in ``last_icp``."""
        com_x, com_z = state.com.tolist()
        com_vx, com_vz = state.com_velocity.tolist()
        omega0 = math.sqrt(self.gravity / max(com_z - self.sole_z, 1e-3))
        icp_x = com_x + com_vx / omega0
        cmp_x = icp_x + self.icp_gain * (icp_x - self.icp_desired)
        self.last_icp = icp_x
        return omega0 * omega0 * (com_x - cmp_x), -self.vertical_damping * com_vz

    def compute(self, state: StepState) -> tuple[np.ndarray, np.ndarray]:
        """``b = [xddot_des - F_push / m, zddot_des + (m + m_foot) g / m]``; ``A`` is constant."""
        x_des, z_des = self.desired_acceleration(state)
        self.b[0] = x_des - state.external_force_x / self.mass
        self.b[1] = z_des + self.carried
        return self.A, self.b
