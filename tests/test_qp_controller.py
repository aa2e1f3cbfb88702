"""QP controller: exact gravity compensation at rest, names, modes, and a moderate push recovered on both models."""

from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

from tulip_qp.controllers import make_controller
from tulip_qp.model import load_robot
from tulip_qp.posture import equilibrium_posture, nominal_posture
from tulip_qp.push import GaussianPush
from tulip_qp.simulation import SimulationConfig, Simulator


@pytest.mark.parametrize("name", ["dipm", "tulip"])
@pytest.mark.parametrize("controller_name", ["qp", "qp-ankle"])
def test_rest_is_gravity_compensation(name, controller_name):
    robot = load_robot(name)
    controller = make_controller(controller_name, robot)
    assert controller.name == controller_name
    assert controller.icp_desired == pytest.approx(robot.foot_middle_x)
    q = nominal_posture(robot)
    tau = controller(q, np.zeros(robot.nq))
    gravity = pin.computeGeneralizedGravity(robot.model, robot.data(), q)
    others = [i for i in range(robot.nq) if i != robot.knee]  # the knee's load is shared with its stop
    assert tau[others] == pytest.approx(gravity[others], abs=1e-6)
    assert controller.status.mode == "ankle"
    assert not controller.status.solver_failed
    assert controller.status.desired_cop == pytest.approx(robot.foot_middle_x, abs=1e-6)


@pytest.mark.parametrize("name", ["dipm", "tulip"])
def test_moderate_push_recovered_within_constraints(name):
    """Recovery judged 1 s after the push (not the default 3 s): the robot is at rest well before."""
    robot = load_robot(name)
    simulator = Simulator(robot, SimulationConfig(settle_time=1.0))
    controller = make_controller("qp", robot)
    q0 = equilibrium_posture(robot, controller, None, simulator.stop_torque)
    log = simulator.run(controller, GaussianPush.from_impulse(2.0), q0)
    assert log.outcome.recovered, log.outcome.reason
    assert not log.torque_saturated.any()
    assert not log.solver_failed.any()
    assert not log.slipping.any()


def test_hip_strategy_emerges_on_a_large_push(dipm):
    """qp uses the hip when the CoP saturates (mode "lunge"), qp-ankle keeps it within a few degrees."""
    simulator = Simulator(dipm)
    push = GaussianPush.from_impulse(5.5)
    hips = {}
    for name in ("qp", "qp-ankle"):
        controller = make_controller(name, dipm)
        q0 = equilibrium_posture(dipm, controller, None, simulator.stop_torque)
        log = simulator.run(controller, push, q0, duration=0.6)
        hips[name] = np.abs(log.q[:, dipm.hip]).max()
        if name == "qp":
            assert (log.mode == 1).any()
    assert hips["qp"] > 0.2
    assert hips["qp-ankle"] < 0.1 < 0.5 * hips["qp"]


def test_the_trunk_task_yields_as_the_icp_nears_the_toe(dipm):
    """With ``trunk_yield`` r the trunk task's weight is w at the ICP's target, r w at a sole edge and
    beyond, linear between; with the default (1) it never changes."""
    from tulip_qp.qp.problem import QpLayout
    from tulip_qp.qp.settings import QpSettings
    from tulip_qp.qp.tasks.trunk_orientation import TrunkOrientationTask

    icp = {"x": 0.0}
    layout = QpLayout(dipm.nq)
    edges = (0.045, dipm.heel_x, dipm.toe_x)
    task = TrunkOrientationTask(layout, np.ones(dipm.nq), 0.1, 10.0, 6.0, 0.0, 0.2, edges, lambda: icp["x"])
    state = SimpleNamespace(trunk_pitch=0.0, trunk_rate=0.0)
    for x, expected in (
        (0.045, 0.1),
        (dipm.toe_x, 0.02),
        (dipm.toe_x + 0.05, 0.02),
        (0.5 * (0.045 + dipm.toe_x), 0.06),
        (dipm.heel_x, 0.02),
    ):
        icp["x"] = x
        task.compute(state)
        assert task.weights[0] == pytest.approx(expected), x
    constant = TrunkOrientationTask(layout, np.ones(dipm.nq), 0.1, 10.0, 6.0, 0.0, 1.0, edges, lambda: dipm.toe_x)
    constant.compute(state)
    assert constant.weights[0] == 0.1 and QpSettings().trunk_yield == 1.0
    with pytest.raises(ValueError, match="trunk_yield"):
        QpSettings(trunk_yield=0.0)


def test_a_controller_composed_from_the_callers_tasks(dipm):
    """``tasks=``: the caller's list replaces the QP's own. Exactly :func:`default_tasks` gives the
    default controller's torques to the bit; without the posture task the QP still solves, differently."""
    from tulip_qp.controllers.qp import default_tasks
    from tulip_qp.qp.tasks import PostureTask

    def without_posture(controller):
        tasks = default_tasks(controller)
        return [task for task in tasks if not isinstance(task, PostureTask)]

    q = nominal_posture(dipm) + 0.05
    v = np.full(dipm.nq, 0.3)
    torques = {}
    for label, options in (
        ("default", {}),
        ("explicit", {"tasks": default_tasks}),
        ("mine", {"tasks": without_posture}),
    ):
        controller = make_controller("qp", dipm, **options)
        torques[label] = [controller(q + 0.01 * step, v) for step in range(5)]
        assert not controller.status.solver_failed, label
    assert not any(isinstance(task, PostureTask) for task in controller.problem.tasks)
    assert all(np.array_equal(a, b) for a, b in zip(torques["default"], torques["explicit"], strict=True))
    assert not np.allclose(torques["default"][-1], torques["mine"][-1], atol=1e-6)
