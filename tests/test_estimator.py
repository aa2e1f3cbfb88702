"""The QP's joint-velocity Kalman filter (tulip_qp.qp.estimator)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tulip_qp.qp.estimator import JointVelocityEstimator, kalman_gains

COUNT = 2.0 * math.pi / 7500
DT = 1e-3


def _quantise(q):
    return np.round(q / COUNT) * COUNT


def test_gains_solve_the_steady_state_riccati_equation():
    noise_q, noise_a = COUNT / math.sqrt(12), 3.0
    gains = kalman_gains(DT, noise_q, noise_a)
    F = np.array([[1.0, DT], [0.0, 1.0]])
    G = np.array([[0.5 * DT * DT], [DT]])
    Q, H, R = noise_a**2 * G @ G.T, np.array([[1.0, 0.0]]), noise_q**2
    # iterate the filter's covariance recursion to its fixed point and compare the gain (the gain agrees to
    # 1e-13 after 500 iterations and stays there: 2000 is well past the fixed point)
    P = np.eye(2)
    for _ in range(2000):
        predicted = F @ P @ F.T + Q
        K = predicted @ H.T / (H @ predicted @ H.T + R)
        P = (np.eye(2) - K @ H) @ predicted
    np.testing.assert_allclose(gains, K.ravel(), rtol=1e-6)


def test_the_filter_beats_differentiation_on_quantised_angles():
    """A sinusoidal joint motion read by a 7500-count encoder, with the acceleration the plan knew."""
    t = np.arange(0.0, 2.0, DT)
    q, v, a = 0.2 * np.sin(3 * t), 0.6 * np.cos(3 * t), -1.8 * np.sin(3 * t)
    estimator = JointVelocityEstimator(1, DT, acceleration_noise=3.0)
    estimates = [
        estimator.update(_quantise(q[k : k + 1]), v[k : k + 1], a[k - 1 : k] if k else np.zeros(1))[0]
        for k in range(len(t))
    ]
    differentiated = np.diff(_quantise(q)) / DT
    error_filter = np.sqrt(np.mean((np.array(estimates)[500:] - v[500:]) ** 2))
    error_difference = np.sqrt(np.mean((differentiated[499:] - v[500:]) ** 2))
    assert error_filter < 0.02 < error_difference / 10


def test_constant_velocity_is_tracked_without_lag_and_reset_restarts():
    estimator = JointVelocityEstimator(2, DT, acceleration_noise=3.0)
    speed = np.array([0.5, -1.0])
    for k in range(2000):
        estimate = estimator.update(_quantise(speed * k * DT), np.zeros(2), np.zeros(2))
    np.testing.assert_allclose(estimate, speed, atol=0.02)
    estimator.reset()
    np.testing.assert_array_equal(estimator.update(np.zeros(2), np.array([3.0, 4.0]), np.zeros(2)), [3.0, 4.0])


@pytest.mark.parametrize(
    ("name", "value"), [("dt", 0.0), ("measurement_noise", -1.0), ("acceleration_noise", math.nan)]
)
def test_bad_filter_constants_are_named(name, value):
    arguments = {"dt": DT, "measurement_noise": 1e-4, "acceleration_noise": 3.0, name: value}
    with pytest.raises(ValueError, match=name):
        kalman_gains(**arguments)


# The filter treats each joint on its own (the same gains, elementwise updates): an example is one process
# noise and 1-8 speeds, one joint each, filtered at once. Ten examples search about as many (noise, speed)
# pairs as thirty single-joint ones did, and ten noise levels, at a third of the cost.
@settings(max_examples=10, deadline=None)
@given(st.floats(0.5, 100.0), st.lists(st.floats(-2.0, 2.0), min_size=1, max_size=8))
def test_estimates_stay_finite_and_near_a_steady_speed(noise, speeds):
    speeds = np.array(speeds)
    estimator = JointVelocityEstimator(len(speeds), DT, acceleration_noise=noise)
    zeros = np.zeros(len(speeds))
    estimates = np.array([estimator.update(_quantise(speeds * k * DT), zeros, zeros) for k in range(1500)])
    # each estimate carries quantisation noise (more with more process noise); their mean has no bias
    assert np.all(np.isfinite(estimates))
    assert np.all(np.abs(np.mean(estimates[-500:], axis=0) - speeds) < 0.01)


def test_a_rocking_foot_is_not_read_as_a_leg_motion():
    """The leg stands still while the foot rocks (3 mrad at 30 Hz, as on MuJoCo's soft floor): the
    ankle angle to the foot moves by s p. Filtered from the foot, a 10 Hz filter returns the rocking
    late, as a leg motion; filtered as the leg's angle, the ankle's rate is the foot's, put back
    unfiltered, and the leg's is zero."""
    t = np.arange(0.0, 1.0, DT)
    omega = 2.0 * math.pi * 30.0
    pitch, rate = 3e-3 * np.sin(omega * t), 3e-3 * omega * np.cos(omega * t)
    sign = -1.0
    # the leg's angle to the ground q_a - s p stays 0: the ankle angle to the foot is s p; a hip at rest
    ankle = np.stack([sign * pitch, np.zeros_like(t)], axis=1)
    rates = np.stack([sign * rate, np.zeros_like(t)], axis=1)
    from_foot = JointVelocityEstimator(2, DT, acceleration_noise=1.0)
    as_leg = JointVelocityEstimator(2, DT, acceleration_noise=1.0)
    leg_error, foot_error = [], []
    for k in range(len(t)):
        angles = _quantise(ankle[k])
        joint_frame = from_foot.update(angles, rates[k], np.zeros(2))
        leg_frame = as_leg.update_on_foot(angles, rates[k], np.zeros(2), 0, sign, pitch[k], rate[k])
        # the ankle's true rate is s p' (the leg's, v_a - s p', is 0: what the ICP feedback sees)
        foot_error.append(joint_frame[0] - sign * rate[k])
        leg_error.append(leg_frame[0] - sign * rate[k])
    assert np.abs(foot_error[200:]).max() > 0.3  # the rocking's 0.57 rad/s, filtered late
    assert np.abs(leg_error[200:]).max() < 0.02  # the leg's quantisation noise only


def test_a_still_foot_filters_exactly_as_the_joint_frame():
    first, second = JointVelocityEstimator(3, DT, 1.0), JointVelocityEstimator(3, DT, 1.0)
    rng = np.random.default_rng(0)
    for _ in range(50):
        q, v, a = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_array_equal(first.update(q, v, a), second.update_on_foot(q, v, a, 0, -1.0, 0.0, 0.0))
