"""Imperfect sensing: encoder quantisation, filtered differentiation and the CoM-estimate drift of Fig. 10-1."""

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tulip_qp.hardware.sensing import SENSINGS, IdealSensing, SensingParameters, ThesisSensing, make_sensing

DT = 1e-3
COUNT = 2 * math.pi / 7500


def run(sensing, qs, vs=None):
    """Reset on the first sample, then measure every sample; stacked (q_hat, v_hat)."""
    vs = np.zeros_like(qs) if vs is None else vs
    sensing.reset(qs[0], vs[0])
    out = [sensing.measure(k * DT, q, v) for k, (q, v) in enumerate(zip(qs, vs, strict=True))]
    return np.array([o[0] for o in out]), np.array([o[1] for o in out])


def hip_ramp(robot, speeds, q0=0.05):
    """Joint trajectories at rest except the hip, which moves at ``speeds[k]`` (rad/s) during step k."""
    qs = np.zeros((len(speeds), robot.nq))
    qs[:, robot.hip] = q0 + np.concatenate([[0.0], np.cumsum(speeds[1:]) * DT])
    return qs


def test_names_and_factory(tulip):
    assert SENSINGS == ("ideal", "thesis")
    assert isinstance(make_sensing("ideal", tulip, DT), IdealSensing)
    sensing = make_sensing("thesis", tulip, DT, SensingParameters(seed=3))
    assert isinstance(sensing, ThesisSensing) and sensing.parameters.seed == 3


def test_default_com_height_is_com_above_ankle(tulip, dipm):
    for robot in (tulip, dipm):
        data = robot.data()
        com = pin.centerOfMass(robot.model, data, np.zeros(robot.nq))
        ankle_z = data.oMi[robot.model.getJointId("ankle_pitch")].translation[2]
        assert ThesisSensing(robot, DT).com_height == pytest.approx(com[2] - ankle_z, abs=1e-12)
    assert ThesisSensing(tulip, DT, com_height=0.9).com_height == 0.9


def test_angles_are_read_in_encoder_counts(tulip):
    sensing = ThesisSensing(tulip, DT)
    q = np.array([0.1234567, 1.0000001, -0.7654321])
    sensing.reset(q, np.zeros(3))
    t = 1.234
    q_hat, _ = sensing.measure(t, q, np.zeros(3))
    for joint in (tulip.knee, tulip.hip):
        counts = q_hat[joint] / COUNT
        assert counts == pytest.approx(round(counts), abs=1e-9)
        assert abs(q_hat[joint] - q[joint]) <= COUNT / 2 + 1e-12
        assert q_hat[joint] != q[joint]
    ankle = round(q[tulip.ankle] / COUNT) * COUNT
    assert q_hat[tulip.ankle] == pytest.approx(ankle + sensing.drift(t)[0], abs=1e-15)
    assert sensing.drift(t)[0] != 0.0


def test_first_velocity_differences_from_reset(tulip):
    sensing = ThesisSensing(tulip, DT)
    q0, q1, v0 = np.array([0.0, 0.3, 0.2]), np.array([0.0, 0.3, 0.21]), np.array([0.0, 0.0, 2.0])
    sensing.reset(q0, v0)
    _, v_hat = sensing.measure(0.0, q1, v0)
    alpha = 1 - math.exp(-2 * math.pi * 50.0 * DT)
    difference = (round(0.21 / COUNT) - round(0.2 / COUNT)) * COUNT / DT
    assert v_hat[tulip.hip] == pytest.approx(2.0 + alpha * (difference - 2.0), abs=1e-12)
    assert v_hat[tulip.knee] == 0.0


def test_constant_speed_is_read_on_average(tulip):
    speeds = np.full(300, 1.0)
    _, v_hat = run(ThesisSensing(tulip, DT), hip_ramp(tulip, speeds))
    tau = 1 / (2 * math.pi * 50.0)
    settled = v_hat[round(5 * tau / DT) + 100 :, tulip.hip]
    assert abs(settled[:100].mean() - 1.0) < 0.01
    assert np.all(np.abs(settled - 1.0) <= COUNT / DT)


