"""MuJoCo as a second engine: the generated MJCF has Pinocchio's dynamics, the plants reproduce the simulator.

Random states come from a seeded generator: joints uniform in their URDF ranges (the knee's stop
then stays inactive), velocities uniform in +-2 rad/s.
"""

import dataclasses
import inspect

import numpy as np
import pinocchio as pin
import pytest

from tulip_qp.capture import cop_from_wrench
from tulip_qp.dynamics import ground_wrench
from tulip_qp.model import ModelError
from tulip_qp.plants.mjcf import mjcf_from_robot
from tulip_qp.plants.mujoco_plant import MujocoFixedFoot, MujocoFootContact
from tulip_qp.plants.stops import MechanicalStops
from tulip_qp.push import GaussianPush, PushApplicator
from tulip_qp.simulation import SimulationConfig

mujoco = pytest.importorskip("mujoco")  # the plant module imports without it; its plants need it

TOLERANCE = 1e-9
STATES = 5
ROBOTS = ["dipm", "tulip"]


def random_state(robot, rng):
    return rng.uniform(robot.lower, robot.upper), rng.uniform(-2.0, 2.0, robot.nq)


def full_mass_matrix(plant, order):
    """MuJoCo's dense mass matrix of the forwarded data, rows and columns in ``order`` of MuJoCo dofs."""
    matrix = np.zeros((plant.model.nv, plant.model.nv))
    mujoco.mj_fullM(plant.model, plant.data, matrix)
    return matrix[np.ix_(order, order)]


def symmetric(upper):
    """Pinocchio's crba fills the upper triangle only."""
    return np.triu(upper) + np.triu(upper, 1).T


@pytest.mark.parametrize("name", ROBOTS)
def test_fixed_foot_dynamics_match_pinocchio(name, request):
    """Mass matrix, bias forces, push generalised force and ground wrench at random states and torques."""
    robot = request.getfixturevalue(name)
    rng = np.random.default_rng(1)
    plant = MujocoFixedFoot(robot, SimulationConfig())
    data = robot.data()
    stops = MechanicalStops(robot, plant.config.stop_joints, plant.config.stop_stiffness, plant.config.stop_damping)
    for _ in range(STATES):
        q, v = random_state(robot, rng)
        tau = rng.uniform(-0.5, 0.5) * robot.effort_limit
        push = GaussianPush(rng.uniform(20.0, 200.0), direction=int(rng.choice([-1, 1])))
        force = push.force(push.centre)  # the peak, signed
        plant.reset(q, v, push)
        dofs = plant.dof_index
        mass = full_mass_matrix(plant, dofs)
        np.testing.assert_allclose(mass, symmetric(pin.crba(robot.model, data, q)), rtol=0, atol=TOLERANCE)
        bias = pin.rnea(robot.model, data, q, v, np.zeros(robot.nq))
        np.testing.assert_allclose(plant.data.qfrc_bias[dofs], bias, rtol=0, atol=TOLERANCE)

        # the push's generalised force: MuJoCo's smooth force with the plant's xfrc_applied minus without
        plant.load(np.zeros(robot.nq), push.centre)
        mujoco.mj_forward(plant.model, plant.data)
        with_push = plant.data.qfrc_smooth[dofs].copy()
        plant.data.xfrc_applied[:] = 0.0
        mujoco.mj_forward(plant.model, plant.data)
        generalised = with_push - plant.data.qfrc_smooth[dofs]
        applicator = PushApplicator(robot, push)
        expected = applicator.generalised_force_physical(data, q, force)
        np.testing.assert_allclose(generalised, expected, rtol=0, atol=TOLERANCE)

        # ground wrench with torques and push, as the Pinocchio plant computes it (ABA, then RNEA)
        pin.forwardKinematics(robot.model, data, q)
        fext = applicator.external_forces(data, force)
        acceleration = pin.aba(robot.model, data, q, v, tau + stops.torque(q, v), fext)
        expected = ground_wrench(robot, data, q, v, acceleration, fext)
        np.testing.assert_allclose(plant.wrench(tau, push.centre), expected, rtol=0, atol=TOLERANCE)
        np.testing.assert_allclose(plant.data.qacc[dofs], acceleration, rtol=0, atol=1e-8)


