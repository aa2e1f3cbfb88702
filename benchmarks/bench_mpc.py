"""Time per plan of ``mpc`` / ``mpc-ankle`` and per 1 kHz step, over the plans of a real push run.

A push run with the controller in the loop (default 6 N s at the ``push`` frame, 1.5 s) records
the inputs of every plan (the predicted state, the observed push and the warm start); each plan is
then solved again ``--repeat`` times with the same inputs and timed. Prints the median and the 99th
percentile per plan (ms) against the re-planning period, the longest plan at a push's detection
against the time it has (the detection latency), the plan failures of the run, and the
median / p99 of a 1 kHz step without its plan (the QP with the tracking task, us)::

    python benchmarks/bench_mpc.py [--models dipm tulip] [--impulse 6.0] [--repeat 3] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from tulip_qp.controllers.mpc import MpcController
from tulip_qp.model import load_robot
from tulip_qp.posture import equilibrium_posture
from tulip_qp.push import GaussianPush
from tulip_qp.simulation import Simulator


def bench(model: str, hip_locked: bool, impulse: float, duration: float, repeat: int) -> dict:
    """Plan and step timings of one controller on one push run."""
    robot = load_robot(model)
    controller = MpcController(robot, hip_locked)
    planner = controller.planner
    inputs: list[tuple] = []
    solve = planner.solve

    def recording(q, v, external, iterations, foot=None, lead=None):
        guess = None if planner.guess is None else planner.guess.copy()
        inputs.append((q.copy(), v.copy(), external.copy(), iterations, foot, lead, guess))
        return solve(q, v, external, iterations, foot, lead)

    planner.solve = recording
    simulator = Simulator(robot)
    q0 = equilibrium_posture(robot, controller, controller.icp_desired, simulator.stop_torque)
    inputs.clear()
    step_times: list[float] = []
    call = controller.qp.__call__

    def timed(*args, **kwargs):
        start = time.perf_counter()
        tau = call(*args, **kwargs)
        step_times.append(time.perf_counter() - start)
        return tau

    controller.qp = _Timed(controller.qp, timed)
    log = simulator.run(controller, GaussianPush.from_impulse(impulse), q0, duration=duration)
    failures, count = controller.plan_failures, controller.plan_count
    planner.solve = solve
    plan_times = []
    event_times = []  # the plans at a push's detection, which have the detection latency to compute
    for q, v, external, iterations, foot, lead, guess in inputs:
        for _ in range(repeat):
            planner.guess = None if guess is None else guess.copy()
            start = time.perf_counter()
            planner.solve(q, v, external, iterations, foot, lead)
            (plan_times if lead is None or lead >= controller.settings.plan.step else event_times).append(
                time.perf_counter() - start
            )
    plans = np.array(plan_times) * 1e3
    steps = np.array(step_times) * 1e6
    return {
        "model": model,
        "controller": controller.name,
        "impulse_Ns": impulse,
        "recovered": bool(log.outcome.recovered),
        "period_ms": 1e3 * controller.settings.plan.step,
        "horizon_s": float(controller.planner.times[-1]),
        "plans": count,
        "plan_failures": failures,
        "plan_median_ms": float(np.median(plans)),
        "plan_p99_ms": float(np.percentile(plans, 99)),
        "plan_max_ms": float(plans.max()),
        "detection_latency_ms": 1e3 * controller.settings.detection_latency,
        "detection_plan_max_ms": float(1e3 * max(event_times, default=float("nan"))),
        "step_median_us": float(np.median(steps)),
        "step_p99_us": float(np.percentile(steps, 99)),
    }


class _Timed:
    """The controller's QP with its call timed (everything else passed through)."""

    def __init__(self, qp, call) -> None:
        self._qp, self._call = qp, call

    def __call__(self, *args, **kwargs):
        return self._call(*args, **kwargs)

    def __getattr__(self, name):
        return getattr(self._qp, name)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--models", nargs="+", default=["dipm", "tulip"])
    parser.add_argument("--impulse", type=float, default=6.0)
    parser.add_argument("--duration", type=float, default=1.5)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    rows = []
    for model in args.models:
        for hip_locked in (False, True):
            row = bench(model, hip_locked, args.impulse, args.duration, args.repeat)
            rows.append(row)
            print(
                f"{model:6} {row['controller']:9} period {row['period_ms']:.0f} ms: plan median "
                f"{row['plan_median_ms']:.2f} ms, p99 {row['plan_p99_ms']:.2f} ms, max {row['plan_max_ms']:.2f} ms; "
                f"at the detection {row['detection_plan_max_ms']:.2f} ms of {row['detection_latency_ms']:.0f}; "
                f"failed {row['plan_failures']}/{row['plans']}; 1 kHz step median {row['step_median_us']:.0f} us, "
                f"p99 {row['step_p99_us']:.0f} us"
            )
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
