"""How much the experiment-grade limits move with the sensing noise's seed and the stiffnesses.

``tulip-qp experiment --tables qp`` reports each limit of one simulation: sensing seed 0, the SEA's
assumed spring stiffness of 150 N m/rad, MuJoCo's default floor. This study searches the same
limits (every effect on, tulip, both engines) over five sensing seeds, the spring stiffness at
0.8 and 1.2 times its value, and, in MuJoCo, the floor's stiffness at 0.8 and 1.2 times its value
(a contact time constant of solref / sqrt(factor): MuJoCo's contact stiffness goes as its inverse
square). Pinocchio's free foot in the experiment is rigid: it has no floor stiffness to vary.
Prints each limit, and per (engine, controller) the median, the range and the spread
(max - min) / median. The seed draws only the CoM-estimate drift (the encoders' quantisation is
the same for every seed, :mod:`tulip_qp.hardware.sensing`), so the last table gives the drift of
each seed when the rod's hit begins (:data:`HIT`: the estimated CoM's position and velocity bias)
and, per (engine, controller), the correlation of the five seeds' limits with each::

    python examples/experiment_spread.py [--controllers vmc-hip-ankle qp-ankle qp] [--json PATH]
"""

from __future__ import annotations

import math
import statistics
from dataclasses import replace

import numpy as np

from tulip_qp.controllers import CONTROLLERS
from tulip_qp.experiment import Effects, job
from tulip_qp.hardware.actuators import SeaParameters
from tulip_qp.hardware.sensing import SensingParameters, ThesisSensing
from tulip_qp.model import load_robot
from tulip_qp.study import Table, parse_study, study_parser, write_json
from tulip_qp.sweep import run_sweep

SEEDS = (0, 1, 2, 3, 4)
#: When the rod's hit begins (s): its contact time, the robot standing (tulip_qp.hardware.rod).
HIT = 0.1
FACTORS = (0.8, 1.2)
ENGINES = ("pinocchio", "mujoco")
LIMITS = Table(
    {"engine": "<9", "controller": "<13", "variant": "<11", "limit": ">6.2f", "fallbacks": ">9", "tipped": ">6"}
)
#: The row's entries in the columns of :data:`LIMITS`.
LIMIT_KEYS = ("engine", "controller", "variant", "max_impulse_Ns", "fallbacks_recovered", "tipped_recovered_runs")
SPREADS = Table(
    {"engine": "<9", "controller": "<13", "median": ">6.2f", "min": ">6.2f", "max": ">6.2f", "spread": ">7"},
    last="(N s)",
)


def variants(controller: str, engine: str) -> list[tuple[str, object]]:
    """(label, SweepJob) of every variation of one (controller, engine)."""
    rows = [(f"seed {seed}", job("tulip", controller, Effects.all(), engine, seed)) for seed in SEEDS]
    base = job("tulip", controller, Effects.all(), engine)
    stiffness = SeaParameters().spring_stiffness
    for factor in FACTORS:
        config = replace(base.config, sea=SeaParameters(spring_stiffness=stiffness * factor))
        rows.append((f"spring x{factor:g}", replace(base, config=config)))
    if engine == "mujoco":
        time_constant, damping = base.config.mujoco_solref
        for factor in FACTORS:
            config = replace(base.config, mujoco_solref=(time_constant / math.sqrt(factor), damping))
            rows.append((f"floor x{factor:g}", replace(base, config=config)))
    return rows


def main() -> None:
    parser = study_parser(__doc__)
    parser.add_argument("--controllers", nargs="+", default=["vmc-hip-ankle", "qp-ankle", "qp"], choices=CONTROLLERS)
    args = parse_study(parser)
    keys, jobs = [], []
    for engine in ENGINES:
        for controller in args.controllers:
            for label, search in variants(controller, engine):
                keys.append((engine, controller, label))
                jobs.append(search)
    results = run_sweep(jobs, show_progress=False)
    rows = []
    for (engine, controller, label), result in zip(keys, results, strict=True):
        checks = result.checks
        rows.append(
            {
                "engine": engine,
                "controller": controller,
                "variant": label,
                "max_impulse_Ns": result.max_impulse_Ns,
                "fallbacks_recovered": checks.get("solver_failed_steps_recovered", 0),
                "tipped_recovered_runs": checks.get("tipped_recovered_runs", 0),
                "caveat": result.caveat,
            }
        )
    print(LIMITS.header)
    for row in rows:
        print(LIMITS.line(*(row[key] for key in LIMIT_KEYS)))
    print(f"\n{SPREADS.header}")
    summary = []
    for engine in ENGINES:
        for controller in args.controllers:
            limits = [r["max_impulse_Ns"] for r in rows if r["engine"] == engine and r["controller"] == controller]
            median = statistics.median(limits)
            spread = 100.0 * (max(limits) - min(limits)) / median if median > 0 else math.inf
            summary.append({"engine": engine, "controller": controller, "median_Ns": median, "spread_pct": spread})
            print(SPREADS.line(engine, controller, median, min(limits), max(limits), f"{spread:.1f}%"))
    drift = seed_drift()
    print(f"\nCoM-estimate bias at the hit ({HIT} s), seeds {SEEDS}: position {drift['position_mm']} mm, ")
    print(f"velocity {drift['velocity_mm_s']} mm/s; correlation of each row's seed limits with them:")
    for item in summary:
        same = [r for r in rows if (r["engine"], r["controller"]) == (item["engine"], item["controller"])]
        limits = [r["max_impulse_Ns"] for r in same if r["variant"].startswith("seed")]
        item["correlation_position"] = float(np.corrcoef(drift["position_mm"], limits)[0, 1])
        item["correlation_velocity"] = float(np.corrcoef(drift["velocity_mm_s"], limits)[0, 1])
        print(
            f"  {item['engine']:<9} {item['controller']:<13} position {item['correlation_position']:+.2f}"
            f"  velocity {item['correlation_velocity']:+.2f}"
        )
    write_json({"rows": rows, "summary": summary, "drift_at_hit": drift}, args.json)


def seed_drift() -> dict:
    """Each seed's CoM-estimate bias at :data:`HIT`: position (mm) and velocity (mm/s)."""
    robot = load_robot("tulip")
    position, velocity = [], []
    for seed in SEEDS:
        sensing = ThesisSensing(robot, 1e-3, SensingParameters(seed=seed))
        bias, rate_bias = sensing.drift(HIT)
        position.append(round(1e3 * bias * sensing.com_height, 2))
        velocity.append(round(1e3 * rate_bias * sensing.com_height, 2))
    return {"position_mm": position, "velocity_mm_s": velocity}


if __name__ == "__main__":
    main()