@pytest.mark.parametrize("name", ROBOTS)
def test_free_foot_in_the_air_matches_floating_model(name, request):
    """Lifted 0.5 m (no contact), MuJoCo's M and bias equal Pinocchio's floating model's at random states."""
    robot = request.getfixturevalue(name)
    rng = np.random.default_rng(2)
    plant = MujocoFootContact(robot, SimulationConfig())
    model, data = robot.floating_model, robot.floating_model.createData()
    order = np.concatenate([plant.foot_dof, plant.dof_index])
    for _ in range(STATES):
        q, v = random_state(robot, rng)
        foot = np.array([rng.uniform(-0.2, 0.2), 0.5 + rng.uniform(0.0, 0.1), rng.uniform(-0.3, 0.3)])
        foot_rate = np.concatenate([rng.uniform(-1.0, 1.0, 2), rng.uniform(-2.0, 2.0, 1)])
        plant.data.qpos[plant.foot_qpos], plant.data.qpos[plant.qpos_index] = foot, q
        plant.data.qvel[plant.foot_dof], plant.data.qvel[plant.dof_index] = foot_rate, v
        mujoco.mj_forward(plant.model, plant.data)
        assert plant.data.ncon == 0
        configuration, velocity = np.concatenate([foot, q]), np.concatenate([foot_rate, v])
        mass = full_mass_matrix(plant, order)
        np.testing.assert_allclose(mass, symmetric(pin.crba(model, data, configuration)), rtol=0, atol=TOLERANCE)
        bias = pin.rnea(model, data, configuration, velocity, np.zeros(model.nv))
        np.testing.assert_allclose(plant.data.qfrc_bias[order], bias, rtol=0, atol=TOLERANCE)


@pytest.mark.parametrize(("name", "posture"), [("dipm", [0.05, -0.1]), ("tulip", [-0.05, 0.1, -0.05])])
def test_free_foot_at_rest_stays_put(name, posture, request):
    """Gravity-compensating torques from the equilibrium reset: 1 s later nothing has moved."""
    robot = request.getfixturevalue(name)
    plant = MujocoFootContact(robot, SimulationConfig())
    q = np.array(posture)
    plant.reset(q, np.zeros(robot.nq), GaussianPush(0.0))
    foot, _ = plant.foot_state()
    assert foot[0] == 0.0 and -1e-3 < foot[1] < 0.0  # MuJoCo's soft floor: the sole sinks a fraction of a mm
    model, data = robot.floating_model, robot.floating_model.createData()
    configuration = np.concatenate([foot, q])
    tau = pin.computeGeneralizedGravity(model, data, configuration)[robot.base_dofs :]
    weight = (robot.mass_above_ankle + robot.foot_mass) * robot.gravity
    centre_of_mass = pin.centerOfMass(model, data, configuration)[0]
    for k in range(int(round(1.0 / plant.config.dt))):
        report = plant.step(tau, k * plant.config.dt)
        if k == 0:  # the floor carries the weight with its CoP under the CoM, split over heel and toe
            assert report.wrench[1] == pytest.approx(weight, rel=1e-9)
            assert cop_from_wrench(report.wrench, robot.sole_z) == pytest.approx(centre_of_mass, abs=1e-9)
            forces = report.contact_forces
            assert forces[[0, 2]].sum() == pytest.approx(report.wrench[0], abs=1e-9)
            assert forces[[1, 3]].sum() == pytest.approx(report.wrench[1], rel=1e-12)
            assert forces[1] > 0.0 and forces[3] > 0.0
    np.testing.assert_allclose(plant.foot_state()[0], foot, rtol=0, atol=1e-6)
    np.testing.assert_allclose(plant.joint_state()[0], q, rtol=0, atol=1e-6)


def test_massless_free_foot_is_refused(dipm):
    massless = dataclasses.replace(dipm, foot_inertia=pin.Inertia.Zero())
    with pytest.raises(ModelError, match="foot link with mass"):
        mjcf_from_robot(massless, free_foot=True)


def test_printed_push_model_is_refused(dipm):
    with pytest.raises(ValueError, match="supports only push model 'force'"):
        MujocoFixedFoot(dipm, SimulationConfig()).reset(
            np.zeros(2), np.zeros(2), GaussianPush(10.0, model="thesis-printed")
        )


class ConstantTorque:
    """Test controller: the same torques whatever the state."""

    name = "constant"

    def __init__(self, tau):
        self.tau = np.asarray(tau, dtype=float)

    def reset(self):
        pass

    def __call__(self, q, v, foot=None):
        return self.tau.copy()


def pinocchio_run(robot, config, controller, push, q0, duration):
    """The Pinocchio simulator's log, or a skip while its API is being refactored."""
    from tulip_qp import simulation

    run = getattr(getattr(simulation, "Simulator", None), "run", None)
    if run is None or not {"controller", "push", "q0", "duration"} <= set(inspect.signature(run).parameters):
        pytest.skip("tulip_qp.simulation.Simulator(robot, config).run(controller, push, q0, duration=...) not there")
    return simulation.Simulator(robot, config).run(controller, push, q0, duration=duration)


