"""The closed loop linearised about standing (tulip_qp.closed_loop): issue 21's first mechanism as an eigenvalue."""

import numpy as np
import pytest

from tulip_qp.closed_loop import ClosedLoop
from tulip_qp.controllers import make_controller
from tulip_qp.model import load_robot
from tulip_qp.qp.estimator import JointVelocityEstimator
from tulip_qp.qp.hardware_settings import DeclaredHardware
from tulip_qp.simulation import SimulationConfig, Simulator

pytest.importorskip("mujoco")
#: The settings the QP derives for TULip's actuators and sensing; the loop itself has torque sources.
HARDWARE = DeclaredHardware("sea", "thesis")


class FootRelativeFilter(JointVelocityEstimator):
    """The velocity filter before issue 21's fix: the ankle's angle to the foot, whatever the foot does."""

    def update_on_foot(self, q_measured, v_initial, acceleration, *foot):  # noqa: ARG002
        return self.update(q_measured, v_initial, acceleration)


def _loop(filter_from_foot=False):
    robot = load_robot("tulip")
    controller = make_controller("qp", robot, hardware=HARDWARE)
    if filter_from_foot:
        controller.velocity_estimator = FootRelativeFilter(robot.nq, 1e-3, controller.gains.acceleration_noise)
    return ClosedLoop(Simulator(robot, SimulationConfig(contact="foot", engine="mujoco")), controller)


def test_the_leg_angle_filter_is_stable_and_the_foot_relative_one_is_not():
    """The same standing state on MuJoCo's floor: the hardware settings' loop decays, and with the
    filter fed the ankle's angle to the foot a 15 Hz mode grows (the foot tipped at 0.24 s after a
    1 N s push before the fix)."""
    stable = _loop()
    standing = stable.stand()
    spectrum = stable.spectrum()
    assert spectrum.residual < 1e-6  # it stood still: linearised about an equilibrium
    assert spectrum.radius < 1.0
    unstable = _loop(filter_from_foot=True)
    unstable.stand(duration=0.01)
    unstable.set_state(standing)
    old = unstable.spectrum()
    assert old.residual < 1e-6
    assert old.radius > 1.02 and 5.0 < old.frequency < 30.0


def test_the_jacobian_predicts_a_small_perturbation():
    loop = _loop()
    standing = loop.stand()
    jacobian = loop.jacobian()
    delta = 1e-5 * np.random.default_rng(0).standard_normal(len(standing))
    change = loop.step(standing + delta) - loop.step(standing.copy())
    # the step is linear there: the Jacobian gives the change to 1 % (MuJoCo's solver and the
    # second-order terms make the rest)
    assert np.linalg.norm(change - jacobian @ delta) < 0.01 * np.linalg.norm(jacobian @ delta)


def test_the_closed_loop_refuses_what_it_cannot_linearise():
    robot = load_robot("tulip")
    controller = make_controller("qp", robot, hardware=HARDWARE)
    with pytest.raises(ValueError, match="MuJoCo's free foot"):
        ClosedLoop(Simulator(robot, SimulationConfig(contact="foot")), controller)
    with pytest.raises(ValueError, match="torque sources"):
        ClosedLoop(Simulator(robot, SimulationConfig(contact="foot", engine="mujoco", actuator="sea")), controller)
    with pytest.raises(ValueError, match="observer"):
        ClosedLoop(Simulator(robot, SimulationConfig(contact="foot", engine="mujoco")), make_controller("qp", robot))
