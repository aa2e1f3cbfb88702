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
"""

from __future__ import annotations

import csv
import json
import math
import numbers
import os
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
from tqdm import tqdm

from tulip_qp.active_constraints import describe, intervals, limited_by
from tulip_qp.controllers import CONTROLLERS, make_controller
from tulip_qp.hardware.rod import DisturbanceRod, RodParameters, distance_for_impulse, theoretical_impulse
from tulip_qp.limit_cache import StoredSearch, linear_estimate, store_bracket, stored_bracket
from tulip_qp.model import load_robot
from tulip_qp.posture import equilibrium_posture
from tulip_qp.push import DEFAULT_SIGMA, MAX_IMPULSE, MAX_SIGMA, PUSH_MODELS, GaussianPush, PushApplicator
from tulip_qp.search import BracketSearch
from tulip_qp.simulation import SimulationConfig, Simulator
from tulip_qp.thesis import THESIS_TABLE_7_3
from tulip_qp.validation import check_choice, check_integer, check_number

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
    disturbance rod, :mod:`tulip_qp.hardware.rod`, of parameters ``rod``): the rod's search runs over its
    theoretical impulse (eq. 8-6, which sets the release distance d_2); what it reports is the
    impulse it delivered, the integral of its contact force, as the thesis's load cell measured.
    The search (:mod:`tulip_qp.search`): ``step`` (N s) is the width of the start bracket when it
    starts from the estimate, ``maximum`` the largest impulse it tries, ``tolerance`` the width of
    the final bracket.
    """

    model: str
    controller: str
    push_frame: str | float = "push"
    push_model: str = "force"
    sigma: float = DEFAULT_SIGMA
    direction: int = 1
    controller_options: tuple = ()
    step: float = 0.16
    maximum: float = 20.0
    tolerance: float = 0.01
    config: SimulationConfig = field(default_factory=SimulationConfig)
    disturbance: str = "gaussian"
    rod: RodParameters = field(default_factory=RodParameters)

    def __post_init__(self) -> None:
        """Check every setting here, where it enters: a bad one would otherwise surface in a worker
        process or, for ``step`` and ``maximum``, make the search endless."""
        for name, known in (
            ("controller", CONTROLLERS),
            ("push_model", PUSH_MODELS),
            ("disturbance", DISTURBANCES),
            ("direction", (1, -1)),
        ):
            check_choice("sweep", name, getattr(self, name), known)
        # a frame name or a height; whether the robot has that frame, or a trunk at that height, is
        # checked where the robot is loaded
        if isinstance(self.push_frame, bool) or not isinstance(self.push_frame, str | numbers.Real):
            raise ValueError(f"push_frame must be a frame name or a height in m, got {self.push_frame!r}")
        if isinstance(self.push_frame, numbers.Real):
            check_number("sweep", "push height", self.push_frame, why="m above the hip")
        # ``maximum`` is named as the command line's --max-impulse, as in the rod's message below
        check_number(
            "sweep", "sigma", self.sigma, 0, MAX_SIGMA, strict_minimum=True, unit="s", why="a push, not a lean"
        )
        check_number("sweep", "step", self.step, 0, strict_minimum=True, unit="N s")
        check_number("sweep", "max impulse", self.maximum, 0, MAX_IMPULSE, strict_minimum=True, unit="N s")
        check_number("sweep", "tolerance", self.tolerance, 0, strict_minimum=True, unit="N s")
        if self.step < self.tolerance:
            raise ValueError(
                f"step {self.step} N s is below the tolerance {self.tolerance} N s: the start bracket must be wider"
            )
        if self.maximum < self.step:
            raise ValueError(f"max impulse {self.maximum} N s is below the step {self.step} N s: nothing to search")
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
    more than :data:`TIP_HEIGHT` (the foot tipped). ``start_from`` says where the search started;
    ``monotonic`` is False if a guard below the edge fell (:mod:`tulip_qp.search`): the outcome is not
    monotonic there, and the edge reported is the one below that fall. ``guards_from`` is
    ``"stored result"`` where the guards' outcomes came with the stored bracket instead of from runs.
    ``caveat`` says when the bracket is open: the search never fell (the limit is at least
    ``max_impulse_Ns``) or fell at every push (the limit is below ``first_fall_Ns``).
    ``limited_by`` names the constraints that bound the limit, from the controller's active sets in the
    first fallen and the last recovered run (:func:`tulip_qp.active_constraints.limited_by`): a list of
    ``{constraint, t_start_s, t_end_s, active_s}``, empty if no push fell.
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
    start_from: str = ""
    monotonic: bool = True
    guards_from: str = "runs"
    caveat: str = ""
    limited_by: list = field(default_factory=list)


