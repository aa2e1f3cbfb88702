"""Largest allowable push: coarse scan of impulses, then bisection.

For one (model, controller, push) the answer is the largest impulse I such
that every scanned push up to I was recovered. The search is a fixed
sequence of pushes: the coarse scan runs impulses ``step, 2 step, ...`` (up
to ``maximum``) until the first fall F; bisection between the last recovered
impulse F - step and F then narrows the edge to ``tolerance``. Pushes between
scan points are assumed to fall if a smaller one falls (monotonic outcome);
the coarse scan guards against the worst of it.

Pushes run in parallel processes (one per core) and show a tqdm progress bar.
Idle processes run pushes the sequence may need next (scan points ahead, both
halves of the bracket); the result, the run count and the checks come from
the sequence's own pushes only, so they are the same for any number of
processes and any timing.
"""

from __future__ import annotations

import csv
import json
import math
import numbers
import os
import time
from collections.abc import Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass, field
from itertools import islice
from pathlib import Path

import numpy as np
from tqdm import tqdm

from tulip_qp.controllers import CONTROLLERS, make_controller
from tulip_qp.model import load_robot
from tulip_qp.posture import equilibrium_posture
from tulip_qp.push import DEFAULT_SIGMA, PUSH_MODELS, GaussianPush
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

    ``push_frame`` is the push point (:mod:`tulip_qp.push`): a frame of the URDF (default its ``push``
    frame), ``"trunk_com"``, or a height above the hip in m on the trunk. ``controller_options``
    go to :func:`tulip_qp.controllers.make_controller` (e.g. ``gains``, ``solver``).
    ``disturbance`` ``"gaussian"`` (eq. 4-3, of width ``sigma``) or ``"rod"`` (the thesis's
    disturbance rod, :mod:`tulip_qp.rod`, of parameters ``rod``): the rod's search runs over its
    theoretical impulse (eq. 8-6, which sets the release distance d_2); what it reports is the
    impulse it delivered, the integral of its contact force, as the thesis's load cell measured.
    """

    model: str
    controller: str
    push_frame: str | float = "push"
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
        """Check every setting here, where it enters: a bad one would otherwise surface in a worker
        process or, for ``step`` and ``maximum``, make the scan endless."""
        for name, value, known in (
            ("controller", self.controller, CONTROLLERS),
            ("push_model", self.push_model, PUSH_MODELS),
            ("disturbance", self.disturbance, DISTURBANCES),
            ("direction", self.direction, (1, -1)),
        ):
            if value not in known:
                raise ValueError(f"{name} must be one of {', '.join(map(str, known))}, got {value!r}")
        # a frame name or a height; whether the robot has that frame, or a trunk at that height, is
        # checked where the robot is loaded
        if isinstance(self.push_frame, bool) or not isinstance(self.push_frame, str | numbers.Real):
            raise ValueError(f"push_frame must be a frame name or a height in m, got {self.push_frame!r}")
        if isinstance(self.push_frame, numbers.Real) and not math.isfinite(self.push_frame):
            raise ValueError(f"push height must be finite (m above the hip), got {self.push_frame}")
        # ``maximum`` is named as the command line's --max-impulse, as in the rod's message below
        for name, label, unit in (
            ("sigma", "sigma", "s"),
            ("step", "step", "N s"),
            ("maximum", "max impulse", "N s"),
            ("tolerance", "tolerance", "N s"),
        ):
            value = getattr(self, name)
            if not (isinstance(value, numbers.Real) and math.isfinite(value) and value > 0.0):
                raise ValueError(f"{label} must be finite and > 0 {unit}, got {value}")
        if self.maximum < self.step:
            raise ValueError(f"max impulse {self.maximum} N s is below the scan step {self.step} N s: nothing to scan")
        if not isinstance(self.config, SimulationConfig):
            raise ValueError(f"config must be a SimulationConfig, got {type(self.config).__name__}")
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
    push_frame: str | float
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
        if hasattr(self.controller, "plan_failures"):  # a planning controller: plans that failed, and all
            checks["plan_failures"] = int(self.controller.plan_failures)
            checks["plans"] = int(self.controller.plan_count)
        # the same counts over recovered runs only: a falling robot's last steps say nothing about a
        # controller's guarantees, a recovered run's do
        checks["recovered_runs"] = int(recovered)
        for name in ("ankle_saturated_steps", "torque_saturated_steps", "slipping_steps", "solver_failed_steps"):
            checks[f"{name}_recovered"] = checks[name] if recovered else 0
        if "plan_failures" in checks:
            checks["plan_failures_recovered"] = checks["plan_failures"] if recovered else 0
        checks["min_normal_force_recovered_N"] = checks["min_normal_force_N"] if recovered else math.inf
        if self.simulator.plant.free_foot:
            lift = float(max(0.0, log.sole_height.max()))
            checks["max_foot_pitch_recovered_rad"] = float(np.abs(log.foot_q[:, 2]).max()) if recovered else 0.0
            checks["max_sole_lift_recovered_m"] = lift if recovered else 0.0
            checks["tipped_recovered_runs"] = int(recovered and lift > TIP_HEIGHT)
        return log.outcome.recovered, log.outcome.reason, checks


class _Search:
    """One job's search, a fixed sequence of pushes (module docstring), and the outcomes known so far.

    The sequence depends only on the job and on the outcomes of its own points, so its points, its
    result and the checks added up over them are the same however many processes evaluate it and
    in whatever order they finish. Points evaluated speculatively (scan points beyond the first
    fall, the halves of a bracket not taken) are kept, since a later step may need them, but count
    towards nothing unless the sequence reaches them.
    """

    def __init__(self, job: SweepJob) -> None:
        self.job = job
        self.outcomes: dict[float, tuple[bool, str, dict]] = {}
        self.running: set[float] = set()
        self.scan_count = math.floor(job.maximum / job.step + 1e-9)

    def _scan_point(self, index: int) -> float:
        """Scan point ``index`` (from 0): (index + 1) step, rounded so that it is one key whatever the
        float error of the product."""
        return round((index + 1) * self.job.step, 10)

    def record(self, impulse: float, ok: bool, reason: str, checks: dict | None = None) -> None:
        """Store the outcome of one push."""
        self.running.discard(impulse)
        self.outcomes[impulse] = (ok, reason, dict(checks or {}))

    def _walk(self) -> tuple[list[float], tuple[float, float, str] | None, Iterator[float]]:
        """Follow the sequence through the known outcomes.

        Returns the points of the sequence known so far, the final bracket ``(low, high, reason)``
        once the sequence has ended (None before), and the unknown points in the order in which
        they are likely to be needed: the sequence's next point first.
        """
        path: list[float] = []
        low = 0.0
        for index in range(self.scan_count):
            impulse = self._scan_point(index)
            if impulse not in self.outcomes:
                return path, None, self._scan_candidates(index)
            path.append(impulse)
            ok, reason, _ = self.outcomes[impulse]
            if not ok:
                return self._bisect(path, low, impulse, reason)
            low = impulse
        return path, (low, math.inf, ""), iter(())

    def _bisect(
        self, path: list[float], low: float, high: float, reason: str
    ) -> tuple[list[float], tuple[float, float, str] | None, Iterator[float]]:
        """Bisection of the bracket (low, high) to the tolerance: the second part of :meth:`_walk`."""
        while high - low > self.job.tolerance:
            middle = 0.5 * (low + high)
            if not low < middle < high:  # the floats' resolution, below any sensible tolerance
                break
            if middle not in self.outcomes:
                return path, None, self._bisection_candidates(low, high)
            path.append(middle)
            ok, middle_reason, _ = self.outcomes[middle]
            if ok:
                low = middle
            else:
                high, reason = middle, middle_reason
        return path, (low, high, reason), iter(())

    def _scan_candidates(self, index: int) -> Iterator[float]:
        """Unknown scan points from ``index`` on; beyond a known fall, that fall's bracket instead."""
        for later in range(index, self.scan_count):
            impulse = self._scan_point(later)
            if impulse not in self.outcomes:
                yield impulse
            elif not self.outcomes[impulse][0]:
                # needed if every scan point below it recovers
                yield from self._bisection_candidates(self._scan_point(later - 1) if later else 0.0, impulse)
                return

    def _bisection_candidates(self, low: float, high: float) -> Iterator[float]:
        """Unknown midpoints of the bisection tree of (low, high), level by level: each level is half
        as likely to be needed as the one above; known midpoints are passed through to the half they
        select."""
        level = [(low, high)]
        while level:
            below = []
            for lo, hi in level:
                while hi - lo > self.job.tolerance and lo < 0.5 * (lo + hi) < hi:
                    middle = 0.5 * (lo + hi)
                    if middle not in self.outcomes:
                        yield middle
                        below += [(lo, middle), (middle, hi)]
                        break
                    if self.outcomes[middle][0]:
                        lo = middle
                    else:
                        hi = middle
            level = below

    @property
    def done(self) -> bool:
        """The sequence has ended."""
        return self._walk()[1] is not None

    def next_points(self, count: int) -> list[float]:
        """Up to ``count`` unknown impulses that are not running, most likely needed first."""
        return list(islice((impulse for impulse in self._walk()[2] if impulse not in self.running), count))

    def result(self) -> SweepResult:
        """The result of the ended sequence, its checks added up over its own points only."""
        job = self.job
        path, bracket, _ = self._walk()
        if bracket is None:
            raise RuntimeError("the search has not ended")
        low, high, reason = bracket
        checks: dict = {}
        delivered = {0.0: 0.0}
        for impulse in path:
            point_checks = dict(self.outcomes[impulse][2])
            delivered[impulse] = point_checks.pop("delivered_impulse_Ns", impulse)
            for key, value in point_checks.items():
                if key.startswith("min_"):
                    checks[key] = min(checks.get(key, math.inf), value)
                elif key.startswith("max_"):
                    checks[key] = max(checks.get(key, 0.0), value)
                else:
                    checks[key] = checks.get(key, 0) + value
        return SweepResult(
            model=job.model,
            controller=job.controller,
            push_frame=job.push_frame,
            push_model=job.push_model,
            sigma_s=job.sigma,
            direction=job.direction,
            max_impulse_Ns=round(delivered[low], 4),
            first_fall_Ns=round(delivered[high], 4) if math.isfinite(high) else math.inf,
            runs=len(path),
            fall_reason=reason,
            thesis_Ns=THESIS_TABLE_7_3.get(job.controller) if job.model == "dipm" else None,
            contact=job.config.contact,
            engine=job.config.engine,
            options={key: str(value) for key, value in job.controller_options},
            checks={key: _significant(value) for key, value in checks.items()},
            disturbance=job.disturbance,
            rod_distance_m=(
                round(distance_for_impulse(low, job.rod), 4) if job.disturbance == "rod" and low > 0 else None
            ),
            actuator=job.config.actuator,
            sensing=job.config.sensing,
        )


