"""The QP step is pinned: recorded torques on fixed state sequences, for every variant and exact backend.

``tests/reference/qp_step.npz`` holds the inputs of each control step of 5 N s push runs (fixed and
free foot, dipm and tulip) and the torques the controller returned (``record_qp_step.py``, which
says when and why it was recorded). Replaying the inputs in order, with the observer and the warm
starts as in a run, today's controller must return the same torques to 1e-9 N m with DAQP (the
default, every variant) and quadprog, and to 1e-5 N m with ProxQP (an augmented-Lagrangian method
stopped at its 1e-10 residual: 4e-9 N m on solved steps, 1.5e-6 N m where a falling run needs the
relaxed problem), the other backends on the default settings.
DAQP and quadprog solve every step themselves; ProxQP hits its 200-iteration cap on some tulip
steps (39 of 400 on the fixed foot), which DAQP then solves (counted in ``solver.retries``). The
first 400 steps of each run hold the push and the hardest part of the recovery.
"""

from pathlib import Path

import numpy as np
import pytest

from tulip_qp.controllers import make_controller
from tulip_qp.model import load_robot
from tulip_qp.qp.solver import available_backends

REFERENCE = np.load(Path(__file__).parent / "reference" / "qp_step.npz")
STEPS = 400
VARIANTS = {
    "default": {},
    "hardware": {"icp_gain": 10.0, "acceleration_noise": 1.0, "observe_push": False},
    "torque_rate": {"torque_rate": (150.0, 1.67, 0.01)},
}
TOLERANCE = {"daqp": 1e-9, "quadprog": 1e-9, "proxqp": 1e-5}
CASES = [("daqp", variant) for variant in VARIANTS] + [
    (backend, "default") for backend in ("quadprog", "proxqp") if backend in available_backends()
]


def replay(controller, model: str, contact: str, rate: bool) -> np.ndarray:
    """Torques of the first STEPS steps, the recorded inputs fed in order (as the recorder does)."""
    inputs = {key: REFERENCE[f"{model}/{contact}/{key}"] for key in ("q", "v", "foot_q", "foot_v")}
    controller.reset()
    torques, tau = [], None
    for k in range(STEPS):
        foot = None if contact == "fixed" else (inputs["foot_q"][k], inputs["foot_v"][k])
        measured = None
        if rate:  # the recorder's "measured" spring torques: the previous torques and a fixed ripple
            measured = np.zeros(len(inputs["q"][k])) if tau is None else tau + 0.05 * np.sin(k)
        tau = controller(inputs["q"][k], inputs["v"][k], foot=foot, torque=measured)
        torques.append(tau)
    return np.array(torques)


@pytest.mark.parametrize("backend, variant", CASES)
@pytest.mark.parametrize("model, contact", [("dipm", "fixed"), ("dipm", "foot"), ("tulip", "fixed"), ("tulip", "foot")])
def test_torques_equal_the_recorded_ones(model, contact, variant, backend):
    robot = load_robot(model)
    for name in ("qp", "qp-ankle"):
        controller = make_controller(name, robot, solver=backend, **VARIANTS[variant])
        torques = replay(controller, model, contact, variant == "torque_rate")
        recorded = REFERENCE[f"{model}/{contact}/{name}/{variant}"][:STEPS]
        assert np.max(np.abs(torques - recorded)) <= TOLERANCE[backend], name
        if backend != "proxqp":
            assert controller.solver.retries == 0  # the exact backend solved every step itself