class _Evaluator:
    """Runs pushes of one job in one process (robot, controller and posture built once).

    Runs are decisive (they stop once recovered for certain, :class:`tulip_qp.simulation.Simulator`)
    unless ``full_length``.
    """

    def __init__(self, job: SweepJob, full_length: bool = False) -> None:
        self.job = job
        self.decisive = not full_length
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
        log = self.simulator.run(self.controller, push, self.q0, decisive=self.decisive)
        checks = {
            "delivered_impulse_Ns": float(push.impulse),
            "active_intervals": intervals(log.t, log.active, log.meta["constraint_names"]),
            "active_until_s": float(log.t[-1]),
            "ankle_saturated_steps": int(log.ankle_saturated.sum()),
            "torque_saturated_steps": int(log.torque_saturated.sum()),
            "slipping_steps": int(log.slipping.sum()),
            "lift_off_steps": int(log.lift_off.sum()),
            "solver_failed_steps": int(log.solver_failed.sum()),
            "steps": int(len(log.t)),
            "min_normal_force_N": float(log.wrench[:, 1].min()),
            "cop_past_edge_steps": int((log.cop_excess > 1e-9).sum()),
            "max_cop_excess_m": float(log.cop_excess.max()),
            "min_edge_force_N": float(log.edge_force_min.min()),
            "joint_range_exits": int("left its range" in log.outcome.reason),
        }
        recovered = log.outcome.recovered
        if hasattr(self.controller, "plan_failures"):  # a planning controller: plans that failed, and all
            checks["plan_failures"] = int(self.controller.plan_failures)
            checks["plans"] = int(self.controller.plan_count)
            checks["push_detections"] = len(self.controller.detected_at)
        # the same counts over recovered runs only: a falling robot's last steps say nothing about a
        # controller's guarantees, a recovered run's do
        checks["recovered_runs"] = int(recovered)
        for name in (
            "ankle_saturated_steps",
            "torque_saturated_steps",
            "slipping_steps",
            "lift_off_steps",
            "solver_failed_steps",
            "cop_past_edge_steps",
        ):
            checks[f"{name}_recovered"] = checks[name] if recovered else 0
        checks["max_cop_excess_recovered_m"] = checks["max_cop_excess_m"] if recovered else 0.0
        checks["min_edge_force_recovered_N"] = checks["min_edge_force_N"] if recovered else math.inf
        if "plan_failures" in checks:
            checks["plan_failures_recovered"] = checks["plan_failures"] if recovered else 0
        checks["min_normal_force_recovered_N"] = checks["min_normal_force_N"] if recovered else math.inf
        if self.simulator.plant.free_foot:
            checks["edge_at_cone_steps"] = int(edge_at_cone(log.contact_forces, self.job.config.friction).sum())
            checks["edge_at_cone_steps_recovered"] = checks["edge_at_cone_steps"] if recovered else 0
            lift = float(max(0.0, log.sole_height.max()))
            checks["max_foot_pitch_recovered_rad"] = float(np.abs(log.foot_q[:, 2]).max()) if recovered else 0.0
            checks["max_sole_lift_recovered_m"] = lift if recovered else 0.0
            checks["tipped_recovered_runs"] = int(recovered and lift > TIP_HEIGHT)
        return log.outcome.recovered, log.outcome.reason, checks


def edge_at_cone(contact_forces: np.ndarray, mu: float) -> np.ndarray:
    """Steps (rows of ``[f_x_heel, f_z_heel, f_x_toe, f_z_toe]``, N) where a loaded edge's force sits
    on its own friction cone, ``|f_x| >= mu f_z``: the other edge may still hold the foot (the
    slip count is the total force's)."""
    forces = np.asarray(contact_forces, dtype=float).reshape(-1, 2, 2)
    cone = mu * np.maximum(forces[:, :, 1], 0.0) * (1.0 - 1e-9)
    return ((np.abs(forces[:, :, 0]) >= cone) & (forces[:, :, 1] > 0.0)).any(axis=1)


