"""How much the experiment's limits hang on the ICP gain the QP derives from the declared actuator.

The QP caps its ICP gain so that the ICP loop stays half as fast as the declared torque loop
(:mod:`tulip_qp.qp.hardware_settings`: 9.79 on TULip with the fitted 12.2 Hz). This searches the
experiment's largest rod impulse (tulip, every effect on, the settings derived for TULip's
series-elastic actuators and sensing) with that gain replaced by each of ``--gains``, for each of
``--controllers`` in each of ``--engines``, and prints the limit, the tipped recovered runs and the
first fall. About 20 s per search on 2 cores::

    python examples/icp_gain_sensitivity.py [--controllers qp mpc] [--engines pinocchio mujoco]
        [--gains 9.0 9.79 10.0 11.0] [--json PATH]
"""

from __future__ import annotations

from dataclasses import replace

from tulip_qp.experiment import Effects, job
from tulip_qp.model import load_robot
from tulip_qp.qp.hardware_settings import DeclaredHardware, derived_options
from tulip_qp.study import Table, parse_study, study_parser, write_json
from tulip_qp.sweep import run_sweep
from tulip_qp.validation import check_number

TABLE = Table(
    {"engine": "<9", "controller": "<10", "ICP gain": ">8.2f", "limit": ">6.2f", "tipped": ">6"}, last="first fall"
)


def _check(args) -> None:
    for gain in args.gains:
        check_number("", "--gains", gain, 0.0, 100.0, strict_minimum=True)


def main() -> None:
    parser = study_parser(__doc__)
    qp_based = ["qp-ankle", "qp", "mpc-ankle", "mpc"]
    parser.add_argument("--controllers", nargs="+", default=["qp", "mpc"], choices=qp_based)
    parser.add_argument("--engines", nargs="+", default=["pinocchio", "mujoco"], choices=["pinocchio", "mujoco"])
    parser.add_argument("--gains", nargs="+", type=float, default=[9.0, 9.79, 10.0, 11.0], help="ICP gains (-)")
    args = parse_study(parser, _check)
    derived = derived_options(load_robot("tulip"), DeclaredHardware("sea", "thesis"))
    keys, jobs = [], []
    for engine in args.engines:
        for controller in args.controllers:
            for gain in args.gains:
                # the declaration would cap the gain again: pass its other derived settings explicitly
                base = job("tulip", controller, Effects.all(), engine, derived=False)
                options = tuple(sorted({**derived, "icp_gain": gain}.items()))
                jobs.append(replace(base, controller_options=options))
                keys.append((engine, controller, gain))
    print(TABLE.header)
    rows = []
    for (engine, controller, gain), result in zip(keys, run_sweep(jobs, show_progress=False), strict=True):
        tipped = result.checks.get("tipped_recovered_runs", 0)
        print(TABLE.line(engine, controller, gain, result.max_impulse_Ns, tipped, last=result.fall_reason), flush=True)
        rows.append(
            {
                "engine": engine,
                "controller": controller,
                "icp_gain": gain,
                "max_impulse_Ns": result.max_impulse_Ns,
                "tipped_recovered_runs": tipped,
                "fall_reason": result.fall_reason,
            }
        )
    write_json(rows, args.json)


if __name__ == "__main__":
    main()
