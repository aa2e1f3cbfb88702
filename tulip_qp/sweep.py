"""Largest allowable push: coarse scan of impulses, then bisection.

For one (model, controller, push) the answer is the largest impulse I such
that every scanned push up to I was recovered: the coarse scan runs impulses
``step, 2 step, ...`` until the first fall F; bisection (k-section when
several cores are free) between the last recovered impulse F - step and F
then narrows the edge to ``tolerance``. Pushes between scan points are
assumed to fall if a smaller one falls (monotonic outcome); the coarse scan
guards against the worst of it.

Pushes run in parallel processes (one per core) and show a tqdm progress bar.
"""

from __future__ import annotations

import csv
import json
import math
import os
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from tulip_qp.controllers import make_controller
from tulip_qp.model import load_robot
from tulip_qp.posture import equilibrium_posture
from tulip_qp.push import DEFAULT_SIGMA, GaussianPush
from tulip_qp.rod import DisturbanceRod, RodParameters, distance_for_impulse, theoretical_impulse
from tulip_qp.simulation import SimulationConfig, Simulator

#: Thesis results for comparison (N s): Table 7-3 (DIPM simulation) and Table 5-5 (simple models).
THESIS_TABLE_7_3 = {"vmc-ankle": 7.82, "vmc-hip-ankle": 9.12}
#: A free foot "tipped" when a sole edge rose this far above the ground (m): far above the rigid
#: contact's round-off, below a visible lift.
TIP_HEIGHT = 1e-4
DISTURBANCES = ("gaussian", "rod")
#: The rod is released at most this fraction of its cable length before the impact position.
ROD_REACH = 0.9