class _Search:
    """One job's search: its :class:`tulip_qp.search.BracketSearch` once its start is known, and its result.

    The points, the result and the checks added up over them depend only on the start and the
    outcomes, so they are the same however many processes evaluate them and in whatever order they
    finish. Points evaluated speculatively (the other end of a bracket, the halves not taken) are
    kept, since a later step may need them, but count towards nothing unless the sequence reaches them.
    """

    def __init__(self, job: SweepJob) -> None:
        self.job = job
        self.bracket: BracketSearch | None = None
        self.start_from = ""

    def begin(self, start: tuple[float, float], start_from: str, stored_guards: dict | None = None) -> None:
        """Start the search from the bracket ``start``; ``start_from`` says where it came from;
        ``stored_guards`` the guards' outcomes stored with it (:class:`tulip_qp.search.BracketSearch`)."""
        self.bracket = BracketSearch(start, self.job.tolerance, self.job.maximum, stored_guards)
        self.start_from = start_from

    def store(self, cache: str | Path) -> None:
        """Store the ended search's bracket and its guards' outcomes (:mod:`tulip_qp.limit_cache`)."""
        low, high, _ = self.final_bracket()
        bracket = self.bracket
        if bracket.guards_stored:
            guards = bracket.stored_guards
        else:
            guards = {g: bracket.outcomes[g][0] for g in bracket.guard_points(low) if g in bracket.outcomes}
        store_bracket(self.job, low, high, cache, guards)

    @property
    def done(self) -> bool:
        return self.bracket is not None and self.bracket.done

    def final_bracket(self) -> tuple[float, float, str]:
        """(low, high, fall reason) of the ended sequence."""
        bracket = None if self.bracket is None else self.bracket.walk()[1]
        if bracket is None:
            raise RuntimeError("the search has not ended")
        return bracket

    @staticmethod
    def _limited_by(activity: dict, low: float, high: float) -> list[dict]:
        """:func:`tulip_qp.active_constraints.limited_by` of the first fall and the last recovered push."""
        if high not in activity:
            return []
        fallen, fallen_until = activity[high]
        if low not in activity:
            return limited_by(fallen, None)
        recovered, recovered_until = activity[low]
        return limited_by(fallen, recovered, min(fallen_until, recovered_until))

    def result(self) -> SweepResult:
        """The result of the ended sequence, its checks added up over its own points only."""
        job = self.job
        low, high, reason = self.final_bracket()
        path = self.bracket.walk()[0]
        checks: dict = {}
        delivered = {0.0: 0.0}
        activity: dict[float, dict] = {}
        for impulse in path:
            point_checks = dict(self.bracket.outcomes[impulse][2])
            delivered[impulse] = point_checks.pop("delivered_impulse_Ns", impulse)
            activity[impulse] = point_checks.pop("active_intervals", {}), point_checks.pop("active_until_s", 0.0)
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
            fall_reason=reason or f"never fell up to the largest impulse tried, {job.maximum:g} N s",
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
            start_from=self.start_from,
            monotonic=not self.bracket.guard_fell,
            guards_from="stored result" if self.bracket.guards_stored else "runs",
            caveat=_caveat(low, high, job.maximum),
            limited_by=self._limited_by(activity, low, high),
        )


def _caveat(low: float, high: float, maximum: float) -> str:
    """What an open bracket means for the limit (:class:`SweepResult`'s ``caveat``)."""
    if not math.isfinite(high):
        return f"no fall up to the largest impulse tried ({maximum:g} N s): the limit is at least that"
    if low <= 0.0:
        return f"fell at every push tried, down to {high:.3g} N s: the limit is below that"
    return ""


