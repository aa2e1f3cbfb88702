"""Thesis chapter 5 and Appendix A: the push limits of the simple models (LIPM, LIPFM, IPM, IPFM).

- :mod:`~tulip_qp.simple_models.models`: the models' parameters, the linear models' bands, the
  locked-joint bound (eq. A-6) and the nonlinear models' runs and largest pushes;
- :mod:`~tulip_qp.simple_models.cli`: ``tulip-qp simple-models`` (Table 5-5 beside the thesis's);
  its figures are drawn by :mod:`tulip_qp.viz.simple_model_plots`.
"""

from tulip_qp.simple_models.models import (
    FALL_ANGLE,
    MODELS,
    SETTLE_TIME,
    SETTLED_ICP,
    SETTLED_SPEED,
    STEP,
    TRAJECTORY_FIELDS,
    SimpleModelParams,
    SimpleTrajectory,
    largest_impulse,
    largest_impulse_ipfm,
    largest_impulse_ipm,
    lipfm_band,
    lipfm_margin,
    lipm_band,
    locked_joint_impulse,
    simulate,
    simulate_batch,
)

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
