"""QP constraints hold on the torques it returns, checked by independent recomputation through Pinocchio.

The torques are applied with ABA (plus a push the controller does not see,
as an external force in the dynamics), the ground wrench is recomputed by
RNEA (:func:`tulip_qp.dynamics.ground_wrench`), and the CoP, friction,
normal force, torque limits and the joint-limit viability condition are
checked on that, not on the QP's variables.

Pushes: the controller does not see the push, but its momentum observer
(:mod:`tulip_qp.qp.observer`, a first-order filter of bandwidth K_O) infers it
from the state history. The property test therefore runs ``SETTLE_STEPS``
control steps from the random state with a constant push acting, and checks
the last one, once the observer's estimate has converged to (1 - K_O dt)^n
of the push. Pushes up to 200 N, the peak of the largest pushes of the sweep.
"""

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from tulip_qp.capture import cop_from_wrench
from tulip_qp.controllers import make_controller
from tulip_qp.dynamics import ground_wrench, push_forces
from tulip_qp.model import load_robot
from tulip_qp.plants.base import two_point_split
from tulip_qp.push import GaussianPush, PushApplicator
from tulip_qp.qp.constraints import acceleration_bounds
from tulip_qp.qp.state import StepState
from tulip_qp.simulation import TORQUE_TOLERANCE

ROBOTS = {name: load_robot(name) for name in ("dipm", "tulip")}
MAX_TEST_PUSH = 200.0  # N: the peak force of a 6.7 N s push (sigma = 0.08 / 6 s)
SETTLE_STEPS = 12  # observer residual (1 - 0.5)^12 = 0.02 % of the push


def _state(robot, ankle, hip, knee, rates):
    q, v = np.zeros(robot.nq), np.array(rates[: robot.nq], dtype=float)
    q[robot.ankle], q[robot.hip] = ankle, hip
    if robot.knee is not None:
        q[robot.knee] = knee
    return q, v


def _realised(robot, controller, q, v, tau, push):
    """Accelerations and ground wrench of the torques ``tau`` with a horizontal push (N) at the push frame.

    A joint on its stop is a rigid unilateral stop: its stop torque is what keeps it at the
    acceleration the stop model imposes (found with two ABA calls), or zero if that would pull.
    """
    data = robot.data()
    pin.forwardKinematics(robot.model, data, q)
    fext = push_forces(robot, data, robot.frame_ids["push"], np.array([push, 0.0, 0.0]))
    stops = _on_stop(robot, controller, q)
    total = tau.copy()
    for joint in stops:
        target = -controller.gains.stop_rate_gain * v[joint]
        a0 = pin.aba(robot.model, data, q, v, total, fext)[joint]
        unit = total.copy()
        unit[joint] += 1.0
        a1 = pin.aba(robot.model, data, q, v, unit, fext)[joint]
        # a stop cannot pull: if it would have to, the joint leaves its stop (as in the simulator)
        total[joint] += max(0.0, (target - a0) / (a1 - a0))
    a = np.array(pin.aba(robot.model, data, q, v, total, fext))
    pin.forwardKinematics(robot.model, data, q)
    return a, ground_wrench(robot, data, q, v, a, fext)


def _on_stop(robot, controller, q):
    """Joints resting on their mechanical stop at q (the controller's stop band)."""
    return [j for j in controller.stop_joints if q[j] <= robot.lower[j] + controller.gains.stop_band]


@pytest.mark.parametrize("name", ["dipm", "tulip"])
def test_foot_rows_and_torque_map_match_fixed_foot_rnea(name):
    """Free-foot model at a flat resting foot: foot rows = fixed-foot RNEA ground wrench, torques = RNEA."""
    robot = ROBOTS[name]
    data = robot.data()
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = rng.uniform(0.5 * robot.lower, 0.5 * robot.upper)
        v, a = rng.normal(size=robot.nq), rng.normal(size=robot.nq) * 5
        state = StepState(robot)
        state.update(q, v)
        pin.forwardKinematics(robot.model, data, q)  # ground_wrench needs data.oMi of q
        wrench = ground_wrench(robot, data, q, v, a)  # ankle wrench + the foot's weight
        assert state.foot_matrix @ a + state.foot_bias == pytest.approx(wrench, abs=1e-9)
        rnea = np.array(pin.rnea(robot.model, data, q, v, a))
        assert state.mass_matrix @ a + state.bias == pytest.approx(rnea, abs=1e-9)
        # B maps heel/toe forces to the wrench about the foot origin: the two-point split inverts it
        split = two_point_split(wrench, robot.heel_x, robot.toe_x, robot.sole_z)
        assert state.contact_matrix @ split == pytest.approx(wrench, abs=1e-9)


