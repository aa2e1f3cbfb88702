"""The experiment's four tables: the searches each is made of, run once each, and the tables as markdown.

1. ``all-effects``: every effect on, ``vmc-ankle`` and ``vmc-hip-ankle`` beside Table 9-3;
2. ``one-at-a-time``: the ideal simulation (fixed foot, torque sources, the true state, the
   Gaussian push) and each effect alone, to see which explains the drop;
3. ``qp``: ``qp-ankle``, ``qp``, ``mpc-ankle`` and ``mpc`` with every effect on, in both engines,
   with the constraint counts, beside ``vmc-hip-ankle`` in the same simulation;
4. ``qp-settings``: ``qp`` with its default settings and with the settings it derives from the
   declared hardware (:mod:`tulip_qp.qp.hardware_settings`), every effect on, beside the ideal
   simulation, where nothing is declared and the two are the same.
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

from tulip_qp.experiment.config import EFFECTS, EXPERIMENT_GAINS, Effects, job
from tulip_qp.sweep import SweepResult, run_sweep
from tulip_qp.thesis import THESIS_TABLE_9_3

#: The tables (module docstring), in the order they are printed.
TABLES = ("all-effects", "one-at-a-time", "qp", "qp-settings")
#: Controllers of the ``qp`` table.
QP_TABLE_CONTROLLERS = ("vmc-hip-ankle", "qp-ankle", "qp", "mpc-ankle", "mpc")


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
    rows.append(("qp-settings", Effects(), job(model, "qp", Effects(), seed=seed, derived=False)))
    for derived in (False, True):
        rows.append(("qp-settings", Effects.all(), job(model, "qp", Effects.all(), seed=seed, derived=derived)))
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


def _head(title: str, *columns: str) -> list[str]:
    """A markdown table's first lines: its title, a blank line, the column names and the rule below them."""
    return [title, "", _line(*columns), "|" + "---|" * len(columns)]


def _line(*cells) -> str:
    """One markdown table row of ``cells``."""
    return "| " + " | ".join(map(str, cells)) + " |"


def _all_effects_table(rows: list[dict]) -> list[str]:
    lines = _head(
        "Table 1: every effect on (free foot, SEA, thesis sensing, disturbance rod), Tables 9-1/9-2 gains",
        *("controller", "largest impulse [N s]", "rod d_2 [m]", "Table 9-3 [N s]", "difference", "first fall"),
    )
    for row in rows:
        impulse, thesis = row["max_impulse_Ns"], row["thesis_Ns"]
        difference = f"{100 * (impulse / thesis - 1):+.0f} %"
        lines.append(
            _line(row["controller"], f"{impulse:.2f}", _distance(row), f"{thesis:.1f}", difference, row["fall_reason"])
        )
    table = {row["controller"]: row["max_impulse_Ns"] for row in rows}
    if table.get("vmc-ankle") and "vmc-hip-ankle" in table:
        gain = 100 * (table["vmc-hip-ankle"] / table["vmc-ankle"] - 1)
        lines.append(f"\nhip-ankle over ankle: {gain:+.1f} % (thesis +18 %)")
    return lines


def _one_at_a_time_table(rows: list[dict]) -> list[str]:
    lines = _head(
        "Table 2: one effect at a time (the rest ideal: fixed foot, torque sources, true state, Gaussian push)",
        *("effects", "vmc-ankle [N s]", "vmc-hip-ankle [N s]", "change from ideal (ankle, hip-ankle)"),
    )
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
        lines.append(_line(label, f"{ankle:.2f}", f"{hip:.2f}", change))
    return lines


def _qp_table(rows: list[dict]) -> list[str]:
    lines = _head(
        "Table 3: the QP in the experiment-grade simulation (every effect on); counts over the search's runs "
        "(recovered runs in brackets)",
        *("engine", "controller", "largest impulse [N s]", "CoP/ankle sat.", "torque sat.", "slipping"),
        *("fallbacks", "joint range exits", "tipped recovered runs", "foot pitch, recovered [mrad]", "first fall"),
    )
    for row in rows:
        checks = row["checks"]
        lines.append(
            _line(
                row["engine"],
                row["controller"],
                f"{row['max_impulse_Ns']:.2f}",
                *(_count(checks, name) for name in ("ankle_saturated_steps", "torque_saturated_steps")),
                *(_count(checks, name) for name in ("slipping_steps", "solver_failed_steps")),
                checks.get("joint_range_exits", 0),
                f"{checks.get('tipped_recovered_runs', 0)} of {checks.get('recovered_runs', 0)}",
                f"{1e3 * checks.get('max_foot_pitch_recovered_rad', 0.0):.1f}",
                row["fall_reason"],
            )
        )
    return lines


def _qp_settings_table(rows: list[dict]) -> list[str]:
    lines = _head(
        "Table 4: the QP's settings derived from the declared hardware against its defaults (Pinocchio)",
        *("simulation", "QP settings", "largest impulse [N s]", "tipped recovered runs", "fallbacks", "first fall"),
    )
    for row in rows:
        settings = "derived" if row["options"] else "default"
        checks = row["checks"]
        lines.append(
            _line(
                row["label"],
                settings,
                f"{row['max_impulse_Ns']:.2f}",
                checks.get("tipped_recovered_runs", "-"),
                checks.get("solver_failed_steps", 0),
                row["fall_reason"],
            )
        )
    return lines


def _distance(row: dict) -> str:
    return f"{row['rod_distance_m']:.3f}" if row.get("rod_distance_m") is not None else "-"


def _count(checks: dict, name: str) -> str:
    return f"{checks.get(name, 0)} ({checks.get(name + '_recovered', 0)})"
