"""Largest allowable push: coarse scan of impulses, then bisection.

For one (model, controller, push) the answer is the largest impulse I such
that every scanned push up to I was recovered: the coarse scan runs impulses
``step, 2 step, ...`` until the first fall F; bisection between the last
recovered impulse F - step and F then narrows the edge to ``tolerance``.
Pushes between scan points are assumed to fall if a smaller one falls
(monotonic outcome); the coarse scan guards against the worst of it.

Jobs run in parallel processes (one per core) and show a tqdm progress bar.
"""

from __future__ import annotations

import csv
import json
import math
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path

from tqdm import tqdm

from tulip_qp.controllers import make_controller
from tulip_qp.model import load_robot
from tulip_qp.posture import equilibrium_posture
from tulip_qp.push import DEFAULT_SIGMA, GaussianPush
from tulip_qp.simulation import SimulationConfig, Simulator

#: Thesis results for comparison (N s): Table 7-3 (DIPM simulation) and Table 5-5 (simple models).
THESIS_TABLE_7_3 = {"vmc-ankle": 7.82, "vmc-hip-ankle": 9.12}


@dataclass(frozen=True)
class SweepJob:
    """One largest-push search: model, controller and push settings.

    ``push_frame`` None means the URDF's ``push`` frame. ``controller_options``
    go to :func:`tulip_qp.controllers.make_controller` (e.g. ``gains``, ``solver``).
    """

    model: str
    controller: str
    push_frame: str = "push"
    push_model: str = "force"
    sigma: float = DEFAULT_SIGMA
    direction: int = 1
    controller_options: tuple = ()
    step: float = 1.0
    maximum: float = 20.0
    tolerance: float = 0.01
    config: SimulationConfig = field(default_factory=SimulationConfig)


@dataclass
class SweepResult:
    """Largest recovered impulse of one job, with the runs it took."""

    model: str
    controller: str
    push_frame: str
    push_model: str
    sigma_s: float
    direction: int
    max_impulse_Ns: float
    first_fall_Ns: float
    runs: int
    fall_reason: str
    thesis_Ns: float | None = None
    options: dict = field(default_factory=dict)


class _Evaluator:
    """Runs pushes of one job in one process (robot, controller and posture built once)."""

    def __init__(self, job: SweepJob) -> None:
        self.job = job
        self.robot = load_robot(job.model)
        self.controller = make_controller(job.controller, self.robot, **dict(job.controller_options))
        self.simulator = Simulator(self.robot, job.config)
        self.q0 = equilibrium_posture(
            self.robot, self.controller, getattr(self.controller, "icp_desired", None), self.simulator.stop_torque
        )

    def __call__(self, impulse: float) -> tuple[bool, str]:
        job = self.job
        push = GaussianPush.from_impulse(
            impulse, sigma=job.sigma, direction=job.direction, frame=job.push_frame, model=job.push_model
        )
        log = self.simulator.run(self.controller, push, self.q0)
        return log.outcome.recovered, log.outcome.reason


def largest_impulse(job: SweepJob, progress: tqdm | None = None) -> SweepResult:
    """Search one job sequentially (see module docstring)."""
    evaluate = _Evaluator(job)
    runs = 0
    last_good, first_bad, reason = 0.0, math.inf, ""
    impulse = job.step
    while impulse <= job.maximum + 1e-9:
        ok, why = evaluate(impulse)
        runs += 1
        if progress is not None:
            progress.update(1)
        if not ok:
            first_bad, reason = impulse, why
            break
        last_good = impulse
        impulse += job.step
    if math.isfinite(first_bad):
        low, high = last_good, first_bad
        while high - low > job.tolerance:
            middle = 0.5 * (low + high)
            ok, why = evaluate(middle)
            runs += 1
            if progress is not None:
                progress.update(1)
            if ok:
                low = middle
            else:
                high, reason = middle, why
        last_good, first_bad = low, high
    thesis = THESIS_TABLE_7_3.get(job.controller) if job.model == "dipm" else None
    return SweepResult(
        model=job.model,
        controller=job.controller,
        push_frame=job.push_frame,
        push_model=job.push_model,
        sigma_s=job.sigma,
        direction=job.direction,
        max_impulse_Ns=round(last_good, 4),
        first_fall_Ns=round(first_bad, 4) if math.isfinite(first_bad) else math.inf,
        runs=runs,
        fall_reason=reason,
        thesis_Ns=thesis,
        options=dict(job.controller_options),
    )


def _run_job(job: SweepJob) -> SweepResult:
    return largest_impulse(job)


def run_sweep(jobs: list[SweepJob], workers: int | None = None, show_progress: bool = True) -> list[SweepResult]:
    """Run jobs in parallel processes (default: one per core) with a progress bar over jobs."""
    workers = workers or os.cpu_count() or 1
    if workers == 1 or len(jobs) == 1:
        results = []
        with tqdm(total=len(jobs), desc="largest push", unit="job", disable=not show_progress) as bar:
            for job in jobs:
                results.append(largest_impulse(job))
                bar.update(1)
        return results
    with ProcessPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
        futures = [pool.submit(_run_job, job) for job in jobs]
        results = []
        with tqdm(total=len(jobs), desc="largest push", unit="job", disable=not show_progress) as bar:
            for future in futures:
                results.append(future.result())
                bar.update(1)
    return results


def format_table(results: list[SweepResult]) -> str:
    """Plain-text table of results with the thesis's numbers where they exist."""
    lines = [
        f"{'model':<8} {'controller':<15} {'push':<10} {'push model':<15} {'max impulse':>12} {'thesis':>8}"
        "  first fall",
    ]
    for result in results:
        thesis = f"{result.thesis_Ns:.2f}" if result.thesis_Ns is not None else "-"
        lines.append(
            f"{result.model:<8} {result.controller:<15} {result.push_frame:<10} {result.push_model:<15} "
            f"{result.max_impulse_Ns:>9.2f} Ns {thesis:>8}  {result.fall_reason}"
        )
    return "\n".join(lines)


def write_json(results: list[SweepResult], path: str | Path) -> None:
    """Write results as a JSON list, one object per (model, controller, push)."""
    Path(path).write_text(json.dumps([asdict(result) for result in results], indent=2, default=str))


def write_csv(results: list[SweepResult], path: str | Path) -> None:
    """Write results as CSV with the same fields as the JSON."""
    rows = [asdict(result) for result in results]
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]) if rows else ["model"])
        writer.writeheader()
        for row in rows:
            row["options"] = json.dumps(row["options"])
            writer.writerow(row)
