"""The largest-push problem: its optimum holds every limit in the simulator, and it moves the right way."""

import re

import numpy as np
import pinocchio as pin
import pytest

pytest.importorskip("casadi")

from tulip_qp.model import URDF_DIR, load_robot  # noqa: E402
from tulip_qp.optimal.bound import BoundError, compute_bound  # noqa: E402
from tulip_qp.optimal.certify import certify  # noqa: E402
from tulip_qp.optimal.problem import BoundProblem  # noqa: E402
from tulip_qp.optimal.settings import BoundSettings  # noqa: E402
from tulip_qp.push import GaussianPush  # noqa: E402


def test_tiny_horizon_optimum_holds_every_limit_when_resimulated(dipm):
    settings = BoundSettings(model="dipm", hip="free")
    problem = BoundProblem(dipm, settings, 0.001, 0.3)
    solution = problem.solve(problem.rest_guess(1.0))
    assert solution.success, solution.status
    assert solution.residuals["defect_max"] < 1e-8 and solution.residuals["row_violation_max"] < 1e-8
    trajectory = solution.trajectory
    assert trajectory.impulse > 1.0
    # no anticipation: the static torques until the onset c - 3 sigma
    static = pin.computeGeneralizedGravity(dipm.model, dipm.data(), trajectory.q[0])
    before = trajectory.t[:-1] < settings.onset - 1e-12
    assert np.abs(trajectory.tau[before] - static).max() < 1e-12
    assert np.all(np.abs(trajectory.tau) <= dipm.effort_limit + 1e-9)
    assert np.all((dipm.heel_x <= trajectory.cop) & (trajectory.cop <= dipm.toe_x))
    assert np.all(np.abs(trajectory.wrench[:, 0]) <= settings.friction * trajectory.wrench[:, 1] + 1e-9)
    assert np.abs(trajectory.v[-1]).max() < 1e-9
    push = GaussianPush.from_impulse(trajectory.impulse, sigma=settings.sigma, frame=settings.push_frame)
    checks = certify(dipm, trajectory, push, settings.min_normal_force)
    assert checks["certified"], checks
    assert checks["ankle_saturated_steps"] == 0 and checks["torque_saturated_steps"] == 0
    assert checks["slipping_steps"] == 0 and checks["min_normal_force_N"] >= settings.min_normal_force
    assert checks["tracking_error_max_rad"] < 1e-6


def _variant(tmp_path, name, pattern, replacement):
    text = (URDF_DIR / "dipm.urdf").read_text()
    changed, count = re.subn(pattern, replacement, text, flags=re.S)
    assert count == 1
    path = tmp_path / f"{name}.urdf"
    path.write_text(changed)
    return str(path)


def _coarse_bound(model, hip):
    settings = BoundSettings(model=model, hip=hip)
    problem = BoundProblem(load_robot(model), settings, 0.01, 1.0)
    solution = problem.solve(problem.rest_guess(1.0))
    assert solution.success, solution.status
    return solution.trajectory.impulse


def test_stronger_hip_raises_only_the_hip_free_bound_and_a_higher_push_lowers_both(tmp_path):
    strong = _variant(tmp_path, "strong_hip", r'(<joint name="hip_pitch".*?effort=")24(")', r"\g<1>40\g<2>")
    high = _variant(tmp_path, "high_push", r'(<joint name="push_fixed".*?<origin xyz="0 0 )0\.250', r"\g<1>0.400")
    base = {hip: _coarse_bound("dipm", hip) for hip in ("free", "locked")}
    assert _coarse_bound(strong, "free") > base["free"] + 0.02
    assert _coarse_bound(strong, "locked") == pytest.approx(base["locked"], rel=1e-6)
    assert _coarse_bound(high, "free") < base["free"] * 0.99
    assert _coarse_bound(high, "locked") < base["locked"] * 0.99


def test_no_solution_is_a_clear_error():
    settings = BoundSettings(model="dipm", hip="locked", min_normal_force=1000.0)
    with pytest.raises(BoundError, match="no solution found on the 10 ms grid .*Infeasible"):
        compute_bound(settings, steps=(0.01,), horizon=0.3, certify_bound=False, sensitivity=False, report=str)


def test_a_robot_that_cannot_stand_is_named(tmp_path):
    weak = _variant(tmp_path, "weak_ankle", r'(<joint name="ankle_pitch".*?effort=")24(")', r"\g<1>2\g<2>")
    with pytest.raises(ValueError, match="needs .* N m at joint 'ankle_pitch', beyond its effort 2 N m"):
        BoundProblem(load_robot(weak), BoundSettings(model=weak), 0.01, 0.3)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"hip": "bent"}, "bound hip must be one of free, locked, got 'bent'"),
        ({"sigma": -0.01}, "bound sigma must be a finite number > 0, got -0.01"),
        ({"centre": 0.01}, "the push must start after t = 0"),
        ({"min_normal_force": -1.0}, "bound min_normal_force must be a finite number >= 0 N, got -1.0"),
    ],
)
def test_bad_settings_are_named(kwargs, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        BoundSettings(**kwargs)


def test_bad_grid_is_named(dipm):
    with pytest.raises(ValueError, match=re.escape("grid step must lie in (0, 0.05] s, got 0.2")):
        BoundProblem(dipm, BoundSettings(), 0.2, 1.0)
    with pytest.raises(ValueError, match="horizon must be longer than the push"):
        BoundProblem(dipm, BoundSettings(), 0.01, 0.05)
