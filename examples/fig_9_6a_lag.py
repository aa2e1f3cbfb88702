"""How far the simulated CoP lags its desired value, against Fig. 9-6a's 0.1 s on TULip.

Thesis section 9-2 (Fig. 9-6a): at the largest allowable hit for the hip-ankle strategy "the
desired CoP quickly increases ... and reaches the support polygon edge. However, the measured CoP
reaches this support polygon edge approximately 0.1 s later"; section 10-1-2 reads the ankle
torque's step rise of about 0.1 s as a bandwidth of 10 Hz. This runs the experiment's hit
(tulip, ``vmc-hip-ankle`` with Table 9-2 gains, every effect on, the rod released at the largest
recovered d_2 of ``tulip-qp experiment``'s Table 1, 0.599 m) in both engines and measures:

- the CoP's lag: from the first step the desired CoP is within ``--near`` of the toe to the first
  step the CoP is;
- the ankle torque's lag: the delay of the applied (spring) torque behind the command that makes
  the two match best over the first 0.6 s (least squares over shifts of up to 0.25 s).

    python examples/fig_9_6a_lag.py [--distance 0.599] [--near 0.002] [--json PATH]
"""

from __future__ import annotations

import math

import numpy as np

from tulip_qp.controllers import make_controller
from tulip_qp.experiment import EXPERIMENT_GAINS, Effects
from tulip_qp.hardware.rod import DisturbanceRod, RodParameters
from tulip_qp.model import load_robot
from tulip_qp.simulation import simulate
from tulip_qp.study import parse_study, study_parser, write_json
from tulip_qp.thesis import THESIS_RISE_TIME


def best_shift(command: np.ndarray, applied: np.ndarray, dt: float, longest: float = 0.25) -> float:
    """The delay (s) of ``applied`` behind ``command`` that makes them match best (least squares)."""
    shifts = range(int(longest / dt))
    errors = [float(np.mean((applied[s:] - command[: len(command) - s]) ** 2)) for s in shifts]
    return float(np.argmin(errors) * dt)


def measure(engine: str, distance: float, near: float) -> dict:
    robot = load_robot("tulip")
    controller = make_controller("vmc-hip-ankle", robot, gains=EXPERIMENT_GAINS["vmc-hip-ankle"])
    push = DisturbanceRod(distance, RodParameters())
    log = simulate(robot, controller, push, Effects.all().config(engine))
    dt = float(log.t[1] - log.t[0])
    early = log.t <= 0.6
    edge = robot.toe_x - near
    desired, actual = np.flatnonzero(log.cop_desired >= edge), np.flatnonzero(log.cop >= edge)
    return {
        "engine": engine,
        "impulse_Ns": float(push.impulse),
        "recovered": bool(log.outcome.recovered),
        "desired_cop_at_toe_s": float(log.t[desired[0]]) if len(desired) else None,
        "cop_at_toe_s": float(log.t[actual[0]]) if len(actual) else None,
        "cop_lag_s": float(log.t[actual[0]] - log.t[desired[0]]) if len(desired) and len(actual) else None,
        "ankle_torque_lag_s": best_shift(log.tau_command[early, robot.ankle], log.tau_applied[early, robot.ankle], dt),
    }


def check(args) -> None:
    """The rod's release distance and how near the toe counts as at it, before any run."""
    DisturbanceRod(args.distance, RodParameters())
    if not (math.isfinite(args.near) and 0.0 < args.near < 0.05):
        raise ValueError(f"--near must be in (0, 0.05) m, got {args.near}")


def main() -> None:
    parser = study_parser(__doc__)
    parser.add_argument("--distance", type=float, default=0.599, help="the rod's release distance d_2 (m)")
    parser.add_argument("--near", type=float, default=0.002, help="how near the toe counts as at it (m)")
    args = parse_study(parser, check)
    rows = [measure(engine, args.distance, args.near) for engine in ("pinocchio", "mujoco")]
    for row in rows:
        lag = "never at the toe" if row["cop_lag_s"] is None else f"{1e3 * row['cop_lag_s']:.0f} ms"
        print(
            f"{row['engine']:<9} {row['impulse_Ns']:.2f} N s, {'recovered' if row['recovered'] else 'fell'}: "
            f"CoP behind the desired CoP at the toe {lag}; ankle torque behind its command "
            f"{1e3 * row['ankle_torque_lag_s']:.0f} ms"
        )
    print(
        f"thesis (TULip): the CoP about {1e3 * THESIS_RISE_TIME:.0f} ms behind (Fig. 9-6a), the ankle torque's rise too"
    )
    write_json(rows, args.json)


if __name__ == "__main__":
    main()
