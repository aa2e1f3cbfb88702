"""The QP's series-elastic torque-rate rows (tulip_qp.qp.constraints.torque_rate)."""

import numpy as np
import pytest

from tulip_qp.controllers import make_controller
from tulip_qp.posture import nominal_posture
from tulip_qp.qp.constraints.torque_rate import TorqueRateConstraint

SEA = (150.0, 1.67, 0.01)  # k_s (N m/rad), w_max (rad/s), horizon (s)


def test_bounds_follow_the_motor_speed_and_the_joint_velocity():
    constraint = TorqueRateConstraint(*SEA)
    constraint.set_measurement(np.array([5.0, 0.0]), np.array([0.0, 2.0]))
    lower, upper = constraint.bounds()
    reach = 150.0 * 0.01
    np.testing.assert_allclose(lower, [5.0 - reach * 1.67, -reach * (1.67 + 2.0)])
    np.testing.assert_allclose(upper, [5.0 + reach * 1.67, reach * (1.67 - 2.0)])  # a joint faster than the motor
    # unloads its spring whatever the motor does: the upper bound is then negative


def test_the_qp_plans_only_reachable_torques_and_is_free_without_a_measurement(tulip):
    controller = make_controller("qp", tulip, torque_rate=SEA)
    q = nominal_posture(tulip, controller.icp_desired)
    v = np.zeros(tulip.nq)
    free = make_controller("qp", tulip)(q, v)
    measured = free + np.array([6.0, -4.0, 3.0])  # springs far from what the QP would like
    tau = controller(q, v, torque=measured)
    reach = SEA[0] * SEA[1] * SEA[2]
    assert np.all(np.abs(tau - measured) <= reach + 1e-6)
    assert np.max(np.abs(tau - measured)) == pytest.approx(reach, abs=1e-4)  # it goes as far as it can
    controller.reset()
    np.testing.assert_allclose(controller(q, v), free, atol=1e-6)


@pytest.mark.parametrize("bad", [(0.0, 1.0, 0.01), (150.0, -1.0, 0.01), (150.0, 1.0, float("nan"))])
def test_bad_constants_are_named(bad):
    with pytest.raises(ValueError, match="torque-rate"):
        TorqueRateConstraint(*bad)


def test_a_band_with_no_feasible_torque_is_set_aside_and_counted(tulip):
    """A measured ankle spring torque far beyond what the CoP allows (40 N m: the CoP past the toe):
    no torque the springs reach within 10 ms keeps the CoP rows, so the step is solved without the
    band, a solution of the physical rows, not a fallback, and counted."""
    controller = make_controller("qp", tulip, torque_rate=SEA)
    q = nominal_posture(tulip, controller.icp_desired)
    v = np.zeros(tulip.nq)
    free = make_controller("qp", tulip)(q, v)
    measured = free + np.array([30.0, 0.0, 0.0])
    tau = controller(q, v, torque=measured)
    assert controller.torque_band_released == 1
    assert not controller.status.solver_failed
    np.testing.assert_allclose(tau, free, atol=1e-6)  # the command that keeps the CoP, as without the band
    controller(q, v, torque=free)  # a reachable band again: solved with it
    assert controller.torque_band_released == 1
