"""``tulip-qp explain``: each controller's active constraints beside the optimum's, at the bound's impulse.

Registered through :data:`tulip_qp.cli.PLUGINS`; reads the bounds ``tulip-qp bound`` stored (no CasADi
needed) and simulates each controller once (:mod:`tulip_qp.explain.optimum`).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from tulip_qp.cli_options import add, subcommand


def cmd_explain(args: argparse.Namespace) -> int:
    """Explain every (model, controller); print the differences, write the JSON and the figures."""
    from tulip_qp.cli import check_output
    from tulip_qp.explain.optimum import explain, plot_timelines

    if args.bound_dir is not None and not args.bound_dir.strip():  # a missing folder: no stored bound, below
        raise ValueError("--bound-dir is empty: give the folder of the stored bounds")
    check_output(args.json, "--json")
    check_output(args.out, "--out", directory=True)
    results = []
    stream = sys.stderr if args.json == "-" else sys.stdout
    for model in args.models:
        for controller in args.controllers:
            try:
                result = explain(model, controller, args.bound_dir)
            except LookupError as error:  # no stored bound: the message names the command that computes it
                raise ValueError(str(error).strip("'\"")) from error
            print(
                f"{model} {controller} at the bound's {result['impulse_Ns']:.2f} N s (hip {result['hip']}): "
                f"{result['outcome']}",
                file=stream,
            )
            for line in result["differences"] or ["no difference in the active constraints"]:
                print(f"  {line}", file=stream)
            if args.out is not None:
                result["figure"] = str(plot_timelines(result, Path(args.out) / f"explain_{model}_{controller}.png"))
            results.append(result)
    if args.json == "-":
        print(json.dumps(results, indent=2))
    elif args.json is not None:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
    return 0


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``explain`` subcommand to an argparse subparsers object."""
    parser = subcommand(
        subparsers,
        cmd_explain,
        "each controller's active constraints beside the optimum's at the bound's impulse",
        "Run each controller at its stored bound's impulse (the hip-locked bound for *-ankle) and set "
        "the constraints it had active, step by step, beside those of the optimal motion, up to its fall.",
    )
    add(parser, "explain", "--models", "--controllers", "--bound-dir", "--json")
    add(parser, "explain", "--out", out="folder for one timeline figure per (model, controller)")
    return parser
