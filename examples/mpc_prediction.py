"""Predicted against realised: the plans of ``mpc`` during a push, drawn over the run that followed.

Runs ``mpc`` on dipm with a 6.4 N s push at the ``push`` frame (about 5 s), keeps every plan, and
draws the realised ankle and hip angles and the ICP with the plans that started at a few times
(thin lines, from where each was used) into ``figures/mpc_prediction.png``::

    python examples/mpc_prediction.py [--model dipm] [--impulse 6.4] [--out figures/mpc_prediction.png]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from tulip_qp.controllers.mpc import MpcController  # noqa: E402
from tulip_qp.model import load_robot  # noqa: E402
from tulip_qp.posture import equilibrium_posture  # noqa: E402
from tulip_qp.push import GaussianPush  # noqa: E402
from tulip_qp.simulation import Simulator  # noqa: E402

#: Start times (s) of the plans drawn.
SHOWN = (0.12, 0.16, 0.24, 0.4, 0.7)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--model", default="dipm")
    parser.add_argument("--impulse", type=float, default=6.4)
    parser.add_argument("--duration", type=float, default=1.6)
    parser.add_argument("--out", default="figures/mpc_prediction.png")
    args = parser.parse_args()
    robot = load_robot(args.model)
    controller = MpcController(robot, hip_locked=False, record=True)
    simulator = Simulator(robot)
    q0 = equilibrium_posture(robot, controller, controller.icp_desired, simulator.stop_torque)
    log = simulator.run(controller, GaussianPush.from_impulse(args.impulse), q0, duration=args.duration)
    terminal = controller.planner.terminal
    dt = controller.dt
    figure, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    labels = ("ankle angle [rad]", "hip angle [rad]", "ICP (LIPM) [m]")
    realised_icp = [terminal.evaluate(q, v)[0] for q, v in zip(log.q, log.v, strict=True)]
    realised = (log.q[:, robot.ankle], log.q[:, robot.hip], realised_icp)
    for axis, values, label in zip(axes, realised, labels, strict=True):
        axis.plot(log.t, values, color="black", linewidth=2.0, label="realised")
        axis.set_ylabel(label)
    starts = {start: plan for start, plan in controller.plans}
    for shown in SHOWN:
        start = int(round(shown / dt))
        if start not in starts:
            continue
        plan = starts[start]
        times = start * dt + plan.times
        icp = [terminal.evaluate(q, v)[0] for q, v in zip(plan.q, plan.v, strict=True)]
        for axis, values in zip(axes, (plan.q[:, robot.ankle], plan.q[:, robot.hip], icp), strict=True):
            axis.plot(times, values, linewidth=1.0, label=f"plan used from {shown:.2f} s")
    axes[2].axhline(terminal.upper, color="grey", linestyle=":", label="ICP the ankle can hold")
    axes[0].set_title(
        f"{args.model} mpc, {args.impulse} N s push: {log.outcome.reason}; plan failures "
        f"{controller.plan_failures}/{controller.plan_count}",
        fontsize=9,
    )
    axes[1].legend(fontsize=7)
    axes[-1].set_xlabel("t [s]")
    figure.tight_layout()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=120)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
