"""Largest allowable push of each job: a search from what is known, over decisive runs.

For one (model, controller, push) the answer is an impulse ``low`` that was recovered with a push
``high`` at most ``tolerance`` above it that fell (:mod:`tulip_qp.search`). A search starts from a
bracket it believes holds that edge: the stored result of the same settings
(:mod:`tulip_qp.limit_cache`), the result of the same controller in another contact mode or engine,
or the linear-pendulum estimate; it runs both ends before trusting it, widens it while an end
disagrees and bisects it to the tolerance. Each run stops as soon as its outcome is decided (a fall,
or the robot settled: :class:`tulip_qp.simulation.Simulator`); ``full_length`` runs every push to
the end of its settling time.

Pushes run in parallel processes (one per core) with a progress bar. The next point of every
search goes first, in the order of the jobs; idle processes then run points a search may need
(the other end of a bracket, the halves of a bracket). The result, the run count and the checks
come from each search's own points only, so they are the same for any number of processes and any
timing.

One job per module: :mod:`~tulip_qp.sweep.job` (the job and its checks), :mod:`~tulip_qp.sweep.checks`
(what a run's log summarises), :mod:`~tulip_qp.sweep.result`, :mod:`~tulip_qp.sweep.search` (one
search's start, bracket and result), :mod:`~tulip_qp.sweep.evaluate` (pushes in this process),
:mod:`~tulip_qp.sweep.schedule` (over processes) and :mod:`~tulip_qp.sweep.output` (table, JSON, CSV).
"""

from tulip_qp.sweep.checks import edge_at_cone
from tulip_qp.sweep.evaluate import Evaluator, largest_impulse
from tulip_qp.sweep.job import DISTURBANCES, SweepJob, check_settings
from tulip_qp.sweep.output import format_table, write_csv, write_json
from tulip_qp.sweep.result import SweepResult
from tulip_qp.sweep.schedule import run_sweep
from tulip_qp.sweep.search import estimated_start

__all__ = [
    "DISTURBANCES",
    "Evaluator",
    "SweepJob",
    "SweepResult",
    "check_settings",
    "edge_at_cone",
    "estimated_start",
    "format_table",
    "largest_impulse",
    "run_sweep",
    "write_csv",
    "write_json",
]
