"""The thesis's VMC: tau = J^T W, the VTP puts the CoP at the desired CoP, the lunge switches as chapter 6-2-3 says."""

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tulip_qp.capture import desired_cop
from tulip_qp.controllers import make_controller
from tulip_qp.model import load_robot
from tulip_qp.posture import equilibrium_posture


@settings(max_examples=40, deadline=None)
@given(
    st.sampled_from(["dipm", "tulip"]),
    st.floats(-0.3, 0.3),
    st.floats(-0.6, 0.6),
    st.floats(-1.0, 1.0),
    st.floats(-1.0, 1.0),
)
def test_torques_are_jacobian_transpose_wrench(name, ankle, hip, ankle_rate, hip_rate):
    robot = load_robot(name)
    controller = make_controller("vmc-hip-ankle", robot)
    q, v = np.zeros(robot.nq), np.zeros(robot.nq)
    q[robot.ankle], q[robot.hip] = ankle, hip
    v[robot.ankle], v[robot.hip] = ankle_rate, hip_rate
    tau = controller(q, v)
    jacobian, point = controller.body_jacobian(q)
    expected = jacobian.T @ controller.last_wrench
    if robot.knee is not None:
        expected[robot.knee] = tau[robot.knee]  # the knee adds its own joint PD
    assert tau == pytest.approx(expected, abs=1e-10)
    # the virtual toe joint at the desired CoP carries no torque (top row of eq. 6-11)
    force_x, force_z, trunk_torque = controller.last_wrench
    lever_x, lever_z = point[0] - controller.status.desired_cop, point[2] - robot.sole_z
    assert -lever_z * force_x + lever_x * force_z + trunk_torque == pytest.approx(0.0, abs=1e-9)
    assert force_z == pytest.approx(robot.mass_above_ankle * robot.gravity)


@settings(max_examples=30, deadline=None)
@given(st.floats(-0.3, 0.2), st.floats(-0.5, 0.5), st.floats(-0.5, 0.5))
def test_ankle_torque_puts_cop_at_desired_cop(ankle, hip, ankle_rate):
    """With F_z = m g (eq. 9-1), the VTP makes tau_a = m g x_CoP_des."""
    robot = load_robot("dipm")
    controller = make_controller("vmc-ankle", robot)
    q, v = np.array([ankle, hip]), np.array([ankle_rate, 0.0])
    tau = controller(q, v)
    assert tau[robot.ankle] / (robot.mass_above_ankle * robot.gravity) == pytest.approx(
        controller.status.desired_cop, abs=1e-12
    )


def test_cop_from_rnea_follows_desired_cop_at_rest(dipm):
    """At rest the true F_z equals m g only if nothing accelerates; at the equilibrium posture it does."""
    controller = make_controller("vmc-ankle", dipm)
    q = equilibrium_posture(dipm, controller)
    tau = controller(q, np.zeros(2))
    data = dipm.data()
    a = pin.aba(dipm.model, data, q, np.zeros(2), tau)
    assert np.max(np.abs(a)) < 1e-6
    assert pin.centerOfMass(dipm.model, data, q)[0] == pytest.approx(dipm.foot_middle_x, abs=1e-9)
    assert controller.status.desired_cop == pytest.approx(dipm.foot_middle_x, abs=1e-9)


def test_desired_cop_law_and_projection():
    """Eq. (6-4) with the projection into the foot."""
    assert desired_cop(0.06, 0.045, 3.0, -0.048, 0.138) == pytest.approx(0.06 + 3 * 0.015)
    assert desired_cop(0.12, 0.045, 3.0, -0.048, 0.138) == pytest.approx(0.138)
    assert desired_cop(-0.02, 0.045, 3.0, -0.048, 0.138) == pytest.approx(-0.048)


def test_hip_ankle_lunges_only_outside_the_foot_and_comes_back(dipm):
    controller = make_controller("vmc-hip-ankle", dipm)
    q = equilibrium_posture(dipm, controller)
    # CoM velocity that puts the ICP beyond the toe
    jacobian = pin.jacobianCenterOfMass(dipm.model, dipm.data(), q)
    v = np.linalg.lstsq(jacobian[[0, 2]], np.array([0.5, 0.0]), rcond=None)[0]
    controller(q, v)
    assert controller.status.icp > dipm.toe_x and controller.mode == "lunge"
    lunge_torque = controller._trunk_torque(q, v, controller.status.icp)
    assert lunge_torque == pytest.approx(150.0 * (dipm.foot_middle_x - controller.status.icp))
    controller(q, np.zeros(2))  # ICP back at 0.045 < 0.100: transition starts
    assert controller.mode == "transition"
    for _ in range(int(0.5 / 1e-3) + 1):
        controller(q, np.zeros(2))
    assert controller.mode == "ankle"
    ankle_only = make_controller("vmc-ankle", dipm)
    ankle_only(q, v)
    assert ankle_only.mode == "ankle"


def test_unknown_preset_is_named(dipm):
    with pytest.raises(ValueError, match="unknown gain preset 'table-1'"):
        make_controller("vmc-ankle", dipm, gains="table-1")
    with pytest.raises(ValueError, match="unknown controller 'pid'"):
        make_controller("pid", dipm)
