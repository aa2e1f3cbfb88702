"""The experiment's figures: Figs. 9-2 and 9-4 (Table 8-1's rod hits) and 9-6 (each controller's largest hit).

The runs are simulated here, in parallel processes; :mod:`tulip_qp.viz.experiment_plots` draws them.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from tulip_qp.experiment.config import Effects, job
from tulip_qp.hardware.rod import DisturbanceRod
from tulip_qp.run_log import RunLog
from tulip_qp.sweep import Evaluator
from tulip_qp.thesis import TABLE_8_1, TABLE_8_1_ANKLE


def _hit(model: str, controller: str, effects: Effects, engine: str, distance: float) -> RunLog:
    """One rod hit from release distance ``distance`` (m) in the experiment-grade simulation."""
    search = job(model, controller, effects, engine)
    evaluator = Evaluator(search)
    return evaluator.simulator.run(evaluator.controller, DisturbanceRod(distance, search.rod), evaluator.q0)


def experiment_figures(rows: list[dict], out_dir: str | Path, model: str = "tulip", workers: int | None = None):
    """Figs. 9-2 / 9-4 (Table 8-1's release distances) and 9-6 (each controller's largest hit); returns paths."""
    from tulip_qp.viz.experiment_plots import disturbance_set_figure, lunge_figure
    from tulip_qp.viz.plots import save_figure

    sets = {
        "fig_9_2": ("vmc-ankle", "Fig. 9-2", list(TABLE_8_1_ANKLE)),
        "fig_9_4": ("vmc-hip-ankle", "Fig. 9-4", list(TABLE_8_1)),
    }
    runs = [(name, controller, "pinocchio", d) for name, (controller, _, ds) in sets.items() for d in ds]
    for row in rows:  # each controller's largest allowable hit in each engine
        if row["table"] == "qp" and row.get("rod_distance_m"):
            name = f"fig_9_6_{row['controller']}_{row['engine']}"
            runs.append((name, row["controller"], row["engine"], row["rod_distance_m"]))
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(_hit, model, controller, Effects.all(), engine, d) for _, controller, engine, d in runs]
        logs = [future.result() for future in futures]
    paths = []
    for name, (controller, figure_name, _) in sets.items():
        chosen = [log for run, log in zip(runs, logs, strict=True) if run[0] == name]
        title = f"{controller}, every effect on, Table 8-1 rod hits ({figure_name})"
        paths += save_figure(disturbance_set_figure(chosen, title), out_dir, name)
    for (name, controller, engine, _), log in zip(runs, logs, strict=True):
        if name.startswith("fig_9_6"):
            title = f"{controller}, {engine}, largest allowable rod hit (Fig. 9-6)"
            paths += save_figure(lunge_figure(log, title), out_dir, name)
    return paths
