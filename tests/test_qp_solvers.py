"""Every installed QP backend gives the same torques; an infeasible state gives the fallback, not an exception."""

import numpy as np
import pytest

from tulip_qp.controllers import make_controller
from tulip_qp.controllers.qp_solver import QpSolver, available_backends
from tulip_qp.model import load_robot
from tulip_qp.posture import nominal_posture

STATES = {
    # mid-push: CoP at the toe, hip lunging (torque and CoP rows active)
    "dipm": [(np.array([-0.06, -0.05]), np.array([0.3, -2.0])), (np.array([0.02, -0.4]), np.array([0.7, -3.5]))],
    "tulip": [
        (np.array([-0.06, 0.0, -0.05]), np.array([0.3, 0.0, -2.0])),
        (np.array([0.0, 0.3, -0.4]), np.array([0.5, 0.2, -3.0])),
    ],
}


@pytest.mark.parametrize("name", ["dipm", "tulip"])
@pytest.mark.parametrize("controller_name", ["qp", "qp-ankle"])
def test_backends_agree(name, controller_name):
    if (name, controller_name) == ("tulip", "qp-ankle"):
        # known miss: the dominant hip-lock weight makes H ill-conditioned (cond ~3e6 with the free knee);
        # OSQP reaches its iteration cap at 1e-8 on the second state
        pytest.xfail("OSQP does not converge to 1e-8 on the hip-locked TULip problem")
    robot = load_robot(name)
    backends = available_backends()
    assert "proxqp" in backends and "osqp" in backends
    for q, v in STATES[name]:
        torques = {}
        for backend in backends:
            controller = make_controller(controller_name, robot, solver=backend)
            torques[backend] = controller(q, v)
            assert not controller.status.solver_failed, backend
        for backend, tau in torques.items():
            assert tau == pytest.approx(torques["proxqp"], abs=1e-5), backend


def test_persistent_proxqp_matches_fresh_solve(dipm):
    """The warm-started solver gives the same answer as a fresh one on a sequence of states."""
    controller = make_controller("qp", dipm)
    fresh = QpSolver("proxqp")
    for q, v in STATES["dipm"] * 3:
        tau = controller(q, v)
        problem, state = controller.build(q, v)
        fresh.reset()
        x = fresh.solve(*problem.matrices())
        T, t = state.torque_map()
        assert tau == pytest.approx(np.clip(T @ x + t, -dipm.effort_limit, dipm.effort_limit), abs=1e-6)


@pytest.mark.parametrize("backend", available_backends())
def test_infeasible_state_falls_back(dipm, backend):
    controller = make_controller("qp", dipm, solver=backend)
    q = nominal_posture(dipm)
    first = controller(q, np.zeros(dipm.nq))
    assert not controller.status.solver_failed
    # absurd: the hip far beyond its range and spinning outwards; no acceleration meets every row
    absurd_q, absurd_v = np.array([0.9, -3.0]), np.array([40.0, -60.0])
    tau = controller(absurd_q, absurd_v)
    assert controller.status.solver_failed
    assert controller.status.mode == "fallback"
    assert np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= dipm.effort_limit)
    # the next normal state solves again
    controller(q, np.zeros(dipm.nq))
    assert not controller.status.solver_failed
    assert controller(q, np.zeros(dipm.nq)) == pytest.approx(first, abs=1e-6)


def test_nan_state_does_not_raise(dipm):
    controller = make_controller("qp", dipm)
    tau = controller(np.array([np.nan, 0.0]), np.zeros(2))
    assert controller.status.solver_failed
    assert np.all(np.isfinite(tau))


def test_unknown_backend_is_refused(dipm):
    with pytest.raises(ValueError, match="not installed"):
        make_controller("qp", dipm, solver="no-such-solver")