@pytest.mark.parametrize("cutoff", [20.0, 50.0])
def test_filter_lag_is_the_first_order_time_constant(tulip, cutoff):
    sensing = ThesisSensing(tulip, DT, SensingParameters(velocity_cutoff=cutoff))
    speed = 10 * COUNT / DT  # ten counts per step: the difference is exact and the step response clean
    speeds = np.concatenate([np.zeros(20), np.full(200, speed)])
    _, v_hat = run(sensing, hip_ramp(tulip, speeds, q0=0.0))
    k = np.arange(1, 200)
    assert np.allclose(v_hat[19 + k, tulip.hip], speed * (1 - np.exp(-2 * math.pi * cutoff * k * DT)), rtol=1e-9)
    rise = (np.argmax(v_hat[20:, tulip.hip] >= (1 - math.exp(-1)) * speed) + 1) * DT  # the speed steps at 19 DT
    assert abs(rise - 1 / (2 * math.pi * cutoff)) <= 2e-3


def test_drift_at_rest_matches_fig_10_1(tulip):
    parameters = SensingParameters()
    sensing = ThesisSensing(tulip, DT, parameters)
    steps = 60001
    q_hat, v_hat = run(sensing, np.zeros((steps, tulip.nq)))
    h = sensing.com_height
    assert np.abs(q_hat[:, tulip.ankle]).max() == pytest.approx(parameters.com_offset / h, abs=1e-9)
    assert np.abs(v_hat[:, tulip.ankle]).max() == pytest.approx(parameters.com_velocity_drift / h, abs=1e-9)
    others = [tulip.knee, tulip.hip]
    assert np.all(q_hat[:, others] == 0.0) and np.all(v_hat[:, others] == 0.0)
    s1, s2 = (
        q_hat[:, tulip.ankle] * h / parameters.com_offset,
        v_hat[:, tulip.ankle] * h / parameters.com_velocity_drift,
    )
    assert abs(np.corrcoef(s1, s2)[0, 1]) < 0.9  # independent signals, not one signal scaled twice
    data = tulip.data()
    true_x = pin.centerOfMass(tulip.model, data, np.zeros(tulip.nq))[0]
    shift = np.array([abs(pin.centerOfMass(tulip.model, data, q)[0] - true_x) for q in q_hat[::5]])
    assert shift.max() <= parameters.com_offset + h * COUNT
    assert shift.max() >= 0.8 * parameters.com_offset
    # slow: the bias changes by far less than its amplitude within 1 ms
    assert np.abs(np.diff(q_hat[:, tulip.ankle])).max() < 0.01 * parameters.com_offset / h


def test_same_seed_same_noise(tulip):
    speeds = np.sin(np.arange(500) * 0.02)
    qs = hip_ramp(tulip, speeds)
    qs[:, tulip.ankle] = 0.01 * np.cos(np.arange(500) * 0.01)
    first = ThesisSensing(tulip, DT, SensingParameters(seed=7))
    a = run(first, qs)
    b = run(ThesisSensing(tulip, DT, SensingParameters(seed=7)), qs)
    again = run(first, qs)
    other = run(ThesisSensing(tulip, DT, SensingParameters(seed=8)), qs)
    for x, y, z in zip(a, b, again, strict=True):
        assert np.array_equal(x, y) and np.array_equal(x, z)
    assert not np.array_equal(a[0][:, tulip.ankle], other[0][:, tulip.ankle])
    assert not np.array_equal(a[1][:, tulip.ankle], other[1][:, tulip.ankle])


def test_ideal_sensing_returns_copies(tulip):
    sensing = make_sensing("ideal", tulip, DT)
    q, v = np.array([0.1234567, 0.2, -0.3]), np.array([1.0, -2.0, 3.0])
    sensing.reset(q, v)
    q_hat, v_hat = sensing.measure(0.5, q, v)
    assert np.array_equal(q_hat, q) and np.array_equal(v_hat, v)
    assert q_hat is not q and v_hat is not v
    q_hat[0] = 9.0
    assert q[0] == 0.1234567
    torque = np.array([1.234, -0.051])
    read = sensing.torque(torque, 0.1)
    assert np.array_equal(read, torque) and read is not torque


