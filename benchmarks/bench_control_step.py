"""Time per control step of each controller and QP backend, over the states of a real push run.

One step = everything the controller does for one (q, v): the Pinocchio pass, the momentum observer,
the mode logic, the QP assembly and the solve (and the retry/relaxed/fallback path when a solve
fails). States come from a ``vmc-hip-ankle`` run of a push (default 5 N s at the ``push`` frame), so
the QP sees the active sets of a real recovery. Prints median and 99th percentile (us); the default
backend's rows have ``"default": true`` in the JSON. Also: the split of a default ``qp`` step into
Pinocchio (state and observer), assembly and solve, and the wall time of a 3 s fixed-foot push
simulation with ``qp`` in the loop::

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
from tulip_qp.simulation import Simulator, simulate

DEFAULT_BACKEND = "daqp"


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


class _Timed:
    """Wraps a bound method and adds its wall time (s) to ``totals[label]``."""

    def __init__(self, method, totals: dict, label: str) -> None:
        self.method, self.totals, self.label = method, totals, label

    def __call__(self, *args, **kwargs):
        start = time.perf_counter()
        result = self.method(*args, **kwargs)
        self.totals[self.label] += time.perf_counter() - start
        return result


def step_split(robot, states: tuple[np.ndarray, np.ndarray]) -> dict:
    """Mean time per step (us) of the default ``qp`` step's parts, by wrapping its pieces with timers."""
    controller = make_controller("qp", robot)
    totals = {"pinocchio_state": 0.0, "observer": 0.0, "assembly": 0.0, "solve": 0.0, "whole_step": 0.0}
    controller.state.update = _Timed(controller.state.update, totals, "pinocchio_state")
    controller.observer.update = _Timed(controller.observer.update, totals, "observer")
    controller.problem.assemble = _Timed(controller.problem.assemble, totals, "assembly")
    controller.solver.solve = _Timed(controller.solver.solve, totals, "solve")
    qs, vs = states
    controller.reset()
    for q, v in zip(qs, vs, strict=True):
        start = time.perf_counter()
        controller(q, v)
        totals["whole_step"] += time.perf_counter() - start
    split = {label: 1e6 * total / len(qs) for label, total in totals.items()}
    split["rest"] = split["whole_step"] - sum(split[k] for k in ("pinocchio_state", "observer", "assembly", "solve"))
    return split


def simulation_time(robot, impulse: float, repeats: int = 3) -> float:
    """Best wall time (s) of a 3 s fixed-foot push simulation with ``qp`` in the loop."""
    best = float("inf")
    for _ in range(repeats):
        controller = make_controller("qp", robot)
        start = time.perf_counter()
        simulate(robot, controller, GaussianPush.from_impulse(impulse), duration=3.0)
        best = min(best, time.perf_counter() - start)
    return best


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models", nargs="+", default=["dipm", "tulip"])
    parser.add_argument("--impulse", type=float, default=5.0, help="push of the recorded run (N s)")
    parser.add_argument("--duration", type=float, default=1.0, help="recorded run length (s)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", type=str, default=None, help="write the rows as JSON")
    args = parser.parse_args(argv)
    rows, splits, simulations = [], {}, {}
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
                    "default": backend in (None, DEFAULT_BACKEND),
                    "median_us": float(np.median(times)),
                    "p99_us": float(np.percentile(times, 99)),
                    "steps": int(len(times)),
                }
            )
            print(
                f"{model:<6} {name:<14} {backend or '-':<9} median {rows[-1]['median_us']:8.1f} us"
                f"   p99 {rows[-1]['p99_us']:8.1f} us{'   (default)' if rows[-1]['default'] else ''}",
                flush=True,
            )
        splits[model] = step_split(robot, states)
        print(f"{model:<6} qp step split (us): " + ", ".join(f"{k} {v:.1f}" for k, v in splits[model].items()))
        simulations[model] = simulation_time(robot, args.impulse)
        print(f"{model:<6} 3 s fixed-foot push simulation with qp: {simulations[model]:.3f} s", flush=True)
    report = {"steps": rows, "qp_step_split_us": splits, "simulation_3s_qp_s": simulations}
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(report, handle, indent=2)
    return report


if __name__ == "__main__":
    main()
