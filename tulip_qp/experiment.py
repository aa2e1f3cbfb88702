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

Three tables, each a set of largest-push searches (:mod:`tulip_qp.sweep`) with the experiment's
gains (Tables 9-1 and 9-2) on ``tulip.urdf``:

1. ``all-effects``: every effect on, ``vmc-ankle`` and ``vmc-hip-ankle`` beside Table 9-3;
2. ``one-at-a-time``: the ideal simulation (fixed foot, torque sources, the true state, the
   Gaussian push) and each effect alone, to see which explains the drop;
3. ``qp``: ``qp-ankle``, ``qp``, ``mpc-ankle`` and ``mpc`` with every effect on, in both engines,
   with the constraint counts, beside ``vmc-hip-ankle`` in the same simulation;
4. ``qp-settings``: ``qp`` with its default settings and with :data:`QP_HARDWARE`, in the ideal
   and in the experiment-grade simulation: what the hardware settings buy and cost.
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

from tulip_qp.hardware.rod import DisturbanceRod
from tulip_qp.model import load_robot
from tulip_qp.run_log import RunLog
from tulip_qp.simulation import SimulationConfig
from tulip_qp.sweep import Evaluator, SweepJob, SweepResult, run_sweep
from tulip_qp.thesis import TABLE_8_1, TABLE_8_1_ANKLE, THESIS_TABLE_9_3

EFFECTS = ("foot", "sea", "sensing", "rod")
#: The experiment's gain presets (Tables 9-1 and 9-2).
EXPERIMENT_GAINS = {"vmc-ankle": "table-9-1", "vmc-hip-ankle": "table-9-2"}
#: The tables (module docstring), in the order they are printed.
TABLES = ("all-effects", "one-at-a-time", "qp", "qp-settings")
#: Controllers of the ``qp`` table.
QP_TABLE_CONTROLLERS = ("vmc-hip-ankle", "qp-ankle", "qp", "mpc-ankle", "mpc")


@dataclass(frozen=True)
class Effects:
    """Which effects of the real robot a simulation has (module docstring)."""

    foot: bool = False
    sea: bool = False
    sensing: bool = False
    rod: bool = False

    @classmethod
    def all(cls) -> Effects:
        return cls(True, True, True, True)

    @property
    def names(self) -> list[str]:
        return [name for name in EFFECTS if getattr(self, name)]

    @property
    def label(self) -> str:
        names = self.names
        return "all effects" if len(names) == len(EFFECTS) else " + ".join(names) if names else "ideal"

    def config(self, engine: str = "pinocchio", seed: int = 0) -> SimulationConfig:
        """The simulator's settings with these effects."""
        return SimulationConfig(
            contact="foot" if self.foot else "fixed",
            actuator="sea" if self.sea else "ideal",
            sensing="thesis" if self.sensing else "ideal",
            sensing_seed=seed,
            engine=engine,
        )


#: QP settings for measured states and lagging actuators (README, experiment section): a lower ICP
#: gain (20 amplifies the encoders' velocity noise into CoP chatter between heel and toe),
#: velocities from the Kalman filter of :mod:`tulip_qp.qp.estimator` instead of differentiated
#: encoders, and no push observer (on noisy velocities and lagging torques its estimate destabilises
#: the loop). Table 4 of the experiment measures what each costs.
QP_HARDWARE: dict = {"icp_gain": 10.0, "acceleration_noise": 1.0, "observe_push": False}


def controller_options(controller: str, hardware: bool = True) -> tuple:
    """Constructor options: the experiment's VMC gains; the QP's settings for measured states."""
    if controller in EXPERIMENT_GAINS:
        return (("gains", EXPERIMENT_GAINS[controller]),)
    return tuple(sorted(QP_HARDWARE.items())) if hardware else ()


def job(
    model: str, controller: str, effects: Effects, engine: str = "pinocchio", seed: int = 0, hardware: bool = True
) -> SweepJob:
    """One largest-push search of the experiment (``hardware``: the QP with :data:`QP_HARDWARE`)."""
    return SweepJob(
        model=model,
        controller=controller,
        controller_options=controller_options(controller, hardware),
        step=0.16,
        maximum=10.0,
        tolerance=0.01,
        config=effects.config(engine, seed),
        disturbance="rod" if effects.rod else "gaussian",
    )


