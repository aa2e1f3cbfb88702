"""The linear models in closed form: the LIPM's and the LIPFM's ICP bands (eqs. 5-7, 5-15 to 5-17)
and the impulse that tips the locked robot (Appendix A, eq. A-6)."""

from __future__ import annotations

import math

from tulip_qp.simple_models.params import SimpleModelParams


def lipm_band(params: SimpleModelParams) -> tuple[float, float]:
    """Bounds (m) on the ICP x_G + xdot_G / omega_0 for the ankle strategy, eq. 5-7: (l_r, l_f)."""
    return params.heel_x, params.toe_x


def lipfm_margin(params: SimpleModelParams) -> tuple[float, float]:
    """(P, T_max): the LIPFM band widening P (m, eq. 5-16) and the one-way torque time T_max (s, eq. 5-17).

    T_max = sqrt(I_Gy theta_max / tau_max) (flywheel from rest at angle 0, full
    torque for T_max then full reverse torque for T_max ends at rest at
    theta_max); P = tau_max / (m g) (1 - exp(-omega_0 T_max))^2.
    """
    t_max = math.sqrt(params.flywheel_inertia * params.theta_max / params.tau_max)
    shift = params.tau_max / (params.mass * params.gravity)
    growth = math.exp(params.omega * t_max)
    return shift * (growth - 1.0) ** 2 / growth**2, t_max


def lipfm_band(params: SimpleModelParams) -> tuple[float, float]:
    """Bounds (m) on the ICP for the hip-ankle strategy, eq. 5-15: (l_r - P, l_f + P)."""
    margin, _ = lipfm_margin(params)
    return params.heel_x - margin, params.toe_x + margin


def locked_joint_impulse(params: SimpleModelParams) -> float:
    """Appendix A eq. A-6: impulse (N s) that tips the locked robot over the toe.

    I = m sqrt(2 g (sqrt(b^2 + h_1^2) - h_1)) with h_1 = z_Gc and b = l_f - x_ICP_des
    (the CoM starts above the desired ICP): 6.23 N s for the thesis's numbers
    (b = 0.093 m).
    """
    b = params.toe_x - params.icp_desired
    h1 = params.com_height
    return params.mass * math.sqrt(2.0 * params.gravity * (math.hypot(b, h1) - h1))
