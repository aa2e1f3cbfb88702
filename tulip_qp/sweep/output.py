"""Results as a plain-text table, JSON and CSV."""

from __future__ import annotations

import csv
import json
import math
from dataclasses import asdict
from pathlib import Path

from tulip_qp.explain.active_constraints import describe
from tulip_qp.sweep.result import SweepResult


def format_table(results: list[SweepResult]) -> str:
    """Plain-text table of results with the thesis's numbers where they exist.

    ``CoP sat.`` counts the control steps (over all runs of the search) where the simulator had to
    saturate the ankle to keep the RNEA CoP in the foot; ``fallbacks`` the failed QP solves.
    """
    header = (
        f"{'model':<8} {'controller':<15} {'contact':<7} {'engine':<9} {'push':<10} {'push model':<15}"
        f" {'max impulse':>12} {'thesis':>7} {'CoP sat.':>9} {'fallbacks':>9} {'runs':>4}  {'limited by':<36}"
        f" first fall"
    )
    lines = [header]
    for result in results:
        thesis = f"{result.thesis_Ns:.2f}" if result.thesis_Ns is not None else "-"
        checks = result.checks
        lines.append(
            f"{result.model:<8} {result.controller:<15} {result.contact:<7} {result.engine:<9} "
            f"{result.push_frame:<10} {result.push_model:<15} "
            f"{_limit_text(result):>12} {thesis:>7} {checks.get('ankle_saturated_steps', 0):>9} "
            f"{checks.get('solver_failed_steps', 0):>9} {result.runs:>4}  {_limited_text(result):<36} "
            f"{result.fall_reason}"
            + ("" if result.monotonic else " (not monotonic: a smaller push fell, this is the edge below it)")
        )
    return "\n".join(lines)


def _limited_text(result: SweepResult) -> str:
    """The first constraint that bound the limit and how many more there are (all in the JSON)."""
    entries = result.limited_by
    more = f" +{len(entries) - 1}" if len(entries) > 1 else ""
    return describe(entries, most=1) + more


def _limit_text(result: SweepResult) -> str:
    """The limit as the table shows it: ``>= max`` for a search that never fell, ``< first fall`` for
    one that fell at every push."""
    if not math.isfinite(result.first_fall_Ns):
        return f">={result.max_impulse_Ns:.2f} Ns"
    if result.max_impulse_Ns <= 0.0:
        return f"<{result.first_fall_Ns:.2f} Ns"
    return f"{result.max_impulse_Ns:.2f} Ns"


def write_json(results: list[SweepResult], path: str | Path) -> None:
    """Write results as a JSON list, one object per (model, controller, push); creates the folder.
    ``path`` ``"-"`` writes to standard output."""
    text = json.dumps([asdict(result) for result in results], indent=2, default=str)
    if str(path) == "-":
        print(text)
        return
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(text)


def write_csv(results: list[SweepResult], path: str | Path) -> None:
    """Write results as CSV with the same fields as the JSON; creates the folder."""
    rows = [asdict(result) for result in results]
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]) if rows else ["model"])
        writer.writeheader()
        for row in rows:
            row["options"] = json.dumps(row["options"])
            row["limited_by"] = json.dumps(row["limited_by"])
            writer.writerow(row)
