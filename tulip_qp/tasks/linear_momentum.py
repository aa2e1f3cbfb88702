"""ICP feedback into a desired linear-momentum rate (the balance task that makes the hip strategy).

With the LIPM (thesis eq. 3-1, 3-9) the horizontal CoM acceleration is set
by the centroidal moment pivot (CMP), ``xddot_G = omega_0^2 (x_G - x_CMP)``,
and the ICP ``x_ICP = x_G + xdot_G / omega_0`` moves as
``xdot_ICP = omega_0 (x_ICP - x_CMP)``. The desired CMP is the ICP law of the
thesis (eq. 6-4) with a large gain ``k``,

    x_CMP_des = x_ICP + k (x_ICP - x_ICP_des)  =>  xdot_ICP = -k omega_0 (x_ICP - x_ICP_des),

so that the ICP is pushed back hard, and the task asks the ground force for

    F_x / m = xddot_G_des = omega_0^2 (x_G - x_CMP_des),
    (F_z - m_foot g) / m - g = zddot_G_des = -d_z zdot_G.

(``F = m cddot_G - m g``: the linear part of Koolen et al. 2016 eq. (3).) The
desired CMP is not projected into the foot: when it lies beyond the toe, the
CoP constraint saturates and the only way left to produce ``F_x`` is to
change the angular momentum about the CoM, i.e. to swing the trunk. With this
task weighted far above the trunk orientation (Stephens & Atkeson 2010,
Koolen et al. 2016) the hip strategy comes out of the QP, with no switch.
The residuals are accelerations (m/s^2): the rows are ``W_lin x / m``.
"""

from __future__ import annotations

import math

import numpy as np

from tulip_qp.capture import icp, omega
from tulip_qp.model import Robot
from tulip_qp.qp_problem import QpProblem, StepState


class IcpMomentumTask:
    """Desired linear-momentum rate from the ICP law (module docstring).

    Parameters
    ----------
    robot
        The robot (mass, gravity, sole height).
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
        icp_desired: float,
        icp_gain: float = 20.0,
        weight: float = 1.0,
        vertical_weight: float = 0.1,
        vertical_damping: float = 5.0,
    ) -> None:
        self.robot = robot
        self.icp_desired = icp_desired
        self.icp_gain = icp_gain
        self.weight = weight
        self.vertical_weight = vertical_weight
        self.vertical_damping = vertical_damping
        self.last_icp = math.nan
        self.last_cmp = math.nan

    def desired_acceleration(self, state: StepState) -> tuple[float, float]:
        """(xddot_G_des, zddot_G_des) (m/s^2); stores the ICP and desired CMP it used."""
        robot = self.robot
        omega0 = omega(max(state.com[1] - robot.sole_z, 1e-3), robot.gravity)
        icp_x = icp(state.com[0], state.com_velocity[0], omega0)
        cmp_x = icp_x + self.icp_gain * (icp_x - self.icp_desired)
        self.last_icp, self.last_cmp = icp_x, cmp_x
        return omega0**2 * (state.com[0] - cmp_x), -self.vertical_damping * state.com_velocity[1]

    def add_to(self, problem: QpProblem, state: StepState) -> None:
        """Rows ``F_x / m = xddot_des`` (weight) and ``F_z / m - g = zddot_des`` (vertical weight)."""
        robot = self.robot
        W, w0 = state.wrench_map()
        x_des, z_des = self.desired_acceleration(state)
        mass = robot.mass
        # the CoM accelerates with the ground force plus the observed push: m xddot_G = F_x + F_push
        problem.add_cost(W[0] / mass, np.array([x_des - (w0[0] + state.external_force_x) / mass]), self.weight)
        # the ground also carries the (resting) foot: m zddot_G = F_z - (m + m_foot) g
        carried = (mass + robot.foot_mass) * robot.gravity
        problem.add_cost(W[1] / mass, np.array([z_des - (w0[1] - carried) / mass]), self.vertical_weight)
