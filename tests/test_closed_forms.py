"""Pinocchio against the thesis's closed forms (eqs. 6-8/6-9, 7-3, Appendix B), and the typos found.

The DIPM closed forms are written with the CoM offsets c_i of Table 7-1 (the
thesis's l_i / 2) so that they describe exactly the URDF.
"""

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tulip_qp.controllers.gains import preset
from tulip_qp.controllers.vmc import VmcController
from tulip_qp.push import GaussianPush, PushApplicator

L1, M1, M2, C1, C2, I1, I2, G = 0.595, 6.48, 11.46, 0.298, 0.250, 0.10186, 0.20518, 9.81

angles = st.floats(-1.0, 1.0)
rates = st.floats(-3.0, 3.0)


def com_closed_form(a, h):
    """Eq. (7-3) / (B-1) with c_i for l_i / 2."""
    x1, z1 = -C1 * math.sin(a), C1 * math.cos(a)
    x2, z2 = -L1 * math.sin(a) - C2 * math.sin(a + h), L1 * math.cos(a) + C2 * math.cos(a + h)
    return np.array([M1 * x1 + M2 * x2, M1 * z1 + M2 * z2]) / (M1 + M2)


def mass_matrix(h):
    """Eq. (B-7a)."""
    m11 = M1 * C1**2 + M2 * (L1**2 + C2**2 + 2 * L1 * C2 * math.cos(h)) + I1 + I2
    m12 = M2 * (C2**2 + L1 * C2 * math.cos(h)) + I2
    return np.array([[m11, m12], [m12, M2 * C2**2 + I2]])


def coriolis(h, da, dh, printed=False):
    """Eq. (B-7b); ``printed`` keeps the typo of its second row (l_2 m_2 missing)."""
    second = 0.5 * L1 * da**2 * math.sin(h) if printed else M2 * L1 * C2 * da**2 * math.sin(h)
    return np.array([-M2 * L1 * C2 * math.sin(h) * (dh**2 + 2 * da * dh), second])


def gravity(a, h, printed=False):
    """Eq. (B-7c); ``printed`` keeps the typo of its first row (+g l_1 m_2 sin(phi_a))."""
    sign = 1.0 if printed else -1.0
    first = -G * C2 * M2 * math.sin(a + h) - G * C1 * M1 * math.sin(a) + sign * G * L1 * M2 * math.sin(a)
    return np.array([first, -C2 * M2 * G * math.sin(a + h)])


@settings(max_examples=40, deadline=None)
@given(angles, angles, rates, rates)
def test_pinocchio_equals_appendix_b(a, h, da, dh):
    from tulip_qp.model import load_robot

    robot = load_robot("dipm")
    model, data = robot.model, robot.data()
    q, v = np.array([a, h]), np.array([da, dh])
    assert pin.centerOfMass(model, data, q)[[0, 2]] == pytest.approx(com_closed_form(a, h), abs=1e-12)
    assert pin.crba(model, data, q) == pytest.approx(mass_matrix(h), abs=1e-10)
    assert pin.nonLinearEffects(model, data, q, v) == pytest.approx(coriolis(h, da, dh) + gravity(a, h), abs=1e-9)


def test_appendix_b_typos_are_typos(dipm):
    """The printed B-7b and B-7c disagree with Pinocchio; the corrected forms above agree."""
    model, data = dipm.model, dipm.data()
    q, v = np.array([0.3, -0.5]), np.array([1.0, 2.0])
    pinocchio = pin.nonLinearEffects(model, data, q, v)
    assert pinocchio == pytest.approx(coriolis(-0.5, 1.0, 2.0) + gravity(0.3, -0.5), abs=1e-9)
    assert abs((coriolis(-0.5, 1.0, 2.0, printed=True) - coriolis(-0.5, 1.0, 2.0))[1]) > 0.1
    assert abs((gravity(0.3, -0.5, printed=True) - gravity(0.3, -0.5))[0]) > 10.0


