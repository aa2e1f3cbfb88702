"""Viability rows with the motor's braking capacity, the holding check, and qp on random URDF variants.

The bounds are checked against a hand computation on the nominal DIPM, against physics (a joint
riding its bound until it stops needs no more than its effort and stops inside its range, where the
constant 12 rad/s^2 of before asked more of the heavy trunk's hip than it has), and in closed-loop
runs: on the DIPM with its trunk 20 % heavier the 6 N s push drove the hip out of its range before;
on random variants of both URDFs no push of the runs makes a joint leave its range, and every
fallback step of the controller appears in the log's count.
"""

import math
import tempfile
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import event, example, given, settings
from hypothesis import strategies as st
from urdf_variants import Variation, variations, write_variant
from wrapped_controller import WrappedController

from tulip_qp.cli import main
from tulip_qp.controllers import make_controller
from tulip_qp.holding import holding_check, holding_sides
from tulip_qp.model import load_robot
from tulip_qp.push import GaussianPush
from tulip_qp.qp.constraints import JointLimitConstraint, acceleration_bounds
from tulip_qp.qp.constraints.joint_limits import braking_capacity, gravity_lipschitz, side_bound
from tulip_qp.simulation import simulate

DT = 1e-3
CAP = 12.0  # the QP controller's largest deceleration assumed (rad/s^2)
MARGIN = 0.02  # its range inset (rad)
HEAVY_TRUNK = Variation("dipm", masses={"trunk": 1.2})


@pytest.fixture(scope="module")
def heavy():
    with tempfile.TemporaryDirectory() as directory:
        yield load_robot(write_variant(HEAVY_TRUNK, directory))


def _state(robot, q, v):
    """The quantities the bounds read, from Pinocchio (the controller's StepState carries the same)."""
    data = robot.data()
    mass = pin.crba(robot.model, data, q)
    return SimpleNamespace(
        q=np.asarray(q, float),
        v=np.asarray(v, float),
        mass_matrix=np.triu(mass) + np.triu(mass, 1).T,
        gravity_torque=np.concatenate([np.zeros(robot.base_dofs), pin.computeGeneralizedGravity(robot.model, data, q)]),
    )


def test_lipschitz_constant_bounds_gravity_and_its_slope(tulip):
    """|g_i| and |d g_i / d q_i| never exceed L_i (sampled over the ranges); for a single rod L = m g c."""
    lipschitz = gravity_lipschitz(tulip)
    data = tulip.data()
    rng = np.random.default_rng(0)
    for _ in range(200):
        q = rng.uniform(tulip.lower, tulip.upper)
        gravity = pin.computeGeneralizedGravity(tulip.model, data, q).copy()
        slope = np.diag(pin.computeGeneralizedGravityDerivatives(tulip.model, data, q))
        assert np.all(np.abs(gravity) <= lipschitz + 1e-9)
        assert np.all(np.abs(slope) <= lipschitz + 1e-9)
    assert lipschitz[tulip.hip] == pytest.approx(tulip.gravity * 11.46 * 0.225)


def test_bound_on_nominal_dipm_equals_hand_computation(dipm):
    """Trunk upright, hip swinging forward at 1 rad/s toward its lower limit: the numbers by hand."""
    constraint = JointLimitConstraint(dipm, DT, CAP, MARGIN)
    q, v = np.zeros(2), np.array([0.0, -1.0])
    lower, _ = constraint.bounds(_state(dipm, q, v))
    lipschitz = 9.81 * 11.46 * 0.250  # trunk mass, CoM 0.250 m above the hip (dipm.urdf)
    inertia = 0.20518 + 11.46 * 0.250**2  # about the hip
    back = DT * 1.0  # the step's travel toward the limit
    torque = 24.0 - 0.0 - lipschitz * back  # effort, no gravity torque upright, less the step's change
    way = 0.0 - (-math.pi / 3 + MARGIN) - back
    reach = torque / lipschitz  # where gravity would have taken the whole effort: 0.853 rad < way
    work = torque * reach - 0.5 * lipschitz * reach**2
    a_dec = work / (inertia * way)  # 10.81 rad/s^2, below the cap
    assert a_dec == pytest.approx(10.81, abs=0.01)
    # rule 3 for the lower side, the mirror of the upper (-q = 0, -v = 1, -q_min = pi/3 - margin); it is
    # the binding rule: the position and velocity rules allow -2e6 and -9000 rad/s^2
    discriminant = a_dec**2 * DT**2 - 4.0 * a_dec * DT * 1.0 + 8.0 * a_dec * (math.pi / 3 - MARGIN)
    viability = -((-(2.0 * 1.0 + a_dec * DT) + math.sqrt(discriminant)) / (2.0 * DT))
    assert lower[dipm.hip] == pytest.approx(viability, rel=1e-12)


