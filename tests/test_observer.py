"""The momentum observer: exact on the joint rows, blind to the ground, and its closed loop stable on soft floors.

The loop the observer closes (the QP feeds its estimate back as a torque) must stay stable when the
foot stands on a compliant floor: a small nudge at rest must die out, across floor stiffness and
foot mass, in Pinocchio's compliant contact and in MuJoCo's soft contact.
"""

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
from wrapped_controller import WrappedController

from tulip_qp.controllers import make_controller
from tulip_qp.model import load_robot
from tulip_qp.posture import equilibrium_posture
from tulip_qp.push import GaussianPush
from tulip_qp.qp.observer import MomentumObserver
from tulip_qp.simulation import SimulationConfig, Simulator


def robot_with_foot_mass(tmp_path, mass):
    """dipm.urdf with the foot's mass (kg) and inertia scaled to ``mass``."""
    base = load_robot("dipm")
    tree = ET.parse(base.path)
    inertial = tree.getroot().find("link[@name='foot']/inertial")
    scale = mass / float(inertial.find("mass").get("value"))
    inertial.find("mass").set("value", str(mass))
    element = inertial.find("inertia")
    for key in ("ixx", "iyy", "izz"):
        element.set(key, str(float(element.get(key)) * scale))
    path = tmp_path / f"dipm_foot_{mass}.urdf"
    tree.write(path)
    return load_robot(path)


def test_observer_recovers_a_known_push_and_ignores_the_ground(dipm):
    """A constant 50 N push at the push frame, free foot on rigid ground: the estimate converges to J^T F."""
    controller = make_controller("qp", dipm)
    simulator = Simulator(dipm, SimulationConfig(contact="foot"))
    q0 = equilibrium_posture(dipm, controller)
    push = GaussianPush(50.0, sigma=1.0, centre=0.05)  # nearly constant over the 60 ms checked
    log = simulator.run(controller, push, q0, duration=0.06)
    observer = controller.observer
    model, data = dipm.floating_model, dipm.floating_model.createData()
    configuration = np.concatenate([log.foot_q[-1], log.q[-1]])
    pin.computeJointJacobians(model, data, configuration)
    frame = model.getFrameId("push")
    jacobian = pin.getFrameJacobian(model, data, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    expected = jacobian[0] * log.push_force[-2]  # the estimate of the last period's push
    assert observer.estimate[3:] == pytest.approx(expected[3:], rel=0.02, abs=0.05)
    assert observer.force_x == pytest.approx(log.push_force[-2], rel=0.02)
    # the foot rows come from the fitted force, not from the ground's forces
    assert observer.estimate[:3] == pytest.approx(expected[:3], rel=0.02, abs=0.05)


def test_observer_bandwidth_is_checked(dipm):
    with pytest.raises(ValueError, match="bandwidth"):
        MomentumObserver(dipm, 1e-3, bandwidth=2500.0, tolerance=1e-4)


NUDGE = 1e-3  # rad/s on the ankle


def _nudged(robot, config, duration=0.6):
    controller = make_controller("qp", robot)
    q0 = equilibrium_posture(robot, controller)
    v0 = np.zeros(robot.nq)
    v0[robot.ankle] = NUDGE
    log = Simulator(robot, config).run(controller, GaussianPush(0.0), q0, v0=v0, duration=duration)
    return log, controller


def _assert_settled(log, controller):
    assert not log.outcome.fell
    assert np.max(np.abs(log.foot_q[:, 2])) < 1e-3  # the foot never tipped
    # the nudge dies out (the weak posture tasks bring the last of it back slowly): no growth, no ringing
    early, late = np.max(np.abs(log.v[100:200])), np.max(np.abs(log.v[-100:]))
    assert late < 0.3 * NUDGE and late <= early
    assert np.max(np.abs(controller.observer.estimate)) < 0.05  # no phantom push from the ground
    assert not log.solver_failed.any()


@pytest.mark.parametrize(("stiffness", "foot_mass"), [(5e4, 0.1), (2e5, 2.0), (1e6, 0.3)])
def test_nudge_dies_out_on_compliant_pinocchio_floor(tmp_path, stiffness, foot_mass):
    robot = robot_with_foot_mass(tmp_path, foot_mass)
    config = SimulationConfig(contact="foot", contact_model="compliant", contact_stiffness=stiffness, substeps=8)
    _assert_settled(*_nudged(robot, config))


@pytest.mark.parametrize(("time_constant", "foot_mass"), [(0.01, 2.0), (0.02, 0.3), (0.05, 0.1)])
def test_nudge_dies_out_on_mujoco_soft_floor(tmp_path, time_constant, foot_mass):
    pytest.importorskip("mujoco")
    robot = robot_with_foot_mass(tmp_path, foot_mass)
    config = SimulationConfig(contact="foot", engine="mujoco", mujoco_solref=(time_constant, 1.0))
    _assert_settled(*_nudged(robot, config))


class ObserverProbe(WrappedController):
    """A QP controller that records its push estimate; ``forward_torque`` False hides the measured torque."""

    def __init__(self, controller, forward_torque):
        super().__init__(controller)
        self.forward_torque, self.force_x = forward_torque, []

    def __call__(self, q, v, foot=None, torque=None):
        tau = self.controller(q, v, foot, torque if self.forward_torque else None)
        self.force_x.append(abs(self.controller.observer.force_x))
        return tau


def test_with_series_elastic_actuators_the_measured_torque_keeps_the_observer_honest(tulip):
    """No push, SEA lag: fed the torques sent, the observer reads the lag as a push; fed the springs' torques, not."""
    largest = {}
    for forward in (False, True):
        probe = ObserverProbe(make_controller("qp", tulip), forward)
        simulator = Simulator(tulip, SimulationConfig(actuator="sea"))
        q0 = equilibrium_posture(tulip, probe.controller, probe.icp_desired, simulator.stop_torque)
        q0[0] += 0.02  # off balance: the controller must change the ankle torque, and the springs lag
        simulator.run(probe, GaussianPush(0.0), q0, duration=0.3)
        largest[forward] = max(probe.force_x)
    assert largest[True] < 1.0 and largest[False] > 10.0, largest
