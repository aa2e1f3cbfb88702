"""Active constraints: the QP's active set is what its solution says, the VMC's saturations match its
law, a run logs them per step, and a search names the constraints that bound its limit."""

import numpy as np
import pytest
from wrapped_controller import WrappedController

from tulip_qp.controllers import make_controller
from tulip_qp.explain.active_constraints import intervals, limited_by
from tulip_qp.posture import equilibrium_posture
from tulip_qp.push import GaussianPush
from tulip_qp.run_log import RunLog
from tulip_qp.simulation import SimulationConfig, Simulator
from tulip_qp.sweep import SweepJob, format_table, largest_impulse


def _active_names(controller) -> list[str]:
    return [name for bit, name in enumerate(controller.constraint_names) if controller.status.active >> bit & 1]


@pytest.mark.parametrize("model", ["dipm", "tulip"])
def test_qp_active_rows_sit_at_their_bounds_and_the_rest_hold(model, request):
    """Over the steps of a hard push, every row DAQP reports active is at the bound of its side, and
    every row is within its bounds: checked from the problem's own arrays, not from DAQP."""
    robot = request.getfixturevalue(model)
    controller = make_controller("qp", robot)
    simulator = Simulator(robot)
    q0 = equilibrium_posture(robot, controller, controller.icp_desired, simulator.stop_torque)
    seen: set[str] = set()
    original = controller.solver.solve

    def checked(problem, retry=True):
        solution = original(problem, retry)
        if solution.ok and solution.active is not None and solution.multipliers is not None:
            values = np.concatenate([solution.x, problem.C @ solution.x])
            scale = np.maximum(1.0, np.abs(values))
            upper, lower = problem.upper_all, problem.lower_all
            assert np.all(values <= upper + 1e-7 * scale) and np.all(values >= lower - 1e-7 * scale)
            at_upper, at_lower = solution.active > 0, solution.active < 0
            assert np.allclose(values[at_upper], upper[at_upper], atol=1e-6 * scale[at_upper].max(initial=1.0))
            assert np.allclose(values[at_lower], lower[at_lower], atol=1e-6 * scale[at_lower].max(initial=1.0))
            for row in np.flatnonzero(solution.active):
                label = problem.labels[row][0 if solution.active[row] < 0 else 1]
                if label:
                    seen.add(label)
        return solution

    controller.solver.solve = checked
    log = simulator.run(controller, GaussianPush.from_impulse(6.0 if model == "dipm" else 5.5), q0, duration=1.0)
    assert "cop at toe" in seen  # a push this hard drives the CoP to the toe
    # the logged masks name the same constraints as the rows, and only while the QP solved
    logged = {name for spans in [intervals(log.t, log.active, log.meta["constraint_names"])] for name in spans}
    assert "cop at toe" in logged and logged <= seen
    assert not log.active[log.solver_failed].any()


def test_cop_at_toe_means_the_heel_carries_its_minimum(dipm):
    """The name is the physics: while "cop at toe" is active the heel's force is at its floor (f_min
    raised by the hold margin's drop that step, which is above f_min on some of them)."""
    controller = make_controller("qp-ankle", dipm)
    simulator = Simulator(dipm)
    q0 = equilibrium_posture(dipm, controller, controller.icp_desired, simulator.stop_torque)
    unit = controller.layout.force_unit
    heel = controller.layout.force(0, 1)
    steps, floors = [], []

    def check(controller):
        if "cop at toe" in _active_names(controller):
            steps.append(controller.last_solution[heel] * unit)
            floors.append(controller.contact_forces.lower[0] * unit)

    simulator.run(_Checked(controller, check), GaussianPush.from_impulse(5.9), q0, duration=0.6)
    assert len(steps) > 10
    assert min(floors) > controller.gains.min_edge_force - 1e-9 and max(floors) > controller.gains.min_edge_force + 0.1
    assert steps == pytest.approx(floors, abs=1e-6)


class _Checked(WrappedController):
    """A controller that calls ``check(controller)`` after each step."""

    def __init__(self, controller, check):
        super().__init__(controller)
        self._check = check
        self.constraint_names = controller.constraint_names

    def __call__(self, q, v, foot=None, torque=None):
        tau = self.controller(q, v, foot, torque)
        self._check(self.controller)
        return tau


def test_vmc_reports_its_cop_and_torque_saturations(dipm):
    controller = make_controller("vmc-hip-ankle", dipm)
    simulator = Simulator(dipm)
    q0 = equilibrium_posture(dipm, controller, controller.icp_desired, simulator.stop_torque)
    log = simulator.run(controller, GaussianPush.from_impulse(5.5), q0, duration=1.0)
    toe = np.array([bool(mask & 1) for mask in log.active])
    assert toe.any()
    np.testing.assert_array_equal(toe, log.cop_desired >= dipm.toe_x)
    effort = dipm.effort_limit
    for joint, name in enumerate(dipm.joint_names):
        bit = log.meta["constraint_names"].index(f"{name} torque max")
        np.testing.assert_array_equal((log.active >> bit) & 1 == 1, log.tau_command[:, joint] > effort[joint])


