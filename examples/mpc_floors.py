"""The MPC's limit on the fixed foot and on free feet over floors a user might simulate, with ``qp`` beside it.

Floors (generated, not picked): Pinocchio's rigid foot and its compliant contact at three
stiffnesses, MuJoCo's default contact and two softer ``solref`` time constants, each at friction
0.7 (the default) and 0.5. Each row is a largest-push search (``tulip_qp.sweep``, stored brackets
off, so nothing is reused across code versions) and the counts the simulator measured over the
recovered runs: slip and lift-off steps, and the recovered runs in which the foot tipped. The QP
and the MPC are given the floor's friction coefficient (``mu``), as a user who chose the floor
would give it. Prints a table and writes it as JSON::

    python examples/mpc_floors.py [--models dipm tulip] [--controllers mpc qp] [--leg-angle] [--no-detection]
        [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict

from tulip_qp.cli import check_output
from tulip_qp.controllers.mpc import MpcSettings
from tulip_qp.simulation import SimulationConfig
from tulip_qp.sweep import SweepJob, run_sweep

#: (label, SimulationConfig options) of each floor.
FLOORS = (
    ("fixed foot", {}),
    ("rigid", {"contact": "foot"}),
    ("compliant 2e5 N/m", {"contact": "foot", "contact_model": "compliant", "contact_stiffness": 2e5}),
    ("compliant 5e4 N/m", {"contact": "foot", "contact_model": "compliant", "contact_stiffness": 5e4}),
    ("mujoco default", {"contact": "foot", "engine": "mujoco"}),
    ("mujoco solref 0.04", {"contact": "foot", "engine": "mujoco", "mujoco_solref": (0.04, 1.0)}),
    ("mujoco solref 0.08", {"contact": "foot", "engine": "mujoco", "mujoco_solref": (0.08, 1.0)}),
)
FRICTIONS = (0.7, 0.5)


def main(argv: list[str] | None = None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0], allow_abbrev=False)
    parser.add_argument("--models", nargs="+", default=["dipm", "tulip"])
    parser.add_argument("--controllers", nargs="+", default=["mpc", "qp"])
    parser.add_argument("--frictions", nargs="+", type=float, default=list(FRICTIONS))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--leg-angle", action="store_true", help="mpc with MpcSettings(leg_angle=True): the ankle as the leg's angle"
    )
    parser.add_argument(
        "--no-detection",
        action="store_true",
        help="mpc with MpcSettings(detection_force=0): no plan at the push's detection, a plan every period only",
    )
    parser.add_argument("--json", default=None, help="write the rows here")
    args = parser.parse_args(argv)
    check_output(args.json, "--json")
    jobs, labels = [], []
    for model in args.models:
        for controller in args.controllers:
            for label, options in FLOORS:
                for friction in args.frictions if options else args.frictions[:1]:
                    config = SimulationConfig(friction=friction, **options)
                    # the controller is told the floor's friction, as a user who chose the floor would
                    told = (("mu", friction),) if controller.startswith(("qp", "mpc")) else ()
                    changes = {"leg_angle": True} if args.leg_angle else {}
                    changes.update({"detection_force": 0.0} if args.no_detection else {})
                    if changes and controller.startswith("mpc"):
                        told += (("settings", MpcSettings(**changes)),)
                    jobs.append(SweepJob(model, controller, config=config, controller_options=told))
                    labels.append((model, controller, label, friction))
    results = run_sweep(jobs, workers=args.workers, show_progress=False, cache=None)
    rows = []
    fixed = {}
    print(
        f"{'model':<6} {'controller':<10} {'floor':<20} {'mu':>4} {'limit':>6} {'vs fixed':>8} "
        f"{'slip':>5} {'lift':>5} {'tipped':>6}"
    )
    for (model, controller, label, friction), result in zip(labels, results, strict=True):
        checks = result.checks
        if label == "fixed foot":
            fixed[(model, controller)] = result.max_impulse_Ns
        reference = fixed.get((model, controller))
        change = (result.max_impulse_Ns / reference - 1.0) * 100.0 if reference else 0.0
        row = {
            "model": model,
            "controller": controller,
            "floor": label,
            "friction": friction,
            "limit_Ns": result.max_impulse_Ns,
            "change_vs_fixed_percent": round(change, 2),
            "slip_steps_recovered": checks.get("slipping_steps_recovered", 0),
            "lift_off_steps_recovered": checks.get("lift_off_steps_recovered", 0),
            "tipped_runs_recovered": checks.get("tipped_recovered_runs", 0),
            "monotonic": result.monotonic,
            "result": asdict(result),
        }
        rows.append(row)
        print(
            f"{model:<6} {controller:<10} {label:<20} {friction:>4.1f} {result.max_impulse_Ns:>6.2f} {change:>+7.1f}% "
            f"{row['slip_steps_recovered']:>5} {row['lift_off_steps_recovered']:>5} {row['tipped_runs_recovered']:>6}"
            + ("" if result.monotonic else "  (not monotonic)")
        )
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(rows, handle, indent=1)
    return rows


if __name__ == "__main__":
    try:
        main()
    except ValueError as error:  # a bad option, named with its value where it enters
        print(f"mpc_floors.py: error: {error}", file=sys.stderr)
        raise SystemExit(2) from None
