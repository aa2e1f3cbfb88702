"""Wall time of free-foot runs in Pinocchio: a rigid-floor ``qp`` push run and a compliant-floor nudge.

The rigid run is a 3 N s push on dipm, 2 s simulated (4 time steps per control step); the compliant
one a 1e-3 rad/s nudge on the ankle, 0.6 s simulated at 8 substeps on a 2e5 N/m floor (the observer
tests' run). Each is run ``--repeat`` times after one warm-up run; prints the median and the minimum::

    python benchmarks/bench_free_foot.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from tulip_qp.controllers import make_controller
from tulip_qp.model import load_robot
from tulip_qp.posture import equilibrium_posture
from tulip_qp.push import GaussianPush
from tulip_qp.simulation import SimulationConfig, Simulator


def _rigid(robot) -> None:
    controller = make_controller("qp", robot)
    Simulator(robot, SimulationConfig(contact="foot")).run(
        controller, GaussianPush.from_impulse(3.0), equilibrium_posture(robot, controller), duration=2.0
    )


def _compliant(robot) -> None:
    config = SimulationConfig(contact="foot", contact_model="compliant", contact_stiffness=2e5, substeps=8)
    controller = make_controller("qp", robot)
    v0 = np.zeros(robot.nq)
    v0[robot.ankle] = 1e-3
    Simulator(robot, config).run(controller, GaussianPush(0.0), equilibrium_posture(robot, controller), v0, 0.6)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0], allow_abbrev=False)
    parser.add_argument("--repeat", type=int, default=5, help="timed runs of each (default 5)")
    args = parser.parse_args()
    robot = load_robot("dipm")
    for name, run in (("rigid floor, qp, 3 N s, 2 s", _rigid), ("compliant floor, qp, nudge, 0.6 s", _compliant)):
        run(robot)
        times = []
        for _ in range(args.repeat):
            start = time.perf_counter()
            run(robot)
            times.append(time.perf_counter() - start)
        print(f"dipm free foot, {name}: median {statistics.median(times):.3f} s, min {min(times):.3f} s")


if __name__ == "__main__":
    main()