def test_no_deceleration_promised_where_gravity_beats_the_effort(heavy):
    """Trunk forward near the hip's lower limit, gravity above 24 N m: the row promises no braking, it lets the
    hip accelerate toward the limit by what the full braking torque leaves, (g - e) / M_hh."""
    constraint = JointLimitConstraint(heavy, DT, CAP, MARGIN)
    q, v = np.array([0.0, -0.95]), np.array([0.0, -0.2])
    state = _state(heavy, q, v)
    gravity = state.gravity_torque[heavy.base_dofs + heavy.hip]
    effort, lipschitz = heavy.effort_limit[heavy.hip], constraint.lipschitz[heavy.hip]
    assert gravity > effort
    lower, _ = constraint.bounds(state)
    torque_left = effort - gravity - lipschitz * DT * 0.2  # negative: no torque left to brake
    assert lower[heavy.hip] == pytest.approx(torque_left / state.mass_matrix[heavy.hip, heavy.hip], rel=1e-12)
    assert lower[heavy.hip] < 0.0
    assert braking_capacity(-1.0, 30.0, 24.0, 1.0, 0.5, CAP) == (0.0, -1.0)
    assert braking_capacity(10.0, 1e-9, 24.0, 1.0, 0.5, CAP) == (CAP, CAP)  # no gravity: the cap


def test_bounds_equal_the_formulas_they_write_out(tulip):
    """``bounds`` writes out braking_capacity and side_bound for speed: the same numbers as the functions."""
    knee = tulip.knee
    constraint = JointLimitConstraint(tulip, DT, CAP, MARGIN, (knee,))
    rng = np.random.default_rng(1)
    for _ in range(200):
        q, v = rng.uniform(tulip.lower - 0.05, tulip.upper + 0.05), rng.normal(scale=3.0, size=tulip.nq)
        state = _state(tulip, q, v)
        lower, upper = constraint.bounds(state)
        gravity, inertia = state.gravity_torque[tulip.base_dofs :], np.diag(state.mass_matrix)
        for i in range(tulip.nq):
            effort, lipschitz, v_max = tulip.effort_limit[i], constraint.lipschitz[i], tulip.velocity_limit[i]
            q_max, q_min = tulip.upper[i] - MARGIN, tulip.lower[i] + MARGIN
            ahead, back = DT * max(v[i], 0.0), DT * max(-v[i], 0.0)
            torque = effort + gravity[i] - lipschitz * ahead
            a_dec, brake = braking_capacity(torque, lipschitz, effort, inertia[i], q_max - q[i] - ahead, CAP)
            assert upper[i] == pytest.approx(side_bound(q[i], v[i], q_max, v_max, a_dec, DT, brake), rel=1e-12)
            if i == knee:  # its stop's side: the velocity rule only
                assert lower[i] == pytest.approx((-v_max - v[i]) / DT, rel=1e-12)
                continue
            torque = effort - gravity[i] - lipschitz * back
            a_dec, brake = braking_capacity(torque, lipschitz, effort, inertia[i], q[i] - q_min - back, CAP)
            expected = -side_bound(-q[i], -v[i], -q_min, v_max, a_dec, DT, brake)
            assert lower[i] == pytest.approx(expected, rel=1e-12)


