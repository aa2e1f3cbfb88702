"""How much the experiment's QP limits hang on two settings: the derived ICP gain and the trunk task's yield.

The QP caps its ICP gain so that the ICP loop stays half as fast as the declared torque loop
(:mod:`tulip_qp.qp.hardware_settings`: 9.79 on TULip with the fitted 12.2 Hz), and holds the trunk
upright with a weight that can yield as the ICP nears a sole edge (``QpSettings.trunk_yield``, 1 by
default: it does not yield). This searches the experiment's largest rod impulse (tulip, every
effect on, the settings derived for TULip's series-elastic actuators and sensing) with one of
them changed at a time: the gain to each of ``--icp-gains``, the yield to each of
``--trunk-yields``, for each of ``--controllers`` in each of ``--engines``, and prints the limit,
the tipped recovered runs and the first fall. About 4 s per search on 2 cores::

    python examples/experiment_qp_sensitivity.py [--controllers qp mpc] [--engines pinocchio mujoco]
        [--icp-gains 9.0 9.79 10.0 11.0] [--trunk-yields 0.3 0.5] [--json PATH]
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
    {"engine": "<9", "controller": "<10", "setting": "<12", "value": ">6.2f", "limit": ">6.2f", "tipped": ">6"},
    last="first fall",
)


def _check(args) -> None:
    for gain in args.icp_gains:
        check_number("", "--icp-gains", gain, 0.0, 100.0, strict_minimum=True)
    for share in args.trunk_yields:
        check_number("", "--trunk-yields", share, 0.0, 1.0, strict_minimum=True)


def main() -> None:
    parser = study_parser(__doc__)
    qp_based = ["qp-ankle", "qp", "mpc-ankle", "mpc"]
    parser.add_argument("--controllers", nargs="+", default=["qp", "mpc"], choices=qp_based)
    parser.add_argument("--engines", nargs="+", default=["pinocchio", "mujoco"], choices=["pinocchio", "mujoco"])
    parser.add_argument("--icp-gains", nargs="+", type=float, default=[9.0, 9.79, 10.0, 11.0], help="ICP gains (-)")
    parser.add_argument("--trunk-yields", nargs="+", type=float, default=[0.3, 0.5], help="trunk task yields (-)")
    args = parse_study(parser, _check)
    derived = derived_options(load_robot("tulip"), DeclaredHardware("sea", "thesis"))
    changes = [("icp_gain", gain) for gain in args.icp_gains] + [("trunk_yield", y) for y in args.trunk_yields]
    keys, jobs = [], []
    for engine in args.engines:
        for controller in args.controllers:
            for name, value in changes:
                # the declaration would cap the gain again: pass its derived settings explicitly
                base = job("tulip", controller, Effects.all(), engine, derived=False)
                options = tuple(sorted({**derived, name: value}.items()))
                jobs.append(replace(base, controller_options=options))
                keys.append((engine, controller, name, value))
    print(TABLE.header)
    rows = []
    for (engine, controller, name, value), result in zip(keys, run_sweep(jobs, show_progress=False), strict=True):
        tipped = result.checks.get("tipped_recovered_runs", 0)
        print(TABLE.line(engine, controller, name, value, result.max_impulse_Ns, tipped, last=result.fall_reason))
        rows.append(
            {
                "engine": engine,
                "controller": controller,
                "setting": name,
                "value": value,
                "max_impulse_Ns": result.max_impulse_Ns,
                "tipped_recovered_runs": tipped,
                "fall_reason": result.fall_reason,
            }
        )
    write_json(rows, args.json)


if __name__ == "__main__":
    main()