def test_viability_bound_stops_inside_range():
    """Braking at a_dec after the bound's acceleration stops the joint before q_max (Del Prete 2018)."""
    dt, a_dec, q_max = 1e-3, 12.0, 1.0
    for q, v in [(0.0, 3.0), (0.5, 3.3), (0.9, 1.0), (0.99, 0.1)]:
        _, upper = acceleration_bounds(q, v, -q_max, q_max, 10.0, a_dec, dt)
        q1, v1 = q + dt * v + 0.5 * dt * dt * upper, v + dt * upper
        assert q1 + max(v1, 0.0) ** 2 / (2 * a_dec) <= q_max + 1e-9


# derandomized, so the suite is deterministic; the example below is a counterexample that a random
# run found (the QP falls back while a 101 N push holds the hip moving at -1 rad/s; issue 22):
# it is expected to fail until the viability rows cover it
@settings(max_examples=60, deadline=None, derandomize=True)
@example(name="dipm", controller_name="qp", ankle=0.0, hip=-0.75, knee=0.0, rates=[0.0, -1.0, 0.0], push=101.0).xfail(
    reason="known fallback: a 101 N push with the hip moving at -1 rad/s (issue 22)", raises=AssertionError
)
@given(
    name=st.sampled_from(["dipm", "tulip"]),
    controller_name=st.sampled_from(["qp", "qp-ankle"]),
    ankle=st.floats(-0.25, 0.25),
    hip=st.floats(-0.8, 0.8),
    knee=st.sampled_from([0.0, 0.004, 0.2, 0.6]),
    rates=st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),
    push=st.floats(-MAX_TEST_PUSH, MAX_TEST_PUSH),
)
def test_returned_torques_satisfy_constraints(name, controller_name, ankle, hip, knee, rates, push):
    robot = ROBOTS[name]
    controller = make_controller(controller_name, robot)
    q, v = _state(robot, ankle, hip, knee, rates)
    data = robot.data()
    com = pin.centerOfMass(robot.model, data, q)
    assume(robot.heel_x + 0.01 <= com[0] <= robot.toe_x - 0.01)  # a reachable standing state
    # the push acts from the start; the observer's estimate converges within SETTLE_STEPS steps
    failed = 0
    for _ in range(SETTLE_STEPS):
        tau = controller(q, v)
        failed += controller.status.solver_failed
        a, _ = _realised(robot, controller, q, v, tau, push)
        q, v = q + 1e-3 * v + 0.5e-6 * a, v + 1e-3 * a
    tau = controller(q, v)
    failed += controller.status.solver_failed
    assert failed == 0  # every drawn state is a reachable standing state: no step may fall back
    assert np.all(np.isfinite(tau))
    assert np.all(np.abs(tau) <= robot.effort_limit + TORQUE_TOLERANCE)  # unclipped: the simulator counts beyond
    a, wrench = _realised(robot, controller, q, v, tau, push)
    force_x, force_z, _ = wrench
    cop = cop_from_wrench(wrench, robot.sole_z)
    assert robot.heel_x - 1e-7 <= cop <= robot.toe_x + 1e-7
    assert abs(force_x) <= 0.7 * force_z + 1e-6
    assert force_z > 0.0
    a_free, wrench_free = _realised(robot, controller, q, v, tau, 0.0)
    assert wrench_free[1] >= 10.0 - 1e-6
    # joint-limit viability of the next state (no push): each joint can still stop inside its range
    joint_limits = controller.joint_limits
    for i in range(robot.nq):
        if i in _on_stop(robot, controller, q):
            continue
        q1, v1 = q[i] + 1e-3 * v[i] + 0.5e-6 * a_free[i], v[i] + 1e-3 * a_free[i]
        q_max = robot.upper[i] - joint_limits.position_margin
        q_min = robot.lower[i] + joint_limits.position_margin
        a_dec = joint_limits.deceleration[i]
        if q_min <= q[i] <= q_max and _viable(q[i], v[i], q_min, q_max, a_dec):
            assert q1 + max(v1, 0.0) ** 2 / (2 * a_dec) <= q_max + 1e-6
            if i not in joint_limits.stop_joints:
                assert q1 - max(-v1, 0.0) ** 2 / (2 * a_dec) >= q_min - 1e-6


def _viable(q, v, q_min, q_max, a_dec):
    """The state itself is viable (with 1 ms of slack): otherwise no bound can make the next one viable."""
    return q + max(v, 0.0) ** 2 / (2 * a_dec) <= q_max - 0.01 and q - max(-v, 0.0) ** 2 / (2 * a_dec) >= q_min + 0.01


def test_knee_stop_torque_pushes(tulip):
    """Standing on its stop, the knee presses it with at least lambda_min (it stays on its stop)."""
    from tulip_qp.posture import nominal_posture

    controller = make_controller("qp", tulip)
    q, v = nominal_posture(tulip), np.zeros(tulip.nq)
    tau = controller(q, v)
    data = tulip.data()
    # rigid stop at rest: the stop supplies what gravity needs beyond the knee torque
    gravity = pin.computeGeneralizedGravity(tulip.model, data, q)
    assert np.delete(tau - gravity, tulip.knee) == pytest.approx(0.0, abs=1e-6)
    assert gravity[tulip.knee] - tau[tulip.knee] >= controller.gains.stop_torque_minimum - 1e-6
    assert not math.isnan(controller.status.desired_cop)