def estimated_start(job: SweepJob) -> tuple[float, float]:
    """The start bracket from the linear-pendulum estimate (:func:`tulip_qp.limit_cache.linear_estimate`).

    ``(I, I + step)`` with I the estimate rounded to the tolerance, at least ``step`` and at most
    ``maximum - step``.
    """
    robot = load_robot(job.model)
    controller = make_controller(job.controller, robot, **dict(job.controller_options))
    icp_desired = float(getattr(controller, "icp_desired", robot.foot_middle_x))
    estimate = linear_estimate(robot, icp_desired, job.push_frame)
    low = round(estimate / job.tolerance) * job.tolerance
    low = round(min(max(low, job.step), max(job.maximum - job.step, job.step)), 9)
    return low, round(min(low + job.step, job.maximum), 9) if low < job.maximum else low


def _family(job: SweepJob) -> SweepJob:
    """The job with the simulator's settings at their defaults: jobs that differ only in contact mode,
    engine or the simulation settings share it, and have limits close to one another."""
    return replace(job, config=SimulationConfig())


def _significant(value: int | float) -> int | float:
    """``value`` with floats rounded to 9 significant digits.

    The same push simulated in two fresh processes can differ in the last bits: with ProxQP one
    process in six gave a minimum F_z 4e-13 N off the others' 164.3 N (DAQP: none in six). Rounded,
    the JSON is the same from run to run.
    """
    return float(f"{value:.9g}") if isinstance(value, float) else value


def largest_impulse(
    job: SweepJob,
    timeout: float | None = None,
    cache: str | Path | None = None,
    full_length: bool = False,
) -> SweepResult:
    """Search one job in this process, one push at a time (:mod:`tulip_qp.search`).

    Parameters
    ----------
    job
        The search.
    timeout
        Wall-clock limit (s) of the whole search, checked after each push (a push in progress is
        not interrupted); None for no limit.
    cache
        Folder of stored brackets (:mod:`tulip_qp.limit_cache`) to start from and to store the result
        in; None (default) starts from the linear-pendulum estimate and stores nothing.
    full_length
        Run every push to the end of the settling time instead of stopping a run once it is decided.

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
    evaluate = _Evaluator(job, full_length)
    search = _begin(_Search(job), stored_bracket(job, cache) if cache is not None else None, {})
    while points := search.bracket.next_points(1):
        search.bracket.record(points[0], *evaluate(points[0]))
        if timeout is not None and time.monotonic() - start > timeout:
            raise TimeoutError(f"search not done after {timeout:g} s ({len(search.bracket.outcomes)} pushes)")
    if cache is not None:
        search.store(cache)
    return search.result()


def _begin(search: _Search, stored: StoredSearch | None, finished: dict) -> _Search:
    """Start ``search`` from what is known: its ``stored`` bracket (and guards), else the final bracket
    of a finished search of the same family (:func:`_family`), else the estimate."""
    if stored is not None:
        search.begin((stored.low, stored.high), "stored result", stored.guards)
    elif _family(search.job) in finished:
        low, high, setting = finished[_family(search.job)]
        search.begin((low, high) if math.isfinite(high) else (low, low + search.job.step), setting)
    else:
        search.begin(estimated_start(search.job), "linear-pendulum estimate")
    return search


_EVALUATORS: dict[tuple[SweepJob, bool], _Evaluator] = {}


def _run_push(job: SweepJob, impulse: float, full_length: bool = False) -> tuple[bool, str, dict]:
    """Worker-process task; each process builds a job's robot, controller and posture once."""
    key = (job, full_length)
    if key not in _EVALUATORS:
        _EVALUATORS[key] = _Evaluator(job, full_length)
    return _EVALUATORS[key](impulse)


def check_settings(models, controllers, push_frame, options: Callable[[str], dict]) -> None:
    """Load each of ``models``, find its ``push_frame`` and build each of ``controllers`` with
    ``options(controller)``: a bad model, push frame or controller option fails here, with a clear
    message, not in a worker process once the searches have started."""
    for model in models:
        robot = load_robot(model)
        PushApplicator(robot, GaussianPush(0.0, frame=push_frame))
        for controller in controllers:
            make_controller(controller, robot, **options(controller))


