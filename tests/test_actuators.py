"""Series-elastic actuator model (thesis section 2-2-2) and ideal torque sources."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tulip_qp.hardware.actuators import ACTUATORS, IdealActuators, SeaParameters, SeriesElasticActuators, make_actuators
from tulip_qp.hardware.fitting import bandwidth, describing_function_magnitude, rise_time, step_response

DEFAULT = SeaParameters()
EFFORT = np.full(3, 24.0)
SLEW = DEFAULT.spring_stiffness * DEFAULT.motor_speed_limit  # N m/s


def _run(actuator, command, velocity, dt, steps):
    for _ in range(steps):
        actuator.step(command, velocity, dt)
    return actuator.torque


@pytest.mark.parametrize("amplitude", range(1, 13))
def test_default_bandwidth_lies_in_the_thesis_bands(amplitude):
    low, high = (10.0, 15.0) if amplitude <= 5 else (5.0, 10.0)
    assert low <= bandwidth(DEFAULT, float(amplitude), dt=5e-4) <= high


def test_small_signal_is_a_first_order_loop_of_bandwidth_f_tau():
    p = SeaParameters(
        torque_bandwidth=12.0, motor_speed_limit=1e3, motor_time_constant=1e-7, motor_acceleration_limit=1e9
    )
    for frequency in (3.0, 12.0, 30.0):
        expected = 1.0 / math.sqrt(1.0 + (frequency / 12.0) ** 2)
        assert describing_function_magnitude(p, 0.1, frequency) == pytest.approx(expected, rel=5e-3)
    assert bandwidth(p, 0.1) == pytest.approx(12.0, rel=5e-3)


def test_bandwidth_falls_with_the_amplitude():
    assert bandwidth(DEFAULT, 2.0, dt=1e-3) > bandwidth(DEFAULT, 6.0, dt=1e-3) > bandwidth(DEFAULT, 12.0, dt=1e-3)


def test_large_step_is_slew_rate_limited():
    actuator = SeriesElasticActuators(np.array([24.0]), substeps=1)
    dt = 1e-4
    torque = [0.0]
    for _ in range(5000):
        actuator.step(np.array([20.0]), np.zeros(1), dt)
        torque.append(actuator.torque[0])
    rate = np.abs(np.diff(torque)) / dt
    assert rate.max() <= SLEW * (1.0 + 1e-9)
    assert rate.max() >= 0.999 * SLEW  # the limit is reached, so the bound above is the one that binds
    assert torque[-1] == pytest.approx(20.0, abs=1e-6)


def test_constant_command_converges_to_the_command_clipped_to_the_effort():
    actuator = SeriesElasticActuators(np.full(4, 24.0))
    torque = _run(actuator, np.array([3.0, -7.0, 40.0, -40.0]), np.zeros(4), 1e-3, 1000)
    np.testing.assert_allclose(torque, [3.0, -7.0, 24.0, -24.0], atol=1e-6)


def test_moving_joint_still_tracks_the_command():
    # without the velocity feed-forward the error would be qdot k_s / (2 pi f_tau), about 1.6 N m
    velocity = np.array([0.5, -0.5, 0.9]) * DEFAULT.motor_speed_limit
    actuator = SeriesElasticActuators(EFFORT)
    actuator.reset(np.array([5.0, 5.0, -2.0]))
    torque = _run(actuator, np.array([5.0, 5.0, -2.0]), velocity, 1e-3, 1000)
    np.testing.assert_allclose(torque, [5.0, 5.0, -2.0], atol=1e-6)


def test_ideal_actuators_apply_the_clipped_command():
    actuator = IdealActuators(EFFORT)
    np.testing.assert_array_equal(actuator.torque, np.zeros(3))
    command = np.array([1.25, -30.0, 24.5])
    applied = actuator.step(command, np.array([3.0, 0.0, -2.0]), 1e-3)
    np.testing.assert_array_equal(applied, [1.25, -24.0, 24.0])
    np.testing.assert_array_equal(actuator.torque, applied)
    actuator.reset(np.array([2.0, -1.0, 0.5]))
    np.testing.assert_array_equal(actuator.torque, [2.0, -1.0, 0.5])


def test_step_returns_the_mean_spring_torque_over_the_period():
    command, velocity, dt = np.array([10.0, -3.0, 0.5]), np.array([-1.5, -0.4, 0.0]), 1e-3
    coarse = SeriesElasticActuators(EFFORT, substeps=10)
    by_hand = SeriesElasticActuators(EFFORT, substeps=1)
    finer = SeriesElasticActuators(EFFORT, substeps=1000)
    for actuator in (coarse, by_hand, finer):
        actuator.reset(np.array([1.0, 2.0, 0.5]))
    for _ in range(3):
        mean = coarse.step(command, velocity, dt)
        pieces = [by_hand.step(command, velocity, dt / 10) for _ in range(10)]
        np.testing.assert_allclose(mean, np.mean(pieces, axis=0), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(coarse.torque, by_hand.torque, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(mean, finer.step(command, velocity, dt), atol=2e-3)
        assert abs(mean[0] - coarse.torque[0]) > 5e-3  # the mean, not the end of the period


def test_same_inputs_give_bit_identical_outputs():
    rng = np.random.default_rng(7)
    commands, velocities = rng.uniform(-30, 30, (200, 3)), rng.uniform(-1, 1, (200, 3))
    runs = []
    for _ in range(2):
        actuator = SeriesElasticActuators(EFFORT)
        runs.append(np.array([actuator.step(c, v, 1e-3) for c, v in zip(commands, velocities, strict=True)]))
    assert np.array_equal(runs[0], runs[1])


def test_torque_resolution_is_one_encoder_count_of_spring_deflection():
    assert SeriesElasticActuators(EFFORT).torque_resolution == pytest.approx(150.0 * 2 * math.pi / 7500, rel=1e-12)


@pytest.mark.parametrize("field", [f.name for f in dataclasses.fields(SeaParameters)])
@pytest.mark.parametrize("value", [0.0, -1.5, math.nan, math.inf])
def test_bad_parameters_name_the_field_and_value(field, value):
    with pytest.raises(ValueError, match=rf"{field}.*{value!r}"):
        SeaParameters(**{field: value})


def test_make_actuators():
    assert ACTUATORS == ("ideal", "sea")
    assert isinstance(make_actuators("ideal", EFFORT), IdealActuators)
    parameters = SeaParameters(torque_bandwidth=8.0)
    sea = make_actuators("sea", EFFORT, parameters)
    assert isinstance(sea, SeriesElasticActuators) and sea.parameters is parameters
    assert make_actuators("sea", EFFORT).parameters == DEFAULT
    with pytest.raises(ValueError, match="actuator.*'hydraulic'"):
        make_actuators("hydraulic", EFFORT)


def test_rise_time_of_a_first_order_response():
    t = np.linspace(0.0, 0.5, 50001)
    tau = 0.02
    assert rise_time(t, 4.0 * (1.0 - np.exp(-t / tau)), 4.0) == pytest.approx(tau * math.log(9.0), rel=1e-6)
    with pytest.raises(ValueError, match="90 %"):
        rise_time(t, 0.5 * (1.0 - np.exp(-t / tau)), 4.0)


def test_step_responses_slow_down_with_the_amplitude():
    small, large = (rise_time(*step_response(DEFAULT, a), a) for a in (1.0, 10.0))
    assert large > small > 0.0
    # a 10 N m step cannot rise faster than the slew rate allows
    assert large >= 0.8 * 10.0 / SLEW


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    st.lists(
        st.tuples(st.lists(st.floats(-60.0, 60.0), min_size=3, max_size=3), st.integers(1, 40)),
        min_size=1,
        max_size=12,
    )
)
def test_spring_torque_stays_within_the_effort_and_finite(segments):
    dt = 1e-3
    actuator = SeriesElasticActuators(EFFORT)
    bound = EFFORT + SLEW * dt
    for command, hold in segments:
        for _ in range(hold):
            mean = actuator.step(np.array(command), np.zeros(3), dt)
            assert np.all(np.isfinite(mean)) and np.all(np.isfinite(actuator.torque))
            assert np.all(np.abs(mean) <= bound) and np.all(np.abs(actuator.torque) <= bound)
