"""Does a slower actuator explain the thesis's larger hip-ankle gain on the real robot?

On TULip the hip-ankle strategy took 18 % more than the ankle strategy (Table 9-3: 3.9 -> 4.6 N s);
in the experiment-grade simulation (``tulip-qp experiment``, every effect on) it takes 8.5 %. The
series-elastic actuators are what the thesis blames for its robot's losses, and the model's speed
is fitted, not measured in closed loop. This searches the largest rod hit of ``vmc-ankle`` and
``vmc-hip-ankle`` (the experiment's gains and effects) with the declared actuator as fitted and
slower: the small-signal torque loop at 8 and 6 Hz instead of 12.2, and the motor's speed limit at
1.2 and 0.8 rad/s instead of 1.67, and prints both limits and the hip-ankle gain::

    python examples/hip_ankle_gain.py [--engines pinocchio mujoco] [--json PATH]
"""

from __future__ import annotations

from dataclasses import replace

from tulip_qp.experiment import Effects, job
from tulip_qp.hardware.actuators import SeaParameters
from tulip_qp.study import Table, parse_study, study_parser, write_json
from tulip_qp.sweep import run_sweep

ACTUATORS = {
    "as fitted": SeaParameters(),
    "torque loop 8 Hz": SeaParameters(torque_bandwidth=8.0),
    "torque loop 6 Hz": SeaParameters(torque_bandwidth=6.0),
    "motor 1.2 rad/s": SeaParameters(motor_speed_limit=1.2),
    "motor 0.8 rad/s": SeaParameters(motor_speed_limit=0.8),
}
CONTROLLERS = ("vmc-ankle", "vmc-hip-ankle")
TABLE = Table(
    {"engine": "<9", "actuator": "<17", "vmc-ankle": ">9.2f", "vmc-hip-ankle": ">13.2f", "gain": ">6"},
    last="(N s; Table 9-3 on TULip: 3.90, 4.60, +18 %)",
)


def main() -> None:
    parser = study_parser(__doc__)
    parser.add_argument("--engines", nargs="+", default=["pinocchio", "mujoco"], choices=["pinocchio", "mujoco"])
    args = parse_study(parser)
    keys, jobs = [], []
    for engine in args.engines:
        for label, sea in ACTUATORS.items():
            for controller in CONTROLLERS:
                base = job("tulip", controller, Effects.all(), engine)
                jobs.append(replace(base, config=replace(base.config, sea=sea)))
                keys.append((engine, label, controller))
    limits = {
        key: result.max_impulse_Ns for key, result in zip(keys, run_sweep(jobs, show_progress=False), strict=True)
    }
    print(TABLE.header)
    rows = []
    for engine in args.engines:
        for label in ACTUATORS:
            ankle, hip_ankle = (limits[(engine, label, controller)] for controller in CONTROLLERS)
            gain = 100.0 * (hip_ankle / ankle - 1.0)
            rows.append({"engine": engine, "actuator": label, "vmc-ankle": ankle, "vmc-hip-ankle": hip_ankle})
            rows[-1]["gain_pct"] = gain
            print(TABLE.line(engine, label, ankle, hip_ankle, f"{gain:+.1f}%"))
    write_json(rows, args.json)


if __name__ == "__main__":
    main()