def test_intervals_merge_short_gaps_and_limited_by_ranks_what_lasted_longer():
    t = np.arange(0.0, 1.0, 0.001)
    masks = np.zeros(len(t), dtype=np.int64)
    masks[100:200] |= 1  # a: 0.1-0.2 s
    masks[203:300] |= 1  # 3 ms later: the same interval
    masks[500:520] |= 2  # b: 20 ms
    spans = intervals(t, masks, ["a", "b", "c"])
    assert spans == {"a": [[0.1, 0.3]], "b": [[0.5, 0.52]]}
    recovered = {"a": [[0.1, 0.28]], "b": [[0.5, 0.52]]}
    (entry,) = limited_by(spans, recovered)  # b lasted as long in the recovered run: not it
    assert entry == {"constraint": "a", "t_start_s": 0.1, "t_end_s": 0.3, "active_s": 0.2}
    # nothing lasted longer: the fallen run's longest ones
    assert [e["constraint"] for e in limited_by(spans, spans)] == ["a", "b"]
    assert limited_by({}, None) == []


def test_a_search_names_what_bound_its_limit_within_the_fallen_run(tmp_path):
    """The JSON's ``limited_by`` of a real search: constraints the controller declares, intervals inside
    the fallen run, and the table's column shows the first."""
    job = SweepJob("dipm", "qp-ankle", step=1.0, tolerance=0.5, config=SimulationConfig(settle_time=1.0))
    result = largest_impulse(job)
    assert result.limited_by, result
    names = make_controller("qp-ankle", _robot("dipm")).constraint_names
    fall_time = float(result.fall_reason.rsplit("t = ", 1)[1].split(" s")[0])
    for entry in result.limited_by:
        assert entry["constraint"] in names
        assert 0.0 <= entry["t_start_s"] < entry["t_end_s"] <= fall_time + 0.002
        assert 0.0 < entry["active_s"] <= entry["t_end_s"] - entry["t_start_s"] + 1e-9
    assert result.limited_by[0]["constraint"] in format_table([result])


def test_the_mask_survives_a_log_round_trip(dipm, tmp_path):
    controller = make_controller("qp", dipm)
    log = Simulator(dipm).run(
        controller, GaussianPush.from_impulse(5.0), equilibrium_posture(dipm, controller), duration=0.3
    )
    again = RunLog.load(log.save(tmp_path / "run.npz"))
    np.testing.assert_array_equal(again.active, log.active)
    assert again.meta["constraint_names"] == list(controller.constraint_names)


def _robot(name):
    from tulip_qp.model import load_robot

    return load_robot(name)


def test_the_optimum_s_constraints_are_read_in_the_same_vocabulary(dipm):
    """A synthetic optimum: a torque at its effort, the CoP at the toe and the hip at its range end are
    named as the QP names them, for the steps they hold."""
    from tulip_qp.explain import optimum_activity
    from tulip_qp.optimal.trajectory import Trajectory

    t = np.arange(0.0, 0.101, 0.001)
    steps = len(t) - 1
    tau = np.zeros((steps, dipm.nq))
    tau[10:30, dipm.ankle] = dipm.effort_limit[dipm.ankle]
    q = np.zeros((len(t), dipm.nq))
    q[50:60, dipm.hip] = dipm.lower[dipm.hip]
    wrench = np.tile([0.0, 100.0, 0.0], (steps, 1))
    cop = np.full(steps, dipm.foot_middle_x)
    cop[20:40] = dipm.toe_x
    trajectory = Trajectory(t, q, np.zeros_like(q), tau, 5.0, np.zeros_like(tau), wrench, np.zeros(len(t)), cop)
    activity = optimum_activity(dipm, trajectory, friction=0.7, min_normal_force=1.0)
    ankle, hip = dipm.joint_names[dipm.ankle], dipm.joint_names[dipm.hip]
    assert activity == {
        f"{ankle} torque max": [[0.01, 0.03]],
        "cop at toe": [[0.02, 0.04]],
        f"{hip} range lower": [[0.05, 0.06]],
    }


def test_explain_sets_the_controller_beside_the_optimum(capsys):
    """``tulip-qp explain`` on the stored dipm bound: the qp run falls at the bound's impulse, and the
    comparison covers only the time until its fall; a missing bound is one line and exit code 2."""
    from tulip_qp.cli import main
    from tulip_qp.explain import explain

    result = explain("dipm", "qp")
    fall = float(result["outcome"].rsplit("t = ", 1)[1].split(" s")[0])
    assert result["impulse_Ns"] == pytest.approx(result["bound_Ns"], abs=0.01)
    assert "cop at toe" in result["optimum"] and "cop at toe" in result["controller_activity"]
    for spans in result["optimum"].values():
        assert spans[-1][1] <= fall + 0.002
    assert result["differences"]
    assert main(["explain", "--bound-dir", "/nonexistent/bounds"]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and "tulip-qp bound --model dipm" in error[0]
