"""``tulip-qp bound``: the largest push any torque history within the robot's limits recovers from.

Registered through :data:`tulip_qp.cli.PLUGINS`; CasADi is imported only when the command runs, so
the rest of the command line works without it.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

#: The trajectory grid's finest and coarsest steps (s) and the longest horizon (s) the bound accepts.
MIN_GRID_S, MAX_GRID_S, MAX_HORIZON_S = 1e-3, 0.1, 10.0


def cmd_bound(args: argparse.Namespace) -> int:
    """Compute one bound, print it, store it in the cache and optionally as JSON."""
    from tulip_qp.cli import check_output
    from tulip_qp.optimal.backend import require_ipopt

    check_output(args.json, "--json")
    if not args.no_cache:
        check_output(args.bound_dir, "--bound-dir", directory=True)
    require_ipopt()
    from tulip_qp.optimal.bound import compute_bound
    from tulip_qp.optimal.cache import store_bound
    from tulip_qp.optimal.settings import BoundSettings

    settings = BoundSettings(
        model=args.model, hip=args.hip, push_frame=args.push_frame, sigma=args.sigma, direction=args.direction
    )
    steps = tuple(step / 1e3 for step in args.grid_ms)
    for step in steps:  # a finer grid or a longer horizon allocates and solves for hours
        if not MIN_GRID_S <= step <= MAX_GRID_S:
            raise ValueError(
                f"--grid-ms values must be between {MIN_GRID_S * 1e3:g} and {MAX_GRID_S * 1e3:g} ms, got {step * 1e3:g}"
            )
    if args.horizon is not None and not 0.0 < args.horizon <= MAX_HORIZON_S:
        raise ValueError(f"--horizon must be in (0, {MAX_HORIZON_S:g}] s, got {args.horizon:g}")

    def report(line: str) -> None:
        if not args.quiet:
            print(line, file=sys.stderr if args.json == "-" else sys.stdout, flush=True)

    report(f"bound: {args.model}, hip {args.hip}, push at '{args.push_frame}', sigma {args.sigma:.4g} s")
    result, trajectory = compute_bound(
        settings,
        steps=steps,
        horizon=args.horizon,
        certify_bound=not args.no_certify,
        sensitivity=not args.no_sensitivity,
        report=report,
    )
    record = result.to_json()
    # the optimum's active constraints in the controllers' vocabulary (tulip_qp.explain.active_constraints)
    from tulip_qp.explain import optimum_activity
    from tulip_qp.model import load_robot

    record["active_constraints"] = optimum_activity(
        load_robot(settings.model), trajectory, settings.friction, settings.min_normal_force, settings.stop_joints
    )
    if not args.no_cache:
        record["cache_file"] = str(store_bound(record, trajectory, settings, args.bound_dir))
    if args.json:
        text = json.dumps(record, indent=2)
        if args.json == "-":
            print(text)
        else:
            Path(args.json).write_text(text + "\n")
    grids = ", ".join(f"{entry['step_s'] * 1e3:g} ms {entry['bound_Ns']:.3f}" for entry in result.grids)
    certified = f"certified >= {result.certified_Ns:.3f} N s" if result.certified_Ns is not None else "not certified"
    change = result.grids[-1].get("change")
    onset = result.onset_sensitivity.get("Ns_per_10ms_later")
    lines = [
        f"{args.model}, hip {args.hip}: {certified}, grid-converged ~ {result.bound_Ns:.3f} N s",
        f"  grids: {grids}" + (f" (last change {100 * change:.3f} %)" if change is not None else ""),
        f"  IPOPT: {result.solver_status}; defect {result.residuals['defect_max']:.1e}, "
        f"row violation {result.residuals['row_violation_max']:.1e}",
    ]
    if onset is not None:
        lines.append(f"  torques freed 10 ms later: {onset:+.3f} N s (per 10 ms)")
    lines.append(
        f"  wall time {result.wall_s:.0f} s" + (f"; stored in {record['cache_file']}" if "cache_file" in record else "")
    )
    report("\n".join(lines))
    return 0


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``bound`` subcommand to an argparse subparsers object."""
    from tulip_qp.cli_options import add, subcommand

    parser = subcommand(
        subparsers,
        cmd_bound,
        "largest push any torque history within the limits recovers from (trajectory optimisation)",
        "Maximise the push's impulse over every torque history within the robot's limits on the "
        "fixed foot (CasADi + IPOPT, direct multiple shooting on the simulator's RK4), refine the grid, and "
        "certify the optimum by replaying it in the simulator. Needs CasADi: pip install -e '.[bound]'.",
    )
    add(parser, "bound", "--model")
    parser.add_argument(
        "--hip",
        default="free",
        choices=("free", "locked"),
        help="free: hip-ankle strategy; locked: ankle strategy (default free)",
    )
    add(parser, "bound", "--push-frame", "--sigma", "--direction")
    parser.add_argument(
        "--grid-ms",
        type=float,
        nargs="+",
        default=[10.0, 5.0, 2.0, 1.0],
        help="grid steps in ms, coarse to fine, refined further until the bound moves < 0.5 %% (default 10 5 2 1)",
    )
    parser.add_argument(
        "--horizon", type=float, default=None, help="s from the push's onset to the end (default: to its end + 3 s)"
    )
    parser.add_argument("--no-certify", action="store_true", help="skip the replay in the simulator")
    parser.add_argument("--no-sensitivity", action="store_true", help="skip the onset-sensitivity solves")
    add(parser, "bound", "--bound-dir", bound_dir="where to store the bound (default: the repository's results/bounds)")
    add(parser, "bound", "--no-cache", no_cache="do not store the bound")
    add(parser, "bound", "--json", "--quiet")
    return parser
