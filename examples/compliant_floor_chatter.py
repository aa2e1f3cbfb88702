"""Why `vmc-ankle` and `mpc` fall standing on Pinocchio's compliant floor, and what stops it.

Each controller stands on dipm's free foot on the compliant contact (2e5 N/m, 300 N s/m per edge,
the defaults), with no push, for 2.5 s, once with ideal torque sources and once with the
series-elastic actuators of the experiment-grade simulation. Printed per run: the outcome, the
foot's largest pitch rate over the last 0.5 s and the ankle torque of steps 50 to 53.

The VMC measures from the ankle (thesis section 6, a flat foot on the ground): the foot's pitch
rate enters its CoM velocity and ICP with the lever of the whole leg. The foot is light (0.3 kg)
and its contact stiff, so one step's torque changes the foot's rate by more than the rate that
caused it: the loop gain across a 1 ms step is above 2 and the torque alternates between the CoP
clip's two ends from the first steps. A torque source of 10-15 Hz bandwidth cannot follow a 500 Hz
alternation, and the robot stands::

    python examples/compliant_floor_chatter.py [--controllers vmc-ankle mpc qp] [--json PATH]
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from tulip_qp.cli import check_output
from tulip_qp.controllers import CONTROLLERS, make_controller
from tulip_qp.model import load_robot
from tulip_qp.push import GaussianPush
from tulip_qp.simulation import SimulationConfig, simulate


def stand(controller: str, actuator: str) -> dict:
    """Stand on the compliant floor for 2.5 s with ``actuator`` torque sources; the row printed."""
    robot = load_robot("dipm")
    config = SimulationConfig(contact="foot", contact_model="compliant", actuator=actuator)
    log = simulate(robot, make_controller(controller, robot), GaussianPush(0.0), config, duration=2.5)
    return {
        "controller": controller,
        "actuator": actuator,
        "stood": bool(log.outcome.recovered),
        "outcome": log.outcome.reason,
        "foot_pitch_rate_max_rad_s": round(float(np.abs(log.foot_v[-500:, 2]).max()), 4),
        "ankle_torque_steps_50_53_Nm": log.tau_command[50:54, robot.ankle].round(2).tolist(),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0], allow_abbrev=False)
    parser.add_argument("--controllers", nargs="+", choices=CONTROLLERS, default=["vmc-ankle", "mpc", "qp"])
    parser.add_argument("--json", default=None, help="write the rows as JSON")
    args = parser.parse_args()
    try:
        check_output(args.json, "--json")
    except ValueError as error:
        parser.error(str(error))
    rows = [stand(controller, actuator) for controller in args.controllers for actuator in ("ideal", "sea")]
    for row in rows:
        print(
            f"{row['controller']:<10} {row['actuator']:<6} foot rate up to {row['foot_pitch_rate_max_rad_s']:.3f} rad/s"
            f" at the end, ankle torque {row['ankle_torque_steps_50_53_Nm']} N m: {row['outcome']}"
        )
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(rows, handle, indent=2)


if __name__ == "__main__":
    main()
