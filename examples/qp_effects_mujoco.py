"""Which hardware effect breaks the QP on MuJoCo's floor: the effects switched on one by one, measured.

``tulip-qp experiment --tables qp`` finds ``qp`` at 0.30 N s and ``qp-ankle`` at 1.86 N s in MuJoCo
with every effect on (Pinocchio: 4.72 and 4.33). This study searches the largest push of ``qp``,
``qp-ankle`` and, for scale, ``vmc-hip-ankle`` on tulip in both engines with the experiment's
settings (the QP's hardware settings, the VMC's Table 9-2 gains), with no effect, each effect
alone, every effect but one, and every effect::

    python examples/qp_effects_mujoco.py [--controllers qp qp-ankle vmc-hip-ankle] [--json PATH]
"""

from __future__ import annotations

import argparse
import json

from tulip_qp.cli import check_output
from tulip_qp.controllers import CONTROLLERS
from tulip_qp.experiment import EFFECTS, Effects, job
from tulip_qp.simulation import ENGINES
from tulip_qp.sweep import run_sweep


def effect_sets() -> list[Effects]:
    """No effect, each alone, all but each, all."""
    alone = [Effects(**{name: True}) for name in EFFECTS]
    but = [Effects(**{name: name != left for name in EFFECTS}) for left in EFFECTS]
    return [Effects(), *alone, *but, Effects.all()]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0], allow_abbrev=False)
    parser.add_argument("--controllers", nargs="+", default=["qp", "qp-ankle", "vmc-hip-ankle"], choices=CONTROLLERS)
    parser.add_argument("--engines", nargs="+", default=["mujoco", "pinocchio"], choices=ENGINES)
    parser.add_argument("--json", default=None, help="write the rows as JSON")
    args = parser.parse_args()
    try:
        check_output(args.json, "--json")
    except ValueError as error:
        parser.error(str(error))
    keys, jobs = [], []
    for engine in args.engines:
        for effects in effect_sets():
            for controller in args.controllers:
                keys.append((engine, effects, controller))
                jobs.append(job("tulip", controller, effects, engine))
    results = run_sweep(jobs, show_progress=False)
    rows = []
    print(f"{'engine':<9} {'effects':<28} {'controller':<13} {'limit':>6} {'tipped':>6} {'fallbacks':>9}  first fall")
    for (engine, effects, controller), result in zip(keys, results, strict=True):
        checks = result.checks
        row = {
            "engine": engine,
            "effects": effects.names,
            "label": effects.label,
            "controller": controller,
            "max_impulse_Ns": result.max_impulse_Ns,
            "tipped_recovered_runs": checks.get("tipped_recovered_runs", 0),
            "fallbacks_recovered": checks.get("solver_failed_steps_recovered", 0),
            "fall_reason": result.fall_reason,
        }
        rows.append(row)
        print(
            f"{engine:<9} {effects.label:<28} {controller:<13} {result.max_impulse_Ns:>6.2f} "
            f"{row['tipped_recovered_runs']:>6} {row['fallbacks_recovered']:>9}  {result.fall_reason}"
        )
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(rows, handle, indent=2)


if __name__ == "__main__":
    main()
