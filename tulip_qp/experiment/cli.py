"""``tulip-qp experiment``: the experiment's tables (and with ``--out`` its figures) from the command line.

Registered through :data:`tulip_qp.cli.PLUGINS`.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from tulip_qp.experiment.figures import experiment_figures
from tulip_qp.experiment.tables import TABLES, format_tables, run_experiment
from tulip_qp.model import load_robot


def cmd_experiment(args: argparse.Namespace) -> int:
    """Run the experiment's tables and print them (with ``--out``, write its figures)."""
    from tulip_qp.cli import check_output, search_cache

    check_output(args.json, "--json")
    check_output(args.out, "--out", directory=True)
    load_robot(args.model)  # here, not in a worker process once the searches have started
    engines = tuple(args.engines)
    if "mujoco" in engines:
        import mujoco  # noqa: F401 - fail here, with the CLI's one-line error, if it is not installed
    rows = run_experiment(
        args.model,
        engines,
        args.sensing_seed,
        args.workers,
        not args.quiet,
        tuple(args.tables),
        cache=search_cache(args),
        full_length=args.full_length,
    )
    print(format_tables(rows))
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(rows, indent=2, default=str))
    if args.out:
        for path in experiment_figures(rows, args.out, args.model, args.workers):
            print(f"wrote {path}")
    return 0


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``experiment`` subcommand."""
    from tulip_qp.cli import add_cache_options
    from tulip_qp.cli_options import add

    parser = subparsers.add_parser(
        "experiment",
        help="the thesis's experiment (chapters 8-10) in an experiment-grade simulation",
        description="Largest allowable rod impulse with every effect of the real robot on, one effect at a time, "
        "and the QP in the same simulation, beside Table 9-3.",
    )
    add(parser, "experiment", "--model", model="tulip (default: the thesis's experiment is on it), dipm or a URDF path")
    add(parser, "experiment", "--engines", engines="engines of the QP table (default: both)")
    parser.add_argument(
        "--tables", nargs="+", default=list(TABLES), choices=TABLES, help="tables to run (default all four)"
    )
    add(parser, "experiment", "--sensing-seed", "--workers")
    add_cache_options(parser, "experiment")
    add(
        parser,
        "experiment",
        "--json",
        "--out",
        "--quiet",
        json="write every search as JSON (the sweep's format plus effects)",
        out="folder for Figs. 9-2, 9-4 and 9-6 (PNG and PDF)",
    )
    parser.set_defaults(func=cmd_experiment)
    return parser
