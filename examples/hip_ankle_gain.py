"""Does a slower actuator, or a shorter sole, explain the thesis's larger hip-ankle gain on the real robot?

On TULip the hip-ankle strategy took 18 % more than the ankle strategy (Table 9-3: 3.9 -> 4.6 N s);
in the experiment-grade simulation (``tulip-qp experiment``, every effect on) it takes 8.5 %. The
series-elastic actuators are what the thesis blames for its robot's losses, and the model's speed
is fitted, not measured in closed loop. This searches the largest rod hit of ``vmc-ankle`` and
``vmc-hip-ankle`` (the experiment's gains and effects) with the declared actuator as fitted and
slower: the small-signal torque loop at 8 and 6 Hz instead of 12.2, and the motor's speed limit at
1.2 and 0.8 rad/s instead of 1.67; and with the sole's toe 10 and 20 mm nearer the ankle (a
rounded or compliant toe that the CoP cannot reach; the URDF's toe frame moved, in a temporary
copy), and prints both limits and the hip-ankle gain::

    python examples/hip_ankle_gain.py [--engines pinocchio mujoco] [--json PATH]
"""

from __future__ import annotations

import tempfile
from dataclasses import replace
from pathlib import Path

from tulip_qp.experiment import Effects, job
from tulip_qp.hardware.actuators import SeaParameters
from tulip_qp.model import resolve_urdf
from tulip_qp.study import Table, parse_study, study_parser, write_json
from tulip_qp.sweep import run_sweep

#: label -> (the declared actuator, how much nearer the ankle the toe is, m)
VARIANTS = {
    "as fitted": (SeaParameters(), 0.0),
    "torque loop 8 Hz": (SeaParameters(torque_bandwidth=8.0), 0.0),
    "torque loop 6 Hz": (SeaParameters(torque_bandwidth=6.0), 0.0),
    "motor 1.2 rad/s": (SeaParameters(motor_speed_limit=1.2), 0.0),
    "motor 0.8 rad/s": (SeaParameters(motor_speed_limit=0.8), 0.0),
    "toe 10 mm nearer": (SeaParameters(), 0.01),
    "toe 20 mm nearer": (SeaParameters(), 0.02),
}
CONTROLLERS = ("vmc-ankle", "vmc-hip-ankle")
TABLE = Table(
    {"engine": "<9", "variant": "<17", "vmc-ankle": ">9.2f", "vmc-hip-ankle": ">13.2f", "gain": ">6"},
    last="(N s; Table 9-3 on TULip: 3.90, 4.60, +18 %)",
)


def main() -> None:
    parser = study_parser(__doc__)
    parser.add_argument("--engines", nargs="+", default=["pinocchio", "mujoco"], choices=["pinocchio", "mujoco"])
    args = parse_study(parser)
    with tempfile.TemporaryDirectory() as folder:
        keys, jobs = [], []
        for engine in args.engines:
            for label, (sea, inset) in VARIANTS.items():
                model = "tulip" if inset == 0.0 else shorter_toe(Path(folder), inset)
                for controller in CONTROLLERS:
                    base = job("tulip", controller, Effects.all(), engine)
                    jobs.append(replace(base, model=model, config=replace(base.config, sea=sea)))
                    keys.append((engine, label, controller))
        results = run_sweep(jobs, show_progress=False)
    limits = {key: result.max_impulse_Ns for key, result in zip(keys, results, strict=True)}
    print(TABLE.header)
    rows = []
    for engine in args.engines:
        for label in VARIANTS:
            ankle, hip_ankle = (limits[(engine, label, controller)] for controller in CONTROLLERS)
            gain = 100.0 * (hip_ankle / ankle - 1.0)
            rows.append({"engine": engine, "variant": label, "vmc-ankle": ankle, "vmc-hip-ankle": hip_ankle})
            rows[-1]["gain_pct"] = gain
            print(TABLE.line(engine, label, ankle, hip_ankle, f"{gain:+.1f}%"))
    write_json(rows, args.json)


def shorter_toe(folder: Path, inset: float) -> str:
    """A copy of tulip.urdf in ``folder`` with its toe frame ``inset`` m nearer the ankle; its path."""
    text = resolve_urdf("tulip").read_text()
    toe = '<parent link="foot"/><child link="toe"/>\n    <origin xyz="0.138 0 0"'
    if toe not in text:
        raise ValueError("tulip.urdf's toe frame is not where this study expects it")
    path = folder / f"tulip_toe_{round(inset * 1000)}mm.urdf"
    path.write_text(text.replace(toe, toe.replace("0.138", f"{0.138 - inset:.3f}")))
    return str(path)


if __name__ == "__main__":
    main()
