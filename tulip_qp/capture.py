"""Capture-point quantities: CoM, ICP and CoP in the sagittal plane (thesis chapter 3).

All positions are along x in the foot frame (m), velocities in m/s; the CoM
given (from Pinocchio), the rest are the closed forms of the LIPM.
"""

from __future__ import annotations

import math


def omega(com_height: float, gravity: float) -> float:
    """LIPM natural frequency omega_0 = sqrt(g / z_G) (1/s), eq. (3-1)."""
    return math.sqrt(gravity / com_height)


def icp(com_x: float, com_velocity_x: float, omega0: float) -> float:
    """Instantaneous Capture Point x_ICP = x_G + xdot_G / omega_0 (m), eq. (3-9) / (6-3)."""
    return com_x + com_velocity_x / omega0


def desired_cop(icp_x: float, icp_desired: float, gain: float, heel_x: float, toe_x: float) -> float:
    """ICP control law (eq. 6-4), projected into the foot.

    x_CoP_des = x_ICP - K_p,ICP (x_ICP_des - x_ICP), clipped to [heel, toe]
    as the thesis does when the desired CoP lies outside the support polygon.
    """
    return min(max(float(icp_x - gain * (icp_desired - icp_x)), heel_x), toe_x)


def cop_moment(wrench, sole_z: float) -> float:
    """``x_CoP F_z = sole_z F_x - M_y`` (N m) of a ground wrench ``[F_x, F_z, M_y]`` about the foot-frame origin.

    ``M_y`` is the moment about +y. The moment about the sole point p = (x, sole_z) vanishes where
    M_y - (sole_z F_x - x F_z) = 0; for point forces on the sole it is ``sum x_i f_z_i``.
    """
    return sole_z * wrench[0] - wrench[2]


def cop_from_wrench(wrench, sole_z: float) -> float:
    """CoP along x (m) of a ground wrench ``[F_x, F_z, M_y]``: ``cop_moment / F_z``; NaN when F_z <= 0."""
    force_z = wrench[1]
    if force_z <= 0.0:
        return math.nan
    return cop_moment(wrench, sole_z) / force_z
