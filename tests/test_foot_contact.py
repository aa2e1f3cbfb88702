"""The free foot: tips when the CoM is past the toe, stays put over the foot, never gains energy from the ground.

Both Pinocchio contact laws (rigid time stepping and compliant springs) and MuJoCo (an independent
engine with its own soft contact, same URDF, same initial state) are checked.
"""

import functools

import numpy as np
import pinocchio as pin
import pytest

from tulip_qp.controllers.base import ControllerStatus
from tulip_qp.model import load_robot
from tulip_qp.plants.foot_contact import PinocchioFootContact
from tulip_qp.posture import place_com
from tulip_qp.push import GaussianPush
from tulip_qp.simulation import SimulationConfig, Simulator


class HoldPosture:
    """Test controller: joints held at q_ref by gravity compensation plus a stiff PD (the same in every engine)."""

    name = "hold"

    def __init__(self, robot, q_ref, stiffness=400.0, damping=40.0):
        self.robot, self.q_ref = robot, np.array(q_ref, dtype=float)
        self.gravity = np.array(pin.computeGeneralizedGravity(robot.model, robot.data(), self.q_ref))
        self.stiffness, self.damping = stiffness, damping
        self.status = ControllerStatus()
        self.icp_desired = robot.foot_middle_x

    def reset(self):
        pass

    def __call__(self, q, v, foot=None):
        return self.gravity + self.stiffness * (self.q_ref - q) - self.damping * v


class Limp:
    """Test controller: no torque at all."""

    name = "limp"
    status = ControllerStatus()

    def reset(self):
        pass

    def __call__(self, q, v, foot=None):
        return np.zeros(len(q))


def leaning(robot, com_x):
    """Straight posture with the CoM at x = com_x (m)."""
    return place_com(robot, np.zeros(robot.nq), com_x)


def tipping_time(log, pitch=0.1):
    """First time (s) the foot pitch passes ``pitch`` (rad)."""
    index = np.flatnonzero(np.abs(log.foot_q[:, 2]) >= pitch)
    return float(log.t[index[0]]) if len(index) else np.inf


@functools.cache
def toe_run(engine, contact_model="rigid"):
    """The DIPM held straight with its CoM 2 cm past the toe, on a free foot, for at most 1.5 s (simulated
    once per process: the rigid Pinocchio run is both a tipping test's and the MuJoCo comparison's)."""
    dipm = load_robot("dipm")
    q0 = leaning(dipm, dipm.toe_x + 0.02)
    simulator = Simulator(dipm, SimulationConfig(contact="foot", contact_model=contact_model, engine=engine))
    return simulator.run(HoldPosture(dipm, q0), GaussianPush(0.0), q0, duration=1.5)


@pytest.mark.parametrize("contact_model", ["rigid", "compliant"])
def test_com_past_the_toe_tips_about_the_toe(contact_model):
    log = toe_run("pinocchio", contact_model)
    assert log.outcome.fell and "foot tipped over" in log.outcome.reason
    assert log.foot_q[-1, 2] > 0.15  # positive pitch about +y: the toe down, the heel up
    assert log.sole_height[-1, 0] > 0.02  # the heel has lifted
    assert abs(log.sole_height[-1, 1]) < 2e-3  # the toe stays on the ground (compliant: sunk in)
    assert np.all(log.contact_forces[-20:, 1] == 0.0)  # the heel carries nothing


def test_com_over_the_foot_stays_put(dipm, tulip):
    """Rigid floor: the joints held by a PD, 1 s, the foot and the joints stay put to 1e-6.

    (The rigid contact holds them exactly: 1e-18 m and 1e-14 rad after 0.5 s, 1 s and 2 s alike; the
    compliant floor's slow drift, below, is the one that needs its 2 s.)"""
    for robot in (dipm, tulip):
        q0 = leaning(robot, 0.05)
        simulator = Simulator(robot, SimulationConfig(contact="foot"))
        log = simulator.run(HoldPosture(robot, q0), GaussianPush(0.0), q0, duration=1.0)
        assert not log.outcome.fell
        assert np.max(np.abs(log.foot_q - log.foot_q[0])) < 1e-6
        assert np.max(np.abs(log.q - q0)) < 1e-6
        weight = (robot.mass_above_ankle + robot.foot_mass) * robot.gravity
        assert log.wrench[-1, 1] == pytest.approx(weight, rel=1e-6)


def test_com_over_the_foot_stays_put_on_compliant_ground(dipm):
    """Compliant floor: the foot starts at its static sinking and stays there with gravity-compensating torques.

    (A joint PD would not do here: any ankle damping above the sole's own, delayed by the 1 kHz
    zero-order hold, drives the light foot's rocking mode on the springs unstable; see the README.)
    """
    q0 = leaning(dipm, 0.05)
    plant = PinocchioFootContact(dipm, SimulationConfig(contact="foot", contact_model="compliant"))
    plant.reset(q0, np.zeros(dipm.nq), GaussianPush(0.0))
    start = plant.q.copy()
    assert start[1] < -1e-4  # sunk in under the weight
    tau = np.array(pin.computeGeneralizedGravity(plant.model, plant.data, start))[3:]
    for k in range(2000):
        plant.step(tau, k * 1e-3)
    assert np.max(np.abs(plant.q - start)) < 1e-6


