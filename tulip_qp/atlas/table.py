"""The atlas as one tidy table (``atlas.csv``) and the ranking of the controllers (``ranking.md``).

One row per job, in the grid's order, with every setting, the result, the search's constraint
counts (:attr:`tulip_qp.sweep.SweepResult.checks`, added up over the search's pushes) and the
search's compute time. Every column but ``compute_s`` is a function of the settings alone, so the
same command writes the same file; ``compute_s`` is the worker's seconds for the search when it
was computed (a job read from the cache keeps the time it took then).
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

#: Columns of every row, in order; the check columns follow ``fall_reason``, sorted by name.
SETTINGS_COLUMNS = (
    "model",
    "controller",
    "gains",
    "push_point",
    "push_height_m",
    "direction",
    "sigma_s",
    "contact",
    "engine",
    "solver",
    "step_Ns",
    "max_scan_Ns",
    "tolerance_Ns",
    "urdf_sha256",
)
RESULT_COLUMNS = ("status", "max_impulse_Ns", "first_fall_Ns", "runs", "fall_reason")
#: Columns added by ``--bound``: the physical limit of any controller, from ``tulip-qp bound``'s store.
BOUND_COLUMNS = ("bound_hip", "bound_Ns", "certified_bound_Ns", "percent_of_bound", "bound_note")
TAIL_COLUMNS = ("error", "compute_s")


def atlas_rows(records: list[dict], bounds: list[dict] | None = None) -> list[dict]:
    """Tidy rows of :attr:`tulip_qp.atlas.run.AtlasRun.records` (``bounds``: one dict per record, or None)."""
    rows = []
    for index, record in enumerate(records):
        job, result = record["job"], record["result"] or {}
        row = {
            "model": job.model,
            "controller": job.controller,
            "gains": job.gains,
            "push_point": job.push_point,
            "push_height_m": job.push_height_m,
            "direction": job.direction_name,
            "sigma_s": job.sigma,
            "contact": job.contact,
            "engine": job.engine,
            "solver": job.solver,
            "step_Ns": job.step,
            "max_scan_Ns": job.maximum,
            "tolerance_Ns": job.tolerance,
            "urdf_sha256": job.urdf_sha256,
            "status": record["status"],
            "max_impulse_Ns": result.get("max_impulse_Ns"),
            "first_fall_Ns": result.get("first_fall_Ns"),
            "runs": result.get("runs"),
            "fall_reason": result.get("fall_reason"),
            **result.get("checks", {}),
        }
        if bounds is not None:
            row.update(bounds[index])
        row["error"] = record["error"]
        row["compute_s"] = record["compute_s"]
        rows.append(row)
    return rows


def columns(rows: list[dict]) -> list[str]:
    """Every column of ``rows``: settings, result, checks (sorted, whichever row came from the cache), bound, tail."""
    fixed = set(SETTINGS_COLUMNS + RESULT_COLUMNS + BOUND_COLUMNS + TAIL_COLUMNS)
    checks = sorted({key for row in rows for key in row if key not in fixed})
    bound = [name for name in BOUND_COLUMNS if any(name in row for row in rows)]
    return [*SETTINGS_COLUMNS, *RESULT_COLUMNS, *checks, *bound, *TAIL_COLUMNS]


def write_csv(rows: list[dict], path: str | Path) -> Path:
    """Write the rows as CSV (missing values empty); creates the folder."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns(rows), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    return path


def write_json(rows: list[dict], path: str | Path) -> Path:
    """Write the rows as a JSON list (missing values null); creates the folder."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(rows, indent=1) + "\n")
    return path


def ranking(rows: list[dict]) -> list[dict]:
    """Per model, the controllers (with their gains) ranked by their mean largest impulse over the grid.

    A cell is a push point and direction. Each entry: ``model``, ``rank``, ``label``, ``mean_Ns``
    over the cells that every controller of the model finished (all cells when no job failed, so
    that a failed job's cell does not favour the controller that failed it), ``forward_Ns`` and
    ``backward_Ns`` (the same means per direction), ``min_Ns`` and ``max_Ns`` over its finished
    cells with where they occur, ``best_cells`` (cells in which it is the largest of its model,
    ties to each) and ``cells`` (finished / all).
    """
    entries = []
    for model in dict.fromkeys(row["model"] for row in rows):
        mine = [row for row in rows if row["model"] == model]
        best: dict[tuple, float] = {}
        for row in _finished(mine):
            best[_key(row)] = max(best.get(_key(row), -math.inf), row["max_impulse_Ns"])
        labelled: dict[str, list[dict]] = {}
        for row in mine:
            labelled.setdefault(_label(row), []).append(row)
        common = set.intersection(*({_key(row) for row in _finished(group)} for group in labelled.values()))
        model_entries = []
        for label, group in labelled.items():
            finished = _finished(group)
            entry = {"model": model, "label": label, "cells": f"{len(finished)}/{len(group)}"}
            for name, direction in (("mean_Ns", None), ("forward_Ns", "forward"), ("backward_Ns", "backward")):
                values = [
                    row["max_impulse_Ns"]
                    for row in finished
                    if _key(row) in common and direction in (None, row["direction"])
                ]
                entry[name] = sum(values) / len(values) if values else math.nan
            if finished:
                low = min(finished, key=lambda row: row["max_impulse_Ns"])
                high = max(finished, key=lambda row: row["max_impulse_Ns"])
                entry["min_Ns"], entry["min_at"] = low["max_impulse_Ns"], _cell(low)
                entry["max_Ns"], entry["max_at"] = high["max_impulse_Ns"], _cell(high)
            entry["best_cells"] = sum(row["max_impulse_Ns"] == best[_key(row)] for row in finished)
            model_entries.append(entry)
        # largest mean first, entries without a finished cell last; ties keep the grid's order
        model_entries.sort(key=lambda entry: (math.isnan(entry["mean_Ns"]), -entry["mean_Ns"]))
        for rank, entry in enumerate(model_entries, start=1):
            entry["rank"] = rank
        entries += model_entries
    return entries


def _finished(rows: list[dict]) -> list[dict]:
    return [row for row in rows if row["status"] == "ok"]


def _key(row: dict) -> tuple:
    """A row's cell: its direction and push point."""
    return row["direction"], row["push_point"]


def _label(row: dict) -> str:
    """``controller`` or ``controller gains``."""
    return f"{row['controller']} {row['gains']}" if row["gains"] else row["controller"]


def _cell(row: dict) -> str:
    """``forward 0.3 m``: where a row's push was."""
    return f"{row['direction']} {row['push_height_m']:g} m"


def ranking_markdown(entries: list[dict]) -> str:
    """The ranking as a markdown table (impulses in N s; means over the cells every controller finished)."""

    def number(value: float | None) -> str:
        return "-" if value is None or math.isnan(value) else f"{value:.2f}"

    lines = [
        "| model | rank | controller | mean [N s] | forward [N s] | backward [N s] | min [N s] (at) "
        "| max [N s] (at) | best in cells | cells done |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for entry in entries:
        low = f"{number(entry.get('min_Ns'))} ({entry['min_at']})" if "min_at" in entry else "-"
        high = f"{number(entry.get('max_Ns'))} ({entry['max_at']})" if "max_at" in entry else "-"
        lines.append(
            f"| {entry['model']} | {entry['rank']} | {entry['label']} | {number(entry['mean_Ns'])} "
            f"| {number(entry['forward_Ns'])} | {number(entry['backward_Ns'])} | {low} | {high} "
            f"| {entry['best_cells']} | {entry['cells']} |"
        )
    return "\n".join(lines) + "\n"
