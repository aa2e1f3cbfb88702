"""Why `vmc-ankle` and `mpc` fall standing on Pinocchio's compliant floor, and what stops it.

Each controller stands on dipm's free foot on the compliant contact (2e5 N/m, 300 N s/m per edge,
the defaults), with no push, for 2.5 s, with ideal torque sources and with the series-elastic
actuators of the experiment-grade simulation; `mpc` and `mpc-ankle` also with
``MpcSettings(leg_angle=True)`` (the ankle tracked as the leg's angle to the ground). Printed per
run: the outcome, the foot's largest pitch rate over the last 0.5 s and the ankle torque of steps
50 to 53.

The VMC measures from the ankle (a flat foot on the ground, as the thesis's), and so does the
MPC's tracking of its plan by default: the foot's pitch rate enters the ankle's feedback with the
lever of the whole leg. The foot is light (0.3 kg) and its contact stiff, so one step's torque
changes the foot's rate by more than the rate that caused it, and the torque alternates between
the CoP clip's two ends from the first steps. A torque loop of 10-15 Hz bandwidth cannot follow a
500 Hz alternation, and the robot stands::

    python examples/compliant_floor_chatter.py [--controllers vmc-ankle mpc qp] [--json PATH]
"""

from __future__ import annotations

import numpy as np

from tulip_qp.controllers import CONTROLLERS, make_controller
from tulip_qp.controllers.mpc import MpcSettings
from tulip_qp.model import load_robot
from tulip_qp.push import GaussianPush
from tulip_qp.simulation import SimulationConfig, simulate
from tulip_qp.study import Table, parse_study, study_parser, write_json

TABLE = Table(
    {"controller": "<21", "actuator": "<8", "foot rate": ">9.3f", "ankle torque, steps 50-53": "<30"}, "outcome"
)


def stand(controller: str, actuator: str, leg_angle: bool = False) -> dict:
    """Stand on the compliant floor for 2.5 s with ``actuator`` torque sources; the row printed."""
    robot = load_robot("dipm")
    options = {"settings": MpcSettings(leg_angle=True)} if leg_angle else {}
    config = SimulationConfig(contact="foot", contact_model="compliant", actuator=actuator)
    log = simulate(robot, make_controller(controller, robot, **options), GaussianPush(0.0), config, duration=2.5)
    return {
        "controller": controller + (" (leg angle)" if leg_angle else ""),
        "actuator": actuator,
        "stood": bool(log.outcome.recovered),
        "outcome": log.outcome.reason,
        "foot_pitch_rate_max_rad_s": round(float(np.abs(log.foot_v[-500:, 2]).max()), 4),
        "ankle_torque_steps_50_53_Nm": log.tau_command[50:54, robot.ankle].round(2).tolist(),
    }


def main() -> None:
    parser = study_parser(__doc__)
    parser.add_argument("--controllers", nargs="+", choices=CONTROLLERS, default=["vmc-ankle", "mpc", "qp"])
    args = parse_study(parser)
    variants = [(name, False) for name in args.controllers]
    variants += [(name, True) for name in args.controllers if name.startswith("mpc")]
    rows = [stand(name, actuator, leg) for name, leg in variants for actuator in ("ideal", "sea")]
    print(TABLE.header)
    for row in rows:
        cells = (row["controller"], row["actuator"], row["foot_pitch_rate_max_rad_s"])
        print(TABLE.line(*cells, str(row["ankle_torque_steps_50_53_Nm"]), last=row["outcome"]))
    write_json(rows, args.json)


if __name__ == "__main__":
    main()
