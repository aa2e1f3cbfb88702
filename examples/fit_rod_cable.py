"""Fit the disturbance rod's cable length so that its hits on the simulated TULip deliver Table 8-1's impulses.

The thesis's eq. 8-6 assumes the rod stops dead at the hit; on a robot it does not, so the
impulse a release distance d_2 delivers depends on the robot's response. This script hits
``tulip.urdf`` standing under ``vmc-hip-ankle`` (Table 9-2 gains, every experiment effect on)
from each d_2 of Table 8-1, integrates the contact force (the load cell's impulse), and fits
the cable length l that minimises the squared differences to Table 8-1's hip-ankle column.
The result is :data:`tulip_qp.hardware.rod.DEFAULT_CABLE_LENGTH`.

    python examples/fit_rod_cable.py [--json results/rod_cable_fit.json]
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

from tulip_qp.experiment import Effects, job
from tulip_qp.hardware.fitting import fit_cable_length
from tulip_qp.hardware.rod import DisturbanceRod, RodParameters, theoretical_impulse
from tulip_qp.sweep import Evaluator
from tulip_qp.thesis import TABLE_8_1

CONTROLLER = "vmc-hip-ankle"


def delivered_impulse(evaluator: Evaluator, length: float, distance: float) -> float:
    """Impulse (N s) of one hit from release distance ``distance`` with cables of ``length``."""
    rod = DisturbanceRod(distance, replace(RodParameters(), cable_length=length))
    evaluator.simulator.run(evaluator.controller, rod, evaluator.q0, duration=rod.end_time + 0.01)
    return rod.impulse


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--json", default="results/rod_cable_fit.json", help="where to write the fit")
    args = parser.parse_args()
    evaluator = Evaluator(job("tulip", CONTROLLER, Effects.all()))
    length = fit_cable_length(lambda length, d: delivered_impulse(evaluator, length, d), bounds=(0.5, 3.0))
    parameters = replace(RodParameters(), cable_length=length)
    rows = []
    print(f"cable length fitted on the robot: l = {length:.4f} m ({CONTROLLER}, every effect on)")
    print("| d_2 [m] | Table 8-1 [N s] | simulated hit [N s] | eq. 8-6 with this l [N s] |")
    print("|---|---|---|---|")
    for distance, measured in TABLE_8_1.items():
        simulated = delivered_impulse(evaluator, length, distance)
        theory = theoretical_impulse(distance, parameters)
        rows.append({"d2_m": distance, "table_8_1_Ns": measured, "simulated_Ns": simulated, "eq_8_6_Ns": theory})
        print(f"| {distance:.3f} | {measured:.1f} | {simulated:.2f} | {theory:.2f} |")
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps({"cable_length_m": length, "controller": CONTROLLER, "rows": rows}, indent=2))


if __name__ == "__main__":
    main()
