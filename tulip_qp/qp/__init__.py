"""The QP balance controller's one-step problem, every part in this subpackage.

- :mod:`~tulip_qp.qp.state`: one step's state quantities, one Pinocchio pass into fixed buffers (``StepState``);
- :mod:`~tulip_qp.qp.tasks`: the weighted least-squares rows, one task per module;
- :mod:`~tulip_qp.qp.constraints`: the hard rows and bounds, one constraint per module;
- :mod:`~tulip_qp.qp.problem`: the layout of ``x`` and the stacked rows filled in place (``QpProblem``);
- :mod:`~tulip_qp.qp.solver`: the backends by name (DAQP, ProxQP, OSQP, qpsolvers);
- :mod:`~tulip_qp.qp.settings`: every number of the QP (``QpSettings``);
- :mod:`~tulip_qp.qp.observer` and :mod:`~tulip_qp.qp.estimator`: the push estimate and the joint-velocity filter.

The controllers that build and solve it (``qp``, ``mpc``) are in :mod:`tulip_qp.controllers`.
"""