@settings(max_examples=30, deadline=None)
@given(angles, angles)
def test_push_generalised_forces_match_b_7d(a, h):
    """Force at the trunk CoM: Q = P dx_2/dq; the printed B-7d drops l_2/2 cos from the ankle row."""
    from tulip_qp.model import load_robot

    robot = load_robot("dipm")
    data = robot.data()
    q, force = np.array([a, h]), 10.0
    physical = PushApplicator(robot, GaussianPush(1.0, model="force")).generalised_force(data, q, force)
    printed = PushApplicator(robot, GaussianPush(1.0, model="thesis-printed")).generalised_force(data, q, force)
    lever_trunk = C2 * math.cos(a + h)
    assert physical == pytest.approx([-force * (L1 * math.cos(a) + lever_trunk), -force * lever_trunk], abs=1e-12)
    assert printed == pytest.approx([-force * L1 * math.cos(a), -force * lever_trunk], abs=1e-12)


def test_push_as_external_force_equals_generalised_force(dipm):
    """ABA with the external force and ABA with J^T F give the same accelerations."""
    model, data = dipm.model, dipm.data()
    q, v, tau = np.array([0.2, -0.4]), np.array([0.5, -1.0]), np.array([3.0, -2.0])
    applicator = PushApplicator(dipm, GaussianPush(1.0))
    pin.forwardKinematics(model, data, q)
    fext = applicator.external_forces(data, 25.0)
    with_force = pin.aba(model, data, q, v, tau, fext).copy()
    generalised = applicator.generalised_force(data, q, 25.0)
    assert pin.aba(model, data, q, v, tau + generalised) == pytest.approx(with_force, abs=1e-10)


@settings(max_examples=30, deadline=None)
@given(angles, angles, st.floats(-0.048, 0.138))
def test_body_jacobian_equals_eq_6_9(a, h, cop):
    """Columns (phi_a, phi_h) of eq. (6-9) with l_2 the height of {B} above the hip, and the VTP's column.

    The VTP sits at the desired CoP. With K_p,ICP = 0 that is the ICP, so an ankle rate puts it at
    ``cop``; the controller's virtual wrench must then satisfy the top row of eq. (6-11) with {B}
    taken relative to that VTP (eq. 6-8).
    """
    from tulip_qp.model import load_robot

    robot = load_robot("dipm")
    height = 0.37
    gains = preset("table-7-2").with_(icp_gain=0.0)
    controller = VmcController(robot, lunging=False, gains=gains, body_point=np.array([0.0, 0.0, height]))
    jacobian, point = controller.body_jacobian(np.array([a, h]))
    j12 = -L1 * math.cos(a) - height * math.cos(a + h)
    j13 = -height * math.cos(a + h)
    j22 = -L1 * math.sin(a) - height * math.sin(a + h)
    j23 = -height * math.sin(a + h)
    assert jacobian == pytest.approx(np.array([[j12, j13], [j22, j23], [1.0, 1.0]]), abs=1e-12)
    assert point[0] == pytest.approx(-L1 * math.sin(a) - height * math.sin(a + h), abs=1e-12)
    assert point[2] == pytest.approx(L1 * math.cos(a) + height * math.cos(a + h), abs=1e-12)
    # the ankle rate whose ICP, x_G + xdot_G / omega_0 from eq. (7-3), lies at cop
    com_x, com_z = com_closed_form(a, h)
    dx_da = -(M1 * C1 * math.cos(a) + M2 * (L1 * math.cos(a) + C2 * math.cos(a + h))) / (M1 + M2)
    rate = (cop - com_x) * math.sqrt(G / com_z) / dx_da
    controller(np.array([a, h]), np.array([rate, 0.0]))
    assert controller.status.desired_cop == pytest.approx(cop, abs=1e-9)
    # eq. (6-8): {B} relative to the VTP at x = cop (phi_vtp = 0)
    x_b = -cop - L1 * math.sin(a) - height * math.sin(a + h)
    z_b = L1 * math.cos(a) + height * math.cos(a + h)
    force_x, force_z, trunk_torque = controller.last_wrench
    assert force_z == pytest.approx((M1 + M2) * G)  # eq. (6-7)
    # top row of eq. (6-11), the VTP's column of eq. (6-9): J_11 = -z_B, J_21 = x_B
    assert -z_b * force_x + x_b * force_z + trunk_torque == pytest.approx(0.0, abs=1e-9)
