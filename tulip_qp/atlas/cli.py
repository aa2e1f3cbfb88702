"""``tulip-qp atlas``: every combination's largest allowable push, computed on Dask.

Registered through :data:`tulip_qp.cli.PLUGINS`; Dask is imported only when the command runs, so
the rest of the command line works without it.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from tulip_qp.atlas.grid import build_grid
from tulip_qp.cli_options import add, print_written, subcommand
from tulip_qp.controllers.gains import PRESETS


def _grid(args: argparse.Namespace) -> list:
    """The jobs of the command's options (:func:`~tulip_qp.atlas.grid.build_grid`)."""
    return build_grid(
        args.models,
        args.controllers,
        args.push_heights,
        args.directions,
        args.gain_sets,
        solver=args.solver,
        sigma=args.sigma,
        step=args.step,
        maximum=20.0 if args.max_impulse is None else args.max_impulse,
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
    from tulip_qp.cli import check_input_folder, check_output

    require_dask()
    check_output(args.out, "--out", directory=True)
    check_output(args.figures, "--figures", directory=True)
    check_output(args.json, "--json")
    # a day: a search takes seconds to minutes, and the atlas waits up to this long for each
    if args.timeout is not None and not 0.0 < args.timeout <= 86400.0:
        raise ValueError(f"--timeout must be in (0, 86400] s, got {args.timeout}")
    if args.engine == "mujoco":
        import mujoco  # noqa: F401 - fail here, with the CLI's one-line error, if it is not installed
    if args.bound:
        import tulip_qp.atlas.bound  # noqa: F401 - here, before any search, if tulip_qp.optimal is missing
    check_input_folder(args.bound_dir, "--bound-dir")
    if args.scheduler is not None and not args.scheduler.strip():
        raise ValueError("--scheduler is empty: give a Dask scheduler's address, or leave it out for a local cluster")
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
    print_written(paths)
    return 0


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``atlas`` subcommand to an argparse subparsers object."""
    parser = subcommand(
        subparsers,
        cmd_atlas,
        "largest allowable push over models, controllers, push heights, directions and gains (Dask)",
        "Every combination's largest allowable impulse, searched on a Dask cluster (a local one by "
        "default), cached in OUT/cache so that an interrupted atlas resumes and a rerun is free; writes "
        "OUT/atlas.csv (one row per combination), OUT/ranking.md, OUT/run.json and the figures. "
        "Needs Dask: pip install -e '.[atlas]'.",
    )
    add(parser, "atlas", "--models", "--controllers")
    parser.add_argument(
        "--push-heights",
        nargs="+",
        default=["push"],
        help="push points: heights above the hip in m on the trunk, or frames on the trunk (default: push)",
    )
    add(parser, "atlas", "--directions")
    parser.add_argument(
        "--gain-sets",
        nargs="+",
        default=["table-7-2"],
        choices=sorted(PRESETS),
        help="VMC gain presets, several (default table-7-2)",
    )
    add(parser, "atlas", "--solver", "--sigma", "--step", "--max-impulse")
    parser.add_argument("--tolerance", type=float, default=0.01, help="bisection tolerance in N s (default 0.01)")
    add(
        parser,
        "atlas",
        "--contact",
        "--engine",
        "--workers",
        workers="worker processes of the local cluster (default: all cores)",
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
    add(parser, "atlas", "--bound-dir")
    parser.add_argument("--out", required=True, help="folder of atlas.csv, ranking.md, run.json and cache/")
    parser.add_argument("--figures", default=None, help="folder of the figures (default: --out)")
    add(parser, "atlas", "--json", "--quiet", json="also write the rows as a JSON list to this file")
    return parser
