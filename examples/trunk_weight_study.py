"""Why ``qp`` never reaches the hip's effort: the trunk-orientation task's weight, measured.

``tulip-qp explain`` shows the optimum holding the hip at its effort where ``qp`` never does. This
study searches the largest push of ``qp`` (and ``qp-ankle``, ``mpc`` for comparison) with the QP's
``trunk_weight`` (``QpSettings``; the trunk task keeps the trunk upright against the lunge) at each
given value, on the fixed foot and on the free foot in both engines, and prints each limit with
its fallback steps and tipped runs among the recovered runs; ``--yields`` also tries a weight that
yields as the ICP nears a sole edge (``QpSettings.trunk_yield``)::

    python examples/trunk_weight_study.py [--weights 0.1 0.01] [--yields 1.0 0.1] [--json PATH]
"""

from __future__ import annotations

from dataclasses import asdict, replace

from tulip_qp.qp.settings import QpSettings
from tulip_qp.simulation import SimulationConfig
from tulip_qp.study import Table, parse_study, study_parser, write_json
from tulip_qp.sweep import SweepJob, run_sweep

CASES = (
    ("dipm", "qp", "fixed", "pinocchio"),
    ("dipm", "mpc", "fixed", "pinocchio"),
    ("tulip", "qp", "fixed", "pinocchio"),
    ("tulip", "qp-ankle", "fixed", "pinocchio"),
    ("dipm", "qp", "foot", "pinocchio"),
    ("dipm", "qp", "foot", "mujoco"),
)
TABLE = Table(
    {
        "weight, yield": ">13",
        "model": "<6",
        "controller": "<9",
        "contact": "<6",
        "engine": "<9",
        "limit": ">6.2f",
        "fallbacks": ">9",
        "tipped": ">6",
    },
    last="first fall",
)


def main() -> None:
    parser = study_parser(__doc__)
    parser.add_argument("--weights", nargs="+", type=float, default=[0.1, 0.01], help="trunk_weight values")
    parser.add_argument(
        "--yields", nargs="+", type=float, default=[1.0], help="trunk_yield values (1: a constant weight)"
    )
    args = parse_study(parser)
    jobs, keys = [], []
    for weight in args.weights:
        for share in args.yields:
            gains = replace(QpSettings(), trunk_weight=weight, trunk_yield=share)
            for model, controller, contact, engine in CASES:
                config = SimulationConfig(contact=contact, engine=engine)
                jobs.append(SweepJob(model, controller, controller_options=(("gains", gains),), config=config))
                keys.append(((weight, share), model, controller, contact, engine))
    results = run_sweep(jobs, show_progress=False)  # from the estimate: the gains are not in the stored brackets
    rows = []
    print(TABLE.header)
    for ((weight, share), model, controller, contact, engine), result in zip(keys, results, strict=True):
        checks = result.checks
        row = {
            "trunk_weight": weight,
            "trunk_yield": share,
            **{k: v for k, v in asdict(result).items() if k in ("model", "controller", "contact", "engine")},
            "max_impulse_Ns": result.max_impulse_Ns,
            "fallbacks_recovered": checks.get("solver_failed_steps_recovered", 0),
            "tipped_recovered_runs": checks.get("tipped_recovered_runs", 0),
            "fall_reason": result.fall_reason,
        }
        rows.append(row)
        setting = f"{weight:g}, {share:g}"
        counts = row["fallbacks_recovered"], row["tipped_recovered_runs"]
        cells = (setting, model, controller, contact, engine, result.max_impulse_Ns, *counts)
        print(TABLE.line(*cells, last=result.fall_reason))
    write_json(rows, args.json)


if __name__ == "__main__":
    main()