@pytest.mark.parametrize(
    ("name", "tau", "cop_limit", "substeps", "saturates", "impulse", "tolerance"),
    [
        ("dipm", [1.0, -0.5], "true-fz", 1, False, 0.0, 1e-6),
        ("tulip", [-8.5, -1.0, 3.0], "true-fz", 2, True, 0.0, 1e-6),  # the CoP would leave the heel: saturated
        ("dipm", [-9.0, -3.0], "thesis-mg", 1, True, 0.0, 1e-6),
        # MuJoCo holds the push over each of its steps, Pinocchio's RK4 not: O(h) apart (4e-5 rad measured)
        ("dipm", [1.0, -0.5], "true-fz", 4, False, 3.0, 1e-4),
    ],
)
def test_fixed_foot_follows_the_pinocchio_simulator(
    name, tau, cop_limit, substeps, saturates, impulse, tolerance, request
):
    """Constant torques for 0.3 s: joint trajectories, applied torques and wrenches agree with Pinocchio's."""
    robot = request.getfixturevalue(name)
    config = SimulationConfig(substeps=substeps, cop_limit=cop_limit)
    q0 = np.zeros(robot.nq) if robot.knee is None else np.array([-0.05, 0.1, -0.05])
    push = GaussianPush.from_impulse(impulse)
    log = pinocchio_run(robot, config, ConstantTorque(tau), push, q0, 0.3)
    assert not log.outcome.fell and log.ankle_saturated.any() == saturates
    plant = MujocoFixedFoot(robot, config)
    plant.reset(q0, np.zeros(robot.nq), push)
    for k, t in enumerate(log.t):
        q, v = plant.joint_state()
        np.testing.assert_allclose(q, log.q[k], rtol=0, atol=tolerance)
        np.testing.assert_allclose(v, log.v[k], rtol=0, atol=100 * tolerance)
        report = plant.step(np.array(tau), t)
        assert report.ankle_saturated == log.ankle_saturated[k]
        np.testing.assert_allclose(report.tau_applied, log.tau_applied[k], rtol=0, atol=tolerance)
        np.testing.assert_allclose(report.wrench, log.wrench[k], rtol=0, atol=1000 * tolerance)


def test_the_contact_forces_after_a_step_are_the_end_states(dipm):
    """After ``mj_step`` with RK4, MuJoCo's contacts are those of the state it stepped to: the forces
    ``mj_forward`` computes there, to its constraint solver's tolerance (what the free foot's least
    edge force reads)."""
    plant = MujocoFootContact(dipm, SimulationConfig(contact="foot", engine="mujoco"))
    plant.reset(np.array([0.05, -0.3]), np.array([0.5, -2.0]), GaussianPush.from_impulse(1.0))
    tau = np.array([10.0, 5.0])
    for _ in range(5):
        plant.load(tau, 0.0)
        mujoco.mj_step(plant.model, plant.data)
        after = plant.contact_wrench()[1]
        mujoco.mj_forward(plant.model, plant.data)
        np.testing.assert_allclose(after, plant.contact_wrench()[1], rtol=0, atol=1e-5)


def test_the_least_edge_force_over_substeps_misses_nothing_behind_its_gate(dipm):
    """On a hard push, reading every substep's end (no gate) changes the least edge force only where
    the step's start was far from unloading: there it stays above half the gate, so the run's least
    edge force and every step near unloading are the same; where the start is near, the substeps go
    lower than the start."""
    from tulip_qp.controllers import make_controller
    from tulip_qp.plants import mujoco_plant
    from tulip_qp.posture import equilibrium_posture
    from tulip_qp.simulation import Simulator

    gate, logs = mujoco_plant.EDGE_FORCE_GATE, {}
    for reads in (gate, np.inf):
        mujoco_plant.EDGE_FORCE_GATE = reads
        try:
            controller = make_controller("qp", dipm)
            simulator = Simulator(dipm, SimulationConfig(contact="foot", engine="mujoco"))
            q0 = equilibrium_posture(dipm, controller, controller.icp_desired, simulator.stop_torque)
            logs[reads] = simulator.run(controller, GaussianPush.from_impulse(6.0), q0, duration=0.4)
        finally:
            mujoco_plant.EDGE_FORCE_GATE = gate
    gated, every = logs[gate].edge_force_min, logs[np.inf].edge_force_min
    start = logs[np.inf].contact_forces[:, 1::2]
    np.testing.assert_array_equal(start, logs[gate].contact_forces[:, 1::2])  # the reads change no state
    near = start.min(axis=1) < gate
    np.testing.assert_array_equal(gated[near], every[near])
    assert np.all(every[~near] > 0.5 * gate)
    assert gated.min() == every.min()
    assert np.all(every <= start + 1e-9) and np.any(every[near] < start[near] - 1e-6)