@dataclass(frozen=True)
class SweepJob:
    """One largest-push search: model, controller and push settings.

    ``push_frame`` None means the URDF's ``push`` frame. ``controller_options``
    go to :func:`tulip_qp.controllers.make_controller` (e.g. ``gains``, ``solver``).
    ``disturbance`` ``"gaussian"`` (eq. 4-3, of width ``sigma``) or ``"rod"`` (the thesis's
    disturbance rod, :mod:`tulip_qp.rod`, of parameters ``rod``): the rod's search runs over its
    theoretical impulse (eq. 8-6, which sets the release distance d_2); what it reports is the
    impulse it delivered, the integral of its contact force, as the thesis's load cell measured.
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
    disturbance: str = "gaussian"
    rod: RodParameters = field(default_factory=RodParameters)

    def __post_init__(self) -> None:
        if self.disturbance not in DISTURBANCES:
            raise ValueError(f"disturbance must be one of {', '.join(DISTURBANCES)}, got '{self.disturbance}'")
        if self.disturbance == "rod":
            reach = theoretical_impulse(ROD_REACH * self.rod.cable_length, self.rod)
            if not self.maximum <= reach:
                raise ValueError(
                    f"max impulse {self.maximum} N s is beyond what the rod's {self.rod.cable_length} m cables "
                    f"reach (d_2 <= {ROD_REACH} l: {reach:.2f} N s)"
                )


@dataclass
class SweepResult:
    """Largest recovered impulse of one job, with the runs it took.

    ``checks`` adds up, over every control step of every run of the search, what the simulator
    measured independently of the controller (:class:`tulip_qp.simulation.RunLog` flags): steps
    where it had to saturate the ankle to keep the RNEA CoP in the foot, steps where commanded
    torques exceeded the URDF effort, slipping and lift-off steps, steps where a QP solve failed
    and fell back, the smallest F_z, and the runs that ended with a joint out of its range; the
    same counts over the recovered runs only (``*_recovered``); with a free foot also the largest
    foot pitch and heel/toe lift in recovered runs, and the recovered runs in which an edge lifted
    more than :data:`TIP_HEIGHT` (the foot tipped).
    """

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
    contact: str = "fixed"
    engine: str = "pinocchio"
    options: dict = field(default_factory=dict)
    checks: dict = field(default_factory=dict)
    disturbance: str = "gaussian"
    rod_distance_m: float | None = None
    actuator: str = "ideal"
    sensing: str = "ideal"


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

    def __call__(self, impulse: float) -> tuple[bool, str, dict]:
        job = self.job
        if job.disturbance == "rod":
            push = DisturbanceRod(distance_for_impulse(impulse, job.rod), job.rod, frame=job.push_frame)
        else:
            push = GaussianPush.from_impulse(
                impulse, sigma=job.sigma, direction=job.direction, frame=job.push_frame, model=job.push_model
            )
        log = self.simulator.run(self.controller, push, self.q0)
        checks = {
            "delivered_impulse_Ns": float(push.impulse),
            "ankle_saturated_steps": int(log.ankle_saturated.sum()),
            "torque_saturated_steps": int(log.torque_saturated.sum()),
            "slipping_steps": int(log.slipping.sum()),
            "lift_off_steps": int(log.lift_off.sum()),
            "solver_failed_steps": int(log.solver_failed.sum()),
            "steps": int(len(log.t)),
            "min_normal_force_N": float(log.wrench[:, 1].min()),
            "joint_range_exits": int("left its range" in log.outcome.reason),
        }
        recovered = log.outcome.recovered
        # the same counts over recovered runs only: a falling robot's last steps say nothing about a
        # controller's guarantees, a recovered run's do
        checks["recovered_runs"] = int(recovered)
        for name in ("ankle_saturated_steps", "torque_saturated_steps", "slipping_steps", "solver_failed_steps"):
            checks[f"{name}_recovered"] = checks[name] if recovered else 0
        checks["min_normal_force_recovered_N"] = checks["min_normal_force_N"] if recovered else math.inf
        if self.simulator.plant.free_foot:
            lift = float(max(0.0, log.sole_height.max()))
            checks["max_foot_pitch_recovered_rad"] = float(np.abs(log.foot_q[:, 2]).max()) if recovered else 0.0
            checks["max_sole_lift_recovered_m"] = lift if recovered else 0.0
            checks["tipped_recovered_runs"] = int(recovered and lift > TIP_HEIGHT)
        return log.outcome.recovered, log.outcome.reason, checks


class _Search:
    """State of one job's search: the coarse scan, then k-section of the bracket (see module docstring)."""

    def __init__(self, job: SweepJob) -> None:
        self.job = job
        self.results: dict[float, tuple[bool, str]] = {}
        self.pending: set[float] = set()
        self.next_scan = 1
        self.low, self.high, self.reason = 0.0, math.inf, ""
        self.scanning = True
        self.round: list[float] = []
        self.checks: dict = {}
        self.delivered: dict[float, float] = {0.0: 0.0}

    @property
    def done(self) -> bool:
        if self.scanning:
            return False
        return not self.pending and (not math.isfinite(self.high) or self.high - self.low <= self.job.tolerance)

    def record(self, impulse: float, ok: bool, reason: str, checks: dict | None = None) -> None:
        self.pending.discard(impulse)
        self.results[impulse] = (ok, reason)
        checks = dict(checks or {})
        self.delivered[impulse] = checks.pop("delivered_impulse_Ns", impulse)
        for key, value in checks.items():
            if key.startswith("min_"):
                self.checks[key] = min(self.checks.get(key, math.inf), value)
            elif key.startswith("max_"):
                self.checks[key] = max(self.checks.get(key, 0.0), value)
            else:
                self.checks[key] = self.checks.get(key, 0) + value
        if self.scanning:
            self._close_scan()
        elif not self.pending:
            self._narrow()

    def _close_scan(self) -> None:
        """The scan ends at the first fall once every smaller scan point is known, or at the maximum."""
        job = self.job
        index = 1
        while True:
            impulse = round(index * job.step, 10)
            if impulse > job.maximum + 1e-9:
                self.low, self.scanning = (index - 1) * job.step, False
                return
            if impulse not in self.results:
                return
            ok, reason = self.results[impulse]
            if not ok:
                self.low, self.high, self.reason, self.scanning = (index - 1) * job.step, impulse, reason, False
                self.pending.clear()  # later scan points still running are ignored
                return
            index += 1

    def _narrow(self) -> None:
        for impulse in sorted(self.round):
            ok, reason = self.results[impulse]
            if ok:
                self.low = max(self.low, impulse)
            else:
                self.high, self.reason = impulse, reason
                break
        self.round = []

    def next_points(self, count: int) -> list[float]:
        """Up to ``count`` impulses to run now."""
        job = self.job
        if self.scanning:
            points = []
            while len(points) < count and self.next_scan * job.step <= job.maximum + 1e-9:
                points.append(round(self.next_scan * job.step, 10))
                self.next_scan += 1
        elif self.pending or self.done:
            return []
        else:
            width = self.high - self.low
            points = [self.low + width * (k + 1) / (count + 1) for k in range(count)]
            self.round = list(points)
        self.pending.update(points)
        return points

    def result(self) -> SweepResult:
        job = self.job
        return SweepResult(
            model=job.model,
            controller=job.controller,
            push_frame=job.push_frame,
            push_model=job.push_model,
            sigma_s=job.sigma,
            direction=job.direction,
            max_impulse_Ns=round(self.delivered.get(self.low, self.low), 4),
            first_fall_Ns=round(self.delivered.get(self.high, self.high), 4) if math.isfinite(self.high) else math.inf,
            runs=len(self.results),
            fall_reason=self.reason,
            thesis_Ns=THESIS_TABLE_7_3.get(job.controller) if job.model == "dipm" else None,
            contact=job.config.contact,
            engine=job.config.engine,
            options={key: str(value) for key, value in job.controller_options},
            checks=dict(self.checks),
            disturbance=job.disturbance,
            rod_distance_m=(
                round(distance_for_impulse(self.low, job.rod), 4) if job.disturbance == "rod" and self.low > 0 else None
            ),
            actuator=job.config.actuator,
            sensing=job.config.sensing,
        )


