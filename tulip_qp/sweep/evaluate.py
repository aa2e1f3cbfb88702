"""One job's pushes in this process: the evaluator of a push, and a whole search one push at a time."""

from __future__ import annotations

import numbers
import time
from pathlib import Path

from tulip_qp.controllers import make_controller
from tulip_qp.hardware.rod import DisturbanceRod, distance_for_impulse
from tulip_qp.limit_cache import stored_bracket
from tulip_qp.model import load_robot
from tulip_qp.posture import equilibrium_posture
from tulip_qp.push import GaussianPush
from tulip_qp.simulation import Simulator
from tulip_qp.sweep.checks import run_checks
from tulip_qp.sweep.job import SweepJob
from tulip_qp.sweep.result import SweepResult
from tulip_qp.sweep.search import Search, begin


class Evaluator:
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
        checks = run_checks(log, push, self.controller, self.simulator.plant.free_foot, job.config.friction)
        return log.outcome.recovered, log.outcome.reason, checks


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
    evaluate = Evaluator(job, full_length)
    search = begin(Search(job), stored_bracket(job, cache) if cache is not None else None, {})
    while points := search.bracket.next_points(1):
        search.bracket.record(points[0], *evaluate(points[0]))
        if timeout is not None and time.monotonic() - start > timeout:
            raise TimeoutError(f"search not done after {timeout:g} s ({len(search.bracket.outcomes)} pushes)")
    if cache is not None:
        search.store(cache)
    return search.result()
