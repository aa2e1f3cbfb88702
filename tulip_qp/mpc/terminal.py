"""The plan's terminal capturability row: the ICP of the final state inside what the ankle can hold.

At the end of the horizon the plan asks the trunk to be at rest (its joints' rates zero, rows of
the planner) and the instantaneous capture point of the bodies above the foot,

    x_ICP = x_G(q) + xdot_G(q, v) / omega_0,    omega_0 = sqrt(g / z_G),   xdot_G = J_x(q) v

(LIPM, thesis eqs. 3-1 and 3-9; ``z_G`` of the standing posture), to lie inside the CoP range the
ankle can hold the CoM over: the foot's edges and the ankle's effort, ``|x_G - x_ankle| <= tau_max / (m g)``.
Then the ankle strategy alone brings the CoM to rest (thesis section 5-2: the ICP inside the support
polygon is capturable), which a velocity of zero at the end would ask only at the price of an
exponentially long horizon near the limit (the CoM reaches the ICP only asymptotically).

Linearised at ``(q, v)``: ``d x_ICP = (J_x + d(J_x v)/dq / omega_0) dq + J_x / omega_0 dv``, the
term ``d(J_x v)/dq`` by central differences of Pinocchio's CoM Jacobian (two passes per joint).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from tulip_qp.model import Robot

#: Central-difference step of ``d(J_x v)/dq`` (rad).
DIFFERENCE_STEP = 1e-6


class TerminalIcp:
    """The terminal ICP row (module docstring).

    Parameters
    ----------
    robot
        The robot (its fixed-foot model's CoM is that of the bodies above the foot).
    planned
        Indices in q of the planned joints (the Jacobian's columns).
    nominal
        The standing posture whose CoM height sets ``omega_0`` (rad).
    margin
        Inset of the CoP range (m).
    """

    def __init__(self, robot: Robot, planned: list[int], nominal: np.ndarray, margin: float) -> None:
        self.model = robot.model
        self.data = robot.data()
        self.planned = list(planned)
        height = float(pin.centerOfMass(self.model, self.data, np.asarray(nominal, dtype=float))[2]) - robot.sole_z
        self.omega = math.sqrt(robot.gravity / height)
        self.sole_z = robot.sole_z
        ankle_x = float(self.model.jointPlacements[self.model.getJointId("ankle_pitch")].translation[0])
        ankle_reach = float(robot.effort_limit[robot.ankle]) / (robot.mass_above_ankle * robot.gravity)
        self.lower = max(robot.heel_x, ankle_x - ankle_reach) + margin
        self.upper = min(robot.toe_x, ankle_x + ankle_reach) - margin

    def _com_rows(self, q: np.ndarray) -> tuple[float, float, np.ndarray, np.ndarray]:
        """``x_G, z_G`` (m, foot frame) and the rows ``J_x, J_z`` (m/rad) at ``q``."""
        jacobian = pin.jacobianCenterOfMass(self.model, self.data, q)
        com = self.data.com[0]
        return float(com[0]), float(com[2]), jacobian[0], jacobian[2]

    def evaluate(self, q: np.ndarray, v: np.ndarray, pitch: float = 0.0) -> tuple[float, np.ndarray, np.ndarray]:
        """``x_ICP`` (m) and its Jacobians over the planned joints' ``q`` and ``v``, on a foot held at
        ``pitch`` (rad about +y).

        The ground stays level: on a foot pitched by ``p`` the world ICP and the edges move by
        ``R_y(p)``, so the row that keeps the world ICP between the world edges reads, divided by
        ``cos p``, ``x_ICP + tan p (z_G - z_s + zdot_G / omega_0)`` against the foot-frame range (the
        rate of ``J_z v`` in q left out: ``tan p`` is a few milliradians).
        """
        com_x, com_z, row, row_z = self._com_rows(q)
        value = com_x + float(row @ v) / self.omega
        d_q = row[self.planned].copy()
        shifted = np.array(q, dtype=float)
        for column, joint in enumerate(self.planned):
            shifted[joint] = q[joint] + DIFFERENCE_STEP
            ahead = float(self._com_rows(shifted)[2] @ v)
            shifted[joint] = q[joint] - DIFFERENCE_STEP
            behind = float(self._com_rows(shifted)[2] @ v)
            shifted[joint] = q[joint]
            d_q[column] += (ahead - behind) / (2.0 * DIFFERENCE_STEP * self.omega)
        d_v = row[self.planned] / self.omega
        if pitch != 0.0:
            slope = math.tan(pitch)
            value += slope * (com_z - self.sole_z + float(row_z @ v) / self.omega)
            d_q += slope * row_z[self.planned]
            d_v += slope * row_z[self.planned] / self.omega
        return value, d_q, d_v
