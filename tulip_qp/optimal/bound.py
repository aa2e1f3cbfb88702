"""The largest push any torque history recovers from: grid refinement, initial guesses, certification.

``compute_bound`` answers for one robot, hip mode and push (:class:`BoundSettings`):

1. on the coarsest grid, :class:`tulip_qp.optimal.problem.BoundProblem` maximises the impulse from
   several initial guesses (standing still with a small and a large impulse; with the hip free
   also the hip-locked optimum, a feasible start) and keeps the largest converged optimum; IPOPT
   finds a local optimum, so several starts guard against a poor one;
2. the grid is refined (default 10, 5, 2, 1 ms; 1 ms is the simulator's control period), each solve
   warm-started from the last, until the bound moves by less than 0.5 % (finer than 1 ms if need
   be): the **grid-converged bound** Y is the finest grid's optimum;
3. **certification**: the optimum on the simulator's own grid is replayed in
   :class:`tulip_qp.simulation.Simulator` under a time-varying LQR (:mod:`tulip_qp.optimal.certify`).
   If the simulator measures any violated limit, the limits are tightened (torque and CoP
   back-offs, :data:`BACKOFFS`), the impulse maximised again and replayed; the first run that
   recovers with every constraint held gives **certified >= X**;
4. **onset sensitivity**: the bound with the torques freed 10 ms before and after the onset
   c - 3 sigma, on the finest grid of at least 2 ms.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace

from tulip_qp.model import load_robot
from tulip_qp.optimal.certify import certify
from tulip_qp.optimal.problem import BoundProblem, Margins, Solution
from tulip_qp.optimal.settings import BoundSettings
from tulip_qp.optimal.trajectory import Trajectory
from tulip_qp.push import GaussianPush
from tulip_qp.simulation import SimulationConfig

#: Grid steps tried by default (s), coarse to fine; the last is the simulator's control period.
DEFAULT_STEPS = (0.01, 0.005, 0.002, 0.001)
#: The grid is converged when the bound moves by less than this fraction.
CONVERGENCE = 0.005
#: No grid finer than this (s).
FINEST_STEP = 2.5e-4
#: Margins tried in turn until a replay holds every constraint: the bound's own, then larger torque,
#: CoP and CoM back-offs (N m, m).
BACKOFFS = (
    Margins(),
    Margins(torque=0.05, cop=5e-4, com=5e-4),
    Margins(torque=0.2, cop=1e-3, com=1e-3),
    Margins(torque=0.5, cop=2e-3, com=2e-3),
)
#: Shift of the instant the torques are freed, for the onset sensitivity (s).
ONSET_SHIFT = 0.01


class BoundError(ValueError):
    """No bound could be computed; the message says which solve failed and how (the CLI prints it in one line)."""


@dataclass
class BoundResult:
    """A computed bound, as written to JSON (impulses in N s, times in s)."""

    model: str
    urdf: str
    urdf_sha256: str
    hip: str
    push_frame: str
    sigma_s: float
    centre_s: float
    direction: int
    bound_Ns: float
    certified_Ns: float | None
    grid: dict
    solver_status: str
    residuals: dict
    grids: list = field(default_factory=list)
    grid_converged: bool = False
    guesses: list = field(default_factory=list)
    certification: dict = field(default_factory=dict)
    onset_sensitivity: dict = field(default_factory=dict)
    trajectory: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)
    wall_s: float = 0.0

    def to_json(self) -> dict:
        """Plain JSON-ready dictionary."""
        return asdict(self)


def _record(problem: BoundProblem, solution: Solution) -> dict:
    return {
        **problem.describe(),
        "bound_Ns": solution.trajectory.impulse,
        "status": solution.status,
        "iterations": solution.iterations,
        "solve_s": round(solution.wall_s, 2),
        "residuals": solution.residuals,
    }


def _best(problem: BoundProblem, guesses: list[tuple[str, Trajectory]], log: list) -> Solution:
    """The largest converged optimum over ``guesses``; BoundError when none converged."""
    best = None
    for name, guess in guesses:
        solution = problem.solve(guess)
        log.append({"guess": name, "bound_Ns": solution.trajectory.impulse, "status": solution.status})
        if solution.success and (best is None or solution.trajectory.impulse > best.trajectory.impulse):
            best = solution
    if best is None:
        statuses = ", ".join(f"{entry['guess']}: {entry['status']}" for entry in log[-len(guesses) :])
        raise BoundError(f"no solution found on the {problem.step * 1e3:g} ms grid ({statuses})")
    return best


def _guesses(robot, settings: BoundSettings, problem: BoundProblem, log: list) -> list[tuple[str, Trajectory]]:
    guesses = [("rest, 1 N s", problem.rest_guess(1.0)), ("rest, 5 N s", problem.rest_guess(5.0))]
    if settings.hip == "free":
        locked = BoundProblem(robot, replace(settings, hip="locked"), problem.step, problem.horizon, problem.margins)
        solution = locked.solve(locked.rest_guess(1.0))
        if solution.success:
            guesses.append(("hip-locked optimum", solution.trajectory))
        else:
            log.append({"guess": "hip-locked optimum", "bound_Ns": None, "status": solution.status})
    return guesses


def _refine(robot, settings, steps, horizon, report, grids, guesses_log) -> dict[float, tuple]:
    """Solve on every grid, coarse to fine, until converged; {step: (problem, solution)}."""
    solved: dict[float, tuple] = {}
    previous = None
    steps = list(steps)
    while steps:
        step = steps.pop(0)
        problem = BoundProblem(robot, settings, step, horizon)
        if previous is None:
            solution = _best(problem, _guesses(robot, settings, problem, guesses_log), guesses_log)
        else:
            solution = problem.solve(previous.trajectory, options={"mu_init": 1e-3})
            if not solution.success:
                solution = _best(problem, [("rest, 1 N s", problem.rest_guess(1.0))], guesses_log)
        solved[step] = (problem, solution)
        grids.append(_record(problem, solution))
        change = None
        if previous is not None:
            change = abs(solution.trajectory.impulse / previous.trajectory.impulse - 1.0)
            grids[-1]["change"] = change
        report(
            f"  grid {step * 1e3:g} ms ({problem.steps} steps): {solution.trajectory.impulse:.4f} N s, "
            f"{solution.status}, {solution.iterations} iterations, {solution.wall_s:.1f} s"
            + (f", change {100 * change:.3f} %" if change is not None else "")
        )
        if not steps and change is not None and change >= CONVERGENCE and step / 2 >= FINEST_STEP:
            steps.append(step / 2)
        previous = solution
    return solved


def _certify(robot, settings, horizon, optimum: Solution, report) -> tuple[float | None, dict]:
    """The largest impulse whose optimum replays with every limit held (module docstring, step 3).

    ``optimum`` is the bound's solution on the simulator's grid, replayed first.
    """
    dt = SimulationConfig().dt
    attempts = []
    solution = optimum
    for margins in BACKOFFS:
        if margins != Margins():
            problem = BoundProblem(robot, settings, dt, horizon, margins)
            solution = problem.solve(solution.trajectory, options={"mu_init": 1e-3})
            if not solution.success:
                attempts.append({"margins": asdict(margins), "status": solution.status})
                continue
        trajectory = solution.trajectory
        push = GaussianPush.from_impulse(
            trajectory.impulse,
            sigma=settings.sigma,
            centre=settings.centre,
            direction=settings.direction,
            frame=settings.push_frame,
        )
        checks = certify(robot, trajectory, push, settings.min_normal_force)
        attempts.append({"margins": asdict(margins), "impulse_Ns": trajectory.impulse, **checks})
        report(
            f"  replay at {trajectory.impulse:.4f} N s (margins {margins.torque:g} N m, {margins.cop * 1e3:g} mm): "
            + ("certified" if checks["certified"] else f"not certified - {checks['reason']}")
        )
        if checks["certified"]:
            return trajectory.impulse, {"attempts": attempts, **checks}
    return None, {"attempts": attempts, "certified": False}


def _sensitivity(robot, settings, horizon, solved: dict, report) -> dict:
    """Bound with the torques freed ONSET_SHIFT before and after the onset (module docstring, step 4)."""
    coarse = [step for step in solved if step >= 0.002 - 1e-12]
    step = min(coarse) if coarse else min(solved)
    base = solved[step][1]
    values = {}
    for shift in (-ONSET_SHIFT, ONSET_SHIFT):
        problem = BoundProblem(robot, settings, step, horizon, free_time=settings.onset + shift)
        solution = problem.solve(base.trajectory, options={"mu_init": 1e-3})
        values[f"{shift * 1e3:+g} ms"] = {"bound_Ns": solution.trajectory.impulse, "status": solution.status}
    slope = (values[f"{ONSET_SHIFT * 1e3:+g} ms"]["bound_Ns"] - values[f"{-ONSET_SHIFT * 1e3:+g} ms"]["bound_Ns"]) / 2
    report(f"  onset sensitivity on the {step * 1e3:g} ms grid: {slope:+.3f} N s per 10 ms later")
    return {"step_s": step, "bound_Ns": base.trajectory.impulse, "shifted": values, "Ns_per_10ms_later": slope}


def compute_bound(
    settings: BoundSettings,
    steps: tuple[float, ...] = DEFAULT_STEPS,
    horizon: float | None = None,
    certify_bound: bool = True,
    sensitivity: bool = True,
    report: Callable[[str], None] = print,
) -> tuple[BoundResult, Trajectory]:
    """Compute one bound (module docstring); returns the result and the finest grid's optimal trajectory.

    Parameters
    ----------
    settings : BoundSettings
        Robot, hip mode, push and limits.
    steps : tuple of float
        Grid steps (s), coarse to fine; refined further while the bound moves by >= 0.5 %.
    horizon : float, optional
        Time from the onset to the end of the run (s); default the simulator's run, to the push's
        end plus its 3 s settling time, when it judges recovery.
    certify_bound : bool
        Replay in the simulator (needs the simulator's 1 ms grid among ``steps``).
    sensitivity : bool
        Also compute the onset sensitivity.
    report : callable
        Receives one line per stage.

    Raises
    ------
    BoundError
        If no grid's problem could be solved from any initial guess.
    """
    start = time.perf_counter()
    robot = load_robot(settings.model)
    config = SimulationConfig()
    horizon = settings.end + config.settle_time - settings.onset if horizon is None else horizon
    if not steps or any(not 0.0 < step for step in steps):
        raise ValueError(f"grid steps must be positive, got {steps}")
    grids, guesses = [], []
    solved = _refine(robot, settings, sorted(steps, reverse=True), horizon, report, grids, guesses)
    finest = min(solved)
    problem, solution = solved[finest]
    certified, certification = None, {}
    if certify_bound:
        on_simulator_grid = [step for step in solved if abs(step - config.dt) < 1e-12]
        if not on_simulator_grid:
            raise ValueError(f"certification needs the simulator's {config.dt} s grid among the grid steps {steps}")
        certified, certification = _certify(robot, settings, horizon, solved[on_simulator_grid[0]][1], report)
    onset = _sensitivity(robot, settings, horizon, solved, report) if sensitivity else {}
    converged = len(grids) > 1 and grids[-1].get("change", 1.0) < CONVERGENCE
    result = BoundResult(
        model=settings.model,
        urdf=str(robot.path),
        urdf_sha256=hashlib.sha256(robot.path.read_bytes()).hexdigest(),
        hip=settings.hip,
        push_frame=settings.push_frame,
        sigma_s=settings.sigma,
        centre_s=settings.centre,
        direction=settings.direction,
        bound_Ns=solution.trajectory.impulse,
        certified_Ns=certified,
        grid=problem.describe(),
        solver_status=solution.status,
        residuals=solution.residuals,
        grids=grids,
        grid_converged=converged,
        guesses=guesses,
        certification=certification,
        onset_sensitivity=onset,
        trajectory=solution.trajectory.summary(),
        settings=settings.push_key(),
        wall_s=time.perf_counter() - start,
    )
    return result, solution.trajectory
