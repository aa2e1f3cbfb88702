"""Record the QP step's torques on fixed state sequences: the reference that pins later rewrites of the step.

Recorded with the exact active-set backend quadprog; ``tests/test_qp_regression.py`` replays the
same inputs through today's controller with every exact backend. Rerun only to pin a deliberate
change of the controller's behaviour, and say in the commit what moved and why::

    python tests/reference/record_qp_step.py

History: first recorded from the step before the fixed-layout rewrite (commit c881d5f); the
rewrite reproduced it to 5e-11 N m with the same backend. Then the contact forces became variables
in units of the robot's weight and the foot rows an augmented-Lagrangian cost (H positive definite):
the torques moved by up to 2.3e-3 N m on the few steps where a friction row is active, where the old
QP was solved only to about four digits (its optimum 1e-8 worse in objective), and every backend
now returns the same torques; the reference was recorded again then (commit 35a62ac). Then the
joint-range rows started to brake as the motors can (a state-dependent deceleration instead of a
constant 12 rad/s^2), which moves the torques near the hip's range limits; recorded again (400
steps a run). Then, for issue 21, the hardware settings' Kalman filter on a free foot ran on the
leg's angle to the ground (the foot's pitch and rate taken out), which moves that variant's
free-foot torques, and a step whose torque-rate band leaves no solution is solved without the band
instead of by the relaxed problem, which moves the torque-rate variant where that happens; recorded
again (the other variants moved by at most 2.6e-10 N m: quadprog's rounding on another machine).
Then, for issue 22, the hold margin (each edge's least force raised by its drop over the last step,
the observed push carried on at its last rate) became the default, which moves every variant's
torques wherever an edge is near its minimum; recorded again.

Sequences, per model: the first 400 states of a 5 N s ``vmc-hip-ankle`` push run on the fixed foot
(the benchmark's states) and on the free foot (foot pose and rates included), fed in order so that the
observer and the warm starts see a real run. Variants: ``qp`` and ``qp-ankle`` with default
settings, with the experiment's hardware settings, and with torque-rate rows fed the previous
torques plus a fixed perturbation as the "measured" spring torques.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tulip_qp.controllers import make_controller
from tulip_qp.model import load_robot
from tulip_qp.posture import equilibrium_posture
from tulip_qp.push import GaussianPush
from tulip_qp.simulation import SimulationConfig, Simulator

OUT = Path(__file__).with_name("qp_step.npz")
STEPS = 400  # the push and the hardest part of the recovery
VARIANTS = {
    "default": {},
    "hardware": {"icp_gain": 10.0, "acceleration_noise": 1.0, "observe_push": False},
    "torque_rate": {"torque_rate": (150.0, 1.67, 0.01)},
}


def states(model: str, contact: str) -> dict[str, np.ndarray]:
    """Inputs of every control step of a 5 N s vmc-hip-ankle run."""
    robot = load_robot(model)
    simulator = Simulator(robot, SimulationConfig(contact=contact))
    controller = make_controller("vmc-hip-ankle", robot)
    q0 = equilibrium_posture(robot, controller, None, simulator.stop_torque)
    log = simulator.run(controller, GaussianPush.from_impulse(5.0), q0, duration=1.0)
    return {"q": log.q[:STEPS], "v": log.v[:STEPS], "foot_q": log.foot_q[:STEPS], "foot_v": log.foot_v[:STEPS]}


def replay(controller, inputs: dict[str, np.ndarray], contact: str, rate: bool) -> np.ndarray:
    """Torques of each step, the inputs fed in order."""
    controller.reset()
    torques = []
    tau = None
    for k in range(len(inputs["q"])):
        foot = None if contact == "fixed" else (inputs["foot_q"][k], inputs["foot_v"][k])
        measured = None
        if rate:
            measured = np.zeros(len(inputs["q"][k])) if tau is None else tau + 0.05 * np.sin(k)
        tau = controller(inputs["q"][k], inputs["v"][k], foot=foot, torque=measured)
        torques.append(tau)
    return np.array(torques)


def main() -> None:
    record = {}
    for model in ("dipm", "tulip"):
        robot = load_robot(model)
        for contact in ("fixed", "foot"):
            inputs = states(model, contact)
            for key, value in inputs.items():
                record[f"{model}/{contact}/{key}"] = value
            for name in ("qp", "qp-ankle"):
                for variant, options in VARIANTS.items():
                    controller = make_controller(name, robot, solver="quadprog", **options)
                    torques = replay(controller, inputs, contact, variant == "torque_rate")
                    record[f"{model}/{contact}/{name}/{variant}"] = torques
                    print(model, contact, name, variant, torques.shape)
    np.savez_compressed(OUT, **record)


if __name__ == "__main__":
    main()
