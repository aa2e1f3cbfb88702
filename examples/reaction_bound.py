"""The physical limit for a controller that can only react once it sees the push: the bound, freed later.

``tulip-qp bound`` frees the torques at the push's onset ``c - 3 sigma`` and from there knows the
whole push (its optimum lunges the hip with its full effort at the onset, when the push is 2 N).
A causal controller sees the push only as it comes: ``mpc`` plans for it once the momentum
observer reads ``MpcSettings.detection_force`` (10 N), and uses that plan ``detection_latency``
(10 ms) later. This re-solves the bound (fixed foot, the stored bound's 2 ms grid, from its
optimum; hip free, and with ``--hips free locked`` also the hip-locked one) with the torques held
static until each of those instants, for a push of the bound's impulse (the instant the Gaussian
reaches 10 N: ``c - sigma sqrt(2 ln(a / 10))``, ``a`` its peak), stores the one freed at 10 N
beside the bound (``reaction`` in its ``results/bounds`` record, which the main job's last table
reads), and prints each with the main job's limits against it (``mpc`` and ``qp``; ``mpc-ankle``
and ``qp-ankle`` against the hip-locked bound). A bound freed later still knows the push from then
on: it is an upper bound for a controller that starts then, not a causal controller's limit.
Needs the ``bound`` extra (CasADi); about 20 s per (model, hip) on this machine::

    python examples/reaction_bound.py [--models dipm tulip] [--hips free locked] [--json PATH]
"""

from __future__ import annotations

import math

from tulip_qp.controllers.mpc import MpcSettings
from tulip_qp.model import load_robot
from tulip_qp.optimal.cache import load_bound, load_trajectory, store_reaction
from tulip_qp.optimal.settings import BoundSettings
from tulip_qp.simulation import SimulationConfig
from tulip_qp.study import Table, parse_study, study_parser, write_json

#: The grid of the re-solves (s): the onset sensitivity's, 2 ms, on which the stored bound converged.
STEP = 0.002
#: The main job's fixed-foot Pinocchio limits (N s, results/compare_vmc_qp.txt).
LIMITS = {
    ("dipm", "free"): {"mpc": 6.56, "qp": 6.48},
    ("tulip", "free"): {"mpc": 5.75, "qp": 5.60},
    ("dipm", "locked"): {"mpc-ankle": 5.99, "qp-ankle": 5.99},
    ("tulip", "locked"): {"mpc-ankle": 5.20, "qp-ankle": 5.20},
}
TABLE = Table(
    {
        "model": "<6",
        "hip": "<7",
        "torques freed": "<38",
        "at [s]": ">7.4f",
        "bound": ">6.3f",
        "mpc %": ">6.1f",
        "qp %": ">6.1f",
    },
    last="(mpc-ankle, qp-ankle with the hip locked)",
)


def detection_time(settings: BoundSettings, impulse: float, force: float) -> float:
    """When a Gaussian push of ``impulse`` (N s) reaches ``force`` (N) on its rising side (s)."""
    peak = impulse / (settings.sigma * math.sqrt(2.0 * math.pi))
    return settings.centre - settings.sigma * math.sqrt(2.0 * math.log(peak / force))


def _check(args) -> None:
    """CasADi with IPOPT, before any work: without it, one line saying how to install it."""
    from tulip_qp.optimal.backend import require_ipopt

    try:
        require_ipopt()
    except ImportError as missing:
        raise ValueError(str(missing)) from None


def main() -> None:
    parser = study_parser(__doc__)
    parser.add_argument("--models", nargs="+", default=["dipm", "tulip"], choices=["dipm", "tulip"])
    parser.add_argument("--hips", nargs="+", default=["free"], choices=["free", "locked"])
    args = parse_study(parser, _check)
    from tulip_qp.optimal.problem import BoundProblem  # needs CasADi, checked above

    mpc = MpcSettings()
    rows = []
    print(TABLE.header)
    for model, hip in ((model, hip) for hip in args.hips for model in args.models):
        settings = BoundSettings(model=model, hip=hip)
        stored = load_bound(settings)
        optimum = load_trajectory(settings)
        robot = load_robot(model)
        horizon = settings.end + SimulationConfig().settle_time - settings.onset
        detected = detection_time(settings, stored["bound_Ns"], mpc.detection_force)
        instants = (
            ("at the onset c - 3 sigma (the bound)", settings.onset),
            (f"when the push reaches {mpc.detection_force:g} N", detected),
            (f"and {mpc.detection_latency * 1e3:g} ms later (mpc's plan)", detected + mpc.detection_latency),
        )
        for label, instant in instants:
            problem = BoundProblem(robot, settings, STEP, horizon, free_time=instant)
            guess = optimum.resample(problem.times)
            solution = problem.solve(guess, options={"mu_init": 1e-3})
            bound = solution.trajectory.impulse
            limits = LIMITS[model, hip]
            shares = {name: 100.0 * limit / bound for name, limit in limits.items()}
            print(TABLE.line(model, hip, label, instant, bound, *shares.values()), flush=True)
            if instant == detected:
                reaction = {"force_N": mpc.detection_force, "free_time_s": instant, "bound_Ns": bound}
                store_reaction(settings, {**reaction, "status": solution.status})
            rows.append(
                {
                    "model": model,
                    "hip": hip,
                    "torques_freed": label,
                    "free_time_s": instant,
                    "bound_Ns": bound,
                    "status": solution.status,
                    "limits_Ns": limits,
                    "percent_of_bound": shares,
                }
            )
    write_json(rows, args.json)


if __name__ == "__main__":
    main()