def _ride_the_bound(robot, lower_bound, speed):
    """The hip swings forward at ``speed`` (rad/s) from -0.3 rad, the ankle held upright: it falls freely
    until its lower bound stops it, then brakes on the bound, for at most 3 s. Returns the hip torque of
    each step, the lowest hip angle and whether it stopped (below 1e-3 rad/s). The held acceleration is
    integrated exactly (Del Prete's discrete-time model)."""
    data = robot.data()
    q, v = np.array([0.0, -0.3]), np.array([0.0, -speed])
    torques, lowest = [], q[robot.hip]
    for _ in range(3000):
        if v[robot.hip] > -1e-3:
            return np.array(torques), lowest, True
        bias = pin.rnea(robot.model, data, q, v, np.zeros(robot.nq))
        inertia = pin.crba(robot.model, data, q)[robot.hip, robot.hip]
        a = np.zeros(robot.nq)
        a[robot.hip] = max(lower_bound(q, v), -bias[robot.hip] / inertia)  # free fall, or the bound
        torques.append(float(pin.rnea(robot.model, data, q, v, a)[robot.hip]))
        q, v = q + DT * v + 0.5 * DT * DT * a, v + DT * a
        lowest = min(lowest, q[robot.hip])
    return np.array(torques), lowest, False


def _new_rows(robot):
    """The hip's lower bound of the rows with the braking capacity."""
    constraint = JointLimitConstraint(robot, DT, CAP, MARGIN)
    return lambda q, v: constraint.bounds(_state(robot, q, v))[0][robot.hip]


def _constant_rows(robot):
    """The hip's lower bound of the rows of before: a constant 12 rad/s^2."""
    hip = robot.hip
    limits = (robot.lower[hip] + MARGIN, robot.upper[hip] - MARGIN, robot.velocity_limit[hip], CAP, DT)
    return lambda q, v: acceleration_bounds(q[hip], v[hip], *limits)[0]


@pytest.mark.parametrize(("name", "speed"), [("dipm", 1.0), ("dipm", 2.5), ("heavy", 1.0)])
def test_braking_on_the_bound_is_deliverable_and_stops_in_range(dipm, heavy, name, speed):
    """Riding the bound needs at most the effort and stops the hip inside the inset range (where gravity
    equals the effort if that comes first); the constant 12 rad/s^2 asks the heavy trunk's hip for more."""
    robot = {"dipm": dipm, "heavy": heavy}[name]
    torques, lowest, stopped = _ride_the_bound(robot, _new_rows(robot), speed)
    assert stopped
    assert np.max(np.abs(torques)) <= robot.effort_limit[robot.hip] + 1e-6
    assert lowest >= robot.lower[robot.hip] + MARGIN - 1e-6
    if name == "heavy":
        torques, _, _ = _ride_the_bound(robot, _constant_rows(robot), speed)
        assert np.max(np.abs(torques)) > 1.5 * robot.effort_limit[robot.hip]


def test_holding_check_findings_are_real(dipm, heavy):
    """Each finding names a configuration with the CoM over the foot where gravity beats the effort."""
    findings = holding_check(heavy)
    assert {(side.joint, side.side) for side in findings} == {("hip_pitch", "lower"), ("hip_pitch", "upper")}
    data = heavy.data()
    for side in findings:
        q = np.array(side.configuration)
        com = pin.centerOfMass(heavy.model, data, q)  # of the bodies above the (fixed) foot
        assert heavy.heel_x <= com[0] <= heavy.toe_x
        index = heavy.joint_names.index(side.joint)
        gravity = pin.computeGeneralizedGravity(heavy.model, data, q)[index]
        assert (gravity if side.side == "lower" else -gravity) == pytest.approx(side.torque)
        assert side.torque > side.effort
        assert "CANNOT HOLD" in side.describe()
    statuses = {(side.joint, side.side): side.status for side in holding_sides(dipm)}
    assert statuses[("ankle_pitch", "lower")] == statuses[("ankle_pitch", "upper")] == "unreachable"
    assert statuses[("hip_pitch", "upper")] == "holds"


def test_info_reports_the_holding_check(heavy, capsys):
    assert main(["info", "--model", str(heavy.path)]) == 0
    assert "hip_pitch lower limit -1.047 rad: CANNOT HOLD" in capsys.readouterr().out


