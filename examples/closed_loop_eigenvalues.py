"""The QP's closed loop on MuJoCo's floor, linearised about standing: its least stable eigenvalue.

Issue 21's first mechanism as a number (:mod:`tulip_qp.closed_loop`). tulip ``qp`` stands on
MuJoCo's free foot with torque sources and the true state, on the default floor and two softer
ones (contact time constants 0.04 and 0.08 s), with: the default settings (push observer off, as
the linearisation needs), the settings the QP derives for TULip's actuators and sensing
(:mod:`tulip_qp.qp.hardware_settings`, without the torque-rate rows, which torque sources do not
need: the Kalman velocity filter of the leg's angle to the ground), the same with the filter fed the
ankle's angle to the foot (the filter before issue 21's fix), and the hardware settings with the
true velocities. The two filtered variants are linearised about the same standing state, the
others about their own (the same posture, without the filter's state). Printed: the
spectral radius of the one-step map (below 1: stable) and the frequency of its mode::

    python examples/closed_loop_eigenvalues.py [--json PATH]
"""

from __future__ import annotations

from tulip_qp.closed_loop import ClosedLoop
from tulip_qp.controllers import make_controller
from tulip_qp.model import load_robot
from tulip_qp.qp.estimator import JointVelocityEstimator
from tulip_qp.qp.hardware_settings import DeclaredHardware, derived_options
from tulip_qp.simulation import SimulationConfig, Simulator
from tulip_qp.study import Table, parse_study, study_parser, write_json

FLOORS = {"default": None, "solref 0.04": (0.04, 1.0), "solref 0.08": (0.08, 1.0)}
VARIANTS = ("default", "hardware", "hardware, filter from the foot", "hardware, true velocities")
TABLE = Table({"floor": "<12", "QP settings": "<31", "radius": ">8.5f", "mode": ">7.1f"}, last="(Hz)")


class FootRelativeFilter(JointVelocityEstimator):
    """The filter before issue 21's fix: the ankle's angle to the foot, whatever the foot does."""

    def update_on_foot(self, q_measured, v_initial, acceleration, *foot):  # noqa: ARG002 - the foot ignored
        return self.update(q_measured, v_initial, acceleration)


def closed_loop(variant: str, solref: tuple[float, float] | None) -> ClosedLoop:
    """tulip ``qp`` with the settings ``variant`` on MuJoCo's free foot with contact time constant ``solref``."""
    robot = load_robot("tulip")
    config = SimulationConfig(contact="foot", engine="mujoco", **({"mujoco_solref": solref} if solref else {}))
    hardware = derived_options(robot, DeclaredHardware("sea", "thesis"))
    hardware.pop("torque_rate")
    options = {"observe_push": False} if variant == "default" else hardware
    if variant.endswith("true velocities"):
        options.pop("acceleration_noise")
    controller = make_controller("qp", robot, **options)
    if variant.endswith("from the foot"):
        old = controller.velocity_estimator
        controller.velocity_estimator = FootRelativeFilter(robot.nq, old.dt, hardware["acceleration_noise"])
    return ClosedLoop(Simulator(robot, config), controller)


def spectra(floor: str) -> list[dict]:
    """Every variant's spectrum on one floor, about the hardware settings' standing state."""
    solref = FLOORS[floor]
    standing = closed_loop("hardware", solref).stand()
    rows = []
    for variant in VARIANTS:
        loop = closed_loop(variant, solref)
        state = loop.stand()
        if len(state) == len(standing):  # the same state layout: linearise about the same point
            loop.set_state(standing)
        spectrum = loop.spectrum()
        rows.append({"floor": floor, "settings": variant, "radius": spectrum.radius, "mode_Hz": spectrum.frequency})
    return rows


def main() -> None:
    args = parse_study(study_parser(__doc__))
    print(TABLE.header)
    rows = []
    for floor in FLOORS:
        for row in spectra(floor):
            rows.append(row)
            print(TABLE.line(row["floor"], row["settings"], row["radius"], row["mode_Hz"]), flush=True)
    write_json(rows, args.json)


if __name__ == "__main__":
    main()
