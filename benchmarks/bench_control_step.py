"""Time per control step of each controller and QP backend, over the states of a real push run.

One step = everything the controller does for one (q, v): the Pinocchio pass, the momentum observer,
the mode logic, the QP assembly and the solve (and the retry/relaxed/fallback path when a solve
fails). States come from a ``vmc-hip-ankle`` run of a push (default 5 N s at the ``push`` frame), so
the QP sees the active sets of a real recovery. Prints median and 99th percentile (us); the default
backend's rows have ``"default": true`` in the JSON. For scale, in the same run, a **bare-bones
step** of the same size: the Pinocchio calls a step needs (all terms, CoM and its Jacobian), the
QP's arrays filled by copies, and ``daqp.solve`` of the default ``qp`` step's own problem; each step
is also given as a ratio to it. Also: the split of a default ``qp`` step into Pinocchio (state and
observer), assembly and solve; the time per 1 ms control step of each plant (fixed foot and free
foot, Pinocchio and MuJoCo) with the torques of a ``qp`` run held; and the wall time of a 3 s
fixed-foot push simulation with ``qp`` in the loop::

    python benchmarks/bench_control_step.py [--models dipm tulip] [--impulse 5.0] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from tulip_qp.controllers import make_controller
from tulip_qp.model import load_robot
from tulip_qp.posture import equilibrium_posture
from tulip_qp.push import GaussianPush
from tulip_qp.qp.solver import available_backends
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


def bare_bones_times(robot, states: tuple[np.ndarray, np.ndarray], repeats: int) -> np.ndarray:
    """Per-step wall times (s) of the least a Python QP step of ``qp``'s size does (module docstring).

    Each step's own QP (recorded by running ``qp`` over the states first) is copied into fixed
    buffers and solved by ``daqp.solve`` from a cold start, after the Pinocchio calls of the state.
    """
    import daqp
    import pinocchio as pin

    controller = make_controller("qp", robot)
    qs, vs = states
    problems = []
    for q, v in zip(qs, vs, strict=True):
        controller(q, v)
        problem = controller.problem
        problems.append([problem.H.copy(), problem.g.copy(), problem.C.copy(), problem.upper_all.copy()])
        problems[-1].append(problem.lower_all.copy())
    buffers = [np.zeros_like(array) for array in problems[0]]
    sense = np.zeros(len(buffers[3]), dtype=np.int32)
    model, data = robot.model, robot.model.createData()
    times = []
    for _ in range(repeats):
        for q, v, arrays in zip(qs, vs, problems, strict=True):
            start = time.perf_counter()
            pin.computeAllTerms(model, data, q, v)
            pin.jacobianCenterOfMass(model, data, q, False)
            for buffer, array in zip(buffers, arrays, strict=True):
                np.copyto(buffer, array)
            sense[:] = 0
            daqp.solve(*buffers, sense)
            times.append(time.perf_counter() - start)
    return np.array(times)


def plant_step_times(robot, impulse: float) -> dict:
    """Median wall time (us) of one 1 ms control step of each plant, in a 1 s closed-loop ``qp`` run of each."""
    from tulip_qp.simulation import SimulationConfig

    medians = {}
    for contact, engine in (("fixed", "pinocchio"), ("foot", "pinocchio"), ("fixed", "mujoco"), ("foot", "mujoco")):
        try:
            simulator = Simulator(robot, SimulationConfig(contact=contact, engine=engine))
        except ImportError:  # mujoco not installed
            continue
        times: list[float] = []
        step = simulator.plant.step

        def timed(tau, t, step=step, times=times):
            start = time.perf_counter()
            report = step(tau, t)
            times.append(time.perf_counter() - start)
            return report

        simulator.plant.step = timed
        controller = make_controller("qp", robot)
        q0 = equilibrium_posture(robot, controller, controller.icp_desired, simulator.stop_torque)
        simulator.run(controller, GaussianPush.from_impulse(impulse), q0, duration=1.0)
        medians[f"{contact}_{engine}"] = 1e6 * float(np.median(times))
    return medians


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
    rows, splits, simulations, plants = [], {}, {}, {}
    for model in args.models:
        robot = load_robot(model)
        states = push_states(model, args.impulse, args.duration)
        reference = float(np.median(bare_bones_times(robot, states, args.repeats))) * 1e6
        rows.append(
            {"model": model, "controller": "bare-bones", "backend": "daqp", "default": False, "median_us": reference}
        )
        print(f"{model:<6} bare-bones step (Pinocchio + array fills + daqp.solve): median {reference:8.1f} us")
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
                    "ratio_to_bare_bones": float(np.median(times)) / reference,
                }
            )
            print(
                f"{model:<6} {name:<14} {backend or '-':<9} median {rows[-1]['median_us']:8.1f} us"
                f"   p99 {rows[-1]['p99_us']:8.1f} us   {rows[-1]['ratio_to_bare_bones']:5.2f} x bare-bones"
                f"{'   (default)' if rows[-1]['default'] else ''}",
                flush=True,
            )
        splits[model] = step_split(robot, states)
        print(f"{model:<6} qp step split (us): " + ", ".join(f"{k} {v:.1f}" for k, v in splits[model].items()))
        plants[model] = plant_step_times(robot, args.impulse)
        print(
            f"{model:<6} plant per 1 ms control step (us): "
            + ", ".join(f"{k} {v:.1f}" for k, v in plants[model].items())
        )
        simulations[model] = simulation_time(robot, args.impulse)
        print(f"{model:<6} 3 s fixed-foot push simulation with qp: {simulations[model]:.3f} s", flush=True)
    report = {
        "steps": rows,
        "qp_step_split_us": splits,
        "plant_step_us": plants,
        "simulation_3s_qp_s": simulations,
    }
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2))
    return report


if __name__ == "__main__":
    main()
