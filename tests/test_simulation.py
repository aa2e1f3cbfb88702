"""The simulator: energy, impulse, ground wrench signs, CoP saturation, outcomes, logs, bad input."""

import json
import math

import numpy as np
import pinocchio as pin
import pytest

from tulip_qp.capture import cop_from_wrench
from tulip_qp.controllers import make_controller
from tulip_qp.controllers.base import ControllerStatus
from tulip_qp.dynamics import ground_wrench
from tulip_qp.model import load_robot
from tulip_qp.posture import equilibrium_posture, nominal_posture
from tulip_qp.push import GaussianPush, PushApplicator
from tulip_qp.simulation import RunLog, SimulationConfig, Simulator, simulate


class ConstantTorque:
    """Test controller: the same torques whatever the state."""

    name = "constant"

    def __init__(self, tau):
        self.tau = np.asarray(tau, float)
        self.status = ControllerStatus()

    def reset(self):
        pass

    def __call__(self, q, v):
        return self.tau.copy()


def energy(robot, data, q, v):
    return pin.computeKineticEnergy(robot.model, data, q, v) + pin.computePotentialEnergy(robot.model, data, q)


def test_zero_torque_conserves_energy(dipm):
    """Over the whole 1 s: 1e-5 rad from upright the robot topples, but too slowly to fall within it."""
    simulator = Simulator(dipm, SimulationConfig(substeps=4))
    q0 = np.array([-5e-6, 1e-5])
    log = simulator.run(ConstantTorque([0.0, 0.0]), GaussianPush(0.0), q0, duration=1.0)
    assert log.t[-1] == pytest.approx(1.0) and not log.outcome.fell, log.outcome.reason
    data = dipm.data()
    energies = np.array([energy(dipm, data, q, v) for q, v in zip(log.q, log.v, strict=True)])
    kinetic_end = pin.computeKineticEnergy(dipm.model, data, log.q[-1], log.v[-1])
    assert kinetic_end > 1.0 and abs(log.q[-1, dipm.hip]) > 0.3  # it really toppled and moved
    assert np.max(np.abs(energies - energies[0])) / abs(energies[0]) < 1e-6
    assert not log.ankle_saturated.any()  # zero ankle torque: CoP at the ankle, inside the foot


def test_push_impulse_equals_analytic_value(dipm):
    push = GaussianPush.from_impulse(6.0)
    assert push.peak * push.sigma * math.sqrt(2 * math.pi) == pytest.approx(6.0)
    times = np.arange(0.0, 0.3, 1e-4)
    assert np.trapezoid([push.force(t) for t in times], times) == pytest.approx(6.0, rel=1e-9)
    log = simulate(dipm, make_controller("vmc-ankle", dipm), GaussianPush.from_impulse(3.0), duration=0.3)
    assert np.trapezoid(log.push_force, log.t) == pytest.approx(3.0, rel=1e-6)
    assert push.end_time == pytest.approx(0.1 + 0.04)


