"""How the QP's hardware settings were chosen: every setting tried in the experiment-grade simulation.

Largest allowable rod impulse of ``qp`` on ``tulip.urdf`` with every experiment effect on (free
foot, series-elastic actuators, thesis sensing, the rod), for each QP option set tried, and the
single runs that show why the defaults and the MuJoCo runs fail. The set chosen then (ICP gain 10,
the Kalman filter, no observer) is what the QP now derives from the declared hardware
(:mod:`tulip_qp.qp.hardware_settings`, the gain 9.8). About 40 min on 2 cores.

    python examples/qp_hardware_settings.py [--json results/qp_hardware_settings.json]
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from tulip_qp.experiment import Effects, job
from tulip_qp.push import GaussianPush
from tulip_qp.sweep import Evaluator, run_sweep

NO_OBSERVER = {"observe_push": False}
#: (engine, effects, QP options) of every search tried.
SEARCHES = [
    ("pinocchio", Effects.all(), {"icp_gain": 3.0, "acceleration_noise": 3.0, **NO_OBSERVER}),
    (
        "pinocchio",
        Effects.all(),
        {"icp_gain": 3.0, "acceleration_noise": 3.0, "observer_bandwidth": 20.0, "observer_tolerance": 0.01},
    ),
    ("pinocchio", Effects.all(), {"icp_gain": 5.0, "acceleration_noise": 3.0, **NO_OBSERVER}),
    ("pinocchio", Effects.all(), {"icp_gain": 3.0, "acceleration_noise": 10.0, **NO_OBSERVER}),
    ("pinocchio", Effects.all(), {"icp_gain": 10.0, "acceleration_noise": 3.0, **NO_OBSERVER}),
    ("pinocchio", Effects.all(), {"icp_gain": 20.0, "acceleration_noise": 3.0, **NO_OBSERVER}),
    ("pinocchio", Effects.all(), {"icp_gain": 7.0, "acceleration_noise": 1.0, **NO_OBSERVER}),
    (
        "pinocchio",
        Effects.all(),
        {"icp_gain": 10.0, "acceleration_noise": 1.0, "observer_bandwidth": 50.0, "observer_tolerance": 0.01},
    ),
    (
        "pinocchio",
        Effects.all(),
        {"icp_gain": 10.0, "acceleration_noise": 1.0, "observer_bandwidth": 100.0, "observer_tolerance": 0.01},
    ),
    ("pinocchio", Effects.all(), {"icp_gain": 10.0, "acceleration_noise": 1.0, "trunk_weight": 0.01, **NO_OBSERVER}),
    (
        "pinocchio",
        Effects.all(),
        {"icp_gain": 10.0, "acceleration_noise": 1.0, "torque_rate": (150.0, 1.67, 0.01), **NO_OBSERVER},
    ),
    ("pinocchio", Effects(sea=True), {"icp_gain": 10.0, "acceleration_noise": 1.0, **NO_OBSERVER}),
    (
        "pinocchio",
        Effects(sea=True),
        {"icp_gain": 10.0, "acceleration_noise": 1.0, "torque_rate": (150.0, 1.67, 0.01), **NO_OBSERVER},
    ),
    ("pinocchio", Effects(foot=True), {"icp_gain": 10.0, "acceleration_noise": 1.0, **NO_OBSERVER}),
    ("pinocchio", Effects.all(), {"icp_gain": 10.0, "acceleration_noise": 10.0, **NO_OBSERVER}),
    ("pinocchio", Effects.all(), {"icp_gain": 10.0, "acceleration_noise": 30.0, **NO_OBSERVER}),
    ("mujoco", Effects.all(), {"icp_gain": 10.0, "acceleration_noise": 3.0, **NO_OBSERVER}),
    ("mujoco", Effects.all(), {"icp_gain": 10.0, "acceleration_noise": 10.0, **NO_OBSERVER}),
    ("mujoco", Effects.all(), {"icp_gain": 10.0, "acceleration_noise": 30.0, **NO_OBSERVER}),
]
#: (label, engine, effects, QP options or None for the defaults, impulse N s, duration s) of single runs.
RUNS = [
    ("default QP at rest, thesis sensing", "pinocchio", Effects(sensing=True), None, 0.1, 1.0),
    (
        "hardware QP, MuJoCo free foot, filtered velocities",
        "mujoco",
        Effects(foot=True),
        {"icp_gain": 10.0, "acceleration_noise": 1.0, **NO_OBSERVER},
        0.5,
        None,
    ),
    (
        "hardware QP, MuJoCo free foot, true velocities",
        "mujoco",
        Effects(foot=True),
        {"icp_gain": 10.0, **NO_OBSERVER},
        0.5,
        None,
    ),
]


def _job(engine: str, effects: Effects, options: dict | None):
    """The experiment's search with these QP options (None: the QP's defaults)."""
    search = job("tulip", "qp", effects, engine, derived=False)
    return search if options is None else replace(search, controller_options=tuple(sorted(options.items())))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--json", default="results/qp_hardware_settings.json", help="where to write the results")
    parser.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    args = parser.parse_args()
    rows = []
    print("| engine | effects | QP options | largest impulse [N s] | tipped recovered runs | first fall |")
    print("|---|---|---|---|---|---|")
    jobs = [_job(engine, effects, options) for engine, effects, options in SEARCHES]
    for (engine, effects, options), result in zip(SEARCHES, run_sweep(jobs, args.workers, False), strict=True):
        checks = result.checks
        tipped = f"{checks.get('tipped_recovered_runs', '-')} of {checks.get('recovered_runs', 0)}"
        impulse = f"{result.max_impulse_Ns:.2f}"
        print(f"| {engine} | {effects.label} | {options} | {impulse} | {tipped} | {result.fall_reason} |")
        rows.append({"engine": engine, "effects": effects.names, "options": options, "result": result.__dict__})
    for label, engine, effects, options, impulse, duration in RUNS:
        evaluator = Evaluator(replace(_job(engine, effects, options), disturbance="gaussian"))
        log = evaluator.simulator.run(
            evaluator.controller, GaussianPush.from_impulse(impulse), evaluator.q0, duration=duration
        )
        spread = np.round(log.tau_command[-500:].std(axis=0), 1).tolist()
        print(f"{label}: {log.outcome.reason}; torque standard deviation over the last 0.5 s {spread} N m")
        rows.append({"run": label, "reason": log.outcome.reason, "torque_std_Nm": spread})
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(rows, indent=2, default=str))


if __name__ == "__main__":
    main()
