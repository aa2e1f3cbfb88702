"""Why it fell: which constraints were active when, which bound a limit, and how the optimum differs.

- :mod:`~tulip_qp.explain.active_constraints`: the constraints' one vocabulary, the per-step masks
  the controllers report and the run logs keep, their intervals and :func:`limited_by` (what bound
  a search's limit); the controllers and the sweep use it;
- :mod:`~tulip_qp.explain.optimum`: a controller's active constraints beside the optimal motion's
  at the bound's impulse (:func:`explain`, :func:`optimum_activity`);
- :mod:`~tulip_qp.explain.cli`: ``tulip-qp explain``.

The why and the measured answers: ``docs/why-it-fell.md``.
"""

from tulip_qp.explain.active_constraints import active_time, describe, intervals, limited_by
from tulip_qp.explain.optimum import differences, explain, optimum_activity, plot_timelines

__all__ = [
    "active_time",
    "describe",
    "differences",
    "explain",
    "intervals",
    "limited_by",
    "optimum_activity",
    "plot_timelines",
]