def test_heavy_trunk_keeps_its_hip_in_range(heavy):
    """The push that drove the heavy trunk's hip out of its range (before: at t = 1.24 s) leaves it inside."""
    log = simulate(heavy, make_controller("qp", heavy), GaussianPush.from_impulse(6.0), duration=1.5)
    assert "left its range" not in log.outcome.reason, log.outcome.reason
    assert log.q[:, heavy.hip].min() >= heavy.lower[heavy.hip]


class _Counting(WrappedController):
    """Passes a controller through and counts the steps it reports as failed (a fallback)."""

    def __init__(self, controller):
        super().__init__(controller)
        self.fallbacks = 0

    def reset(self):
        super().reset()
        self.fallbacks = 0

    def __call__(self, q, v, **options):
        tau = self.controller(q, v, **options)
        self.fallbacks += bool(self.controller.status.solver_failed)
        return tau


@settings(max_examples=40, deadline=None, derandomize=True)
@given(variation=variations(), data=st.data())
def test_the_rows_never_ask_more_than_the_effort_on_random_urdfs(variation, data):
    """On random URDF variants (efforts -30 to +80 %, ranges -40 to +20 %) and random states, past the
    inset range included: each joint's bounds leave it an acceleration its effort delivers with the
    other joints held, ``lower <= (e - g) / M_ii`` and ``upper >= (-e - g) / M_ii`` (velocity products
    neglected, as in the rows). Before, a joint 0.1 mrad past the inset line (the drift of a torque held
    over a step) was asked for 330 rad/s^2, and the QP fell back (dipm, hip at 40 N m, 6.5 N s)."""
    with tempfile.TemporaryDirectory() as directory:
        robot = load_robot(write_variant(variation, directory))
    constraint = JointLimitConstraint(robot, DT, CAP, MARGIN)
    # each joint near one end of its inset range: up to 10 mrad past it, or up to 30 mrad inside
    depths = [data.draw(st.floats(-0.01, 0.03)) for _ in range(robot.nq)]
    ends = [data.draw(st.sampled_from(("lower", "upper"))) for _ in range(robot.nq)]
    q = np.array(
        [
            robot.lower[i] + MARGIN + depth if end == "lower" else robot.upper[i] - MARGIN - depth
            for i, (depth, end) in enumerate(zip(depths, ends, strict=True))
        ]
    )
    v = np.array([data.draw(st.floats(-v_max, v_max)) for v_max in robot.velocity_limit])
    state = _state(robot, q, v)
    lower, upper = constraint.bounds(state)
    gravity, inertia = state.gravity_torque[robot.base_dofs :], np.diag(state.mass_matrix)
    effort = robot.effort_limit
    assert np.all(lower <= (effort - gravity) / inertia + 1e-9)
    assert np.all(upper >= (-effort - gravity) / inertia - 1e-9)


#: dipm with its hip at 40 N m (24 in the URDF): the push that drove the hip 0.2 mrad past its inset
#: range while it braked at the rows' 12 rad/s^2, so that the QP fell back for 10 steps (issue 22)
STRONG_HIP = Variation("dipm", efforts={"hip_pitch": 40.0 / 24.0})


@settings(max_examples=6, deadline=None, derandomize=True)
@given(variation=variations(), impulse=st.floats(4.0, 7.0))
@example(variation=STRONG_HIP, impulse=6.4)
def test_qp_keeps_joints_in_range_on_random_urdfs(variation, impulse):
    """Fixed foot, up to 1.5 s after a push: no joint leaves its range, a recovered run has no fallback
    step, and the log counts every fallback step.

    The runs are decisive: one that has settled at rest (no constraint active, every joint slower than
    0.1 rad/s for 0.2 s, :class:`tulip_qp.simulation.Simulator`) stops there, about 0.5 s after a small
    push; a joint at rest and held there leaves its range no more."""
    with tempfile.TemporaryDirectory() as directory:
        robot = load_robot(write_variant(variation, directory))
    controller = _Counting(make_controller("qp", robot))
    log = simulate(robot, controller, GaussianPush.from_impulse(impulse), duration=1.5, decisive=True)
    assert "left its range" not in log.outcome.reason, log.outcome.reason
    assert int(log.solver_failed.sum()) == controller.fallbacks
    if log.outcome.recovered:
        assert controller.fallbacks == 0, log.outcome.reason
    event(f"fallback steps: {controller.fallbacks}")
