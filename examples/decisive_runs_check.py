"""Experiment-grade rod hits run decisively and at full length: do the verdicts agree?

Every effect of the thesis's experiment on (free foot, series-elastic actuators, TULip's sensing, the
rod; :mod:`tulip_qp.experiment`), on ``tulip.urdf``, for rod impulses below, near and above each
controller's experiment limit; prints both verdicts and the wall time of each run::

    python examples/decisive_runs_check.py [--engines pinocchio mujoco]
"""

from __future__ import annotations

import argparse
import time

from tulip_qp.experiment import Effects, job
from tulip_qp.hardware.rod import DisturbanceRod, distance_for_impulse
from tulip_qp.sweep import Evaluator

#: Rod impulses (N s, eq. 8-6) per controller: below, near and above its experiment-grade limit.
IMPULSES = {"vmc-hip-ankle": (3.0, 4.0, 4.6), "qp": (1.0, 3.0, 4.6), "mpc": (3.0, 4.5)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--engines", nargs="+", default=["pinocchio", "mujoco"], choices=["pinocchio", "mujoco"])
    args = parser.parse_args()
    disagreements = 0
    for engine in args.engines:
        for controller, impulses in IMPULSES.items():
            search = job("tulip", controller, Effects.all(), engine)
            evaluator = Evaluator(search)
            for impulse in impulses:
                logs, times = [], []
                for decisive in (True, False):
                    rod = DisturbanceRod(distance_for_impulse(impulse, search.rod), search.rod, frame=search.push_frame)
                    start = time.perf_counter()
                    logs.append(evaluator.simulator.run(evaluator.controller, rod, evaluator.q0, decisive=decisive))
                    times.append(time.perf_counter() - start)
                early, full = (log.outcome for log in logs)
                agree = early.recovered == full.recovered
                disagreements += not agree
                print(
                    f"{engine:<9} {controller:<14} {impulse:.2f} N s: decisive {early.recovered} at {early.time:.2f} s"
                    f" ({times[0]:.1f} s), full {full.recovered} at {full.time:.2f} s ({times[1]:.1f} s)"
                    f" {'same' if agree else 'DIFFERENT'} | {early.reason}",
                    flush=True,
                )
    print(f"{disagreements} verdicts differ")


if __name__ == "__main__":
    main()
