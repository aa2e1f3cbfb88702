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

import argparse
import json

from tulip_qp.cli import check_output
from tulip_qp.model import ModelError, load_robot
from tulip_qp.qp.settings import QpSettings
from tulip_qp.simulation import SimulationConfig
from tulip_qp.sweep import SweepJob, run_sweep

CONTROLLERS = ("qp-ankle", "qp", "mpc-ankle", "mpc")
CONTACTS = ("fixed", "foot")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0], allow_abbrev=False)
    parser.add_argument("--models", nargs="+", default=["dipm", "tulip"], help="packaged models or URDF paths")
    parser.add_argument("--json", default=None, help="write the rows as JSON")
    args = parser.parse_args()
    try:
        check_output(args.json, "--json")
        for model in args.models:
            load_robot(model)
    except (ValueError, ModelError) as error:
        parser.error(str(error))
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
    print(f"{'model':<6} {'contact':<6} {'controller':<9} {'hold':<5} {'limit':>6} {'CoP>edge':>9} "
          f"{'least edge':>10} {'fallbacks':>9}  first fall")  # fmt: skip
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
        print(
            f"{model:<6} {contact:<6} {controller:<9} {str(hold):<5} {result.max_impulse_Ns:>6.2f} {excess:>9} "
            f"{edge:>10} {row['fallbacks_recovered']:>9}  {result.fall_reason}"
        )
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(rows, handle, indent=2)


if __name__ == "__main__":
    main()