@pytest.mark.parametrize("name", ["dipm", "tulip"])
def test_ground_wrench_sign_convention_by_centroidal_dynamics(name):
    """RNEA's ankle wrench equals the centroidal momentum rate minus gravity and the push (Newton-Euler)."""
    robot = load_robot(name)
    model, data = robot.model, robot.data()
    q = nominal_posture(robot)
    q[robot.hip] += 0.3
    v = np.linspace(0.4, -0.8, robot.nq)
    tau = np.full(robot.nq, 5.0)
    applicator = PushApplicator(robot, GaussianPush(1.0))
    pin.forwardKinematics(model, data, q)
    push = np.array([40.0, 0.0, 0.0])
    fext = applicator.external_forces(data, push[0])
    point = applicator.point_world(data)
    a = pin.aba(model, data, q, v, tau, fext).copy()
    # the fixed foot's own weight rests on the ground as well
    wrench = ground_wrench(robot, data, q, v, a, fext) - robot.foot_weight_wrench
    # momentum about the foot-frame origin: dh/dt = sum of external wrenches
    pin.computeCentroidalMomentumTimeVariation(model, data, q, v, a)
    com = data.com[0].copy()
    momentum_rate = data.dhg.copy()  # about the CoM
    force_rate = momentum_rate.linear
    moment_rate_origin = momentum_rate.angular + np.cross(com, force_rate)
    weight = np.array([0.0, 0.0, -robot.mass_above_ankle * robot.gravity])
    force = force_rate - weight - push
    moment = moment_rate_origin - np.cross(com, weight) - np.cross(point, push)
    assert wrench == pytest.approx([force[0], force[2], moment[1]], abs=1e-8)
    # at rest, upright: F_z = m g and the CoP under the CoM
    q_rest = nominal_posture(robot)
    static = ground_wrench(robot, data, q_rest, np.zeros(robot.nq), np.zeros(robot.nq))
    assert static[1] == pytest.approx((robot.mass_above_ankle + robot.foot_mass) * robot.gravity)
    # the CoP under the CoM of robot and foot (the foot's CoM lies at the foot's middle)
    foot_x = float(robot.foot_inertia.lever[0])
    both = (robot.mass_above_ankle * robot.foot_middle_x + robot.foot_mass * foot_x) / (
        robot.mass_above_ankle + robot.foot_mass
    )
    assert cop_from_wrench(static, robot.sole_z) == pytest.approx(both, abs=1e-9)


def recompute_cop(robot, log, k):
    """CoP of step k rebuilt from the logged state, applied torque and push force (not the logged CoP)."""
    model, data = robot.model, robot.data()
    push = GaussianPush(
        **{key: log.meta["push"][key] for key in ("peak", "centre", "sigma", "direction", "frame", "model")}
    )
    applicator = PushApplicator(robot, push)
    q, v, tau = log.q[k], log.v[k], log.tau_applied[k]
    pin.forwardKinematics(model, data, q)
    fext = applicator.external_forces(data, push.force(log.t[k]))
    a = pin.aba(model, data, q, v, tau, fext).copy()
    stop = Simulator(robot).stop_torque(q, v)
    a = pin.aba(model, data, q, v, tau + stop, fext).copy()
    return cop_from_wrench(ground_wrench(robot, data, q, v, a, fext), robot.sole_z)


@pytest.mark.parametrize("name", ["dipm", "tulip"])
def test_simulator_keeps_the_cop_in_the_foot(name):
    robot = load_robot(name)
    tau = np.zeros(robot.nq)
    tau[robot.ankle] = 24.0  # far more than m g x_toe allows once the robot moves
    q0 = nominal_posture(robot)
    log = Simulator(robot).run(ConstantTorque(tau), GaussianPush.from_impulse(4.0), q0, duration=0.4)
    assert log.ankle_saturated.any()
    for k in range(0, len(log.t), 7):
        cop = recompute_cop(robot, log, k)
        assert robot.heel_x - 1e-9 <= cop <= robot.toe_x + 1e-9


@pytest.mark.parametrize("name", ["dipm", "tulip"])
@pytest.mark.parametrize("controller_name", ["vmc-ankle", "vmc-hip-ankle"])
def test_small_push_recovered_huge_push_not(name, controller_name):
    """Recovery is judged 1 s after the push (not the default 3 s): the small push has settled well before."""
    robot = load_robot(name)
    controller = make_controller(controller_name, robot)
    small = simulate(robot, controller, GaussianPush.from_impulse(2.0), SimulationConfig(settle_time=1.0))
    assert small.outcome.recovered and small.t[-1] == pytest.approx(1.14), small.outcome.reason
    assert abs(small.icp[-1] - robot.foot_middle_x) < 0.02
    huge = simulate(robot, controller, GaussianPush.from_impulse(15.0))
    assert not huge.outcome.recovered
    assert huge.t[-1] < 1.5  # stopped early on the fall


def test_initial_posture_is_held_without_drift(tulip):
    controller = make_controller("vmc-hip-ankle", tulip)
    simulator = Simulator(tulip)
    q0 = equilibrium_posture(tulip, controller, None, simulator.stop_torque)
    log = simulator.run(controller, GaussianPush(0.0), q0, duration=1.0)
    assert np.max(np.abs(log.q - q0)) < 1e-6
    assert log.com[0, 0] == pytest.approx(tulip.foot_middle_x, abs=1e-9)


