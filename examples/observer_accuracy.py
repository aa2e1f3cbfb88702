"""How well the QP's momentum observer sees a push it is never told about, and what the push does to F_z.

For pushes at the ``push`` frame, on the fixed foot and on the free foot, runs ``qp`` and prints
the largest error of the observer's horizontal-force estimate against the true push force (the
estimate is a first-order low-pass of bandwidth K_O of the push one period earlier, so it lags)
and against that low-pass of the true push (what the observer is designed to deliver), the ProxQP
steps re-solved by DAQP, and the ground normal force range; then ``qp`` without the observer.
Then prints how far the true F_z falls during the thesis's printed-push run of vmc-hip-ankle at
8.1 N s (why its true-F_z CoP limit is tighter than the thesis's m g).
Run: ``python examples/observer_accuracy.py``.
"""

from __future__ import annotations

import numpy as np

from tulip_qp.controllers import make_controller
from tulip_qp.model import load_robot
from tulip_qp.posture import equilibrium_posture
from tulip_qp.push import GaussianPush
from tulip_qp.simulation import SimulationConfig, Simulator, simulate


def low_pass(force: np.ndarray, gain: float) -> np.ndarray:
    """The observer's designed response to ``force``: r_k = r_k-1 + K_O dt (F_k-1 - r_k-1), r_0 = 0."""
    response = np.zeros_like(force)
    for k in range(1, len(force)):
        response[k] = response[k - 1] + gain * (force[k - 1] - response[k - 1])
    return response


class Recording:
    """Wraps a QP controller and records its observer's force estimate at every step."""

    def __init__(self, controller) -> None:
        self.controller = controller
        self.name = controller.name
        self.icp_desired = controller.icp_desired
        self.estimates: list[float] = []

    @property
    def status(self):
        return self.controller.status

    def reset(self) -> None:
        self.controller.reset()
        self.estimates = []

    def __call__(self, q, v, foot=None):
        tau = self.controller(q, v, foot=foot)
        self.estimates.append(self.controller.observer.force_x)
        return tau


def main() -> None:
    for model, impulse, contact in (
        ("dipm", 5.0, "fixed"),
        ("dipm", 5.8, "fixed"),
        ("tulip", 5.0, "fixed"),
        ("dipm", 5.8, "foot"),
        ("tulip", 5.0, "foot"),
    ):
        robot = load_robot(model)
        simulator = Simulator(robot, SimulationConfig(contact=contact))
        controller = Recording(make_controller("qp", robot))
        q0 = equilibrium_posture(robot, controller.controller, None, simulator.stop_torque)
        log = simulator.run(controller, GaussianPush.from_impulse(impulse), q0)
        estimates = np.array(controller.estimates)
        observer = controller.controller.observer
        designed = low_pass(log.push_force, observer.bandwidth * observer.dt)
        error = np.abs(estimates - log.push_force)
        model_error = np.abs(estimates - designed)
        print(
            f"{model}, {'free' if contact == 'foot' else 'fixed'} foot: qp, {impulse} N s, {len(log.t)} steps, "
            f"peak push {log.push_force.max():.1f} N; "
            f"estimate off the push by at most {error.max():.1f} N (the lag of K_O = {observer.bandwidth:.0f} 1/s), "
            f"off its designed low-pass by {model_error.max():.2f} N; "
            f"DAQP re-solves {controller.controller.solver.retries}; F_z {log.wrench[:, 1].min():.1f}.."
            f"{log.wrench[:, 1].max():.1f} N (m g = {robot.mass_above_ankle * robot.gravity:.1f} N); "
            f"{'recovered' if log.outcome.recovered else 'fell'}"
        )
    robot = load_robot("dipm")
    blind = simulate(robot, make_controller("qp", robot, observe_push=False), GaussianPush.from_impulse(5.0))
    print(
        f"dipm: qp without the observer, 5.0 N s: the simulator had to saturate the ankle in "
        f"{int(blind.ankle_saturated.sum())} steps (its CoP would have left the foot)"
    )
    log = simulate(
        robot, make_controller("vmc-hip-ankle", robot), GaussianPush.from_impulse(8.1, model="thesis-printed")
    )
    lunging = log.mode == 1
    print(
        f"dipm: vmc-hip-ankle, printed push 8.1 N s: F_z while lunging {log.wrench[lunging, 1].min():.1f}.."
        f"{log.wrench[lunging, 1].max():.1f} N, median {np.median(log.wrench[lunging, 1]):.1f} N; "
        f"{'recovered' if log.outcome.recovered else 'fell'}"
    )


if __name__ == "__main__":
    main()
