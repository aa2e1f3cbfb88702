"""Thesis chapter 5 and Appendix A: push limits of the simple models.

Four models of a robot standing on one rigid foot, sagittal plane, world frame =
foot frame (x forward, z up, origin at the ankle on the sole), SI units:

- LIPM (eqs. 5-1 to 5-7): point mass m at constant height z_Gc with ankle torque
  tau_a. Balance is possible iff the ICP x_G + xdot_G / omega_0 lies on the foot,
  l_r < x_ICP < l_f (:func:`lipm_band`, figure 5-2).
- LIPFM (eqs. 5-11 to 5-17): the point mass is a flywheel of inertia I_Gy driven
  by a torque |tau_f| <= tau_max whose angle is limited to theta_max. A bang-bang
  torque of duration T_max each way widens the band by P (:func:`lipfm_margin`,
  :func:`lipfm_band`, figure 5-8).
- IPM (eqs. 5-8 to 5-10): a rigid massless rod of length l = z_Gc from the ankle
  to a point mass m, the ankle torque set by the ICP law
  x_CoP_des = x_ICP - K_p,ICP (x_ICP_des - x_ICP), tau_a = m g x_CoP_des, clipped
  to m g [l_r, l_f].
- IPFM (section 5-2-2): the IPM whose point mass is the flywheel, with the
  bang-bang flywheel torque of eq. 5-13 (:mod:`~tulip_qp.simple_models.nonlinear`).

Measured with the thesis's parameters (``tulip-qp simple-models``, 0.01 N s
resolution): with the default sigma = 0.08/6 s (+-3 sigma spans the thesis's
~0.08 s pushes) the IPM recovers up to 6.66 N s (thesis 6.58, +1.3 %) and the
IPFM up to 8.71 N s (thesis 8.79, -0.9 %), +30.7 % (thesis +33.6 %); eq. A-6
gives 6.23 N s. sigma matters: the longer the push, the more the saturated
ankle torque works against it while it lasts. sigma = 0.0106 s reproduces 6.58
(IPFM then 8.63) and sigma = 0.0162 s reproduces 8.79 (IPM then 6.75); no single
sigma gives both, and the gain stays between +30 % and +32.5 % for sigma in
0.002..0.04 s. The thesis's +33.6 % is close to the ratio of the linear bands,
(l_f - x_ICP_des + P) / (l_f - x_ICP_des) = 1.332.

One job per module:

- :mod:`~tulip_qp.simple_models.params`: the models' parameters, the thesis's or a URDF's
  (:class:`SimpleModelParams`);
- :mod:`~tulip_qp.simple_models.linear`: the LIPM's and LIPFM's bands and the locked-joint bound
  (eq. A-6), in closed form;
- :mod:`~tulip_qp.simple_models.nonlinear`: the IPM's and IPFM's runs (:func:`simulate`,
  :func:`simulate_batch`) and their largest pushes;
- :mod:`~tulip_qp.simple_models.cli`: ``tulip-qp simple-models`` (Table 5-5 beside the thesis's);
  its figures are drawn by :mod:`tulip_qp.viz.simple_model_plots`.
"""

from tulip_qp.simple_models.linear import lipfm_band, lipfm_margin, lipm_band, locked_joint_impulse
from tulip_qp.simple_models.nonlinear import (
    FALL_ANGLE,
    MODELS,
    SETTLE_TIME,
    SETTLED_ICP,
    SETTLED_SPEED,
    STEP,
    TRAJECTORY_FIELDS,
    SimpleTrajectory,
    largest_impulse,
    largest_impulse_ipfm,
    largest_impulse_ipm,
    simulate,
    simulate_batch,
)
from tulip_qp.simple_models.params import SimpleModelParams

__all__ = [
    "FALL_ANGLE",
    "MODELS",
    "SETTLE_TIME",
    "SETTLED_ICP",
    "SETTLED_SPEED",
    "STEP",
    "TRAJECTORY_FIELDS",
    "SimpleModelParams",
    "SimpleTrajectory",
    "largest_impulse",
    "largest_impulse_ipfm",
    "largest_impulse_ipm",
    "lipfm_band",
    "lipfm_margin",
    "lipm_band",
    "locked_joint_impulse",
    "simulate",
    "simulate_batch",
]