def run_sweep(
    jobs: list[SweepJob],
    workers: int | None = None,
    show_progress: bool = True,
    cache: str | Path | None = None,
    full_length: bool = False,
    on_result: Callable[[int, SweepResult], None] | None = None,
) -> list[SweepResult]:
    """Run all jobs' searches, their pushes in parallel processes (default: one per core).

    Each search starts from its stored bracket in ``cache`` (see :func:`largest_impulse`), else from
    the result of the first listed job of its family (:func:`_family`: the same controller and push
    in another contact mode or engine), waiting for it, else from the estimate. Every free process
    gets a push: first the next point of each search in the order of ``jobs``, then points a
    search may need later (the other end of its bracket, the halves of its bracket), round robin.
    The results are the same whatever ``workers`` and the timing: speculation only saves time.
    ``on_result(index, result)`` is called as each search ends; the progress bar counts runs
    against an estimated total.

    Raises
    ------
    ValueError
        If ``workers`` is not a positive integer.
    """
    if workers is not None:
        check_integer("sweep", "workers", workers, 1)
    workers = workers or os.cpu_count() or 1
    searches = [_Search(job) for job in jobs]
    heads = {}  # family -> index of its first listed job
    for index, job in enumerate(jobs):
        heads.setdefault(_family(job), index)
    finished: dict = {}  # family -> (low, high, setting) of its first listed job, once ended
    # read once: a search stores its own bracket when it ends, which must not change another's start
    stored = [stored_bracket(job, cache) if cache is not None else None for job in jobs]
    reported: set[int] = set()
    pool = ProcessPoolExecutor(max_workers=workers) if workers > 1 else None
    bar = tqdm(total=0, desc="largest push", unit="run", disable=not show_progress)
    running: dict = {}
    try:
        while True:
            for index, search in enumerate(searches):  # start what can start, report what ended
                head = heads[_family(search.job)]
                if search.bracket is None and (index == head or searches[head].done or stored[index]):
                    _begin(search, stored[index], finished)
                if search.done and index not in reported:
                    reported.add(index)
                    if index == head:
                        low, high, _ = search.final_bracket()
                        config = search.job.config
                        setting = f"result on {config.contact} foot in {config.engine}"
                        finished[_family(search.job)] = (low, high, setting)
                    if cache is not None:
                        search.store(cache)
                    if on_result is not None:
                        bar.clear()
                        on_result(index, search.result())
            active = [search for search in searches if search.bracket is not None and not search.done]
            if not active and len(reported) == len(searches):
                break
            waiting = sum(search.bracket is None for search in searches)
            bar.total = bar.n + sum(search.bracket.remaining() for search in active) + 7 * waiting
            bar.refresh()
            for search, impulse in _pick(active, workers - len(running)):
                search.bracket.running.add(impulse)
                if pool is None:
                    outcome = _run_push(search.job, impulse, full_length)
                    search.bracket.record(impulse, *outcome)
                    bar.update(1)
                else:
                    running[pool.submit(_run_push, search.job, impulse, full_length)] = (search, impulse)
            if pool is not None and running:
                done, _ = wait(list(running), return_when=FIRST_COMPLETED)
                for future in done:
                    search, impulse = running.pop(future)
                    bar.update(1)
                    search.bracket.record(impulse, *future.result())
    finally:
        bar.close()
        if pool is not None:
            for future in running:  # speculative pushes no search needs any more
                future.cancel()
            pool.shutdown(wait=True, cancel_futures=True)
    return [search.result() for search in searches]


def _pick(active: list[_Search], free: int) -> list[tuple[_Search, float]]:
    """Up to ``free`` (search, impulse) pairs: every search's own next point in list order, then the
    points they may need later, round robin (a speculative point never runs before a needed one)."""
    if free <= 0:
        return []
    picked: list[tuple[_Search, float]] = []
    for search in active:
        point = search.bracket.needed_now()
        if point is not None:
            picked.append((search, point))
            if len(picked) == free:
                return picked
    taken = {(id(search), point) for search, point in picked}
    wanted = [[p for p in s.bracket.next_points(3) if (id(s), p) not in taken] for s in active]
    for rank in range(3):
        for search, points in zip(active, wanted, strict=True):
            if rank < len(points):
                picked.append((search, points[rank]))
                if len(picked) == free:
                    return picked
    return picked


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