def test_log_icp_is_the_lipm_formula(dipm):
    """The logged ICP is x + xdot / sqrt(g / z) of the CoM rebuilt here from the logged joint state."""
    log = simulate(dipm, make_controller("vmc-ankle", dipm), GaussianPush.from_impulse(3.0), duration=0.3)
    model, data = dipm.model, dipm.data()

    def com(q):  # the bodies above the fixed foot, each at its URDF CoM
        pin.forwardKinematics(model, data, q)
        bodies = range(1, model.njoints)
        weighted = sum(model.inertias[j].mass * data.oMi[j].act(model.inertias[j].lever) for j in bodies)
        return weighted[[0, 2]] / sum(model.inertias[j].mass for j in bodies)

    for k in (120, 150, 200):
        q, v, step = log.q[k], log.v[k], 1e-6
        x, z = com(q)
        x_rate = (com(q + step * v)[0] - com(q - step * v)[0]) / (2 * step)  # d/dt x_G along the motion
        assert abs(x_rate) > 0.05  # mid-push: the velocity term matters
        assert log.icp[k] == pytest.approx(x + x_rate / math.sqrt(9.81 / (z - dipm.sole_z)), abs=1e-8)


def test_log_round_trip(tmp_path, dipm):
    log = simulate(dipm, make_controller("vmc-ankle", dipm), GaussianPush.from_impulse(1.0), duration=0.2)
    path = log.save(tmp_path / "run.npz")
    again = RunLog.load(path)
    assert np.array_equal(again.q, log.q) and again.meta == json.loads(json.dumps(log.meta))
    (tmp_path / "bad.npz").write_bytes(b"not a log")
    with pytest.raises(ValueError, match="bad.npz"):
        RunLog.load(tmp_path / "bad.npz")


def test_bad_state_and_push_are_caught(dipm):
    simulator = Simulator(dipm)
    controller = make_controller("vmc-ankle", dipm)
    with pytest.raises(ValueError, match="q0 is not finite"):
        simulator.run(controller, GaussianPush(0.0), np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="q0 must have 2 entries"):
        simulator.run(controller, GaussianPush(0.0), np.zeros(3))
    with pytest.raises(ValueError, match="push impulse must be a finite number"):
        GaussianPush.from_impulse(-1.0)
    with pytest.raises(ValueError, match="push model"):
        GaussianPush(1.0, model="magic")
    with pytest.raises(ValueError, match="substeps"):
        SimulationConfig(substeps=0)
    with pytest.raises(ValueError, match="push frame 'nose' not found"):
        simulator.run(controller, GaussianPush(1.0, frame="nose"), np.zeros(2))


def test_a_controller_that_fails_is_logged_not_raised(dipm):
    class Broken(ConstantTorque):
        def __call__(self, q, v):
            return np.array([np.nan, 0.0])

    log = Simulator(dipm).run(Broken([0.0, 0.0]), GaussianPush(0.0), nominal_posture(dipm), duration=0.05)
    assert log.solver_failed.all()
    assert np.all(log.tau_applied == 0.0)


@pytest.mark.parametrize(
    "contact, engine, controller, impulse",
    [
        ("fixed", "pinocchio", "qp", 3.0),
        ("fixed", "mujoco", "vmc-hip-ankle", 3.5),
        ("foot", "pinocchio", "vmc-ankle", 3.5),
        ("foot", "mujoco", "qp-ankle", 3.5),
    ],
)
def test_a_decisive_run_stops_settled_and_the_full_run_agrees(dipm, contact, engine, controller, impulse):
    """An early verdict of every contact mode and engine, checked by running the push to full length: the
    robot recovers there too, and from the decision on it stays within twice the settled bounds (a 1.5 s
    settling time keeps the full runs short; the main job's limits are checked at full length by
    ``examples/compare_vmc_qp.py --full-length``)."""
    if engine == "mujoco":
        pytest.importorskip("mujoco")
    config = SimulationConfig(contact=contact, engine=engine, settle_time=1.5)
    simulator = Simulator(dipm, config)
    policy = make_controller(controller, dipm)
    q0 = equilibrium_posture(dipm, policy, getattr(policy, "icp_desired", None), simulator.stop_torque)
    push = GaussianPush.from_impulse(impulse)
    early = simulator.run(policy, push, q0, decisive=True)
    full = simulator.run(policy, push, q0)
    assert early.outcome.recovered and "settled" in early.outcome.reason, early.outcome.reason
    assert early.t[-1] < full.t[-1] - 0.3  # it decided early
    assert full.outcome.recovered, full.outcome.reason
    np.testing.assert_allclose(early.q, full.q[: len(early.t)], atol=1e-12)  # the same run, cut short
    after = slice(len(early.t), None)
    target = early.meta["icp_desired"]
    assert np.abs(full.icp[after] - target).max() <= 2 * config.settled_icp
    assert np.abs(full.v[after]).max() <= 2 * config.settled_speed