def test_torque_is_read_in_resolution_steps(tulip):
    sensing = ThesisSensing(tulip, DT)
    torque = np.array([1.234, -0.051, 0.0, 7.3])
    read = sensing.torque(torque, 0.1)
    assert np.allclose(read, [1.2, -0.1, 0.0, 7.3], atol=1e-12)
    assert np.all(np.abs(read - torque) <= 0.05 + 1e-12)
    with pytest.raises(ValueError, match="resolution"):
        sensing.torque(torque, 0.0)


def test_non_finite_state_passes_through(tulip):
    sensing = ThesisSensing(tulip, DT)
    _, v_hat = sensing.measure(0.0, np.zeros(3), np.array([0.0, 0.5, 0.0]))  # no reset: resets from this state
    assert v_hat[tulip.knee] == pytest.approx(0.5 * math.exp(-2 * math.pi * 50.0 * DT), abs=1e-12)
    q = np.array([np.nan, 0.1, 0.2])
    q_hat, v_hat = sensing.measure(DT, q, np.zeros(3))
    assert np.isnan(q_hat[0]) and q_hat[1] == 0.1 and np.array_equal(v_hat, np.zeros(3))
    q_hat, v_hat = sensing.measure(2 * DT, np.zeros(3), np.array([np.inf, 0.0, 0.0]))
    assert np.isinf(v_hat[0])
    assert np.all(np.isfinite(np.concatenate(sensing.measure(3 * DT, np.zeros(3), np.zeros(3)))))


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("velocity_cutoff", -1.0),
        ("velocity_cutoff", "fast"),
        ("encoder_counts", 0),
        ("encoder_counts", 7500.0),
        ("com_offset", math.nan),
        ("com_velocity_drift", -0.015),
        ("drift_band", (0.5, 0.02)),
        ("drift_band", (0.0, 0.5)),
        ("drift_band", (0.02, math.inf)),
        ("drift_components", 0),
        ("seed", -1),
        ("seed", 1.5),
    ],
)
def test_bad_parameters_are_named(field, value):
    with pytest.raises(ValueError) as error:
        SensingParameters(**{field: value})
    assert field in str(error.value) and repr(value) in str(error.value)


def test_unknown_sensing_and_bad_step_are_named(tulip):
    with pytest.raises(ValueError, match="sensing.*'perfect'"):
        make_sensing("perfect", tulip, DT)
    with pytest.raises(ValueError, match="dt.*0.0"):
        ThesisSensing(tulip, 0.0)
    with pytest.raises(ValueError, match="com_height.*-1"):
        ThesisSensing(tulip, DT, com_height=-1.0)


@settings(max_examples=40, deadline=None)
@given(
    fractions=st.lists(st.floats(0.0, 1.0), min_size=3, max_size=3),
    seed=st.integers(0, 2**32),
    t=st.floats(0.0, 60.0),
)
def test_readings_stay_within_a_half_count_and_the_drift(tulip, fractions, seed, t):
    q = tulip.lower + np.array(fractions) * (tulip.upper - tulip.lower)
    sensing = ThesisSensing(tulip, DT, SensingParameters(seed=seed))
    sensing.reset(q, np.zeros(3))
    q_hat, v_hat = sensing.measure(t, q, np.zeros(3))
    bias, rate_bias = sensing.drift(t)
    error = np.abs(q_hat - q)
    error[tulip.ankle] -= abs(bias)
    assert np.all(error <= COUNT / 2 + 1e-12)
    assert abs(bias) <= 1.01 * sensing.parameters.com_offset / sensing.com_height
    assert np.all(np.isfinite(q_hat)) and np.all(np.isfinite(v_hat)) and math.isfinite(rate_bias)
