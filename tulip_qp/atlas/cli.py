"""``tulip-qp atlas``: every combination's largest allowable push, computed on Dask.

Registered through :data:`tulip_qp.cli.PLUGINS`; Dask is imported only when the command runs, so
the rest of the command line works without it.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from tulip_qp.atlas.grid import DIRECTIONS, build_grid
from tulip_qp.controllers import CONTROLLERS
from tulip_qp.controllers.gains import PRESETS
from tulip_qp.push import DEFAULT_SIGMA
from tulip_qp.simulation import CONTACTS, ENGINES


def _grid(args: argparse.Namespace) -> list:
    """The jobs of the command's options (:func:`~tulip_qp.atlas.grid.build_grid`)."""
    return build_grid(
        args.models,
        args.controllers,
        args.push_heights,
        args.directions,
        args.gains,
        solver=args.solver,
        sigma=args.sigma,
        step=args.step,
        maximum=args.max_impulse,
        tolerance=args.tolerance,
        contact=args.contact,
        engine=args.engine,
    )


def _write(args: argparse.Namespace, run, workers: int) -> list[Path]:
    """Write the table, the ranking, the run's summary, the JSON and the figures; print the ranking."""
    from tulip_qp.atlas.table import atlas_rows, ranking, ranking_markdown, write_csv, write_json
    from tulip_qp.viz.atlas_plots import save_atlas_figures

    out = Path(args.out)
    bounds = None
    if args.bound:
        from tulip_qp.atlas.bound import bound_columns

        bounds = bound_columns(run.records, args.bound_dir)
    rows = atlas_rows(run.records, bounds)
    table = ranking_markdown(ranking(rows))
    paths = [write_csv(rows, out / "atlas.csv"), out / "ranking.md", out / "run.json"]
    paths[1].write_text(table)
    summary = {"jobs": len(run.records), "computed": run.computed, "cached": run.cached, "failed": run.failed}
    summary |= {"wall_s": round(run.wall_s, 1), "workers": workers, "scheduler": args.scheduler or "local"}
    paths[2].write_text(json.dumps(summary, indent=2) + "\n")
    if args.json:
        paths.append(write_json(rows, args.json))
    paths += save_atlas_figures(rows, args.figures or out)
    print(table, end="")
    for row in rows:
        if row["status"] != "ok":
            print(
                f"  {row['status']}: {row['model']} {row['controller']} {row['gains']} {row['direction']} "
                f"{row['push_point']}: {row['error']}"
            )
    return paths


def cmd_atlas(args: argparse.Namespace) -> int:
    """Build the grid, run it (cache first), write the table, the ranking and the figures."""
    from tulip_qp.atlas.run import dask_client, require_dask, run_atlas
    from tulip_qp.cli import check_output

    require_dask()
    check_output(args.out, "--out", directory=True)
    check_output(args.figures, "--figures", directory=True)
    check_output(args.json, "--json")
    if args.timeout is not None and not args.timeout > 0.0:
        raise ValueError(f"--timeout must be > 0 s, got {args.timeout}")
    if args.engine == "mujoco":
        import mujoco  # noqa: F401 - fail here, with the CLI's one-line error, if it is not installed
    if args.bound:
        import tulip_qp.atlas.bound  # noqa: F401 - here, before any search, if tulip_qp.optimal is missing
    if args.bound_dir is not None and not Path(args.bound_dir).is_dir():
        raise ValueError(f"--bound-dir {args.bound_dir}: no such folder of stored bounds (tulip-qp bound --cache-dir)")
    jobs = _grid(args)
    cache = Path(args.out) / "cache"
    try:
        with dask_client(args.scheduler, args.workers) as client:
            workers = len(client.scheduler_info()["workers"])
            if not args.quiet:
                where = args.scheduler or "a local cluster"
                print(f"atlas: {len(jobs)} jobs on {where} of {workers} worker(s)", file=sys.stderr)
            run = run_atlas(jobs, cache, client, timeout=args.timeout, show_progress=not args.quiet)
    except KeyboardInterrupt:
        print(
            f"tulip-qp atlas: interrupted; the finished searches are in {cache}, the same command resumes from them",
            file=sys.stderr,
        )
        return 130
    paths = _write(args, run, workers)
    print(
        f"atlas: {len(jobs)} jobs, {run.computed} computed, {run.cached} from the cache, {run.failed} failed, "
        f"{run.wall_s:.1f} s on {workers} worker{'s' if workers != 1 else ''}"
    )
    for path in paths:
        print(f"wrote {path}")
    return 0


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``atlas`` subcommand to an argparse subparsers object."""
    parser = subparsers.add_parser(
        "atlas",
        help="largest allowable push over models, controllers, push heights, directions and gains (Dask)",
        description="Every combination's largest allowable impulse, searched on a Dask cluster (a local one by "
        "default), cached in OUT/cache so that an interrupted atlas resumes and a rerun is free; writes "
        "OUT/atlas.csv (one row per combination), OUT/ranking.md, OUT/run.json and the figures. "
        "Needs Dask: pip install -e '.[atlas]'.",
    )
    parser.add_argument("--models", nargs="+", default=["dipm"], help="dipm, tulip or URDF paths (default: dipm)")
    parser.add_argument(
        "--controllers", nargs="+", default=list(CONTROLLERS), choices=CONTROLLERS, help="(default: all)"
    )
    parser.add_argument(
        "--push-heights",
        nargs="+",
        default=["push"],
        help="push points: heights above the hip in m on the trunk, or frames on the trunk (default: push)",
    )
    parser.add_argument(
        "--directions", nargs="+", default=list(DIRECTIONS), choices=tuple(DIRECTIONS), help="(default: both)"
    )
    parser.add_argument(
        "--gains",
        nargs="+",
        default=["table-7-2"],
        choices=sorted(PRESETS),
        help="VMC gain presets (default table-7-2)",
    )
    parser.add_argument("--solver", default="daqp", help="QP backend of the qp controllers (default: daqp)")
    parser.add_argument("--sigma", type=float, default=DEFAULT_SIGMA, help="Gaussian push width in s (default 0.08/6)")
    parser.add_argument(
        "--step", type=float, default=0.16, help="width of the start bracket from the estimate in N s (default 0.16)"
    )
    parser.add_argument("--max-impulse", type=float, default=20.0, help="largest impulse tried in N s (default 20)")
    parser.add_argument("--tolerance", type=float, default=0.01, help="bisection tolerance in N s (default 0.01)")
    parser.add_argument("--contact", default="fixed", choices=CONTACTS, help="fixed or foot (default fixed)")
    parser.add_argument("--engine", default="pinocchio", choices=ENGINES, help="physics engine (default pinocchio)")
    parser.add_argument(
        "--workers", type=int, default=None, help="worker processes of the local cluster (default: the core count)"
    )
    parser.add_argument(
        "--scheduler", default=None, help="address of a running Dask scheduler, e.g. tcp://host:8786 (default: local)"
    )
    parser.add_argument(
        "--timeout", type=float, default=None, help="time limit of each search in s, checked between pushes"
    )
    parser.add_argument(
        "--bound", action="store_true", help="add the stored bounds of tulip-qp bound (fixed foot) to each row"
    )
    parser.add_argument(
        "--bound-dir", type=Path, default=None, help="where tulip-qp bound stored them (default: results/bounds)"
    )
    parser.add_argument("--out", required=True, help="folder of atlas.csv, ranking.md, run.json and cache/")
    parser.add_argument("--figures", default=None, help="folder of the figures (default: --out)")
    parser.add_argument("--json", default=None, help="also write the rows as a JSON list to this file")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(func=cmd_atlas)
    return parser