def test_rigid_contact_impulses_do_no_positive_work(dipm):
    """A limp robot dropped 5 mm onto its foot collapses; the impulses only ever take energy out."""
    q0 = leaning(dipm, 0.09)
    plant = PinocchioFootContact(dipm, SimulationConfig(contact="foot"))
    plant.reset(q0, np.zeros(dipm.nq), GaussianPush(0.0))
    plant.q[1] = 0.005  # lift the foot: the first contact is an impact
    energy0, works = plant.energy(), []
    for k in range(600):
        before = plant.contact_work
        plant.step(np.zeros(dipm.nq), k * 1e-3)
        works.append(plant.contact_work - before)
    assert max(works) <= 1e-9
    assert plant.contact_work < -0.05  # the impact and the collapse dissipated energy
    # semi-implicit Euler drifts a little in free flight; the ground took out far more than that
    assert plant.energy() <= energy0 + 1e-3


def test_compliant_contact_never_creates_energy(dipm):
    """Kinetic + potential + spring energy of a limp robot dropped onto compliant ground never rises."""
    q0 = leaning(dipm, 0.09)
    plant = PinocchioFootContact(dipm, SimulationConfig(contact="foot", contact_model="compliant"))
    plant.reset(q0, np.zeros(dipm.nq), GaussianPush(0.0))
    plant.q[1] = 0.005
    energies = [plant.energy()]
    for k in range(600):
        plant.step(np.zeros(dipm.nq), k * 1e-3)
        energies.append(plant.energy())
    changes = np.diff(energies)
    # RK4's error at the non-smooth touch-down is a few microjoules; the ground takes out joules
    assert np.max(changes) <= 2e-5
    assert changes[changes > 0].sum() < 1e-3
    assert energies[-1] < energies[0] - 0.05


def test_tipping_time_agrees_with_mujoco():
    pytest.importorskip("mujoco")
    times = {engine: tipping_time(toe_run(engine)) for engine in ("pinocchio", "mujoco")}
    assert np.isfinite(times["pinocchio"])
    assert times["mujoco"] == pytest.approx(times["pinocchio"], rel=0.05)


def test_heel_and_toe_states_and_ground_wrench_are_pinocchio_s(tulip):
    """The compliant contact's compiled kinematics and wrench give what Pinocchio's frame calls give."""
    from tulip_qp.plants.foot_contact import local_wrench

    plant = PinocchioFootContact(tulip, SimulationConfig(contact="foot", contact_model="compliant"))
    model, data = plant.model, plant.model.createData()
    rng = np.random.default_rng(3)
    for _ in range(20):
        q, v = rng.normal(size=model.nq), rng.normal(size=model.nv)
        points, velocities = plant.point_states(q, v)
        pin.forwardKinematics(model, data, q, v)
        world = pin.Force.Zero()
        forces = rng.normal(size=(2, 2))
        for i, frame in enumerate(plant.points):
            placement = pin.updateFramePlacement(model, data, frame)
            velocity = pin.getFrameVelocity(model, data, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            assert points[i] == pytest.approx(placement.translation[[0, 2]], abs=1e-14)
            assert velocities[i] == pytest.approx(velocity.linear[[0, 2]], abs=1e-13)
            force = np.array([forces[i, 0], 0.0, forces[i, 1]])
            world += pin.Force(force, np.cross(placement.translation, force))
        wrench = np.empty(6)
        local_wrench(data.oMi[plant.foot_joint].rotation, plant._offsets, forces, wrench)
        assert wrench == pytest.approx(data.oMi[plant.foot_joint].actInv(world).vector, abs=1e-12)


def test_the_least_edge_force_over_the_substeps_is_logged(dipm):
    """On the free foot the log keeps each edge's least normal force over a step's substeps: never above
    the step's start, below it where a substep unloads the edge more; the fixed foot's is its split."""
    from tulip_qp.controllers import make_controller
    from tulip_qp.posture import equilibrium_posture

    controller = make_controller("qp", dipm)
    for contact in ("foot", "fixed"):
        simulator = Simulator(dipm, SimulationConfig(contact=contact))
        q0 = equilibrium_posture(dipm, controller, controller.icp_desired, simulator.stop_torque)
        log = simulator.run(controller, GaussianPush.from_impulse(6.0), q0, duration=0.6)
        start = log.contact_forces[:, 1::2]
        if contact == "foot":
            assert np.all(log.edge_force_min <= start + 1e-9)
            assert np.any(log.edge_force_min < start - 1e-6)  # the substeps see what the step's start does not
        else:
            np.testing.assert_array_equal(log.edge_force_min, start)