def largest_impulse(job: SweepJob) -> SweepResult:
    """Search one job in this process, one push at a time (see module docstring)."""
    evaluate = _Evaluator(job)
    search = _Search(job)
    while not search.done:
        for impulse in search.next_points(1):
            search.record(impulse, *evaluate(impulse))
    return search.result()


_EVALUATORS: dict[SweepJob, _Evaluator] = {}


def _run_push(job: SweepJob, impulse: float) -> tuple[bool, str, dict]:
    """Worker-process task; each process builds a job's robot, controller and posture once."""
    if job not in _EVALUATORS:
        _EVALUATORS[job] = _Evaluator(job)
    return _EVALUATORS[job](impulse)


def run_sweep(jobs: list[SweepJob], workers: int | None = None, show_progress: bool = True) -> list[SweepResult]:
    """Run all jobs' pushes in parallel processes (default: one per core), with a progress bar over pushes.

    With fewer jobs than workers, several pushes of one job run at once: the coarse scan runs ahead
    and the bracket is split into ``workers // len(jobs)`` points per round (k-section instead of
    bisection), a fixed number so that the result does not depend on timing.
    """
    workers = workers or os.cpu_count() or 1
    searches = [_Search(job) for job in jobs]
    if workers == 1:
        with tqdm(total=len(jobs), desc="largest push", unit="job", disable=not show_progress) as bar:
            results = []
            for job in jobs:
                results.append(largest_impulse(job))
                bar.update(1)
        return results
    share = max(1, workers // len(jobs))
    with (
        ProcessPoolExecutor(max_workers=workers) as pool,
        tqdm(desc="largest push", unit="push", disable=not show_progress) as bar,
    ):
        running: dict = {}
        while True:
            active = [search for search in searches if not search.done]
            if not active and not running:
                break
            for search in active:
                # a fixed number of points in flight per job keeps each job's bracket deterministic
                for impulse in search.next_points(max(0, share - len(search.pending))):
                    running[pool.submit(_run_push, search.job, impulse)] = (search, impulse)
            if not running:
                continue
            finished, _ = wait(list(running), return_when=FIRST_COMPLETED)
            for future in finished:
                search, impulse = running.pop(future)
                bar.update(1)
                if impulse in search.pending:
                    search.record(impulse, *future.result())
    return [search.result() for search in searches]


def format_table(results: list[SweepResult]) -> str:
    """Plain-text table of results with the thesis's numbers where they exist.

    ``CoP sat.`` counts the control steps (over all runs of the search) where the simulator had to
    saturate the ankle to keep the RNEA CoP in the foot; ``fallbacks`` the failed QP solves.
    """
    header = (
        f"{'model':<8} {'controller':<15} {'contact':<7} {'engine':<9} {'push':<10} {'push model':<15}"
        f" {'max impulse':>12} {'thesis':>7} {'CoP sat.':>9} {'fallbacks':>9}  first fall"
    )
    lines = [header]
    for result in results:
        thesis = f"{result.thesis_Ns:.2f}" if result.thesis_Ns is not None else "-"
        checks = result.checks
        lines.append(
            f"{result.model:<8} {result.controller:<15} {result.contact:<7} {result.engine:<9} "
            f"{result.push_frame:<10} {result.push_model:<15} "
            f"{result.max_impulse_Ns:>9.2f} Ns {thesis:>7} {checks.get('ankle_saturated_steps', 0):>9} "
            f"{checks.get('solver_failed_steps', 0):>9}  {result.fall_reason}"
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
