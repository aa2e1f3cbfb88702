"""Which hardware effect breaks the QP on MuJoCo's floor: the effects switched on one by one, measured.

``tulip-qp experiment --tables qp`` finds ``qp`` at 0.30 N s and ``qp-ankle`` at 1.86 N s in MuJoCo
with every effect on (Pinocchio: 4.72 and 4.33). This study searches the largest push of ``qp``,
``qp-ankle`` and, for scale, ``vmc-hip-ankle`` on tulip in both engines with the experiment's
settings (the QP's hardware settings, the VMC's Table 9-2 gains), with no effect, each effect
alone, every effect but one, and every effect::

    python examples/qp_effects_mujoco.py [--controllers qp qp-ankle vmc-hip-ankle] [--json PATH]
"""

from __future__ import annotations

from tulip_qp.controllers import CONTROLLERS
from tulip_qp.experiment import EFFECTS, Effects, job
from tulip_qp.simulation import ENGINES
from tulip_qp.study import Table, parse_study, study_parser, write_json
from tulip_qp.sweep import run_sweep

TABLE = Table(
    {"engine": "<9", "effects": "<28", "controller": "<13", "limit": ">6.2f", "tipped": ">6", "fallbacks": ">9"},
    last="first fall",
)


def effect_sets() -> list[Effects]:
    """No effect, each alone, all but each, all."""
    alone = [Effects(**{name: True}) for name in EFFECTS]
    but = [Effects(**{name: name != left for name in EFFECTS}) for left in EFFECTS]
    return [Effects(), *alone, *but, Effects.all()]


def main() -> None:
    parser = study_parser(__doc__)
    parser.add_argument("--controllers", nargs="+", default=["qp", "qp-ankle", "vmc-hip-ankle"], choices=CONTROLLERS)
    parser.add_argument("--engines", nargs="+", default=["mujoco", "pinocchio"], choices=ENGINES)
    args = parse_study(parser)
    keys, jobs = [], []
    for engine in args.engines:
        for effects in effect_sets():
            for controller in args.controllers:
                keys.append((engine, effects, controller))
                jobs.append(job("tulip", controller, effects, engine))
    results = run_sweep(jobs, show_progress=False)
    rows = []
    print(TABLE.header)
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
        counts = row["tipped_recovered_runs"], row["fallbacks_recovered"]
        print(TABLE.line(engine, effects.label, controller, result.max_impulse_Ns, *counts, last=result.fall_reason))
    write_json(rows, args.json)


if __name__ == "__main__":
    main()
