"""``tulip-qp simple-models``: Table 5-5 and Appendix A of the thesis from :mod:`tulip_qp.simple_models`."""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict
from pathlib import Path

from tulip_qp.push import DEFAULT_SIGMA
from tulip_qp.simple_models import (
    SimpleModelParams,
    largest_impulse_ipfm,
    largest_impulse_ipm,
    lipfm_margin,
    locked_joint_impulse,
)
from tulip_qp.thesis import THESIS_IMPROVEMENT_PCT, THESIS_IPFM_NS, THESIS_IPM_NS, THESIS_LOCKED_JOINT_NS
from tulip_qp.viz.simple_model_plots import write_figures


def _params_for(model: str) -> SimpleModelParams:
    if model == "thesis":
        return SimpleModelParams.thesis()
    from tulip_qp.model import load_robot

    return SimpleModelParams.from_robot(load_robot(model))


def results(params: SimpleModelParams, sigma: float = DEFAULT_SIGMA) -> dict:
    """Table 5-5 and Appendix A for ``params`` with the thesis's values, as a JSON-ready dict."""
    margin, t_max = lipfm_margin(params)
    ipm = largest_impulse_ipm(params, sigma)
    ipfm = largest_impulse_ipfm(params, sigma)
    return {
        "locked_joint_Ns": locked_joint_impulse(params),
        "ipm_Ns": ipm,
        "ipfm_Ns": ipfm,
        "improvement_pct": 100.0 * (ipfm / ipm - 1.0),
        "lipfm_P_m": margin,
        "T_max_s": t_max,
        "sigma_s": sigma,
        "resolution_Ns": 0.01,
        "thesis_locked_joint_Ns": THESIS_LOCKED_JOINT_NS,
        "thesis_ipm_Ns": THESIS_IPM_NS,
        "thesis_ipfm_Ns": THESIS_IPFM_NS,
        "thesis_improvement_pct": THESIS_IMPROVEMENT_PCT,
        "params": asdict(params),
    }


def format_table(res: dict, model: str) -> str:
    """Table 5-5 (and eq. A-6) beside the thesis's values."""
    rows = [
        f"Table 5-5, largest forward push at the CoM [N s]; model '{model}', Gaussian push sigma = "
        f"{res['sigma_s']:.5f} s (+-3 sigma = {6 * res['sigma_s']:.3f} s), resolution {res['resolution_Ns']} N s",
        f"{'':28s}{'this code':>12s}{'thesis':>10s}{'difference':>12s}",
    ]
    for label, key, thesis in (
        ("Ankle strategy (IPM)", "ipm_Ns", THESIS_IPM_NS),
        ("Hip-ankle strategy (IPFM)", "ipfm_Ns", THESIS_IPFM_NS),
        ("Locked joints (eq. A-6)", "locked_joint_Ns", THESIS_LOCKED_JOINT_NS),
    ):
        rows.append(f"{label:28s}{res[key]:12.2f}{thesis:10.2f}{100 * (res[key] / thesis - 1):+11.1f}%")
    rows.append(f"{'Improvement IPFM / IPM':28s}{res['improvement_pct']:+11.1f}%{THESIS_IMPROVEMENT_PCT:+9.1f}%")
    rows.append(f"LIPFM: P = {res['lipfm_P_m'] * 1e3:.2f} mm (eq. 5-16), T_max = {res['T_max_s']:.4f} s (eq. 5-17)")
    return "\n".join(rows)


def cmd_simple_models(args: argparse.Namespace) -> int:
    """Run ``tulip-qp simple-models``: print Table 5-5, optionally write JSON and figures."""
    from tulip_qp.cli import check_output

    check_output(args.json, "--json")
    check_output(args.out, "--out", directory=True)
    params = _params_for(args.model)
    res = results(params, args.sigma)
    res["model"] = args.model
    print(format_table(res, args.model))
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(res, indent=2))
    if args.out:
        from tulip_qp.cli_options import print_written

        print_written(write_figures(params, args.out, limits=(res["ipm_Ns"], res["ipfm_Ns"]), sigma=args.sigma))
    return 0


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``simple-models`` subcommand to an argparse subparsers object."""
    from tulip_qp.cli_options import add, subcommand

    parser = subcommand(
        subparsers,
        cmd_simple_models,
        "thesis chapter 5: LIPM/LIPFM regions, IPM/IPFM push limits, Appendix A",
        "Largest forward push at the CoM of the IPM (ankle strategy) and IPFM (bang-bang flywheel), "
        "the LIPFM band and the locked-joint bound (eq. A-6), beside the thesis's Table 5-5.",
    )
    add(
        parser,
        "simple-models",
        "--model",
        "--sigma",
        "--out",
        "--json",
        model="thesis (Tables 5-1..5-4, default), dipm, tulip or a URDF path (parameters from the URDF)",
        sigma="Gaussian push width in s (default 0.08/6: +-3 sigma spans the thesis's 0.08 s push)",
        out="folder for figures 5-2, 5-8, 5-9 (PNG and PDF)",
    )
    return parser