def _significant(value: int | float) -> int | float:
    """``value`` with floats rounded to 9 significant digits.

    The same push simulated in two fresh processes can differ in the last bits: with ProxQP one
    process in six gave a minimum F_z 4e-13 N off the others' 164.3 N (DAQP: none in six). Rounded,
    the JSON is the same from run to run.
    """
    return float(f"{value:.9g}") if isinstance(value, float) else value


def largest_impulse(job: SweepJob, timeout: float | None = None) -> SweepResult:
    """Search one job in this process, one push at a time (see module docstring).

    Parameters
    ----------
    job
        The search.
    timeout
        Wall-clock limit (s) of the whole search, checked after each push (a push in progress is
        not interrupted); None for no limit.

    Raises
    ------
    TimeoutError
        If the search is still running after ``timeout`` s; the message gives the pushes done.
    ValueError
        If ``timeout`` is not a number > 0.
    """
    if timeout is not None and not (isinstance(timeout, numbers.Real) and timeout > 0.0):
        raise ValueError(f"timeout must be > 0 s or None, got {timeout}")
    start = time.monotonic()
    evaluate = _Evaluator(job)
    search = _Search(job)
    while points := search.next_points(1):
        search.record(points[0], *evaluate(points[0]))
        if timeout is not None and time.monotonic() - start > timeout:
            raise TimeoutError(f"search not done after {timeout:g} s ({len(search.outcomes)} pushes)")
    return search.result()


