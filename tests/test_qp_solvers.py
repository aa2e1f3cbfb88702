"""Every installed QP backend gives the same torques; an infeasible state gives the fallback, not an exception."""

import numpy as np
import pytest

from tulip_qp.controllers import make_controller
from tulip_qp.model import load_robot
from tulip_qp.posture import nominal_posture
from tulip_qp.qp.solver import QpSolver, available_backends

STATES = {
    # mid-push: CoP at the toe, hip lunging (torque and CoP rows active)
    "dipm": [(np.array([-0.06, -0.05]), np.array([0.3, -2.0])), (np.array([0.02, -0.4]), np.array([0.7, -3.5]))],
    "tulip": [
        (np.array([-0.06, 0.0, -0.05]), np.array([0.3, 0.0, -2.0])),
        (np.array([0.0, 0.3, -0.4]), np.array([0.5, 0.2, -3.0])),
    ],
}


def test_reference_backends_are_installed():
    assert {"daqp", "proxqp", "osqp"} <= set(available_backends())  # core dependencies


def backend_cases():
    """(model, controller, backend) for every installed backend.

    OSQP used to miss the hip-locked TULip problem (an xfail): with the contact forces in units of
    the robot's weight and the foot rows as a cost, H is far better conditioned and it converges.
    """
    return [
        (name, controller_name, backend)
        for name in ("dipm", "tulip")
        for controller_name in ("qp", "qp-ankle")
        for backend in available_backends()
    ]


@pytest.mark.parametrize("name, controller_name, backend", backend_cases())
def test_backends_agree(name, controller_name, backend):
    robot = load_robot(name)
    reference = make_controller(controller_name, robot, solver="daqp")
    controller = make_controller(controller_name, robot, solver=backend)
    for q, v in STATES[name]:
        tau = controller(q, v)
        assert not controller.status.solver_failed
        # OSQP is a first-order method (ADMM): it meets its 1e-8 residuals, not 1e-8 on the torques
        assert tau == pytest.approx(reference(q, v), abs=1e-4 if backend == "osqp" else 1e-7)


@pytest.mark.parametrize("backend", ["daqp", "proxqp"])
def test_warm_started_solver_matches_fresh_solve(dipm, backend):
    """The warm-started solver (DAQP's active set, ProxQP's persistent QP) gives a fresh solver's answer."""
    controller = make_controller("qp", dipm, solver=backend)
    fresh = QpSolver(backend)
    for q, v in STATES["dipm"] * 3:
        controller(q, v)
        fresh.reset()
        solution = fresh.solve(controller.problem, retry=False)  # the problem of the step just taken
        assert solution.status == "solved"
        assert solution.x == pytest.approx(controller.last_solution, abs=1e-8)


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


def test_a_failed_warm_start_is_retried_by_daqp_from_scratch_the_same_every_time():
    """A step of tulip ``qp`` (SEA, sensing, the rod) where DAQP's warm start from the previous
    working set fails (``tests/reference/daqp_warm_start_failure.npz``). The retry is DAQP from
    scratch, the same bits every time; ProxQP, the retry before, returned one of two answers a few
    ulps apart for this problem, and the experiment's runs differed from one process to the next."""
    from pathlib import Path
    from types import SimpleNamespace

    from tulip_qp.qp.solver import QpSolver

    data = np.load(Path(__file__).parent / "reference" / "daqp_warm_start_failure.npz")
    problem = SimpleNamespace(H=data["H"], g=data["g"], C=data["C"], lower_all=data["lower"], upper_all=data["upper"])
    answers = set()
    for _ in range(10):
        solver = QpSolver("daqp")
        solver._sense = np.zeros(len(data["lower"]), dtype=np.int32)
        solver._active, solver._warm = data["active"].copy(), True  # the working set the run carried here
        solution = solver.solve(problem)
        assert (solution.status, solution.backend) == ("retried", "daqp")
        answers.add(solution.x.tobytes())
    assert len(answers) == 1