def experiment_jobs(
    model: str = "tulip",
    engines: tuple[str, ...] = ("pinocchio", "mujoco"),
    seed: int = 0,
    tables: tuple[str, ...] = TABLES,
):
    """The ``tables``' jobs as ``(table, effects, job)``."""
    rows = []
    for controller in EXPERIMENT_GAINS:
        rows.append(("all-effects", Effects.all(), job(model, controller, Effects.all(), seed=seed)))
    singles = [Effects()] + [Effects(**{name: True}) for name in EFFECTS]
    for effects in singles:
        for controller in EXPERIMENT_GAINS:
            rows.append(("one-at-a-time", effects, job(model, controller, effects, seed=seed)))
    for engine in engines:
        for controller in QP_TABLE_CONTROLLERS:
            rows.append(("qp", Effects.all(), job(model, controller, Effects.all(), engine, seed)))
    for effects in (Effects(), Effects.all()):
        for hardware in (False, True):
            rows.append(("qp-settings", effects, job(model, "qp", effects, seed=seed, hardware=hardware)))
    return [row for row in rows if row[0] in tables]


def run_experiment(
    model: str = "tulip",
    engines: tuple[str, ...] = ("pinocchio", "mujoco"),
    seed: int = 0,
    workers: int | None = None,
    show_progress: bool = True,
    tables: tuple[str, ...] = TABLES,
    cache: str | Path | None = None,
    full_length: bool = False,
) -> list[dict]:
    """Run every search of ``tables`` once (a job shared by two tables runs once); one row per table entry.

    ``cache`` and ``full_length`` as in :func:`tulip_qp.sweep.run_sweep`.
    """
    rows = experiment_jobs(model, engines, seed, tables)
    unique = list(dict.fromkeys(job for _, _, job in rows))
    searched = run_sweep(unique, workers, show_progress, cache=cache, full_length=full_length)
    results = dict(zip(unique, searched, strict=True))
    return [_row(table, effects, results[job]) for table, effects, job in rows]


def _row(table: str, effects: Effects, result: SweepResult) -> dict:
    row = {"table": table, "effects": effects.names, "label": effects.label, **asdict(result)}
    row["thesis_Ns"] = THESIS_TABLE_9_3.get(result.controller) if table == "all-effects" else None
    return row


def format_tables(rows: list[dict]) -> str:
    """The tables that have rows, as markdown."""
    writers = {
        "all-effects": _all_effects_table,
        "one-at-a-time": _one_at_a_time_table,
        "qp": _qp_table,
        "qp-settings": _qp_settings_table,
    }
    parts = []
    for name in TABLES:
        chosen = [row for row in rows if row["table"] == name]
        if chosen:
            parts.append("\n".join(writers[name](chosen)))
    return "\n\n".join(parts)


def _all_effects_table(rows: list[dict]) -> list[str]:
    lines = [
        "Table 1: every effect on (free foot, SEA, thesis sensing, disturbance rod), Tables 9-1/9-2 gains",
        "",
        "| controller | largest impulse [N s] | rod d_2 [m] | Table 9-3 [N s] | difference | first fall |",
        "|---|---|---|---|---|---|",
    ]
    for row in rows:
        thesis = row["thesis_Ns"]
        lines.append(
            f"| {row['controller']} | {row['max_impulse_Ns']:.2f} | {_distance(row)} | {thesis:.1f} | "
            f"{100 * (row['max_impulse_Ns'] / thesis - 1):+.0f} % | {row['fall_reason']} |"
        )
    table = {row["controller"]: row["max_impulse_Ns"] for row in rows}
    if table.get("vmc-ankle") and "vmc-hip-ankle" in table:
        gain = 100 * (table["vmc-hip-ankle"] / table["vmc-ankle"] - 1)
        lines.append(f"\nhip-ankle over ankle: {gain:+.1f} % (thesis +18 %)")
    return lines


def _one_at_a_time_table(rows: list[dict]) -> list[str]:
    lines = [
        "Table 2: one effect at a time (the rest ideal: fixed foot, torque sources, true state, Gaussian push)",
        "",
        "| effects | vmc-ankle [N s] | vmc-hip-ankle [N s] | change from ideal (ankle, hip-ankle) |",
        "|---|---|---|---|",
    ]
    singles: dict[str, dict] = {}
    for row in rows:
        singles.setdefault(row["label"], {})[row["controller"]] = row["max_impulse_Ns"]
    ideal = singles.get("ideal", {})
    for label, values in singles.items():
        ankle, hip = values.get("vmc-ankle", float("nan")), values.get("vmc-hip-ankle", float("nan"))
        change = (
            f"{100 * (ankle / ideal['vmc-ankle'] - 1):+.0f} %, {100 * (hip / ideal['vmc-hip-ankle'] - 1):+.0f} %"
            if ideal
            else "-"
        )
        lines.append(f"| {label} | {ankle:.2f} | {hip:.2f} | {change} |")
    return lines


