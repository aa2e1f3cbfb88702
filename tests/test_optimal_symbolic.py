"""The CasADi chain equals Pinocchio: RNEA, ABA, mass matrix, ground wrench and CoM at random states."""

import numpy as np
import pinocchio as pin
import pytest

pytest.importorskip("casadi")

import casadi as ca  # noqa: E402

from tulip_qp.dynamics import com_above_foot, ground_wrench  # noqa: E402
from tulip_qp.optimal.symbolic import SymbolicChain  # noqa: E402
from tulip_qp.push import GaussianPush, PushApplicator  # noqa: E402


def functions(robot, frame):
    applicator = PushApplicator(robot, GaussianPush(0.0, frame=frame))
    placement = robot.model.frames[applicator.frame_id]
    chain = SymbolicChain(robot, placement.parentJoint, placement.placement.act(applicator.point))
    n = robot.nq
    q, v, a, tau = (ca.SX.sym(name, n) for name in ("q", "v", "a", "tau"))
    force = ca.SX.sym("F")
    torques, wrench = chain.rnea(q, v, a, force)
    return applicator, {
        "rnea": ca.Function("rnea", [q, v, a, force], [torques, wrench]),
        "aba": ca.Function("aba", [q, v, tau, force], [chain.aba(q, v, tau, force)]),
        "mass": ca.Function("mass", [q], [chain.mass_matrix(q)]),
        "com": ca.Function("com", [q], [chain.com(q)]),
        "point": ca.Function("point", [q], [chain.push_point_world(q)]),
    }


@pytest.mark.parametrize("name", ["dipm", "tulip"])
@pytest.mark.parametrize("frame", ["push", "trunk_com"])
def test_symbolic_dynamics_equal_pinocchio(name, frame, request):
    robot = request.getfixturevalue(name)
    model, data = robot.model, robot.data()
    applicator, f = functions(robot, frame)
    floating = robot.floating_model.createData()
    rng = np.random.default_rng(11)
    for _ in range(25):
        q = rng.uniform(robot.lower, robot.upper)
        v, a, tau = rng.uniform(-5, 5, robot.nq), rng.uniform(-30, 30, robot.nq), rng.uniform(-24, 24, robot.nq)
        force = rng.uniform(-300, 300)
        pin.forwardKinematics(model, data, q)
        fext = applicator.external_forces(data, force)
        torques, wrench = (np.array(item).ravel() for item in f["rnea"](q, v, a, force))
        assert np.abs(torques - pin.rnea(model, data, q, v, a, fext)).max() < 1e-10
        assert np.abs(wrench - ground_wrench(robot, data, q, v, a, fext)).max() < 1e-10
        pin.forwardKinematics(model, data, q)
        expected = pin.aba(model, data, q, v, tau, applicator.external_forces(data, force))
        assert np.abs(np.array(f["aba"](q, v, tau, force)).ravel() - expected).max() < 1e-10
        assert np.abs(np.array(f["mass"](q)) - pin.crba(model, data, q)).max() < 1e-10
        configuration = robot.floating_configuration(q)
        com, _ = com_above_foot(robot, robot.floating_model, floating, configuration, np.zeros(robot.nq + 3))
        assert np.abs(np.array(f["com"](q)).ravel() - com).max() < 1e-12
        pin.forwardKinematics(model, data, q)
        assert np.abs(np.array(f["point"](q)).ravel() - applicator.point_world(data)[[0, 2]]).max() < 1e-12
