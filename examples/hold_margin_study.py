"""What the QP's hold margin buys between control steps, and what it costs, measured.

The QP's heel and toe forces hold at each step's start; the torques are then held for the step
while the state moves on, and an edge's force drifts (``tulip_qp.qp.constraints.contact_forces``).
``QpSettings.hold_margin`` raises each edge's least force by its drop over the last step. This study
searches the largest push of the four QP-based controllers on both models, fixed foot and free foot
(Pinocchio), without and with the margin, and prints per search the limit, how far the CoP passed
a sole edge at a substep's end in the recovered runs (fixed foot), the least edge force over the
substeps of the recovered runs (free foot) and the fallback steps in the recovered runs::

    python examples/hold_margin_study.py [--models dipm tulip] [--json PATH]
"""

from __future__ import annotations

from tulip_qp.model import load_robot
from tulip_qp.qp.settings import QpSettings
from tulip_qp.simulation import SimulationConfig
from tulip_qp.study import Table, parse_study, study_parser, write_json
from tulip_qp.sweep import SweepJob, run_sweep

CONTROLLERS = ("qp-ankle", "qp", "mpc-ankle", "mpc")
CONTACTS = ("fixed", "foot")
TABLE = Table(
    {
        "model": "<6",
        "contact": "<6",
        "controller": "<9",
        "hold": "<5",
        "limit": ">6.2f",
        "CoP>edge": ">9",
        "least edge": ">10",
        "fallbacks": ">9",
    },
    last="first fall",
)


def main() -> None:
    parser = study_parser(__doc__)
    parser.add_argument("--models", nargs="+", default=["dipm", "tulip"], help="packaged models or URDF paths")
    args = parse_study(parser, lambda args: [load_robot(model) for model in args.models])
    jobs, keys = [], []
    for model in args.models:
        for contact in CONTACTS:
            for controller in CONTROLLERS:
                for hold in (False, True):
                    options = (("gains", QpSettings(hold_margin=hold)),)
                    config = SimulationConfig(contact=contact)
                    jobs.append(SweepJob(model, controller, controller_options=options, config=config))
                    keys.append((model, contact, controller, hold))
    results = run_sweep(jobs, show_progress=False)  # from the estimate: the gains are not in the stored brackets
    print(TABLE.header)
    rows = []
    for (model, contact, controller, hold), result in zip(keys, results, strict=True):
        checks = result.checks
        row = {
            "model": model,
            "contact": contact,
            "controller": controller,
            "hold_margin": hold,
            "max_impulse_Ns": result.max_impulse_Ns,
            "max_cop_excess_recovered_m": checks.get("max_cop_excess_recovered_m", 0.0),
            "min_edge_force_recovered_N": checks.get("min_edge_force_recovered_N"),
            "fallbacks_recovered": checks.get("solver_failed_steps_recovered", 0),
            "fall_reason": result.fall_reason,
        }
        rows.append(row)
        excess = f"{1000 * row['max_cop_excess_recovered_m']:.2f} mm" if contact == "fixed" else "-"
        edge = row["min_edge_force_recovered_N"]
        edge = f"{edge:.2f} N" if contact == "foot" and edge is not None else "-"
        cells = (model, contact, controller, str(hold), result.max_impulse_Ns, excess, edge, row["fallbacks_recovered"])
        print(TABLE.line(*cells, last=result.fall_reason))
    write_json(rows, args.json)


if __name__ == "__main__":
    main()
