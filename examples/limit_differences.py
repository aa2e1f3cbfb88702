"""Where the main job's limits differ from the previous release's, the runs that say why.

The previous release searched by a coarse scan (1, 2, 3 ... N s up to the first fall F) and bisected
(F - 1, F) to a bracket of 1/128 N s, reporting its recovered end rounded to 0.01 N s. This release
verifies a stored bracket of width 0.01 N s on a 0.01 N s grid (:mod:`tulip_qp.search`). Where the two
reported limits differ, this script runs, at full length with the current code, the previous
search's candidate ends (the multiples of 1/128 N s that round to its reported limit, and the next one
up) and this release's two ends, and prints each outcome in order of impulse. If every recovered push
lies below every fallen one, the outcome is monotonic there and both searches found the same edge,
to their resolutions; otherwise the listed runs show where it is not::

    python examples/limit_differences.py [--json results/limit_differences.json]
"""

from __future__ import annotations

import argparse
import json
import math
import os
from concurrent.futures import ProcessPoolExecutor

from tulip_qp.controllers import make_controller
from tulip_qp.limit_cache import LIMITS_DIR, stored_bracket
from tulip_qp.model import load_robot
from tulip_qp.posture import equilibrium_posture
from tulip_qp.push import GaussianPush
from tulip_qp.simulation import SimulationConfig, Simulator
from tulip_qp.sweep import SweepJob

#: The previous release's limits (N s; README table of the main job) where this release's differ.
PREVIOUS = {
    ("dipm", "vmc-hip-ankle", "fixed", "pinocchio"): 5.80,
    ("dipm", "vmc-hip-ankle", "fixed", "mujoco"): 5.80,
    ("dipm", "vmc-hip-ankle", "foot", "pinocchio"): 6.05,
    ("dipm", "vmc-ankle", "foot", "mujoco"): 5.69,
    ("dipm", "qp", "fixed", "pinocchio"): 6.48,
    ("dipm", "qp", "fixed", "mujoco"): 6.48,
    ("dipm", "qp", "foot", "pinocchio"): 6.48,
    ("dipm", "mpc-ankle", "foot", "mujoco"): 5.98,
    ("tulip", "vmc-ankle", "fixed", "pinocchio"): 4.91,
    ("tulip", "vmc-hip-ankle", "fixed", "pinocchio"): 5.12,
    ("tulip", "vmc-hip-ankle", "fixed", "mujoco"): 5.12,
    ("tulip", "qp-ankle", "foot", "mujoco"): 5.23,
    ("tulip", "mpc", "fixed", "mujoco"): 5.76,
    ("tulip", "mpc", "foot", "mujoco"): 5.37,
}


def job_of(row: tuple[str, str, str, str]) -> SweepJob:
    model, controller, contact, engine = row
    options = (("solver", "daqp"),) if controller.startswith(("qp", "mpc")) else ()
    return SweepJob(
        model, controller, controller_options=options, config=SimulationConfig(contact=contact, engine=engine)
    )


def previous_candidates(limit: float) -> list[float]:
    """The previous search's grid points k/128 N s that round to ``limit``, and the next one up."""
    points = [k / 128 for k in range(math.floor((limit - 0.01) * 128), math.ceil((limit + 0.01) * 128) + 1)]
    rounding = [p for p in points if round(p, 2) == round(limit, 2)]
    return [*rounding, rounding[-1] + 1 / 128] if rounding else []


def outcome(row: tuple[str, str, str, str], impulse: float) -> tuple[float, bool, str]:
    """Full-length run of ``row`` at ``impulse``: (impulse, recovered, reason)."""
    job = job_of(row)
    robot = load_robot(job.model)
    simulator = Simulator(robot, job.config)
    controller = make_controller(job.controller, robot, **dict(job.controller_options))
    q0 = equilibrium_posture(robot, controller, getattr(controller, "icp_desired", None), simulator.stop_torque)
    log = simulator.run(controller, GaussianPush.from_impulse(impulse), q0)
    return impulse, bool(log.outcome.recovered), log.outcome.reason


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", default=None, help="write the runs as JSON")
    parser.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    args = parser.parse_args()
    tasks = []
    for row, previous in PREVIOUS.items():
        bracket = stored_bracket(job_of(row), LIMITS_DIR)
        if bracket is None:
            raise SystemExit(f"no stored result for {row} in {LIMITS_DIR}: run python examples/compare_vmc_qp.py first")
        points = sorted({round(p, 9) for p in (*previous_candidates(previous), *bracket)})
        tasks += [(row, previous, bracket, point) for point in points]
    with ProcessPoolExecutor(max_workers=args.workers or os.cpu_count() or 1) as pool:
        runs = list(pool.map(outcome, [task[0] for task in tasks], [task[3] for task in tasks]))
    report = []
    for row, previous in PREVIOUS.items():
        mine = [(task, run) for task, run in zip(tasks, runs, strict=True) if task[0] == row]
        bracket = mine[0][0][2]
        recovered = [impulse for _, (impulse, ok, _) in mine if ok]
        fallen = [impulse for _, (impulse, ok, _) in mine if not ok]
        monotonic = not recovered or not fallen or max(recovered) < min(fallen)
        print(
            f"{' '.join(row)}: previous {previous:.2f}, now {bracket[0]:.2f} (fell at {bracket[1]:.2f}); "
            f"{'monotonic' if monotonic else 'NOT monotonic'} over these runs"
        )
        for _, (impulse, ok, reason) in mine:
            print(f"    {impulse:8.5f} N s  {'recovered' if ok else 'fell     '}  {reason}")
        report.append(
            {
                "setting": list(row),
                "previous_Ns": previous,
                "bracket_Ns": list(bracket),
                "monotonic": monotonic,
                "runs": [{"impulse_Ns": i, "recovered": ok, "reason": why} for _, (i, ok, why) in mine],
            }
        )
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(report, handle, indent=2)


if __name__ == "__main__":
    main()
