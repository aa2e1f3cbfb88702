"""Time per control step of each controller and QP backend, over the states of a real push run.

One step = everything the controller does for one (q, v): all Pinocchio
calls, the QP assembly and the solve. States come from a ``vmc-hip-ankle``
run of a push (default 5 N s at the ``push`` frame), so the QP sees the
active sets of a real recovery. Prints median and 99th percentile (us)::

    python benchmarks/bench_control_step.py [--models dipm tulip] [--impulse 5.0] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from tulip_qp.controllers import make_controller
from tulip_qp.controllers.qp_solver import available_backends
from tulip_qp.model import load_robot
from tulip_qp.posture import equilibrium_posture
from tulip_qp.push import GaussianPush
from tulip_qp.simulation import Simulator


def push_states(model: str, impulse: float, duration: float) -> tuple[np.ndarray, np.ndarray]:
    """(q, v) of every control step of a vmc-hip-ankle push run."""
    robot = load_robot(model)
    simulator = Simulator(robot)
    controller = make_controller("vmc-hip-ankle", robot)
    q0 = equilibrium_posture(robot, controller, None, simulator.stop_torque)
    log = simulator.run(controller, GaussianPush.from_impulse(impulse), q0, duration=duration)
    return log.q, log.v


def time_controller(controller, states: tuple[np.ndarray, np.ndarray], repeats: int) -> np.ndarray:
    """Per-step wall times (s), the state sequence played ``repeats`` times in order (warm starts as in a run)."""
    qs, vs = states
    times = []
    for _ in range(repeats):
        controller.reset()
        for q, v in zip(qs, vs, strict=True):
            start = time.perf_counter()
            controller(q, v)
            times.append(time.perf_counter() - start)
    return np.array(times)


def main(argv: list[str] | None = None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models", nargs="+", default=["dipm", "tulip"])
    parser.add_argument("--impulse", type=float, default=5.0, help="push of the recorded run (N s)")
    parser.add_argument("--duration", type=float, default=1.0, help="recorded run length (s)")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--json", type=str, default=None, help="write the rows as JSON")
    args = parser.parse_args(argv)
    rows = []
    for model in args.models:
        robot = load_robot(model)
        states = push_states(model, args.impulse, args.duration)
        variants = [("vmc-ankle", None), ("vmc-hip-ankle", None)]
        variants += [(name, backend) for name in ("qp-ankle", "qp") for backend in available_backends()]
        for name, backend in variants:
            options = {} if backend is None else {"solver": backend}
            controller = make_controller(name, robot, **options)
            times = time_controller(controller, states, args.repeats) * 1e6
            rows.append(
                {
                    "model": model,
                    "controller": name,
                    "backend": backend or "-",
                    "median_us": float(np.median(times)),
                    "p99_us": float(np.percentile(times, 99)),
                    "steps": int(len(times)),
                }
            )
            print(
                f"{model:<6} {name:<14} {backend or '-':<9} median {rows[-1]['median_us']:8.1f} us"
                f"   p99 {rows[-1]['p99_us']:8.1f} us",
                flush=True,
            )
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(rows, handle, indent=2)
    return rows


if __name__ == "__main__":
    main()
