"""The receding-horizon controller (issue 12): the plan meets its own rows, rest, failed plans, random states."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import tulip_qp.mpc.planner as planner_module
from tulip_qp.controllers.mpc import MpcController, MpcSettings
from tulip_qp.controllers.qp import QpController
from tulip_qp.model import load_robot
from tulip_qp.mpc.planner import BalancePlanner, PlanSettings
from tulip_qp.posture import equilibrium_posture, nominal_posture
from tulip_qp.push import GaussianPush
from tulip_qp.simulation import Simulator

ROBOTS = {name: load_robot(name) for name in ("dipm", "tulip")}
#: Rows of a plan after a few SQP iterations hold to this fraction of their scale (24 N m for torques, 100 N
#: for forces: 0.024 N m, 0.1 N); a wrong Jacobian breaks them by percent (measured 0.1 on unconverged plans).
ROW_TOLERANCE = 1e-3
#: The planner's DAQP, reporting infeasibility (exit flag -1) on every plan; the 1 kHz QP keeps the real one.
#: How far beyond the ankle's reach the pushed state's ICP lies (m). The plan (4 iterations, default grid) captures
#: this state up to 1.5 mm (dipm) and 2.5 mm (tulip) beyond; on the former uniform 20 ms grid up to 0.5 mm (dipm, its
#: rows then off by 0.2 %) and 1 mm (tulip). A state with the hip at rest has little hip authority: the push
#: states of the bound move the hip at 2-5 rad/s.
BEYOND_REACH = 1e-3
FAILING_DAQP = SimpleNamespace(solve=lambda H, f, *rows: (np.zeros(len(f)), 0.0, -1, {}))


def _planner(robot, hip_locked: bool = False, plan: PlanSettings | None = None) -> BalancePlanner:
    free = [j for j in range(robot.nq) if robot.joint_names[j] != "knee_pitch"]
    planned = [robot.ankle] if hip_locked else free
    return BalancePlanner(robot, planned, free, nominal_posture(robot), plan or PlanSettings())


def _worst_violation(planner: BalancePlanner, plan, external: np.ndarray) -> float:
    """Largest violation of the nonlinear node rows at both ends of every interval, relative to its scale."""
    lower, upper = planner.node.bounds()
    scale = np.concatenate([np.ones(planner.node.rows - 5) * 24.0, np.full(5, 100.0)])
    worst = 0.0
    for k in range(planner.N):
        for q, v in ((plan.q[k], plan.v[k]), (plan.q[k + 1], plan.v[k + 1])):
            values = planner.node.values(q, v, plan.a[k], planner._decay[k] * external)
            worst = max(worst, float((np.maximum(lower - values, values - upper) / scale).max()))
    return worst


def _plan_steps(controller: MpcController, steps: int) -> list[int]:
    """The steps at which the controller should have planned in a run of ``steps`` steps: every period,
    and at each detection, after which the periods count from the detection's plan's start."""
    planned, next_plan = [], 0
    for step in range(steps):
        if step in controller.detected_at:
            planned.append(step)
            next_plan = step + controller.detection_steps
        elif step >= next_plan:
            planned.append(step)
            next_plan = step + controller.period_steps
    return planned


def test_a_detected_push_is_planned_for_at_once():
    """The plan at a detection starts ``detection_latency`` later, from the state predicted there, and the
    next periodic plan starts one period after it; before the push, one plan a period."""
    robot = ROBOTS["dipm"]
    controller = MpcController(robot, hip_locked=False, record=True)
    simulator = Simulator(robot)
    q0 = equilibrium_posture(robot, controller, controller.icp_desired, simulator.stop_torque)
    push = GaussianPush.from_impulse(4.0)
    log = simulator.run(controller, push, q0, duration=0.3)
    (detected,) = controller.detected_at
    # detected on the push's rise, before its peak (the observer's bandwidth lags it by a few ms)
    assert push.centre - 3 * push.sigma < detected * controller.dt < push.centre
    starts = [start for start, _ in controller.plans]
    event = detected + controller.detection_steps
    periodic_before = [k + controller.period_steps for k in range(0, detected, controller.period_steps)]
    assert starts[: len(periodic_before)] == periodic_before
    after = starts[len(periodic_before) :]
    assert after[0] == event and np.all(np.diff(after) == controller.period_steps)
    assert controller.plan_count == len(_plan_steps(controller, len(log.t)))


def _check_plan(robot, planner: BalancePlanner, plan, q0: np.ndarray, v0: np.ndarray, external: np.ndarray) -> None:
    """Double integrator, ranges, speeds, terminal rest and ICP, node rows: everything the plan promises."""
    h, planned = np.diff(plan.times)[:, None], planner.planned
    assert plan.q[0] == pytest.approx(q0, abs=1e-12)
    np.testing.assert_allclose(plan.q[1:], plan.q[:-1] + h * plan.v[:-1] + 0.5 * h * h * plan.a, atol=1e-12)
    np.testing.assert_allclose(plan.v[1:], plan.v[:-1] + h * plan.a, atol=1e-12)
    margin = planner.settings.position_margin
    assert np.all(plan.q[1:, planned] >= robot.lower[planned] + margin - 1e-9)
    assert np.all(plan.q[1:, planned] <= robot.upper[planned] - margin + 1e-9)
    above_ankle = [j for j in planned if j != robot.ankle]
    # the terminal rows are an exact penalty: met to the solver's tolerance
    assert plan.v[-1, above_ankle] == pytest.approx(0.0, abs=1e-5)
    icp = planner.terminal.evaluate(plan.q[-1], plan.v[-1])[0]
    assert planner.terminal.lower - 1e-5 <= icp <= planner.terminal.upper + 1e-5
    assert planner.last_slack == pytest.approx((0.0, 0.0), abs=1e-5)
    assert _worst_violation(planner, plan, external) <= ROW_TOLERANCE


@pytest.mark.parametrize("name", ["dipm", "tulip"])
def test_plan_of_a_pushed_state_meets_its_constraints(name):
    """A forward fall whose ICP lies BEYOND_REACH past the ankle's reach ``x_ankle + tau_max / (m g)``
    (past the terminal set by that plus its inset): the ankle alone cannot stop it, the hip-locked plan
    has no capturing plan, the hip-free plan bends the hip and captures it, and along it every torque,
    CoP, friction and F_z row holds at both ends of every interval."""
    robot = ROBOTS[name]
    planner = _planner(robot)
    q0 = nominal_posture(robot)
    reach = planner.terminal.upper + planner.settings.icp_margin  # the ankle's reach (inside the toe)
    v0 = np.zeros(robot.nq)
    at_rest = planner.terminal.evaluate(q0, v0)[0]
    v0[robot.ankle] = 1.0
    per_rate = planner.terminal.evaluate(q0, v0)[0] - at_rest  # the ICP is affine in the rates
    v0[robot.ankle] = (reach + BEYOND_REACH - at_rest) / per_rate
    assert planner.terminal.evaluate(q0, v0)[0] == pytest.approx(reach + BEYOND_REACH, abs=1e-9)
    external = np.zeros(robot.floating_model.nv)
    plan = planner.solve(q0, v0, external, iterations=4)
    assert plan is not None
    _check_plan(robot, planner, plan, q0, v0, external)
    assert np.abs(plan.q[:, robot.hip] - q0[robot.hip]).max() > 0.1  # the hip strategy
    # with the hip locked the same state has no capturing plan: the terminal slack says so
    locked = _planner(robot, hip_locked=True)
    assert locked.solve(q0, v0, external, iterations=4) is not None
    assert locked.last_slack[0] > 1e-3


@settings(max_examples=25, deadline=None)
@given(
    name=st.sampled_from(["dipm", "tulip"]),
    ankle=st.floats(-0.08, 0.08),
    hip=st.floats(-0.4, 0.4),
    rates=st.lists(st.floats(-0.15, 0.15), min_size=2, max_size=2),
    push=st.floats(-20.0, 20.0),
)
def test_plans_of_random_standing_states_meet_their_constraints(name, ankle, hip, rates, push):
    """Random slowly moving standing states (CoM over the foot) under a small observed push: capturable,
    and the converged plan keeps every row (the QP's hypothesis test, for the plan)."""
    robot = ROBOTS[name]
    q0 = nominal_posture(robot)
    q0[robot.ankle] += ankle
    q0[robot.hip] += hip
    v0 = np.zeros(robot.nq)
    v0[[robot.ankle, robot.hip]] = rates
    com = pin.centerOfMass(robot.model, robot.data(), q0)
    assume(robot.heel_x + 0.03 <= com[0] <= robot.toe_x - 0.06)
    model = robot.floating_model
    data = model.createData()
    pin.computeJointJacobians(model, data, robot.floating_configuration(q0))
    pin.updateFramePlacements(model, data)
    jacobian = pin.getFrameJacobian(model, data, model.getFrameId("push"), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    external = push * jacobian[0]
    planner = _planner(robot)
    plan = planner.solve(q0, v0, external, iterations=4)
    assert plan is not None
    _check_plan(robot, planner, plan, q0, v0, external)


@pytest.mark.parametrize("hip_locked", [False, True])
def test_holds_still_at_rest(hip_locked):
    """At its equilibrium posture the controller sends gravity compensation and does not drift over 1 s."""
    robot = ROBOTS["dipm"]
    controller = MpcController(robot, hip_locked)
    simulator = Simulator(robot)
    q0 = equilibrium_posture(robot, controller, controller.icp_desired, simulator.stop_torque)
    controller.reset()
    tau = controller(q0, np.zeros(robot.nq))
    gravity = pin.computeGeneralizedGravity(robot.model, robot.data(), q0)
    assert tau == pytest.approx(gravity, abs=1e-6)
    log = simulator.run(controller, GaussianPush.from_impulse(1e-9), q0, duration=1.0)
    assert np.abs(log.q - q0).max() < 1e-6
    assert np.abs(log.v).max() < 1e-5
    assert controller.plan_failures == 0
    assert controller.plan_count == (len(log.t) - 1) // controller.period_steps + 1  # one at every period's step


@pytest.mark.parametrize("leg_angle", [False, True])
def test_the_ankle_measured_from_a_rocking_foot_chatters_and_the_leg_angle_does_not(leg_angle):
    """On a 0.3 kg foot on 2e5 N/m edges with torque sources, the ankle tracked from the foot takes
    the foot's own pitch rate into its damping: the ankle torque alternates between the CoP's ends
    at every 1 kHz step (about 2.5 rad/s of foot rate); tracked as the leg's angle it stands still."""
    from tulip_qp.simulation import SimulationConfig

    robot = ROBOTS["dipm"]
    controller = MpcController(robot, False, settings=MpcSettings(leg_angle=leg_angle))
    config = SimulationConfig(contact="foot", contact_model="compliant", contact_stiffness=2e5)
    simulator = Simulator(robot, config)
    q0 = equilibrium_posture(robot, controller, controller.icp_desired, simulator.stop_torque)
    log = simulator.run(controller, GaussianPush(0.0), q0, duration=0.3)
    rate, steps = np.abs(log.foot_v[50:, 2]).max(), np.abs(np.diff(log.tau_command[50:, robot.ankle])).max()
    if leg_angle:
        assert not log.outcome.fell and rate < 0.01 and steps < 0.1  # rad/s, N m per step
    else:
        assert rate > 1.0 and steps > 20.0


def test_failed_plans_fall_back_without_raising(monkeypatch):
    """With every plan failing, nothing raises, every plan is counted as failed, the QP runs on its own ICP
    task (the same torques as ``qp``) and ``status.solver_failed`` stays the 1 kHz QP's."""
    robot = ROBOTS["dipm"]
    controller = MpcController(robot, hip_locked=False)
    reference = QpController(robot, hip_locked=False)
    simulator = Simulator(robot)
    q0 = equilibrium_posture(robot, reference, reference.icp_desired, simulator.stop_torque)

    monkeypatch.setattr(planner_module, "daqp", FAILING_DAQP)
    push = GaussianPush.from_impulse(4.0)
    log = simulator.run(controller, push, q0, duration=0.3)
    assert controller.plan_count == len(_plan_steps(controller, len(log.t)))
    assert controller.plan_failures == controller.plan_count
    assert controller.plan is None and not log.solver_failed.any()
    assert np.allclose(log.tau_command, simulator.run(reference, push, q0, duration=0.3).tau_command, atol=1e-9)


def test_a_failed_plan_keeps_the_last_one(monkeypatch):
    """Plans fail after the first: the QP goes on tracking the first plan, whose end is its rest posture."""
    robot = ROBOTS["dipm"]
    controller = MpcController(robot, hip_locked=False, settings=MpcSettings())
    q0 = equilibrium_posture(robot, controller, controller.icp_desired, Simulator(robot).stop_torque)
    controller.reset()
    v = np.zeros(robot.nq)
    controller(q0, v)  # step 0 plans
    assert controller.pending is not None and controller.plan_failures == 0
    monkeypatch.setattr(planner_module, "daqp", FAILING_DAQP)
    for _ in range(3 * controller.period_steps):
        tau = controller(q0, v)
        assert np.all(np.isfinite(tau))
    assert controller.plan is not None and controller.tracking.reference is not None
    assert controller.plan_failures == 3


def test_the_sweep_counts_the_plans_of_a_planning_controller_only():
    from tulip_qp.sweep import Evaluator, SweepJob

    evaluator = Evaluator(SweepJob(model="dipm", controller="mpc"))
    ok, _, checks = evaluator(1.0)
    # a 1 N s push recovers; a plan every 20 ms over the run's 3.1 s and one at the push's detection,
    # none of them failed
    assert ok and len(evaluator.controller.detected_at) == 1
    assert checks["plans"] == len(_plan_steps(evaluator.controller, checks["steps"]))
    assert checks["plan_failures"] == checks["plan_failures_recovered"] == 0
    _, _, qp_checks = Evaluator(SweepJob(model="dipm", controller="qp"))(1.0)
    assert "plans" not in qp_checks and "plan_failures" not in qp_checks


@pytest.mark.parametrize(
    ("settings", "change", "named"),
    [
        (PlanSettings, {"step": 0.0}, "step"),
        (PlanSettings, {"intervals": 0}, "intervals"),
        (PlanSettings, {"fine_step": math.nan}, "fine_step"),
        (PlanSettings, {"fine_intervals": 41}, "fine_intervals"),
        (PlanSettings, {"friction": -0.1}, "friction"),
        (PlanSettings, {"velocity_fraction": 1.5}, "velocity_fraction"),
        (PlanSettings, {"intervals": 2.5}, "intervals"),
        (MpcSettings, {"tracking_weight": math.inf}, "tracking_weight"),
        (MpcSettings, {"warm_iterations": 0}, "warm_iterations"),
        (MpcSettings, {"plan": "fast"}, "plan"),
    ],
)
def test_bad_plan_settings_are_refused_with_their_name(settings, change, named):
    with pytest.raises(ValueError, match=named):
        settings(**change)


@pytest.mark.parametrize("name", ["dipm", "tulip"])
@pytest.mark.parametrize("pitch", [-0.02, 0.015])
def test_the_plan_sees_a_pitched_foot_as_the_legs_angle_to_the_ground(name, pitch):
    """A foot pitched by p with the ankle turned back by p is the flat foot's pose of every body above it.

    The plan's joint torques and F_z must then be the flat foot's; F_x and M_y turn with the foot, and
    the terminal ICP (level ground) is the flat foot's world ICP. A planner that ignored the foot's
    pitch (the plan's foot at the origin) gives torques off by m g z_G p, about 1 N m per 10 mrad.
    """
    robot = ROBOTS[name]
    planner = _planner(robot)
    node, terminal = planner.node, planner.terminal
    q = nominal_posture(robot)
    q[robot.hip] += 0.2
    v = np.zeros(robot.nq)
    v[robot.ankle], v[robot.hip] = 0.3, -0.8
    a = np.zeros(robot.nq)
    a[robot.hip] = 5.0
    external = np.zeros(robot.floating_model.nv)
    node.set_foot(np.zeros(3))
    flat = node.values(q, v, a, external)
    flat_icp = terminal.evaluate(q, v)[0]
    turned = q.copy()
    turned[robot.ankle] += pitch * robot.pitch_sign(robot.ankle)  # the leg keeps its angle to the ground
    node.set_foot(np.array([0.01, 0.0, pitch]))
    pitched = node.values(turned, v, a, external)
    torques = node.rows - 5
    np.testing.assert_allclose(pitched[:torques], flat[:torques], atol=1e-9)
    assert pitched[-1] == pytest.approx(flat[-1], abs=1e-9)  # F_z
    # the heel's and toe's normal forces: those of the flat foot but for the edges' move in the world
    # (z_s sin p and L (1 - cos p), under a millimetre: F_z times that over L, about half a newton)
    np.testing.assert_allclose(pitched[torques : torques + 2], flat[torques : torques + 2], atol=0.5)
    world_icp = terminal.evaluate(turned, v, pitch)[0] * math.cos(pitch)
    assert world_icp == pytest.approx(flat_icp, abs=2e-4)
    node.set_foot(np.zeros(3))
    assert np.abs(node.values(turned, v, a, external)[:torques] - flat[:torques]).max() > 0.3


def test_the_log_keeps_the_plan_ahead_for_the_playback_s_ghost(dipm):
    """An MPC run logs its plan's joints 0.2 s ahead once it has a plan (the playback draws them faintly);
    a QP run logs none."""
    from tulip_qp.controllers.mpc import PREVIEW_TIME

    mpc = MpcController(dipm, hip_locked=False)
    simulator = Simulator(dipm)
    q0 = equilibrium_posture(dipm, mpc, mpc.icp_desired, simulator.stop_torque)
    log = simulator.run(mpc, GaussianPush.from_impulse(5.0), q0, duration=0.3)
    planned = np.isfinite(log.plan_q).all(axis=1)
    assert planned[len(log.t) // 2 :].all()
    last = len(log.t) - 1
    expected = mpc.plan.reference((last - mpc.plan_start) * mpc.dt + PREVIEW_TIME)[0]
    np.testing.assert_allclose(log.plan_q[last], expected)
    qp = QpController(dipm, hip_locked=False)
    assert np.isnan(Simulator(dipm).run(qp, GaussianPush.from_impulse(5.0), q0, duration=0.05).plan_q).all()