@pytest.mark.parametrize("name", ["dipm", "tulip"])
def test_held_normal_forces_are_the_torques_held_on_the_next_state(name):
    """The hold margin's edge forces (the last torques acting on the new state, and with a change of the
    push as its anticipation adds one) equal ABA + RNEA's."""
    robot = ROBOTS[name]
    controller = make_controller("qp", robot, hold_margin=True)
    constraint = controller.contact_forces
    data = robot.data()
    rng = np.random.default_rng(5)
    for _ in range(10):
        q = rng.uniform(0.5 * robot.lower, 0.5 * robot.upper)
        if robot.knee is not None:
            q[robot.knee] = 0.5  # off its stop: no stop torque
        v, tau = rng.normal(size=robot.nq), rng.uniform(-20.0, 20.0, size=robot.nq)
        x = np.zeros(controller.layout.nx)
        x[controller.layout.force(0, 0)], x[controller.layout.force(1, 0)] = 0.3, 0.7  # any f_x split
        constraint.remember(x, tau)
        controller.state.update(q, v)
        controller.state.set_external(None, 0.0)
        a = np.array(pin.aba(robot.model, data, q, v, tau))
        wrench = ground_wrench(robot, data, q, v, a)
        expected = two_point_split(wrench, robot.heel_x, robot.toe_x, robot.sole_z)[[1, 3]]
        assert constraint.held_normal_forces(controller.state) == pytest.approx(expected, abs=1e-8)
        # a change of the push, as the anticipation adds it: the same torques against a horizontal
        # force at the push frame, its generalised force in the floating model J^T f = h(q) - rnea(q, f)
        pusher = PushApplicator(robot, GaussianPush.from_impulse(1.0))
        force = rng.uniform(-50.0, 50.0)
        pin.forwardKinematics(robot.model, data, q)
        applied = pusher.external_forces(data, force)
        a = np.array(pin.aba(robot.model, data, q, v, tau, applied))
        wrench = ground_wrench(robot, data, q, v, a, applied)
        expected = two_point_split(wrench, robot.heel_x, robot.toe_x, robot.sole_z)[[1, 3]]
        floating, floating_data = robot.floating_model, robot.floating_model.createData()
        configuration, zero = np.concatenate([np.zeros(3), q]), np.zeros(floating.nv)
        pin.forwardKinematics(floating, floating_data, configuration)
        floating_applied = pusher.floating_external_forces(floating_data, force)
        change = pin.rnea(floating, floating_data, configuration, zero, zero) - pin.rnea(
            floating, floating_data, configuration, zero, zero, floating_applied
        )
        assert constraint.held_normal_forces(controller.state, change) == pytest.approx(expected, abs=1e-8)


def test_the_hold_margin_keeps_the_cop_in_the_sole_to_the_end_of_each_step(dipm):
    """dipm ``mpc`` at 6.5 N s: its CoP passes the toe by 1.3 mm at the end of a step without the
    margin (the hip spins at -7 rad/s, the torques are held for 1 ms); with it, by nothing."""
    from tulip_qp.push import GaussianPush
    from tulip_qp.simulation import simulate

    excess = {}
    for hold in (False, True):
        controller = make_controller("mpc", dipm, hold_margin=hold)
        log = simulate(dipm, controller, GaussianPush.from_impulse(6.5), duration=0.3)
        excess[hold] = float(log.cop_excess.max())
    assert excess[False] > 5e-4
    assert excess[True] == 0.0


def test_the_hold_margin_keeps_each_edge_loaded_at_every_substep_of_a_free_foot_push(dipm):
    """dipm ``qp`` on the free foot at 6.4 N s: the least heel/toe force over every substep (the plant's
    own, per point) stays within 0.1 N of the QP's 1 N minimum with the hold margin (the default). Without
    its push anticipation the rising push unloads the heel to about 0.3 N, without the margin to 0."""
    from tulip_qp.simulation import SimulationConfig, simulate

    least = {}
    for variant in ("off", "no anticipation", "default"):
        controller = make_controller("qp", dipm, hold_margin=variant != "off")
        if variant == "no anticipation":
            controller.contact_forces.push_steps = 0.0
        log = simulate(dipm, controller, GaussianPush.from_impulse(6.4), SimulationConfig(contact="foot"), duration=0.4)
        assert not log.outcome.fell and not log.solver_failed.any()
        least[variant] = float(log.edge_force_min.min())
    assert least["off"] < 0.2 and least["no anticipation"] < 0.6
    assert least["default"] > controller.gains.min_edge_force - 0.1
