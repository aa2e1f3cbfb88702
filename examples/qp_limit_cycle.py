"""Which effects make the QP rock heel to toe, and what the declared actuator's torque-rate rows do.

Issue 21's second mechanism, measured one effect at a time. tulip ``qp`` with the settings it
derives for TULip's series-elastic actuators and sensing (:mod:`tulip_qp.qp.hardware_settings`)
stands on the free foot after a Gaussian push, in each engine, with the effects of the
experiment-grade robot switched on in turn (the free foot always; the series-elastic actuators;
TULip's sensing; both), without and with the torque-rate rows of the declared actuator (what the
QP derives whenever the SEA is declared; with torque sources the rows have nothing to bound).
Printed per run: the standard deviation of the ankle torque command after 1.5 s (at rest with
sensing noise about 2 N m; the limit cycle 13 N m), the foot's pitch range there and the
outcome. ``--figure`` draws the ankle torque of the 1 N s MuJoCo run with every effect but the rod,
without and with the rows. ``--icp-gain`` replaces the derived ICP gain (9.79): the cycle was found
with the gain of 10 the QP had before it derived its settings::

    python examples/qp_limit_cycle.py [--impulses 0.3 1.0 2.0 3.0] [--icp-gain K] [--figure PATH] [--json PATH]
"""

from __future__ import annotations

import numpy as np

from tulip_qp.controllers import make_controller
from tulip_qp.experiment import Effects
from tulip_qp.model import load_robot
from tulip_qp.posture import equilibrium_posture
from tulip_qp.push import MAX_IMPULSE, GaussianPush
from tulip_qp.qp.hardware_settings import DeclaredHardware, derived_options
from tulip_qp.simulation import Simulator
from tulip_qp.study import Table, parse_study, study_parser, write_json
from tulip_qp.validation import check_number

EFFECTS = (Effects(foot=True), Effects(foot=True, sea=True), Effects(foot=True, sensing=True))
EFFECTS += (Effects(foot=True, sea=True, sensing=True),)
ENGINES = ("mujoco", "pinocchio")
#: After this time (s) the run is judged: at rest, or still rocking.
SETTLED_FROM = 1.5
TABLE = Table(
    {
        "engine": "<9",
        "effects": "<22",
        "torque-rate rows": "<16",
        "push": ">5.2f",
        "ankle std": ">9.2f",
        "pitch p2p": ">9.2f",
    },
    last="outcome (N s, N m, mrad)",
)


def run(engine: str, effects: Effects, rows: bool, impulse: float, gain: float | None, duration: float = 3.0):
    """One 3 s run of tulip ``qp`` with the settings derived for the SEA and sensing (the ICP gain
    ``gain`` unless None); its log."""
    robot = load_robot("tulip")
    simulator = Simulator(robot, effects.config(engine))
    options = derived_options(robot, DeclaredHardware("sea", "thesis"))
    if not rows:
        options.pop("torque_rate")
    if gain is not None:
        options["icp_gain"] = gain
    controller = make_controller("qp", robot, **options)
    q0 = equilibrium_posture(robot, controller, controller.icp_desired, simulator.stop_torque)
    return simulator.run(controller, GaussianPush.from_impulse(impulse), q0, duration=duration)


def row(engine: str, effects: Effects, rows: bool, impulse: float, gain: float | None) -> dict:
    """The printed and stored figures of one run."""
    log = run(engine, effects, rows, impulse, gain)
    late = log.t >= SETTLED_FROM
    return {
        "engine": engine,
        "effects": effects.label,
        "torque_rate_rows": rows,
        "impulse_Ns": impulse,
        "ankle_torque_std_Nm": float(np.std(np.asarray(log.tau_command)[late, 0])) if late.any() else float("nan"),
        "foot_pitch_range_mrad": float(np.ptp(np.asarray(log.foot_q)[late, 2]) * 1e3) if late.any() else float("nan"),
        "outcome": log.meta["outcome"]["reason"],
    }


def figure(path: str, gain: float | None) -> None:
    """The ankle torque of the 1 N s MuJoCo run with the SEA and the sensing, without and with the rows."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for axis, rows in zip(axes, (False, True), strict=True):
        log = run("mujoco", Effects(foot=True, sea=True, sensing=True), rows, 1.0, gain)
        axis.plot(log.t, np.asarray(log.tau_command)[:, 0], lw=0.6, label="commanded")
        axis.plot(log.t, np.asarray(log.tau_applied)[:, 0], lw=0.8, label="spring (applied)")
        axis.set_ylabel("ankle torque [N m]")
        state = "on" if rows else "off"
        shown = "derived" if gain is None else f"{gain:g}"
        axis.set_title(f"qp, ICP gain {shown}, MuJoCo, SEA + sensing, 1 N s; torque-rate rows {state}")
        axis.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


def check(args) -> None:
    """Refuse a push outside the simulator's range and an unwritable figure before any run."""
    from tulip_qp.cli import check_output

    for impulse in args.impulses:
        check_number("push", "impulse (--impulses, N s)", impulse, 0.0, MAX_IMPULSE)
    check_output(args.figure, "--figure")
    if args.icp_gain is not None:
        check_number("", "--icp-gain", args.icp_gain, 0.0, 100.0, strict_minimum=True)


def main() -> None:
    parser = study_parser(__doc__)
    parser.add_argument("--impulses", nargs="+", type=float, default=[0.3, 1.0, 2.0, 3.0], help="pushes (N s)")
    parser.add_argument("--figure", default=None, help="draw the 1 N s MuJoCo run's ankle torque here")
    parser.add_argument("--icp-gain", type=float, default=None, help="ICP gain (default: the derived one)")
    args = parse_study(parser, check)
    print(TABLE.header)
    rows = []
    for engine in ENGINES:
        for effects in EFFECTS:
            for with_rows in (False, True) if effects.sea else (False,):
                for impulse in args.impulses:
                    result = row(engine, effects, with_rows, impulse, args.icp_gain)
                    rows.append(result)
                    cells = (engine, effects.label, "on" if with_rows else "off", impulse)
                    figures = (result["ankle_torque_std_Nm"], result["foot_pitch_range_mrad"])
                    print(TABLE.line(*cells, *figures, last=result["outcome"]), flush=True)
    if args.figure:
        figure(args.figure, args.icp_gain)
    write_json(rows, args.json)


if __name__ == "__main__":
    main()
