"""What one access to a Pinocchio object costs from Python, beside the dynamics calls it serves.

The plants and the run loop read frames, placements and forces from Pinocchio's bindings at every
step; each read builds a Python object. This times, on dipm's fixed-foot model at a random
configuration, the median over ``--repeat`` batches of 20 000 calls of: a frame, a placement, an
SE3 product, a new ``Force``, ABA without external forces, and ABA with the external forces as a
Python list and as a ``StdVec_Force`` (which Pinocchio takes as it is)::

    python benchmarks/bench_pinocchio_access.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import statistics
import timeit

import numpy as np
import pinocchio as pin

from tulip_qp.model import load_robot


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0], allow_abbrev=False)
    parser.add_argument("--repeat", type=int, default=5, help="batches of 20 000 calls (default 5)")
    args = parser.parse_args()
    if not 1 <= args.repeat <= 100:
        parser.error(f"--repeat must be in 1..100, got {args.repeat}")
    robot = load_robot("dipm")
    model, data = robot.model, robot.data()
    q = np.random.default_rng(0).uniform(-0.3, 0.3, model.nq)
    v, tau = 0.1 * q, np.ones(model.nq)
    pin.forwardKinematics(model, data, q)
    frame_id, joint = robot.frame_ids["push"], model.frames[robot.frame_ids["push"]].parentJoint
    placement = model.frames[frame_id].placement
    as_list = [pin.Force.Zero() for _ in range(model.njoints)]
    as_vector = pin.StdVec_Force()
    as_vector.extend(pin.Force.Zero() for _ in range(model.njoints))
    calls = {
        "model.frames[i]": lambda: model.frames[frame_id],
        "data.oMi[j]": lambda: data.oMi[joint],
        "data.oMi[j] * placement": lambda: data.oMi[joint] * placement,
        "pin.Force(linear, angular)": lambda: pin.Force(q[:3] if model.nq >= 3 else np.zeros(3), np.zeros(3)),
        "pin.aba, no external forces": lambda: pin.aba(model, data, q, v, tau),
        "pin.aba, forces as a list": lambda: pin.aba(model, data, q, v, tau, as_list),
        "pin.aba, forces as a StdVec_Force": lambda: pin.aba(model, data, q, v, tau, as_vector),
    }
    number = 20000
    for name, call in calls.items():
        times = [timeit.timeit(call, number=number) / number * 1e6 for _ in range(args.repeat)]
        print(f"{name:<36} median {statistics.median(times):6.2f} us")


if __name__ == "__main__":
    main()