def _qp_table(rows: list[dict]) -> list[str]:
    lines = [
        "Table 3: the QP in the experiment-grade simulation (every effect on); counts over the search's runs "
        "(recovered runs in brackets)",
        "",
        "| engine | controller | largest impulse [N s] | CoP/ankle sat. | torque sat. | slipping | fallbacks "
        "| joint range exits | tipped recovered runs | foot pitch, recovered [mrad] | first fall |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        checks = row["checks"]
        lines.append(
            f"| {row['engine']} | {row['controller']} | {row['max_impulse_Ns']:.2f} | "
            f"{_count(checks, 'ankle_saturated_steps')} | {_count(checks, 'torque_saturated_steps')} | "
            f"{_count(checks, 'slipping_steps')} | {_count(checks, 'solver_failed_steps')} | "
            f"{checks.get('joint_range_exits', 0)} | {checks.get('tipped_recovered_runs', 0)} of "
            f"{checks.get('recovered_runs', 0)} | {1e3 * checks.get('max_foot_pitch_recovered_rad', 0.0):.1f} | "
            f"{row['fall_reason']} |"
        )
    return lines


def _qp_settings_table(rows: list[dict]) -> list[str]:
    lines = [
        "Table 4: what the QP's hardware settings cost and buy (Pinocchio)",
        "",
        "| simulation | QP settings | largest impulse [N s] | tipped recovered runs | fallbacks | first fall |",
        "|---|---|---|---|---|---|",
    ]
    for row in rows:
        settings = "hardware" if row["options"] else "default"
        checks = row["checks"]
        lines.append(
            f"| {row['label']} | {settings} | {row['max_impulse_Ns']:.2f} | "
            f"{checks.get('tipped_recovered_runs', '-')} | {checks.get('solver_failed_steps', 0)} | "
            f"{row['fall_reason']} |"
        )
    return lines


def _distance(row: dict) -> str:
    return f"{row['rod_distance_m']:.3f}" if row.get("rod_distance_m") is not None else "-"


def _count(checks: dict, name: str) -> str:
    return f"{checks.get(name, 0)} ({checks.get(name + '_recovered', 0)})"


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


def cmd_experiment(args: argparse.Namespace) -> int:
    """Run the experiment's three tables and print them."""
    from tulip_qp.cli import check_output, search_cache

    check_output(args.json, "--json")
    check_output(args.out, "--out", directory=True)
    load_robot(args.model)  # here, not in a worker process once the searches have started
    engines = tuple(args.engines)
    if "mujoco" in engines:
        import mujoco  # noqa: F401 - fail here, with the CLI's one-line error, if it is not installed
    rows = run_experiment(
        args.model,
        engines,
        args.sensing_seed,
        args.workers,
        not args.quiet,
        tuple(args.tables),
        cache=search_cache(args),
        full_length=args.full_length,
    )
    print(format_tables(rows))
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(rows, indent=2, default=str))
    if args.out:
        for path in experiment_figures(rows, args.out, args.model, args.workers):
            print(f"wrote {path}")
    return 0


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``experiment`` subcommand."""
    from tulip_qp.cli import add_cache_options
    from tulip_qp.cli_options import add

    parser = subparsers.add_parser(
        "experiment",
        help="the thesis's experiment (chapters 8-10) in an experiment-grade simulation",
        description="Largest allowable rod impulse with every effect of the real robot on, one effect at a time, "
        "and the QP in the same simulation, beside Table 9-3.",
    )
    add(parser, "experiment", "--model", model="tulip (default: the thesis's experiment is on it), dipm or a URDF path")
    add(parser, "experiment", "--engines", engines="engines of the QP table (default: both)")
    parser.add_argument(
        "--tables", nargs="+", default=list(TABLES), choices=TABLES, help="tables to run (default all four)"
    )
    add(parser, "experiment", "--sensing-seed", "--workers")
    add_cache_options(parser, "experiment")
    add(
        parser,
        "experiment",
        "--json",
        "--out",
        "--quiet",
        json="write every search as JSON (the sweep's format plus effects)",
        out="folder for Figs. 9-2, 9-4 and 9-6 (PNG and PDF)",
    )
    parser.set_defaults(func=cmd_experiment)
    return parser