def test_a_run_near_its_limit_is_not_decided_early_while_the_hip_returns(dipm):
    """Close to qp's limit the ICP is on target at 2 s while the hip still swings back at 1 rad/s: not at
    rest, so the decisive run goes on (here to the end)."""
    simulator = Simulator(dipm)
    policy = make_controller("qp", dipm)
    q0 = equilibrium_posture(dipm, policy, policy.icp_desired, simulator.stop_torque)
    log = simulator.run(policy, GaussianPush.from_impulse(6.45), q0, decisive=True)
    assert log.outcome.recovered and log.t[-1] > 2.5, log.outcome.reason


def test_settled_rule_settings_are_checked_where_they_enter():
    for name in ("settled_icp", "settled_speed", "settled_hold"):
        with pytest.raises(ValueError, match=name):
            SimulationConfig(**{name: 0.0})


def test_the_cop_past_an_edge_between_updates_is_measured_from_the_state(dipm):
    """The fixed foot limits the CoP at each step's start; ``cop_excess`` is where the CoP went by the
    step's end with the torques held. Recomputed here from the logged next state by ABA and RNEA,
    on a run without the QP's hold margin, whose CoP passes the toe between updates."""
    controller = make_controller("mpc", dipm, hold_margin=False)
    simulator = Simulator(dipm)
    q0 = equilibrium_posture(dipm, controller, controller.icp_desired, simulator.stop_torque)
    log = simulator.run(controller, GaussianPush.from_impulse(6.5), q0)
    assert log.outcome.recovered and (log.cop_excess > 1e-4).any()  # it passes the toe between updates
    data = dipm.model.createData()
    after_push = np.flatnonzero(log.t > 0.2)[:-1]
    for k in after_push[np.argsort(log.cop_excess[after_push])[-5:]]:  # where it passed most, and 0 elsewhere
        q, v, tau = log.q[k + 1], log.v[k + 1], log.tau_applied[k]
        acceleration = pin.aba(dipm.model, data, q, v, tau)
        cop = cop_from_wrench(ground_wrench(dipm, data, q, v, acceleration, None, 0.0), dipm.sole_z)
        expected = max(cop - dipm.toe_x, dipm.heel_x - cop, 0.0)
        assert log.cop_excess[k] == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize(("name", "impulse"), [("mpc", 6.5), ("vmc-hip-ankle", 5.7)])
def test_the_end_of_substep_check_misses_nothing_where_it_is_skipped(dipm, monkeypatch, name, impulse):
    """The end of a substep is checked only where its start's CoP is near an edge (EDGE_GATE): on hard
    pushes the check everywhere finds the same excesses."""
    import tulip_qp.plants.base as base

    def run():
        controller = make_controller(name, dipm, **({"hold_margin": False} if name == "mpc" else {}))
        simulator = Simulator(dipm)
        q0 = equilibrium_posture(dipm, controller, getattr(controller, "icp_desired", None), simulator.stop_torque)
        return simulator.run(controller, GaussianPush.from_impulse(impulse), q0, duration=1.0).cop_excess

    gated = run()
    monkeypatch.setattr(base, "EDGE_GATE", math.inf)
    np.testing.assert_array_equal(run(), gated)
    assert (gated > 0).any()