_EVALUATORS: dict[SweepJob, _Evaluator] = {}


def _run_push(job: SweepJob, impulse: float) -> tuple[bool, str, dict]:
    """Worker-process task; each process builds a job's robot, controller and posture once."""
    if job not in _EVALUATORS:
        _EVALUATORS[job] = _Evaluator(job)
    return _EVALUATORS[job](impulse)


def run_sweep(jobs: list[SweepJob], workers: int | None = None, show_progress: bool = True) -> list[SweepResult]:
    """Run all jobs' pushes in parallel processes (default: one per core), with a progress bar over pushes.

    Every free process gets a push: first each unfinished job's next point, then the points each
    job is next most likely to need (scan points ahead, the halves of its bracket), round robin
    over the jobs. The results are those of :func:`largest_impulse` whatever ``workers`` and the
    timing (see :class:`_Search`): speculation only saves time.

    Raises
    ------
    ValueError
        If ``workers`` is not a positive integer.
    """
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers must be a positive integer, got {workers}")
    workers = workers or os.cpu_count() or 1
    if workers == 1:
        with tqdm(total=len(jobs), desc="largest push", unit="job", disable=not show_progress) as bar:
            results = []
            for job in jobs:
                results.append(largest_impulse(job))
                bar.update(1)
        return results
    searches = [_Search(job) for job in jobs]
    with (
        ProcessPoolExecutor(max_workers=workers) as pool,
        tqdm(desc="largest push", unit="push", disable=not show_progress) as bar,
    ):
        running: dict = {}
        while active := [search for search in searches if not search.done]:
            free = workers - len(running)
            wanted = [search.next_points(free) for search in active]
            ranked = [
                (rank, search, points[rank])
                for search, points in zip(active, wanted, strict=True)
                for rank in range(len(points))
            ]
            for _, search, impulse in sorted(ranked, key=lambda item: item[0])[:free]:
                search.running.add(impulse)
                running[pool.submit(_run_push, search.job, impulse)] = (search, impulse)
            finished, _ = wait(list(running), return_when=FIRST_COMPLETED)
            for future in finished:
                search, impulse = running.pop(future)
                bar.update(1)
                search.record(impulse, *future.result())
        for future in running:  # speculative pushes no search needs any more
            future.cancel()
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
    """Write results as a JSON list, one object per (model, controller, push); creates the folder."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps([asdict(result) for result in results], indent=2, default=str))


def write_csv(results: list[SweepResult], path: str | Path) -> None:
    """Write results as CSV with the same fields as the JSON; creates the folder."""
    rows = [asdict(result) for result in results]
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]) if rows else ["model"])
        writer.writeheader()
        for row in rows:
            row["options"] = json.dumps(row["options"])
            writer.writerow(row)
