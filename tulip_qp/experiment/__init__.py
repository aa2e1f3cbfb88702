"""The thesis's experiment in simulation (chapters 8-10): ``tulip-qp experiment``.

On the real TULip the largest allowable pushes were about half of every simulation's (Table 9-3:
3.9 and 4.6 N s, +18 %), and the thesis blames the series-elastic actuators' bandwidth, foot
rotation and the CoM estimate (sections 9-2, 10-1-2, 10-2). The experiment-grade simulation has
each of those effects as a switch:

- ``foot``: a free foot that can tip, slide or lift (``contact="foot"``, chapter 8's robot stands
  on its feet, not welded to the ground);
- ``sea``: series-elastic actuators with the measured torque bandwidths (:mod:`tulip_qp.hardware.actuators`);
- ``sensing``: encoders, filtered velocities and the CoM-estimate drift (:mod:`tulip_qp.hardware.sensing`);
- ``rod``: the disturbance rod of chapter 8 instead of the Gaussian push (:mod:`tulip_qp.hardware.rod`).

Four tables, each a set of largest-push searches (:mod:`tulip_qp.sweep`) with the experiment's
gains (Tables 9-1 and 9-2) on ``tulip.urdf``: every effect on beside Table 9-3, one effect at a
time, the QP and the MPC with every effect on, and the QP's settings derived from the hardware against its defaults
(:mod:`~tulip_qp.experiment.tables`).

One job per module:

- :mod:`~tulip_qp.experiment.config`: the effects (:class:`Effects`), the controllers' settings
  (:func:`controller_options`), one search (:func:`job`);
- :mod:`~tulip_qp.experiment.tables`: the tables' searches (:func:`experiment_jobs`, :func:`run_experiment`) and the
  tables as markdown (:func:`format_tables`);
- :mod:`~tulip_qp.experiment.figures`: Figs. 9-2, 9-4 and 9-6 (:func:`experiment_figures`);
- :mod:`~tulip_qp.experiment.cli`: the ``experiment`` subcommand.
"""

from tulip_qp.experiment.config import (
    EFFECTS,
    EXPERIMENT_GAINS,
    Effects,
    controller_options,
    job,
)
from tulip_qp.experiment.figures import experiment_figures
from tulip_qp.experiment.tables import QP_TABLE_CONTROLLERS, TABLES, experiment_jobs, format_tables, run_experiment

__all__ = [
    "EFFECTS",
    "EXPERIMENT_GAINS",
    "QP_TABLE_CONTROLLERS",
    "TABLES",
    "Effects",
    "controller_options",
    "experiment_figures",
    "experiment_jobs",
    "format_tables",
    "job",
    "run_experiment",
]
