"""One job's search: where it starts, its bracket, and its result from its own points."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

from tulip_qp.controllers import make_controller
from tulip_qp.explain.active_constraints import limited_by
from tulip_qp.hardware.rod import distance_for_impulse
from tulip_qp.limit_cache import StoredSearch, linear_estimate, store_bracket
from tulip_qp.model import load_robot
from tulip_qp.search import BracketSearch
from tulip_qp.simulation import SimulationConfig
from tulip_qp.sweep.checks import add_up, significant
from tulip_qp.sweep.job import SweepJob
from tulip_qp.sweep.result import SweepResult, caveat_of
from tulip_qp.thesis import table_7_3_reference


class Search:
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
        """:func:`tulip_qp.explain.active_constraints.limited_by` of the first fall and the last recovered push."""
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
            add_up(checks, point_checks)
        where = (job.model, job.controller, job.config.contact, job.push_frame, job.direction, job.sigma)
        thesis = table_7_3_reference(*where)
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
            thesis_Ns=thesis,
            contact=job.config.contact,
            engine=job.config.engine,
            options={key: str(value) for key, value in job.controller_options},
            checks={key: significant(value) for key, value in checks.items()},
            disturbance=job.disturbance,
            rod_distance_m=(
                round(distance_for_impulse(low, job.rod), 4) if job.disturbance == "rod" and low > 0 else None
            ),
            actuator=job.config.actuator,
            sensing=job.config.sensing,
            start_from=self.start_from,
            monotonic=not self.bracket.guard_fell,
            guards_from="stored result" if self.bracket.guards_stored else "runs",
            caveat=caveat_of(low, high, job.maximum),
            limited_by=self._limited_by(activity, low, high),
        )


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


def family(job: SweepJob) -> SweepJob:
    """The job with the simulator's settings at their defaults: jobs that differ only in contact mode,
    engine or the simulation settings share it, and have limits close to one another."""
    return replace(job, config=SimulationConfig())


def begin(search: Search, stored: StoredSearch | None, finished: dict) -> Search:
    """Start ``search`` from what is known: its ``stored`` bracket (and guards), else the final bracket
    of a finished search of the same family (:func:`family`), else the estimate."""
    if stored is not None:
        search.begin((stored.low, stored.high), "stored result", stored.guards)
    elif family(search.job) in finished:
        low, high, setting = finished[family(search.job)]
        search.begin((low, high) if math.isfinite(high) else (low, low + search.job.step), setting)
    else:
        search.begin(estimated_start(search.job), "linear-pendulum estimate")
    return search
